// The PLY reader (ply_reader.h): the header, then the body through an ascii or a binary reader.
#include "render/models/ply_reader.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "render/models/ascii_case.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> parse_ply_type(const std::string& name) {
  if (name == "char" || name == "int8") return PlyType::kInt8;
  if (name == "uchar" || name == "uint8") return PlyType::kUint8;
  if (name == "short" || name == "int16") return PlyType::kInt16;
  if (name == "ushort" || name == "uint16") return PlyType::kUint16;
  if (name == "int" || name == "int32") return PlyType::kInt32;
  if (name == "uint" || name == "uint32") return PlyType::kUint32;
  if (name == "float" || name == "float32") return PlyType::kFloat32;
  if (name == "double" || name == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

size_t ply_type_size(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool is_integer_type(PlyType type) {
  return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::string texture_file;
  size_t data_offset = 0;
};

std::vector<std::string> split_words(std::string_view line) {
  std::vector<std::string> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) words.emplace_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

PlyHeader parse_ply_header(const std::string& bytes, const std::string& name) {
  auto fail = [&name](const std::string& expected, const std::string& found) {
    throw_input_error(name, "PLY header", expected, found);
  };
  if (bytes.compare(0, 3, "ply") != 0 ||
      (bytes.size() > 3 && bytes[3] != '\n' && bytes[3] != '\r')) {
    fail("'ply' on the first line",
         "\"" + bytes.substr(0, std::min<size_t>(bytes.size(), 16)) + "\"");
  }
  PlyHeader header;
  bool have_format = false;
  size_t position = 0;
  size_t line_number = 0;
  while (true) {
    const size_t end = bytes.find('\n', position);
    if (end == std::string::npos) fail("a header ending in 'end_header'", "end of file");
    std::string_view line(bytes.data() + position, end - position);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    position = end + 1;
    ++line_number;
    if (line_number == 1) continue;  // "ply"
    const std::vector<std::string> words = split_words(line);
    const std::string where = "line " + std::to_string(line_number);
    if (words.empty()) continue;
    const std::string& keyword = words[0];
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") {
      if (words.size() >= 3 && lowercase_ascii(words[1]) == "texturefile") {
        const size_t start = line.find(words[1]) + words[1].size();
        std::string texture(line.substr(start));
        texture.erase(0, texture.find_first_not_of(" \t"));
        texture.erase(texture.find_last_not_of(" \t") + 1);
        if (header.texture_file.empty()) header.texture_file = texture;
      }
      continue;
    }
    if (keyword == "format") {
      if (words.size() < 2) fail(where + ": a format name", "\"" + std::string(line) + "\"");
      if (words[1] == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        fail(where + ": ascii, binary_little_endian or binary_big_endian", words[1]);
      }
      have_format = true;
      continue;
    }
    if (keyword == "element") {
      unsigned long long count = 0;
      const char* first = words.size() == 3 ? words[2].data() : nullptr;
      if (!first ||
          std::from_chars(first, first + words[2].size(), count).ptr != first + words[2].size()) {
        fail(where + ": 'element NAME COUNT'", "\"" + std::string(line) + "\"");
      }
      header.elements.push_back({words[1], static_cast<size_t>(count), {}});
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty()) fail(where + ": 'element' before 'property'", "property");
      PlyProperty property;
      if (words.size() == 5 && words[1] == "list") {
        const auto count_type = parse_ply_type(words[2]);
        const auto type = parse_ply_type(words[3]);
        if (!count_type || !type || !is_integer_type(*count_type)) {
          fail(where + ": 'property list INTTYPE TYPE NAME'", "\"" + std::string(line) + "\"");
        }
        property = {words[4], *type, true, *count_type};
      } else if (words.size() == 3) {
        const auto type = parse_ply_type(words[1]);
        if (!type) fail(where + ": 'property TYPE NAME'", "\"" + std::string(line) + "\"");
        property = {words[2], *type, false, PlyType::kUint8};
      } else {
        fail(where + ": 'property TYPE NAME'", "\"" + std::string(line) + "\"");
      }
      header.elements.back().properties.push_back(property);
      continue;
    }
    fail(where + ": a header keyword (format, element, property, comment, end_header)",
         "\"" + std::string(line.substr(0, 60)) + "\"");
  }
  if (!have_format) fail("a 'format' line", "none");
  header.data_offset = position;
  return header;
}

// Reads values from the body of a PLY file; each reader throws on the end of the data.
class PlyAsciiReader {
  static bool is_blank(char c) {
    return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\v' || c == '\f';
  }

 public:
  PlyAsciiReader(const std::string& bytes, size_t offset, const std::string& name)
      : cursor_(bytes.data() + offset), end_(bytes.data() + bytes.size()), name_(name) {}

  double read(PlyType type, const char* what) {
    while (cursor_ < end_ && is_blank(*cursor_)) ++cursor_;
    if (cursor_ == end_) throw_input_error(name_, what, "a number", "end of file");
    const char* token_end = cursor_;
    while (token_end < end_ && !is_blank(*token_end)) ++token_end;
    double value = 0;
    bool parsed = false;
    if (type == PlyType::kFloat32) {
      float f = 0;
      const auto result = std::from_chars(cursor_, token_end, f);
      parsed = result.ec == std::errc() && result.ptr == token_end;
      value = f;
    } else if (type == PlyType::kFloat64) {
      const auto result = std::from_chars(cursor_, token_end, value);
      parsed = result.ec == std::errc() && result.ptr == token_end;
    } else {
      long long integer = 0;
      const auto result = std::from_chars(cursor_, token_end, integer);
      parsed = result.ec == std::errc() && result.ptr == token_end;
      value = static_cast<double>(integer);
      if (!parsed) {  // tolerate "255.0" for an integer property
        const auto again = std::from_chars(cursor_, token_end, value);
        parsed = again.ec == std::errc() && again.ptr == token_end;
      }
    }
    if (!parsed) {
      throw_input_error(name_, what, "a number", "\"" + std::string(cursor_, token_end) + "\"");
    }
    cursor_ = token_end;
    return value;
  }

 private:
  const char* cursor_;
  const char* end_;
  const std::string& name_;
};

class PlyBinaryReader {
 public:
  PlyBinaryReader(const std::string& bytes, size_t offset, bool big_endian, const std::string& name)
      : cursor_(bytes.data() + offset),
        end_(bytes.data() + bytes.size()),
        swap_(big_endian),
        name_(name) {}

  double read(PlyType type, const char* what) {
    const size_t size = ply_type_size(type);
    if (static_cast<size_t>(end_ - cursor_) < size) {
      throw_input_error(name_, what, "more data", "end of file (truncated)");
    }
    unsigned char raw[8];
    std::memcpy(raw, cursor_, size);
    cursor_ += size;
    if (swap_) std::reverse(raw, raw + size);
    switch (type) {
      case PlyType::kInt8:
        return static_cast<double>(static_cast<int8_t>(raw[0]));
      case PlyType::kUint8:
        return static_cast<double>(raw[0]);
      case PlyType::kInt16:
        return static_cast<double>(load<int16_t>(raw));
      case PlyType::kUint16:
        return static_cast<double>(load<uint16_t>(raw));
      case PlyType::kInt32:
        return static_cast<double>(load<int32_t>(raw));
      case PlyType::kUint32:
        return static_cast<double>(load<uint32_t>(raw));
      case PlyType::kFloat32:
        return static_cast<double>(load<float>(raw));
      case PlyType::kFloat64:
        return load<double>(raw);
    }
    return 0;
  }

 private:
  template <typename T>
  static T load(const unsigned char* raw) {
    T value;
    std::memcpy(&value, raw, sizeof(T));
    return value;
  }

  const char* cursor_;
  const char* end_;
  bool swap_;
  const std::string& name_;
};

// Where each vertex property goes.
enum Slot { kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kU, kV, kSlotCount, kSkip = -1 };

int vertex_slot(const std::string& name) {
  static const std::pair<const char*, int> kNames[] = {{"x", kX},
                                                       {"y", kY},
                                                       {"z", kZ},
                                                       {"nx", kNx},
                                                       {"ny", kNy},
                                                       {"nz", kNz},
                                                       {"red", kRed},
                                                       {"green", kGreen},
                                                       {"blue", kBlue},
                                                       {"diffuse_red", kRed},
                                                       {"diffuse_green", kGreen},
                                                       {"diffuse_blue", kBlue},
                                                       {"texture_u", kU},
                                                       {"texture_v", kV},
                                                       {"texture_s", kU},
                                                       {"texture_t", kV},
                                                       {"s", kU},
                                                       {"t", kV},
                                                       {"u", kU},
                                                       {"v", kV}};
  for (const auto& [key, slot] : kNames) {
    if (name == key) return slot;
  }
  return kSkip;
}

// A number read for a PLY value, as text for an error message (never converted to an integer:
// it may be huge, fractional or NaN).
std::string number_text(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

// A list's element count as read: a whole number in [0, 2^32 - 1] (the ascii reader takes any
// number, "255.0" too, and a binary int8 count may be negative), else an rdpn::Error naming `what`.
size_t list_count(double count, const std::string& name, const std::string& what) {
  if (!(count >= 0 && count <= 4294967295.0) || count != std::floor(count)) {
    throw_input_error(name, what, "a list count in [0, 4294967295]", number_text(count));
  }
  return static_cast<size_t>(count);
}

template <typename Reader>
void read_ply_body(Reader& reader, const PlyHeader& header, const std::string& name,
                   TriangleMesh& mesh) {
  bool have_vertices = false;
  for (const PlyElement& element : header.elements) {
    const std::string element_what = "element '" + element.name + "'";
    if (element.name == "vertex" && !have_vertices) {
      have_vertices = true;
      std::vector<int> slots;
      std::array<bool, kSlotCount> present{};
      std::array<bool, kSlotCount> integer_slot{};
      for (const PlyProperty& property : element.properties) {
        int slot = property.is_list ? kSkip : vertex_slot(property.name);
        if (slot != kSkip && present[slot]) slot = kSkip;  // first of aliases wins
        if (slot != kSkip) {
          present[slot] = true;
          integer_slot[slot] = is_integer_type(property.type);
        }
        slots.push_back(slot);
      }
      if (!present[kX] || !present[kY] || !present[kZ]) {
        throw_input_error(name, "element 'vertex'", "properties x, y and z", "some missing");
      }
      const bool normals = present[kNx] && present[kNy] && present[kNz];
      const bool colors = present[kRed] && present[kGreen] && present[kBlue];
      const bool uvs = present[kU] && present[kV];
      mesh.vertices_mm.resize(element.count);
      if (normals) mesh.normals.resize(element.count);
      if (colors) mesh.colors.resize(element.count);
      if (uvs) mesh.uvs.resize(element.count);
      const std::string what = "vertex data";
      for (size_t i = 0; i < element.count; ++i) {
        float values[kSlotCount] = {};
        for (size_t p = 0; p < element.properties.size(); ++p) {
          const PlyProperty& property = element.properties[p];
          if (property.is_list) {
            const size_t n = list_count(reader.read(property.count_type, what.c_str()), name, what);
            for (size_t k = 0; k < n; ++k) reader.read(property.type, what.c_str());
            continue;
          }
          const double value = reader.read(property.type, what.c_str());
          if (slots[p] != kSkip) values[slots[p]] = static_cast<float>(value);
        }
        mesh.vertices_mm[i] = Eigen::Vector3f(values[kX], values[kY], values[kZ]);
        if (normals) mesh.normals[i] = Eigen::Vector3f(values[kNx], values[kNy], values[kNz]);
        if (colors) {
          mesh.colors[i] = Eigen::Vector3f(values[kRed], values[kGreen], values[kBlue]);
          if (integer_slot[kRed]) mesh.colors[i] /= 255.0f;  // 8-bit file value / 255
        }
        if (uvs) mesh.uvs[i] = Eigen::Vector2f(values[kU], values[kV]);
      }
      continue;
    }
    if (element.name == "face") {
      int index_property = -1;
      for (size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (property.is_list &&
            (property.name == "vertex_indices" || property.name == "vertex_index") &&
            index_property < 0) {
          if (!is_integer_type(property.type)) {
            throw_input_error(name, "face property '" + property.name + "'",
                              "an integer index type", "a float type");
          }
          index_property = static_cast<int>(p);
        }
      }
      if (index_property < 0) {
        throw_input_error(name, "element 'face'",
                          "a list property 'vertex_indices' or 'vertex_index'", "none");
      }
      mesh.faces.reserve(mesh.faces.size() + element.count);
      const std::string what = "face data";
      std::vector<uint32_t> polygon;
      for (size_t f = 0; f < element.count; ++f) {
        for (size_t p = 0; p < element.properties.size(); ++p) {
          const PlyProperty& property = element.properties[p];
          if (!property.is_list) {
            reader.read(property.type, what.c_str());
            continue;
          }
          const size_t count =
              list_count(reader.read(property.count_type, what.c_str()), name, what);
          if (static_cast<int>(p) != index_property) {
            for (size_t k = 0; k < count; ++k) reader.read(property.type, what.c_str());
            continue;
          }
          if (count < 3) {
            throw_input_error(name, "face " + std::to_string(f), "at least 3 vertex indices",
                              std::to_string(count));
          }
          polygon.clear();
          for (size_t k = 0; k < count; ++k) {
            const double index = reader.read(property.type, what.c_str());
            // Negated so that NaN (an ascii "nan") fails too.
            if (!(index >= 0 &&
                  index <= static_cast<double>(std::numeric_limits<uint32_t>::max()))) {
              throw_input_error(name, "face " + std::to_string(f), "non-negative vertex indices",
                                number_text(index));
            }
            polygon.push_back(static_cast<uint32_t>(index));
          }
          for (size_t k = 1; k + 1 < polygon.size(); ++k) {
            mesh.faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
          }
        }
      }
      continue;
    }
    // Any other element: read and drop.
    const std::string what = "data of " + element_what;
    for (size_t i = 0; i < element.count; ++i) {
      for (const PlyProperty& property : element.properties) {
        if (property.is_list) {
          const size_t n = list_count(reader.read(property.count_type, what.c_str()), name, what);
          for (size_t k = 0; k < n; ++k) reader.read(property.type, what.c_str());
        } else {
          reader.read(property.type, what.c_str());
        }
      }
    }
  }
  if (!have_vertices) throw_input_error(name, "PLY header", "an element 'vertex'", "none");
}

// The whole file in one read (std::ostringstream << rdbuf() is several times slower).
std::string read_whole_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return read_file(file);  // its error message
  const std::streamoff size = in.tellg();
  if (size < 0) return read_file(file);
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  in.read(bytes.data(), size);
  if (in.gcount() != size) {
    throw_input_error(file.string(), "", "a readable file", "a read error");
  }
  return bytes;
}

// The header's counts must fit the file before anything is allocated for them: each item takes at
// least its fixed-size properties (binary) or one character and a separator per value (ascii).
void check_counts_fit_the_file(const PlyHeader& header, size_t data_bytes,
                               const std::string& name) {
  double needed = 0;
  for (const PlyElement& element : header.elements) {
    size_t item_bytes = 0;
    for (const PlyProperty& property : element.properties) {
      if (header.format == PlyFormat::kAscii) {
        item_bytes += 2;
      } else {
        item_bytes += ply_type_size(property.is_list ? property.count_type : property.type);
      }
    }
    item_bytes = std::max<size_t>(item_bytes, 1);  // nothing is free: a bound for empty items too
    needed += static_cast<double>(element.count) * static_cast<double>(item_bytes);
    if (needed > static_cast<double>(data_bytes)) {
      throw_input_error(
          name, "element '" + element.name + "'",
          "a count whose data fits the file's " + std::to_string(data_bytes) + " data bytes",
          std::to_string(element.count) + " (at least " + std::to_string(item_bytes) +
              " bytes each)");
    }
  }
}

}  // namespace

TriangleMesh read_ply(const fs::path& file) {
  const std::string name = file.string();
  const std::string bytes = read_whole_file(file);
  const PlyHeader header = parse_ply_header(bytes, name);
  check_counts_fit_the_file(header, bytes.size() - std::min(bytes.size(), header.data_offset),
                            name);
  TriangleMesh mesh;
  if (header.format == PlyFormat::kAscii) {
    PlyAsciiReader reader(bytes, header.data_offset, name);
    read_ply_body(reader, header, name, mesh);
  } else {
    PlyBinaryReader reader(bytes, header.data_offset, header.format == PlyFormat::kBinaryBigEndian,
                           name);
    read_ply_body(reader, header, name, mesh);
  }
  if (!header.texture_file.empty()) {
    fs::path texture = header.texture_file;
    if (texture.is_relative()) texture = fs::absolute(file).parent_path() / texture;
    texture = texture.lexically_normal();
    if (!fs::exists(texture)) {
      throw_input_error(name, "comment TextureFile", "an existing texture image",
                        texture.string() + " (no such file)");
    }
    mesh.texture = texture;
  }
  return mesh;
}

bool looks_like_ply(const fs::path& file) {
  if (lowercase_ascii(file.extension().string()) == ".ply") return true;
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  return in.gcount() == 4 && std::memcmp(magic, "ply", 3) == 0 &&
         (magic[3] == '\n' || magic[3] == '\r');
}

}  // namespace rdpn
