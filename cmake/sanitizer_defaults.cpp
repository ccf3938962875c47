// SPDX-License-Identifier: Apache-2.0
// The sanitizer runtime options of a -DXMPVO_SANITIZE build (README, Reliability), built
// into each of its executables: the runtimes call these hooks at start, so every run of
// build-asan/xmpvo or xmpvo_tests, from ctest, a test's subprocess or by hand, checks
// leaks against .ci/lsan.supp and stops at the first UBSan report, with no variables to
// set. ASAN_OPTIONS, LSAN_OPTIONS and UBSAN_OPTIONS in the environment still add to them.
extern "C" {

const char* __asan_default_options() { return "detect_leaks=1"; }

const char* __lsan_default_options() { return "suppressions=" XMPVO_LSAN_SUPPRESSIONS; }

const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }

}  // extern "C"
