// Linked into the test programs that drive Mesa's EGL/llvmpipe (tests/CMakeLists.txt), and only
// matters in an AddressSanitizer build (scripts/sanitize.sh): LeakSanitizer reports a few kB of
// Mesa's driver state there with its default (frame-pointer) unwinder, attributed to whatever
// library lies near Debian's stripped Mesa code, and none when it unwinds exactly
// (fast_unwind_on_malloc=0). Leak checking is off in these programs; every other ASan and
// UBSan check stays on, and every other test program is leak-checked.
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0";
}
#endif
