// run_deflate.h: the streams are valid zlib streams of their input (inflated with zlib) for runs
// of every length around the match limits, literals, mixed data and the empty input.
#include "render/io/codec/run_deflate.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <random>
#include <vector>

namespace rdpn {
namespace {

std::vector<uint8_t> inflate_all(const std::vector<uint8_t>& stream, size_t expected) {
  std::vector<uint8_t> out(expected + 16);
  uLongf size = static_cast<uLongf>(out.size());
  const int status =
      uncompress(out.data(), &size, stream.data(), static_cast<uLong>(stream.size()));
  EXPECT_EQ(status, Z_OK);
  out.resize(size);
  return out;
}

void expect_round_trip(const std::vector<uint8_t>& data) {
  std::vector<uint8_t> stream(run_zlib_bound(data.size()));
  stream.resize(run_zlib_compress(data.data(), data.size(), stream.data()));
  EXPECT_EQ(inflate_all(stream, data.size()), data) << data.size() << " bytes";
}

TEST(RunDeflate, EmptyAndOneByte) {
  expect_round_trip({});
  expect_round_trip({7});
}

TEST(RunDeflate, RunsOfEveryLengthAroundTheMatchLimits) {
  for (size_t length = 1; length < 800; ++length) {
    std::vector<uint8_t> data(length, 128);
    data.insert(data.begin(), 3);  // a literal first, then a run continuing nothing
    data.push_back(9);
    expect_round_trip(data);
  }
}

TEST(RunDeflate, LiteralsRunsAndLongInputs) {
  std::mt19937 random(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<uint8_t> data;
    while (data.size() < 300000) {
      const uint8_t value = static_cast<uint8_t>(random());
      const size_t run = random() % 4 == 0 ? random() % 5000 : 1 + random() % 3;
      data.insert(data.end(), run, value);
    }
    expect_round_trip(data);
  }
  std::vector<uint8_t> noise(100000);
  for (uint8_t& byte : noise) byte = static_cast<uint8_t>(random());
  expect_round_trip(noise);
}

TEST(RunDeflate, PiecesGiveTheStreamOfTheirConcatenation) {
  // Runs that cross pieces, fill pieces next to equal bytes, empty pieces and a fill first.
  std::mt19937 random(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::vector<uint8_t>> bytes;
    std::vector<BytePiece> pieces;
    std::vector<uint8_t> whole;
    const int count = 1 + static_cast<int>(random() % 12);
    bytes.reserve(count);
    for (int p = 0; p < count; ++p) {
      const size_t size = random() % 3 == 0 ? random() % 4 : random() % 700;
      const uint8_t value = static_cast<uint8_t>(random() % 3 == 0 ? 128 : random() % 4);
      if (random() % 2) {
        pieces.push_back({nullptr, size, value});
        whole.insert(whole.end(), size, value);
        continue;
      }
      bytes.emplace_back(size);
      for (uint8_t& byte : bytes.back()) {
        byte = random() % 3 ? value : static_cast<uint8_t>(random());
      }
      pieces.push_back({bytes.back().data(), size, 0});
      whole.insert(whole.end(), bytes.back().begin(), bytes.back().end());
    }
    std::vector<uint8_t> a(run_zlib_bound(whole.size())), b(a.size());
    a.resize(run_zlib_compress(whole.data(), whole.size(), a.data()));
    b.resize(run_zlib_compress_pieces(pieces.data(), pieces.size(), b.data()));
    ASSERT_EQ(a, b) << "trial " << trial;
    EXPECT_EQ(inflate_all(b, whole.size()), whole);
  }
}

TEST(RunDeflate, SameInputSameStream) {
  std::vector<uint8_t> data(5000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>((i / 7) * 31);
  std::vector<uint8_t> a(run_zlib_bound(data.size())), b(a.size());
  a.resize(run_zlib_compress(data.data(), data.size(), a.data()));
  b.resize(run_zlib_compress(data.data(), data.size(), b.data()));
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace rdpn
