// Modes as enums with one table of names each: an enum E declares its (value, name) pairs once, in
// EnumNames<E> beside it, and name(e), find_enum<E>(text) and enum_names<E>() read that table. The
// command line, view files, stats and messages spell a mode by its name; the code compares enums.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace candela {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

// Specialised beside each enum: `static constexpr std::array<EnumName<E>, N> table` (the order of
// --help, of the choices messages list, and of enum_names).
template <class E>
struct EnumNames;

template <class E>
concept NamedEnum = requires { EnumNames<E>::table; };

// The name of `e` in its table ("?" for a value outside it, which no code makes).
template <NamedEnum E>
constexpr const char* name(E e) {
  for (const EnumName<E>& n : EnumNames<E>::table)
    if (n.value == e) return n.name;
  return "?";
}

// The value named `text` (exact spelling), or nullopt.
template <NamedEnum E>
constexpr std::optional<E> find_enum(std::string_view text) {
  for (const EnumName<E>& n : EnumNames<E>::table)
    if (text == n.name) return n.value;
  return std::nullopt;
}

// Every name in table order, for --help and the messages that list the choices.
template <NamedEnum E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const EnumName<E>& n : EnumNames<E>::table) names.emplace_back(n.name);
  return names;
}

}  // namespace candela
