// Printed AprilTags: the rendered tag decodes as its id with the AprilTag 3 detector, its
// corners land where the tag frame's corners project, and the white plate keeps its depth.
#include "sim/core/render/fiducial.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "sim/core/render/test/render_test_util.h"

namespace cell::sim {
namespace {

using testing::At;
using testing::BoxMesh;
using testing::HeadLight;
using testing::MakeRenderer;
using testing::TestCamera;

constexpr double kSize = 0.04;  // black square edge

struct Detection {
  int hamming = 0;
  Eigen::Vector2d p[4];
};

// Runs the AprilTag detector on the grey of an RGB image.
std::map<int, Detection> Detect(const RgbdImage& image) {
  std::vector<uint8_t> grey(static_cast<size_t>(image.width) * image.height);
  for (size_t i = 0; i < grey.size(); ++i) {
    grey[i] = static_cast<uint8_t>(
        (299 * image.rgb[3 * i] + 587 * image.rgb[3 * i + 1] + 114 * image.rgb[3 * i + 2]) / 1000);
  }
  image_u8_t im{image.width, image.height, image.width, grey.data()};
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->quad_decimate = 1.0f;
  detector->nthreads = 1;
  zarray_t* found = apriltag_detector_detect(detector, &im);
  std::map<int, Detection> out;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    Detection& det = out[d->id];
    det.hamming = d->hamming;
    // AprilTag puts the top-left pixel's corner at (0, 0); the camera model its centre.
    for (int k = 0; k < 4; ++k) det.p[k] = Eigen::Vector2d(d->p[k][0], d->p[k][1]).array() - 0.5;
  }
  apriltag_detections_destroy(found);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
  return out;
}

// The white plate of the cell (56 mm, 1 mm thick) with its top face at z = 0 of the object.
model::TriangleMesh Plate() {
  model::TriangleMesh mesh = BoxMesh({0.056, 0.056, 0.001});
  for (auto& v : mesh.vertices) v.z() -= 0.0005f;
  return mesh;
}

Surface PlateSurface(int id) {
  Surface s;
  s.material.albedo = Eigen::Vector3d::Constant(0.9);
  s.material.specular = 0.02;
  s.material.shininess = 10.0;
  auto tag = AprilTagTexture("tag36h11", id, kSize, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(tag.ok()) << tag.status();
  s.fiducial = *tag;
  return s;
}

// The tag faces the camera (z_T toward the camera), tilted by `tilt` about x_T and turned by
// `yaw` about z_T.
Eigen::Isometry3d Facing(const Eigen::Vector3d& p_C, double tilt, double yaw) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI + tilt, Eigen::Vector3d::UnitX()).matrix() *
                            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  return At(p_C, R);
}

TEST(AprilTagTextureTest, Tag36h11GridHasTheBordersAndTheCodeBits) {
  auto t = AprilTagTexture("tag36h11", 0, kSize, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->cells, 10);
  EXPECT_DOUBLE_EQ(t->cell_size, kSize / 8);
  int black_data = 0;
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      const bool black = t->black[r * 10 + c] != 0;
      if (r == 0 || c == 0 || r == 9 || c == 9) {
        EXPECT_FALSE(black) << r << "," << c;  // white outer border
      } else if (r == 1 || c == 1 || r == 8 || c == 8) {
        EXPECT_TRUE(black) << r << "," << c;  // black square's border
      } else {
        black_data += black;
      }
    }
  }
  apriltag_family_t* family = tag36h11_create();
  const int set_bits = __builtin_popcountll(family->codes[0]);
  tag36h11_destroy(family);
  EXPECT_EQ(black_data, 36 - set_bits);
}

TEST(AprilTagTextureTest, RejectsUnknownFamilyIdAndSize) {
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_EQ(AprilTagTexture("tag25h9", 0, kSize, I).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto bad_id = AprilTagTexture("tag36h11", 587, kSize, I);
  EXPECT_EQ(bad_id.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_id.status().message().find("587"), std::string::npos);
  EXPECT_EQ(AprilTagTexture("tag36h11", 1, 0.0, I).status().code(),
            absl::StatusCode::kInvalidArgument);
  Surface s;
  s.fiducial.cells = 10;  // no bits
  s.fiducial.cell_size = 0.005;
  auto r = MakeRenderer();
  auto id = r->AddObject(Plate(), s);
  EXPECT_EQ(id.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(id.status().message().find("fiducial.black"), std::string::npos);
}

TEST(AprilTagRenderTest, RenderedTagsDecodeAsTheirIdsWithCornersWhereTheyProject) {
  auto r = MakeRenderer();
  const CameraModel camera = TestCamera();
  struct Placed {
    int id;
    Eigen::Isometry3d X_C_T;
  };
  const std::vector<Placed> tags = {{3, Facing({-0.06, 0.02, 0.42}, 0.35, 0.3)},
                                    {4, Facing({0.07, -0.03, 0.5}, -0.2, 2.0)},
                                    {586, Facing({0.0, 0.09, 0.38}, 0.0, -1.2)}};
  for (const Placed& t : tags) {
    const int id = *r->AddObject(Plate(), PlateSurface(t.id));
    r->SetPose(id, t.X_C_T);
  }
  const RgbdImage ideal = r->RenderIdeal(camera, Eigen::Isometry3d::Identity(), HeadLight(0.3));
  const std::map<int, Detection> found = Detect(ideal);
  ASSERT_EQ(found.size(), tags.size());
  const double h = kSize / 2;
  // AprilTag's corners p[0..3] are its ideal tag's (-1, 1), (1, 1), (1, -1), (-1, -1) with y
  // down the image: in T (y up the image) (-h, -h), (h, -h), (h, h), (-h, h).
  const Eigen::Vector3d corners_T[4] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  for (const Placed& t : tags) {
    ASSERT_EQ(found.count(t.id), 1u) << "tag " << t.id;
    const Detection& d = found.at(t.id);
    EXPECT_EQ(d.hamming, 0) << "tag " << t.id;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d expected = camera.Project(t.X_C_T * corners_T[k]);
      // The print is averaged over each pixel; AprilTag's quads on such edges come out about
      // 0.4 px small per edge (its edge refinement), hence the tolerance.
      EXPECT_LT((d.p[k] - expected).norm(), 1.0) << "tag " << t.id << " corner " << k;
    }
  }
}

TEST(AprilTagRenderTest, WhitePlateKeepsItsDepthWithTheSensorModel) {
  auto r = MakeRenderer();
  const CameraModel camera = TestCamera();
  const int id = *r->AddObject(Plate(), PlateSurface(7));
  r->SetPose(id, Facing({0.0, 0.0, 0.35}, 0.3, 0.0));
  std::mt19937_64 rng(5);
  const RgbdImage frame =
      r->Render(camera, Eigen::Isometry3d::Identity(), HeadLight(0.3), SensorModel(), rng);
  EXPECT_FALSE(Detect(frame).empty());
  int white = 0, white_holes = 0;
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    if (frame.object_id[i] != id) continue;
    const int grey = frame.rgb[3 * i + 1];
    if (grey > 150) {
      ++white;
      white_holes += std::isnan(frame.depth[i]) ? 1 : 0;
    }
  }
  ASSERT_GT(white, 1000);
  EXPECT_LT(white_holes, white / 100) << white_holes << " holes in " << white << " white pixels";
}

}  // namespace
}  // namespace cell::sim
