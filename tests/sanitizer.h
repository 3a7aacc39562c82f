#pragma once
// Long test loops (random cases, simulated frames) are shortened under the address
// sanitizer, which runs 10–30 times slower: there the tests are for memory errors and
// undefined behaviour, and the Release run (`make test` runs both) has the full counts.
namespace hairlod::test {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr int kSanitizerDivisor = 8;
#else
inline constexpr int kSanitizerDivisor = 1;
#endif

/// `n` in Release, n / kSanitizerDivisor (at least `least`) under the sanitizer.
constexpr int underSanitizer(int n, int least = 1) {
  return n / kSanitizerDivisor > least ? n / kSanitizerDivisor : (n < least ? n : least);
}

}  // namespace hairlod::test
