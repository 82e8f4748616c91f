// check_exr_attribute_sizes (render/io/exr_header_check.h) against OpenEXR 3.1's own writer and
// reader: a file OpenEXR writes with every attribute type whose length OpenEXR takes from its
// content (channel list, string vector, preview), a float vector, a fixed-size type and a long
// name passes the walk and reads back; the same file edited in place so that OpenEXR would read an
// attribute to another length than its declared size (and every later attribute out of step) is
// refused, naming the file and the attribute.
#include "render/io/exr_header_check.h"

#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfPreviewImage.h>
#include <ImfStringVectorAttribute.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

const std::string kLongName(40, 'n');  // longer than 31: OpenEXR sets the long-names flag

/// A 4 x 3 one-channel file written by OpenEXR with an attribute of each kind the walk frames.
fs::path write_sample_exr() {
  const fs::path file = test::fresh_temp_dir() / "sample.exr";
  Imf::Header header(4, 3);
  header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
  header.insert("notes", Imf::StringVectorAttribute({"a", "bc"}));
  header.insert("gain", Imf::FloatAttribute(1.5f));
  header.insert("weights", Imf::FloatVectorAttribute({1.0f, 2.0f, 3.0f}));
  header.insert(kLongName, Imf::IntAttribute(7));
  header.setPreviewImage(Imf::PreviewImage(2, 1));
  std::vector<float> pixels(12, 0.25f);
  Imf::OutputFile out(file.c_str(), header);
  Imf::FrameBuffer buffer;
  buffer.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), 4, 16));
  out.setFrameBuffer(buffer);
  out.writePixels(3);
  return file;
}

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The offset of the int32 size of attribute `name` of `type`.
size_t size_offset(const std::string& bytes, const std::string& name, const std::string& type) {
  const std::string key = name + '\0' + type + '\0';
  const size_t at = bytes.find(key);
  EXPECT_NE(at, std::string::npos) << name;
  return at + key.size();
}

void put_int32(std::string& bytes, size_t at, int32_t value) {
  std::memcpy(&bytes[at], &value, 4);
}

/// The error the walk gives for `bytes` written to `file`.
std::string walk_error(const fs::path& file, const std::string& bytes) {
  test::write_text(file, bytes);
  return test::error_of([&] { check_exr_attribute_sizes(file); });
}

TEST(ExrHeaderCheck, FileOpenExrWritesPassesAndReadsBack) {
  const fs::path file = write_sample_exr();
  EXPECT_NO_THROW(check_exr_attribute_sizes(file));
  Imf::InputFile in(file.c_str());
  const auto* notes = in.header().findTypedAttribute<Imf::StringVectorAttribute>("notes");
  ASSERT_NE(notes, nullptr);
  EXPECT_EQ(notes->value(), (std::vector<std::string>{"a", "bc"}));
  const auto* long_named = in.header().findTypedAttribute<Imf::IntAttribute>(kLongName);
  ASSERT_NE(long_named, nullptr);
  EXPECT_EQ(long_named->value(), 7);
  EXPECT_EQ(in.header().previewImage().width(), 2u);
}

TEST(ExrHeaderCheck, FixedSizeTypeDeclaredAtAnotherSizeIsRefused) {
  const fs::path file = write_sample_exr();
  std::string bytes = read_bytes(file);
  put_int32(bytes, size_offset(bytes, "gain", "float"), 5);
  EXPECT_EQ(walk_error(file, bytes), file.string() +
                                         ": header attribute \"gain\" (float): expected a size of "
                                         "4 bytes (a float), found 5 bytes");
}

// The fuzzer's case: OpenEXR reads a channel list to its empty name, whatever its declared size
// says; a list declared shorter than that made OpenEXR take the next attribute's size from the
// bytes of a channel name (1.8 GB allocated and zero-filled before the file was found short).
TEST(ExrHeaderCheck, ChannelListThatDoesNotEndAtItsSizeIsRefused) {
  const fs::path file = write_sample_exr();
  const std::string bytes = read_bytes(file);
  const size_t at = size_offset(bytes, "channels", "chlist");
  std::string longer = bytes;
  put_int32(longer, at, 23);  // "Y\0", 16 bytes, the empty name: 19
  EXPECT_EQ(walk_error(file, longer),
            file.string() +
                ": header attribute \"channels\" (chlist): expected a channel list that ends at "
                "its size (23 bytes), found one that ends after 19 bytes");
  std::string shorter = bytes;
  put_int32(shorter, at, 15);
  EXPECT_EQ(walk_error(file, shorter),
            file.string() +
                ": header attribute \"channels\" (chlist): expected 16 bytes after channel \"Y\" "
                "within its 15 bytes, found 13 bytes");
}

TEST(ExrHeaderCheck, StringVectorLengthBeyondItsSizeIsRefused) {
  const fs::path file = write_sample_exr();
  std::string bytes = read_bytes(file);
  const size_t at = size_offset(bytes, "notes", "stringvector");
  put_int32(bytes, at + 4, 1000);  // the first string's length
  EXPECT_EQ(walk_error(file, bytes),
            file.string() +
                ": header attribute \"notes\" (stringvector): expected strings each after a "
                "length that fits the 11 bytes, found a length of 1000 at byte 0");
}

TEST(ExrHeaderCheck, PreviewWhosePixelsDoNotFillItIsRefused) {
  const fs::path file = write_sample_exr();
  std::string bytes = read_bytes(file);
  put_int32(bytes, size_offset(bytes, "preview", "preview") + 4, 3);  // width 3 of a 2 x 1
  EXPECT_EQ(walk_error(file, bytes), file.string() +
                                         ": header attribute \"preview\" (preview): expected 8 "
                                         "+ 4 x width x height bytes, found 16 bytes for 3 x 1");
}

TEST(ExrHeaderCheck, FloatVectorOfNoWholeNumberOfFloatsIsRefused) {
  const fs::path file = write_sample_exr();
  std::string bytes = read_bytes(file);
  put_int32(bytes, size_offset(bytes, "weights", "floatvector"), 13);
  EXPECT_EQ(walk_error(file, bytes),
            file.string() +
                ": header attribute \"weights\" (floatvector): expected a size that is a whole "
                "number of floats (4 bytes), found 13 bytes");
}

// The format allows 31 characters without the long-names flag (OpenEXR 3.1 reads the
// 40-character name either way); the walk keeps to the format, so that it never ends a name where
// OpenEXR does not.
TEST(ExrHeaderCheck, NameLongerThanTheVersionAllowsIsRefused) {
  const fs::path file = write_sample_exr();
  std::string bytes = read_bytes(file);
  ASSERT_NE(bytes[5] & 0x04, 0);  // version flags: bit 10, long names
  bytes[5] = static_cast<char>(bytes[5] & ~0x04);
  const size_t at = bytes.find(kLongName + '\0');
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(walk_error(file, bytes),
            file.string() + ": header attribute name at byte " + std::to_string(at) +
                ": expected a name of at most 31 characters ended by a 0 (no long-names flag), "
                "found no 0 within 32 bytes");
}

}  // namespace
}  // namespace rdpn
