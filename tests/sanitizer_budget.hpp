// Under the sanitizers a test checks memory and undefined behaviour along its code paths, not its
// figures: repetitions that only change the numbers (more sets, more angles, more seeds) run fewer
// times there, and the optimised builds check every one.
#pragma once

namespace twinrig::test {

#ifdef TWINRIG_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// `full` repetitions in the optimised builds, `sanitized` (at least one) under the sanitizers.
constexpr int repetitions(int full, int sanitized = 1) { return kSanitized ? sanitized : full; }

}  // namespace twinrig::test
