// PCD reading for the tests, with liblzf decompression for binary_compressed data.
#include "services/perception/core/test/pcd_reader.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "absl/strings/str_cat.h"

namespace cell::perception::testing {
namespace {

// liblzf's decompressor (the format PCL writes).
bool LzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_size;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    unsigned ctrl = *ip++;
    if (ctrl < 32) {
      ++ctrl;
      if (op + ctrl > out_end || ip + ctrl > in_end) return false;
      std::memcpy(op, ip, ctrl);
      op += ctrl;
      ip += ctrl;
    } else {
      unsigned len = ctrl >> 5;
      if (ip >= in_end) return false;
      if (len == 7) {
        len += *ip++;
        if (ip >= in_end) return false;
      }
      const uint8_t* ref = op - ((ctrl & 0x1f) << 8) - 1 - *ip++;
      len += 2;
      if (op + len > out_end || ref < out) return false;
      for (unsigned k = 0; k < len; ++k) *op++ = *ref++;  // may overlap
    }
  }
  return op == out_end;
}

}  // namespace

absl::StatusOr<PcdCloud> ReadPcd(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return absl::NotFoundError(absl::StrCat("pcd: cannot open ", path));
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  int width = 0, height = 1;
  size_t points = 0;
  std::string data;
  std::string line;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "FIELDS") {
      for (std::string f; ls >> f;) fields.push_back(f);
    } else if (tag == "SIZE") {
      for (int v; ls >> v;) sizes.push_back(v);
    } else if (tag == "TYPE") {
      for (char v; ls >> v;) types.push_back(v);
    } else if (tag == "COUNT") {
      for (int v; ls >> v;) counts.push_back(v);
    } else if (tag == "WIDTH") {
      ls >> width;
    } else if (tag == "HEIGHT") {
      ls >> height;
    } else if (tag == "POINTS") {
      ls >> points;
    } else if (tag == "DATA") {
      ls >> data;
      break;
    }
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      counts.size() != fields.size() || data.empty()) {
    return absl::DataLossError(absl::StrCat("pcd: ", path, ": malformed header"));
  }
  if (points == 0) points = static_cast<size_t>(width) * height;
  int field_x = -1, field_y = -1, field_z = -1;
  std::vector<size_t> offset(fields.size());
  size_t point_size = 0;
  for (size_t f = 0; f < fields.size(); ++f) {
    offset[f] = point_size;
    point_size += static_cast<size_t>(sizes[f]) * counts[f];
    const bool is_float = types[f] == 'F' && sizes[f] == 4 && counts[f] == 1;
    if (fields[f] == "x" && is_float) field_x = static_cast<int>(f);
    if (fields[f] == "y" && is_float) field_y = static_cast<int>(f);
    if (fields[f] == "z" && is_float) field_z = static_cast<int>(f);
  }
  if (field_x < 0 || field_y < 0 || field_z < 0) {
    return absl::InvalidArgumentError(absl::StrCat("pcd: ", path, ": no float x y z fields"));
  }
  PcdCloud out;
  out.width = width;
  out.height = height;
  out.cloud.points.resize(points);
  const int xyz[3] = {field_x, field_y, field_z};
  if (data == "ascii") {
    for (size_t i = 0; i < points; ++i) {
      for (size_t f = 0; f < fields.size(); ++f) {
        for (int c = 0; c < counts[f]; ++c) {
          std::string token;
          if (!(file >> token)) {
            return absl::DataLossError(absl::StrCat("pcd: ", path, ": truncated at point ", i));
          }
          for (int a = 0; a < 3; ++a) {
            if (static_cast<int>(f) == xyz[a]) out.cloud.points[i][a] = std::stof(token);
          }
        }
      }
    }
    return out;
  }
  std::vector<uint8_t> raw(points * point_size);
  if (data == "binary") {
    if (!file.read(reinterpret_cast<char*>(raw.data()), raw.size())) {
      return absl::DataLossError(absl::StrCat("pcd: ", path, ": truncated binary data"));
    }
    for (size_t i = 0; i < points; ++i) {
      for (int a = 0; a < 3; ++a) {
        std::memcpy(&out.cloud.points[i][a], raw.data() + i * point_size + offset[xyz[a]], 4);
      }
    }
    return out;
  }
  if (data != "binary_compressed") {
    return absl::InvalidArgumentError(absl::StrCat("pcd: ", path, ": DATA ", data));
  }
  uint32_t sizes_header[2];
  if (!file.read(reinterpret_cast<char*>(sizes_header), sizeof(sizes_header))) {
    return absl::DataLossError(absl::StrCat("pcd: ", path, ": truncated compressed header"));
  }
  std::vector<uint8_t> compressed(sizes_header[0]);
  if (!file.read(reinterpret_cast<char*>(compressed.data()), compressed.size()) ||
      sizes_header[1] != raw.size() ||
      !LzfDecompress(compressed.data(), compressed.size(), raw.data(), raw.size())) {
    return absl::DataLossError(absl::StrCat("pcd: ", path, ": corrupt compressed data"));
  }
  // Compressed data is stored field by field (all x, then all y, ...).
  for (int a = 0; a < 3; ++a) {
    const uint8_t* base = raw.data() + offset[xyz[a]] * points;
    for (size_t i = 0; i < points; ++i) std::memcpy(&out.cloud.points[i][a], base + 4 * i, 4);
  }
  return out;
}

}  // namespace cell::perception::testing
