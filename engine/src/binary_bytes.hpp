// Unaligned loads and stores of fixed-size values with optional byte swapping (private to the
// engine's readers and writers).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

namespace partgrasp::detail {

template <class T>
T byteswap_value(T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) {
    const unsigned char t = b[i];
    b[i] = b[sizeof(T) - 1 - i];
    b[sizeof(T) - 1 - i] = t;
  }
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// Reads a T from `p` (any alignment); `swap` reverses its bytes first.
template <class T>
T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return swap ? byteswap_value(v) : v;
}

// Appends the bytes of `v` to `out`, reversed when `swap`.
template <class T>
void store(std::string& out, T v, bool swap) {
  if (swap) v = byteswap_value(v);
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

}  // namespace partgrasp::detail
