#include "render/io/codec/lz_deflate.h"

#include <libdeflate.h>

#include <map>
#include <memory>

#include "render/util/error.h"

namespace rdpn {
namespace {

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

/// This thread's compressor of `level` (made once per thread and level).
libdeflate_compressor* thread_compressor(int level) {
  thread_local std::map<int, std::unique_ptr<libdeflate_compressor, CompressorDeleter>> made;
  auto& compressor = made[level];
  if (!compressor) compressor.reset(libdeflate_alloc_compressor(level));
  RDPN_CHECK(compressor) << "libdeflate compressor of level " << level;
  return compressor.get();
}

}  // namespace

void lz_zlib_compress(const uint8_t* data, size_t n, int level, std::vector<uint8_t>& out) {
  libdeflate_compressor* compressor = thread_compressor(level);
  out.resize(libdeflate_zlib_compress_bound(compressor, n));
  const size_t size = libdeflate_zlib_compress(compressor, data, n, out.data(), out.size());
  RDPN_CHECK(size > 0) << "libdeflate: " << n << " bytes did not fit their bound";
  out.resize(size);
}

}  // namespace rdpn
