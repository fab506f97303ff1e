// Errors, in pbrt's three tiers:
//  - user errors (bad file, bad option, bad scene) throw UserError; the CLI prints its one line and exits 2;
//  - invariants are checked with CANDELA_CHECK (always on, for cheap checks) or CANDELA_DCHECK (debug only,
//    for hot paths);
//  - nothing throws inside the per-ray hot path.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace candela {

// A problem with the user's input. what() is one line: "<file or element>: <what is wrong>".
class UserError : public std::runtime_error {
 public:
  explicit UserError(const std::string& message) : std::runtime_error(message) {}
};

template <typename... Args>
[[noreturn]] void throw_user_error(fmt::format_string<Args...> format, Args&&... args) {
  throw UserError(fmt::format(format, std::forward<Args>(args)...));
}

[[noreturn]] void check_failed(const char* expr, const char* file, int line);

}  // namespace candela

#define CANDELA_CHECK(expr) \
  do {                      \
    if (!(expr)) ::candela::check_failed(#expr, __FILE__, __LINE__); \
  } while (0)

#ifdef NDEBUG
#define CANDELA_DCHECK(expr) \
  do {                       \
  } while (0)
#else
#define CANDELA_DCHECK(expr) CANDELA_CHECK(expr)
#endif
