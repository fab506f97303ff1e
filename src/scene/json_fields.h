// Strict, typed reading of a JSON file: every failure is one UserError line naming the file and the
// JSON path of the value ("scene.json: cameras[0].eye: expected 3 numbers, found a string"). The JSON
// scene, view files (`render --view`) and walk edits read through it, so they refuse the same things
// (unknown keys, wrong types, numbers out of range, integers that would wrap or truncate) the same way.
#pragma once

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <concepts>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "core/math.h"

namespace candela {

class JsonFields {
 public:
  using json = nlohmann::json;
  explicit JsonFields(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  // Throws UserError "<file>: <where>: <what>" (or "<file>: <what>" when `where` is empty).
  [[noreturn]] void fail(const std::string& where, const std::string& what) const;

  // "null", "a boolean", "a string", "an array of N", "an object" or the number itself.
  static std::string describe(const json& j);

  // `j`, which must be an object whose keys are all among `keys` (an unknown key fails, naming it
  // and listing the known ones).
  const json& object(const json& j, const std::string& where, std::initializer_list<std::string_view> keys) const;
  const json& object(const json& j, const std::string& where, std::span<const std::string_view> keys) const;
  // j[key] of an object; fails with 'missing "key"' when absent.
  const json& required(const json& j, const std::string& where, const char* key) const;
  const json& array(const json& j, const std::string& where) const;

  // A finite number that fits a float.
  float number(const json& j, const std::string& where) const;
  // A finite number, as a double (settings that must round-trip exactly).
  double real(const json& j, const std::string& where) const;
  // A finite number in [lo, hi].
  double number_in(const json& j, const std::string& where, double lo, double hi) const;
  Vec3f vec3(const json& j, const std::string& where) const;
  // A colour: one number (grey) or three; no component may be negative, nor above `max`.
  Vec3f color(const json& j, const std::string& where, float max = std::numeric_limits<float>::max()) const;
  // A non-empty string.
  std::string string(const json& j, const std::string& where) const;
  bool boolean(const json& j, const std::string& where) const;

  // An integer in [lo, hi] that T represents exactly: a JSON integer, or a number with no fraction
  // (3.0, 1e3). Fractions (2.9), values beyond the range (4294967296 for an int, -1 for an unsigned,
  // 18446744073709551615 for an int64) and non-numbers fail, quoting the value.
  template <std::integral T>
  T integer(const json& j, const std::string& where, T lo = std::numeric_limits<T>::lowest(),
            T hi = std::numeric_limits<T>::max()) const {
    bool ok = false;
    T v{};
    if (j.is_number_unsigned()) {
      const uint64_t u = j.get<uint64_t>();
      ok = std::in_range<T>(u);
      if (ok) v = T(u);
    } else if (j.is_number_integer()) {
      const int64_t s = j.get<int64_t>();
      ok = std::in_range<T>(s);
      if (ok) v = T(s);
    } else if (j.is_number_float()) {
      // Exact only below 2^53 in magnitude, which is also as far as a double's integers go one by one
      const double d = j.get<double>();
      ok = std::isfinite(d) && d == std::floor(d) && std::abs(d) <= 9007199254740992.0 && std::in_range<T>(int64_t(d));
      if (ok) v = T(int64_t(d));
    } else {
      fail(where, "expected an integer, found " + describe(j));
    }
    if (!ok || v < lo || v > hi) fail(where, fmt::format("{} is not an integer from {} to {}", j.dump(), lo, hi));
    return v;
  }

  static std::string at(const std::string& where, size_t i) { return fmt::format("{}[{}]", where, i); }
  static std::string dot(const std::string& where, std::string_view key) {
    return where.empty() ? std::string(key) : where + "." + std::string(key);
  }

 private:
  std::string file_;
};

}  // namespace candela
