#pragma once
// Whether this test binary is the ASan/UBSan build of scripts/check_sanitizers.sh. Solves there are several
// times slower than in the product's build, so the variants with the production wall-clock deadline (20 ms)
// would test the instrumentation, not the controller: they run in the normal build only.

namespace iaplan::test {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitizedBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
#else
inline constexpr bool kSanitizedBuild = false;
#endif

}  // namespace iaplan::test
