// SPDX-License-Identifier: Apache-2.0
// The sanitizer runtime options of a -DXMPVO_SANITIZE build (README, Reliability), built
// into each of its executables: the runtimes call these hooks at start, so every run of
// build-asan/xmpvo or xmpvo_tests, from ctest, a test's subprocess or by hand, checks
// leaks against .ci/lsan.supp and stops at the first UBSan report, with no variables to
// set. ASAN_OPTIONS, LSAN_OPTIONS and UBSAN_OPTIONS in the environment still add to them.
extern "C" {

// intercept_tls_get_addr=0: LeakSanitizer's tracer otherwise scans the dynamic TLS of
// dlopen'ed modules (the OpenImageIO module) from a range it misreads under Debian 12's
// glibc 2.36 and dies with "Tracer caught signal 11" after a passing run (the runtime's
// glibc-version guess, google/sanitizers issue 1322); heap blocks held only from such TLS
// are then not seen as reachable, none in this code base.
const char* __asan_default_options() { return "detect_leaks=1:intercept_tls_get_addr=0"; }

const char* __lsan_default_options() { return "suppressions=" XMPVO_LSAN_SUPPRESSIONS; }

const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }

}  // extern "C"
