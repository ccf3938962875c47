// SPDX-License-Identifier: Apache-2.0
// Checks in tiers: CHECK always on (prints the failed condition or both values, then
// aborts), DCHECK only in debug builds. These guard programming errors, never user input:
// bad input is reported through Status.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace xmpvo::detail {

[[noreturn]] inline void CheckFailed(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "xmpvo: internal error: %s:%d: check failed: %s\n", file, line,
               what.c_str());
  std::abort();
}

template <class A, class B>
std::string CheckOpMessage(const char* expr, const A& a, const B& b) {
  std::ostringstream os;
  os << expr << " (" << a << " vs " << b << ")";
  return os.str();
}

}  // namespace xmpvo::detail

#define XMPVO_CHECK(cond) \
  ((cond) ? (void)0 : ::xmpvo::detail::CheckFailed(__FILE__, __LINE__, #cond))

#define XMPVO_CHECK_OP(a, b, op)                                                   \
  do {                                                                             \
    const auto& xmpvo_a_ = (a);                                                    \
    const auto& xmpvo_b_ = (b);                                                    \
    if (!(xmpvo_a_ op xmpvo_b_))                                                   \
      ::xmpvo::detail::CheckFailed(                                                \
          __FILE__, __LINE__,                                                      \
          ::xmpvo::detail::CheckOpMessage(#a " " #op " " #b, xmpvo_a_, xmpvo_b_)); \
  } while (0)

#define XMPVO_CHECK_EQ(a, b) XMPVO_CHECK_OP(a, b, ==)
#define XMPVO_CHECK_NE(a, b) XMPVO_CHECK_OP(a, b, !=)
#define XMPVO_CHECK_LT(a, b) XMPVO_CHECK_OP(a, b, <)
#define XMPVO_CHECK_LE(a, b) XMPVO_CHECK_OP(a, b, <=)
#define XMPVO_CHECK_GT(a, b) XMPVO_CHECK_OP(a, b, >)
#define XMPVO_CHECK_GE(a, b) XMPVO_CHECK_OP(a, b, >=)

#ifdef NDEBUG
#define XMPVO_DCHECK(cond) ((void)0)
#else
#define XMPVO_DCHECK(cond) XMPVO_CHECK(cond)
#endif
