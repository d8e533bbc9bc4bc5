// Throwing checks for bad input and configuration.
//
//   SYMFM6D_CHECK(cond, "message parts ", value, ...);    throws symfm6d::core::Error
//   SYMFM6D_CHECK_FINITE(x, "what");                      x: double or Eigen expression
//   SYMFM6D_THROW("message parts", ...);
//
// The message is built by streaming every argument; it is prefixed by the failed condition and
// followed by the source location, so a user sees what was wrong and a developer where.
// Use assert() only for internal invariants that no input can break.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace symfm6d::core {

/// The exception every symfm6d check throws. what() holds the full message.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {

template <typename... Args>
std::string StrCat(const Args&... args) {
  std::ostringstream stream;
  ((stream << args), ...);
  return stream.str();
}

[[noreturn]] void ThrowCheckFailure(const char* condition,
                                    const char* file,
                                    int line,
                                    const std::string& message);

}  // namespace internal
}  // namespace symfm6d::core

#define SYMFM6D_THROW(...)                                                  \
  ::symfm6d::core::internal::ThrowCheckFailure(nullptr, __FILE__, __LINE__, \
                                               ::symfm6d::core::internal::StrCat(__VA_ARGS__))

#define SYMFM6D_CHECK(cond, ...)                                                      \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      ::symfm6d::core::internal::ThrowCheckFailure(                                   \
          #cond, __FILE__, __LINE__, ::symfm6d::core::internal::StrCat(__VA_ARGS__)); \
    }                                                                                 \
  } while (false)

#define SYMFM6D_CHECK_FINITE(x, ...) \
  SYMFM6D_CHECK(::symfm6d::core::internal::AllFinite(x), __VA_ARGS__, " contains NaN or Inf")

namespace symfm6d::core::internal {

inline bool AllFinite(double x) { return x - x == 0.0; }

template <typename Derived>
auto AllFinite(const Derived& x) -> decltype(x.allFinite()) {
  return x.allFinite();
}

}  // namespace symfm6d::core::internal
