// Integers from text that refuse what their type cannot represent. Every integer Candela reads from a
// user (command-line values it parses itself, JSON files, OBJ face indices) goes through here or
// through JsonFields::integer (scene/json_fields.h), so that nothing wraps (4294967296 read as 0,
// 18446744073709551615 as -1), truncates (2.9 read as 2) or silently drops a sign.
#pragma once

#include <charconv>
#include <concepts>
#include <optional>
#include <string_view>

namespace candela {

// `text` as a T when it is exactly a decimal integer that T holds: an optional '-' (signed types
// only), then digits, nothing else (no '+', no spaces, no fraction, no exponent). Empty otherwise,
// including on overflow.
template <std::integral T>
std::optional<T> parse_integer(std::string_view text) {
  if (text.empty()) return std::nullopt;
  if constexpr (std::is_unsigned_v<T>) {
    if (text.front() == '-') return std::nullopt;  // from_chars would refuse it too; say why here
  }
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace candela
