#pragma once
// Little-endian integers of binary file formats (OpenEXR and GLB headers) read from a stream.
#include <cstddef>
#include <istream>
#include <type_traits>

namespace rdpn {

/// Reads sizeof(T) bytes, least significant first, into `value` (a signed T gets the two's
/// complement of those bits); false when the stream ends first (`value` is then unspecified).
template <typename T>
bool read_little_endian(std::istream& in, T& value) {
  static_assert(std::is_integral_v<T>, "an integer type");
  using Bits = std::make_unsigned_t<T>;
  unsigned char bytes[sizeof(T)];
  if (!in.read(reinterpret_cast<char*>(bytes), sizeof(T))) return false;
  Bits bits = 0;
  for (size_t i = 0; i < sizeof(T); ++i) bits |= static_cast<Bits>(Bits{bytes[i]} << (8 * i));
  value = static_cast<T>(bits);
  return true;
}

}  // namespace rdpn
