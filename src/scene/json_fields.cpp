#include "scene/json_fields.h"

#include <fmt/format.h>

#include "core/error.h"
#include "scene/import.h"

namespace candela {

void JsonFields::fail(const std::string& where, const std::string& what) const {
  // One line even when the message quotes the file's own strings (a light type "poi\nt")
  if (where.empty()) throw_user_error("{}: {}", file_, importers::one_line(what));
  throw_user_error("{}: {}: {}", file_, importers::one_line(where), importers::one_line(what));
}

std::string JsonFields::describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::string: return "a string";
    case json::value_t::array: return fmt::format("an array of {}", j.size());
    case json::value_t::object: return "an object";
    default: return j.dump();
  }
}

const JsonFields::json& JsonFields::object(const json& j, const std::string& where,
                                           std::initializer_list<std::string_view> keys) const {
  return object(j, where, std::span<const std::string_view>(keys.begin(), keys.size()));
}

const JsonFields::json& JsonFields::object(const json& j, const std::string& where,
                                           std::span<const std::string_view> keys) const {
  if (!j.is_object()) fail(where, "expected an object, found " + describe(j));
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (std::string_view k : keys) known = known || key == k;
    if (!known) {
      std::string list;
      for (std::string_view k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
      fail(dot(where, key), "unknown key (expected " + list + ")");
    }
  }
  return j;
}

const JsonFields::json& JsonFields::required(const json& j, const std::string& where, const char* key) const {
  if (!j.contains(key)) fail(where, fmt::format("missing \"{}\"", key));
  return j[key];
}

const JsonFields::json& JsonFields::array(const json& j, const std::string& where) const {
  if (!j.is_array()) fail(where, "expected an array, found " + describe(j));
  return j;
}

float JsonFields::number(const json& j, const std::string& where) const {
  if (!j.is_number()) fail(where, "expected a number, found " + describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v) || std::abs(v) > 3.0e38) fail(where, "expected a finite number");
  return float(v);
}

double JsonFields::real(const json& j, const std::string& where) const {
  if (!j.is_number()) fail(where, "expected a number, found " + describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "expected a finite number");
  return v;
}

double JsonFields::number_in(const json& j, const std::string& where, double lo, double hi) const {
  if (!j.is_number()) fail(where, "expected a number, found " + describe(j));
  const double v = j.get<double>();
  if (!(v >= lo && v <= hi)) fail(where, fmt::format("{} is not in [{:g}, {:g}]", j.dump(), lo, hi));
  return v;
}

Vec3f JsonFields::vec3(const json& j, const std::string& where) const {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    fail(where, "expected 3 numbers, found " + describe(j));
  return {number(j[0], where), number(j[1], where), number(j[2], where)};
}

Vec3f JsonFields::color(const json& j, const std::string& where, float max) const {
  Vec3f c;
  if (j.is_number()) c = Vec3f(number(j, where));
  else if (j.is_array() && j.size() == 3) c = vec3(j, where);
  else fail(where, "expected a number or 3 numbers, found " + describe(j));
  if (c.x < 0 || c.y < 0 || c.z < 0) fail(where, "must not be negative");
  if (c.x > max || c.y > max || c.z > max) fail(where, fmt::format("must be at most {:g}", double(max)));
  return c;
}

std::string JsonFields::string(const json& j, const std::string& where) const {
  if (!j.is_string()) fail(where, "expected a string, found " + describe(j));
  std::string s = j.get<std::string>();
  if (s.empty()) fail(where, "must not be empty");
  return s;
}

bool JsonFields::boolean(const json& j, const std::string& where) const {
  if (!j.is_boolean()) fail(where, "expected true or false, found " + describe(j));
  return j.get<bool>();
}

}  // namespace candela
