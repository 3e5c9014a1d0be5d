#pragma once

// Invariant checks, after Drake's DRAKE_ASSERT / DRAKE_DEMAND (drake/common/drake_assert.h):
//
//  - FRAMEGRAPH_DEMAND(condition) always runs. Use it where a broken invariant would corrupt
//    memory or silently give wrong answers and the check is cheap next to the work around it.
//  - FRAMEGRAPH_ASSERT(condition) runs only when kFramegraphAssertIsArmed: Debug builds (no
//    NDEBUG), or any build compiled with FRAMEGRAPH_ENABLE_ASSERTS. It costs nothing otherwise
//    (the condition is compiled, so it cannot rot, but never evaluated). Use it for checks that
//    are too expensive for the hot path (e.g. "this time cache is still sorted") or that guard a
//    caller's precondition (e.g. MakeUnchecked's unit quaternion).
//
// A failed check prints "framegraph: <kind> failed: <condition> at <file>:<line>" to stderr and
// calls std::abort(): it reports a bug in framegraph (or a broken precondition), never bad input.
// Bad input is refused with a Result error (STYLE: three error tiers); an assertion must not be
// reachable from any input a peer or a user can send.
//
// Tests guard Debug-only checks with `if (!kFramegraphAssertIsArmed) GTEST_SKIP()`, as Drake's
// tests do with kDrakeAssertIsArmed.

#if defined(FRAMEGRAPH_ENABLE_ASSERTS) && defined(FRAMEGRAPH_DISABLE_ASSERTS)
#error "FRAMEGRAPH_ENABLE_ASSERTS and FRAMEGRAPH_DISABLE_ASSERTS are mutually exclusive"
#endif

#if defined(FRAMEGRAPH_ENABLE_ASSERTS) || (!defined(NDEBUG) && !defined(FRAMEGRAPH_DISABLE_ASSERTS))
#define FRAMEGRAPH_ASSERT_IS_ARMED 1
#else
#define FRAMEGRAPH_ASSERT_IS_ARMED 0
#endif

namespace framegraph::core {

/// True when FRAMEGRAPH_ASSERT checks its condition in this translation unit's build.
inline constexpr bool kFramegraphAssertIsArmed = FRAMEGRAPH_ASSERT_IS_ARMED != 0;

namespace internal {
/// Prints the failure and aborts. Out of line and cold, so a check costs one compare and a
/// never-taken branch at its call site.
[[noreturn]] [[gnu::cold]] void AssertionFailed(const char* kind, const char* condition, const char* file,
                                                int line) noexcept;
}  // namespace internal

}  // namespace framegraph::core

// One check, named by the macro that made it.
#define FRAMEGRAPH_INTERNAL_CHECK(kind, condition)                                               \
  do {                                                                                           \
    if (!(condition)) [[unlikely]] {                                                             \
      ::framegraph::core::internal::AssertionFailed(kind, #condition, __FILE__, __LINE__);       \
    }                                                                                            \
  } while (false)

#define FRAMEGRAPH_DEMAND(condition) FRAMEGRAPH_INTERNAL_CHECK("FRAMEGRAPH_DEMAND", condition)

#if FRAMEGRAPH_ASSERT_IS_ARMED
#define FRAMEGRAPH_ASSERT(condition) FRAMEGRAPH_INTERNAL_CHECK("FRAMEGRAPH_ASSERT", condition)
#else
// sizeof keeps the condition compiled (it must stay valid code) without evaluating it.
#define FRAMEGRAPH_ASSERT(condition) static_cast<void>(sizeof(static_cast<bool>(condition)))
#endif
