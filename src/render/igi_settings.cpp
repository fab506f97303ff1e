#include "render/igi_settings.h"

#include <fmt/format.h>

#include <cmath>
#include <type_traits>

#include "core/error.h"

namespace candela {

namespace {

// "1, 3 or 5", "'dither' or 'diffusion'"
std::string choice_list(const std::vector<std::string>& choices, bool quoted) {
  std::string list;
  const size_t n = choices.size();
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) list += i + 1 == n ? " or " : ", ";
    list += quoted ? fmt::format("'{}'", choices[i]) : choices[i];
  }
  return list;
}

std::string choice_list(const IgiRange& r, bool quoted) {
  std::vector<std::string> choices;
  for (const char* c : r.choices)
    if (c) choices.emplace_back(c);
  return choice_list(choices, quoted);
}

template <class T>
bool is_choice(const IgiRange& r, const T& value) {
  const std::string v = fmt::format("{}", value);
  for (const char* c : r.choices)
    if (c && v == c) return true;
  return false;
}

}  // namespace

template <class T>
std::string igi_range_problem(const IgiRange& r, const T& value) {
  using Kind = IgiRange::Kind;
  if constexpr (NamedEnum<T> || std::is_same_v<T, bool>) {
    return "";
  } else {
    const double v = double(value);
    switch (r.kind) {
      case Kind::Any:
        return "";
      case Kind::Between:
        if (v < r.lo || v > r.hi) return fmt::format("{} must be between {} and {}", value, int64_t(r.lo), int64_t(r.hi));
        return "";
      case Kind::Interval:
        // Written so that NaN fails
        if (!((r.lo_open ? v > r.lo : v >= r.lo) && (r.hi_open ? v < r.hi : v <= r.hi)))
          return fmt::format("{} must be in {}{}, {}{}", value, r.lo_open ? '(' : '[', r.lo, r.hi, r.hi_open ? ')' : ']');
        return "";
      case Kind::Distance:
        if (!(v >= 0) || !std::isfinite(v)) return fmt::format("{} must be a finite distance >= 0", value);
        return "";
      case Kind::AtMost:
        if (v > r.hi) return fmt::format("{} is more than {}", value, r.hi_name);
        return "";
      case Kind::OneOf:
        if (!is_choice(r, value)) return fmt::format("{} must be {}", value, choice_list(r, false));
        return "";
    }
    return "";
  }
}

template std::string igi_range_problem(const IgiRange&, const uint32_t&);
template std::string igi_range_problem(const IgiRange&, const int&);
template std::string igi_range_problem(const IgiRange&, const float&);
template std::string igi_range_problem(const IgiRange&, const double&);
template std::string igi_range_problem(const IgiRange&, const bool&);
template std::string igi_range_problem(const IgiRange&, const VplPdf&);
template std::string igi_range_problem(const IgiRange&, const VplCounts&);

std::string igi_name_problem(std::string_view text, const std::vector<std::string>& names) {
  return fmt::format("'{}' must be {}", text, choice_list(names, true));
}

std::optional<IgiProblem> igi_settings_problem(const IgiSettings& s, const std::optional<IgiBadName>& bad_name) {
  std::optional<IgiProblem> first;
  size_t index = 0;
  visit_igi_fields(s, [&](const auto& value, const IgiField& field) {
    const size_t i = index++;
    if (first) return;
    if (bad_name && bad_name->index == i) first = bad_name->problem;
    else if (std::string what = igi_range_problem(field.range, value); !what.empty()) first = IgiProblem{field, std::move(what)};
  });
  return first;
}

void validate_igi_settings(const IgiSettings& s, const std::optional<IgiBadName>& bad_name) {
  if (const std::optional<IgiProblem> p = igi_settings_problem(s, bad_name)) throw_user_error("{}: {}", p->field.option, p->what);
}

}  // namespace candela
