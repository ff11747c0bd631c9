// The DNN segmenter's real loading and inference path on a tiny ONNX model the test writes
// itself: Conv(1x1, 3 -> 1) + Sigmoid, weights chosen so red pixels are foreground. The file is
// hand-encoded in the protobuf wire format (no onnx package or onnx.proto is available; the
// few ModelProto fields used are listed with their numbers from onnx/onnx.proto3).
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/core/segmenter.h"

namespace cell::perception {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// ---- protobuf wire format -------------------------------------------------------------------
void Varint(std::string& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}
void Tag(std::string& out, int field, int wire_type) { Varint(out, (field << 3) | wire_type); }
void IntField(std::string& out, int field, int64_t v) {
  Tag(out, field, 0);
  Varint(out, static_cast<uint64_t>(v));
}
void BytesField(std::string& out, int field, const std::string& bytes) {
  Tag(out, field, 2);
  Varint(out, bytes.size());
  out += bytes;
}
void PackedFloats(std::string& out, int field, const std::vector<float>& v) {
  std::string packed;
  for (float f : v) {
    char b[4];
    std::memcpy(b, &f, 4);  // little-endian hosts
    packed.append(b, 4);
  }
  BytesField(out, field, packed);
}

// ---- the ONNX messages used (field numbers of onnx.proto3) ----------------------------------
constexpr int kFloat = 1;  // TensorProto.DataType.FLOAT

std::string Tensor(const std::string& name, const std::vector<int64_t>& dims,
                   const std::vector<float>& data) {
  std::string t;
  for (int64_t d : dims) IntField(t, 1, d);  // dims
  IntField(t, 2, kFloat);                    // data_type
  PackedFloats(t, 4, data);                  // float_data
  BytesField(t, 8, name);                    // name
  return t;
}

std::string ValueInfo(const std::string& name, const std::vector<int64_t>& dims) {
  std::string shape;
  for (int64_t d : dims) {
    std::string dim;
    IntField(dim, 1, d);        // Dimension.dim_value
    BytesField(shape, 1, dim);  // TensorShapeProto.dim
  }
  std::string tensor_type;
  IntField(tensor_type, 1, kFloat);   // TypeProto.Tensor.elem_type
  BytesField(tensor_type, 2, shape);  // TypeProto.Tensor.shape
  std::string type;
  BytesField(type, 1, tensor_type);  // TypeProto.tensor_type
  std::string v;
  BytesField(v, 1, name);  // ValueInfoProto.name
  BytesField(v, 2, type);  // ValueInfoProto.type
  return v;
}

std::string Node(const std::vector<std::string>& inputs, const std::string& output,
                 const std::string& op, const std::string& attributes = "") {
  std::string n;
  for (const std::string& i : inputs) BytesField(n, 1, i);  // input
  BytesField(n, 2, output);                                 // output
  BytesField(n, 3, op + "_0");                              // name
  BytesField(n, 4, op);                                     // op_type
  n += attributes;
  return n;
}

std::string IntsAttribute(const std::string& name, const std::vector<int64_t>& ints) {
  std::string a;
  BytesField(a, 1, name);                    // AttributeProto.name
  for (int64_t i : ints) IntField(a, 8, i);  // ints
  IntField(a, 20, 7);                        // type = INTS
  std::string wrapped;
  BytesField(wrapped, 5, a);  // NodeProto.attribute
  return wrapped;
}

/// Conv(input, W, B) -> Sigmoid: probability = σ(w · rgb + b) per pixel.
std::string TinyModel(int width, int height, const std::vector<float>& w, float b) {
  std::string graph;
  BytesField(graph, 1,
             Node({"input", "W", "B"}, "logit", "Conv", IntsAttribute("kernel_shape", {1, 1})));
  BytesField(graph, 1, Node({"logit"}, "probability", "Sigmoid"));
  BytesField(graph, 2, "tiny_red_segmenter");          // name
  BytesField(graph, 5, Tensor("W", {1, 3, 1, 1}, w));  // initializer
  BytesField(graph, 5, Tensor("B", {1}, {b}));
  BytesField(graph, 11, ValueInfo("input", {1, 3, height, width}));
  BytesField(graph, 12, ValueInfo("probability", {1, 1, height, width}));
  std::string opset;
  BytesField(opset, 1, "");  // domain: the default operator set
  IntField(opset, 2, 11);    // version
  std::string model;
  IntField(model, 1, 7);                       // ir_version
  BytesField(model, 2, "dnn_segmenter_test");  // producer_name
  BytesField(model, 7, graph);                 // graph
  BytesField(model, 8, opset);                 // opset_import
  return model;
}

// ---- the scene: a flat plate 0.8 m in front of the camera, two red patches on grey ----------
constexpr int kWidth = 64, kHeight = 48;
struct Patch {
  int u0, v0, u1, v1;  // inclusive pixel bounds
};
constexpr Patch kBig{5, 5, 24, 19};      // 20 x 15 = 300 px
constexpr Patch kSmall{40, 25, 53, 36};  // 14 x 12 = 168 px
bool Inside(const Patch& p, int u, int v) {
  return u >= p.u0 && u <= p.u1 && v >= p.v0 && v <= p.v1;
}

class DnnSegmenterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("dnn_segmenter_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
    // Red (1, 0, 0): 10 - 5 = 5 -> 0.993; grey (0.4, 0.4, 0.4): -8 - 5 -> 0.000002.
    model_ = (dir_ / "tiny.onnx").string();
    std::ofstream(model_, std::ios::binary) << TinyModel(kWidth, kHeight, {10, -10, -10}, -5);

    image_.width = cloud_.width = kWidth;
    image_.height = cloud_.height = kHeight;
    image_.depth.assign(kWidth * kHeight, 0.8f);
    image_.rgb.resize(3 * kWidth * kHeight);
    for (int v = 0; v < kHeight; ++v) {
      for (int u = 0; u < kWidth; ++u) {
        const size_t i = v * kWidth + u;
        const bool red = Inside(kBig, u, v) || Inside(kSmall, u, v);
        image_.rgb[3 * i] = red ? 255 : 100;
        image_.rgb[3 * i + 1] = red ? 0 : 100;
        image_.rgb[3 * i + 2] = red ? 0 : 100;
        cloud_.points.emplace_back((u - 32) * 0.002f, (v - 24) * 0.002f, 0.8f);
        cloud_.normals.emplace_back(0.0f, 0.0f, -1.0f);  // toward the camera at the origin
        cloud_.valid.push_back(1);
      }
    }
    cloud_.valid_count = kWidth * kHeight;
  }
  void TearDown() override { fs::remove_all(dir_); }

  DnnSegmenterParams Params() const {
    DnnSegmenterParams p;
    p.onnx_path = model_;
    p.split.min_segment_pixels = 50;
    return p;
  }

  fs::path dir_;
  std::string model_;
  RgbdImage image_;
  OrganizedCloud cloud_;
};

TEST_F(DnnSegmenterTest, RunsTheTinyModelAndSplitsTheRedPatches) {
  absl::StatusOr<std::unique_ptr<Segmenter>> seg = MakeDnnSegmenter(Params());
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_EQ((*seg)->name(), "dnn");
  SegmentationInput in;
  in.cloud = &cloud_;
  in.image = &image_;
  absl::StatusOr<Segmentation> s = (*seg)->Segment(in);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->width, kWidth);
  ASSERT_EQ(s->height, kHeight);
  ASSERT_EQ(s->count, 2);
  int mismatches = 0;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const int expected = Inside(kBig, u, v) ? 1 : Inside(kSmall, u, v) ? 2 : 0;  // largest first
      mismatches += s->labels[v * kWidth + u] != expected;
    }
  }
  EXPECT_EQ(mismatches, 0);

  // The caller's foreground (e.g. the bin's interior) and the valid mask both restrict it.
  std::vector<uint8_t> left_half(kWidth * kHeight, 0);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth / 2; ++u) left_half[v * kWidth + u] = 1;
  }
  in.foreground = &left_half;
  s = (*seg)->Segment(in);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->count, 1);
  EXPECT_EQ(s->labels[10 * kWidth + 10], 1);
  EXPECT_EQ(s->labels[30 * kWidth + 45], 0);
}

TEST_F(DnnSegmenterTest, ResizesToTheNetworkInputAndBack) {
  // A network for a quarter-size input: the image is resized in, the map resized out.
  std::ofstream(model_, std::ios::binary) << TinyModel(kWidth / 2, kHeight / 2, {10, -10, -10}, -5);
  DnnSegmenterParams p = Params();
  p.input_width = kWidth / 2;
  p.input_height = kHeight / 2;
  absl::StatusOr<std::unique_ptr<Segmenter>> seg = MakeDnnSegmenter(p);
  ASSERT_TRUE(seg.ok()) << seg.status();
  SegmentationInput in;
  in.cloud = &cloud_;
  in.image = &image_;
  absl::StatusOr<Segmentation> s = (*seg)->Segment(in);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->count, 2);
  EXPECT_EQ(s->labels[12 * kWidth + 14], 1);  // the big patch's centre
  EXPECT_EQ(s->labels[30 * kWidth + 46], 2);
  EXPECT_EQ(s->labels[40 * kWidth + 10], 0);
  int wrong = 0;  // only the patches' borders may differ after two resizes
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const int expected = Inside(kBig, u, v) ? 1 : Inside(kSmall, u, v) ? 2 : 0;
      wrong += s->labels[v * kWidth + u] != expected;
    }
  }
  EXPECT_LT(wrong, 2 * (20 + 15 + 14 + 12) * 2);
}

TEST_F(DnnSegmenterTest, MissingFileIsNotFound) {
  DnnSegmenterParams p = Params();
  p.onnx_path = (dir_ / "missing.onnx").string();
  absl::StatusOr<std::unique_ptr<Segmenter>> seg = MakeDnnSegmenter(p);
  ASSERT_FALSE(seg.ok());
  EXPECT_EQ(seg.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(seg.status().message()), HasSubstr(p.onnx_path));
}

TEST_F(DnnSegmenterTest, GarbageFileIsInvalidArgument) {
  DnnSegmenterParams p = Params();
  p.onnx_path = (dir_ / "garbage.onnx").string();
  std::ofstream(p.onnx_path, std::ios::binary) << "\x08\x07 this is not an ONNX model \xff\xfe";
  absl::StatusOr<std::unique_ptr<Segmenter>> seg = MakeDnnSegmenter(p);
  ASSERT_FALSE(seg.ok());
  EXPECT_EQ(seg.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(seg.status().message()), HasSubstr(p.onnx_path));
}

TEST_F(DnnSegmenterTest, BadParamsAndInputs) {
  DnnSegmenterParams p = Params();
  p.input_width = 32;  // without a height
  absl::StatusOr<std::unique_ptr<Segmenter>> bad = MakeDnnSegmenter(p);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("input_width"));

  absl::StatusOr<std::unique_ptr<Segmenter>> seg = MakeDnnSegmenter(Params());
  ASSERT_TRUE(seg.ok()) << seg.status();
  SegmentationInput in;
  in.cloud = &cloud_;
  absl::StatusOr<Segmentation> s = (*seg)->Segment(in);  // no image
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("image.rgb"));
  RgbdImage grey = image_;
  grey.rgb.clear();  // depth only
  in.image = &grey;
  s = (*seg)->Segment(in);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);

  RgbdImage small = image_;
  small.width = kWidth / 2;
  small.rgb.resize(3 * small.width * kHeight);
  in.image = &small;
  s = (*seg)->Segment(in);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("image.rgb"));

  std::vector<uint8_t> short_mask(10, 1);
  in.image = &image_;
  in.foreground = &short_mask;
  s = (*seg)->Segment(in);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("foreground"));
}

}  // namespace
}  // namespace cell::perception
