// The harness of `cell-bench perception` without the detector: scoring against a synthetic
// truth, and one simulated scene (walk, bin_view, capture) with its truth and visibility.
#include <chrono>
#include <cmath>
#include <cstdlib>

#include "gtest/gtest.h"
#include "services/common/model/part_library.h"
#include "tools/cell-bench/perception_scenes.h"
#include "tools/cell-bench/perception_score.h"

namespace cell::bench::perception_bench {
namespace {

perception::PoseError PlainError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return {(a.translation() - b.translation()).norm(),
          Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle()};
}

Eigen::Isometry3d At(double x, double y, double yaw_deg = 0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).matrix();
  X.translation() = Eigen::Vector3d(x, y, 0.1);
  return X;
}

std::vector<TruePart> Truth() {
  std::vector<TruePart> t(3);
  t[0] = {"part-01", At(0, 0), 31, 800, 1000, 0.8};
  t[1] = {"part-02", At(0.2, 0), 32, 300, 1000, 0.3};
  t[2] = {"part-03", At(0, 0.2), 33, 600, 1000, 0.6};
  return t;
}

TEST(PerceptionScoreTest, TopPickWithinToleranceAndRecall) {
  std::vector<DetectedPose> d = {{At(0.001, 0, 0.5), 1, false},  // part-01, 1 mm / 0.5°
                                 {At(0.003, 0.2), 2, false},     // part-03, 3 mm off
                                 {At(0, 0.2), 0, true}};         // part-03, rejected
  const SceneScore s = ScoreScene(d, Truth(), PlainError, Tolerance(), "");
  EXPECT_TRUE(s.has_top);
  EXPECT_TRUE(s.top_ok) << s.failure;
  EXPECT_EQ(s.top_part, "part-01");
  EXPECT_NEAR(s.top_translation, 0.001, 1e-9);
  EXPECT_EQ(s.pickable, 2);
  EXPECT_EQ(s.rejected, 1);
  EXPECT_EQ(s.visible_parts, 2);  // part-02 is 30 % visible
  EXPECT_EQ(s.found, 1);
  EXPECT_EQ(s.found_with_rejected, 2);
}

TEST(PerceptionScoreTest, FailuresSayWhy) {
  SceneScore s = ScoreScene({{At(0.003, 0), 1, false}}, Truth(), PlainError, Tolerance(), "");
  EXPECT_FALSE(s.top_ok);
  EXPECT_EQ(s.failure, "top pick 3.0 mm / 0.0° off part-01");
  s = ScoreScene({{At(0, 0, 1.5), 1, false}}, Truth(), PlainError, Tolerance(), "");
  EXPECT_FALSE(s.top_ok);
  EXPECT_EQ(s.failure, "top pick 0.0 mm / 1.5° off part-01");
  s = ScoreScene({{At(0, 0), 0, true}}, Truth(), PlainError, Tolerance(), "");
  EXPECT_FALSE(s.has_top);
  EXPECT_EQ(s.failure, "none pickable");
  EXPECT_EQ(s.found, 0);
  EXPECT_EQ(s.found_with_rejected, 1);
  s = ScoreScene({}, Truth(), PlainError, Tolerance(), "no part found");
  EXPECT_EQ(s.failure, "no part found");
}

TEST(PerceptionScenesTest, OneSimulatedBinWithTruth) {
  const char* root = std::getenv("CELL_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "CELL_SOURCE_DIR unset";
  const auto t0 = std::chrono::steady_clock::now();
  auto source = SceneSource::Create(root, 8, 7);
  ASSERT_TRUE(source.ok()) << source.status();
  auto scene = (*source)->Make(0);
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::printf("scene made in %.2f s (wall)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const BenchScene& s = *scene;
  EXPECT_EQ(s.seed, 7u);
  ASSERT_EQ(s.image.width, s.intrinsics.width);
  ASSERT_EQ(s.image.height, s.intrinsics.height);
  ASSERT_EQ(s.image.depth.size(), static_cast<size_t>(s.image.width * s.image.height));
  ASSERT_EQ(s.image.rgb.size(), 3 * s.image.depth.size());
  EXPECT_EQ(s.intrinsics.distortion.size(), 5u);  // the episode's k1
  // The walk's stop error (2-3 cm in sim/config/randomization.yaml) separates belief and truth.
  EXPECT_GT(s.stop_error_m, 0.015);
  EXPECT_LT(s.stop_error_m, 0.035);
  EXPECT_NEAR((s.bin_prior.X_B_bin.translation() - s.X_B_bin_true.translation()).head<2>().norm(),
              s.stop_error_m, 0.05);
  EXPECT_EQ(s.bin_prior.inner_size, Eigen::Vector3d(0.4, 0.6, 0.2));
  // bin_view looks down at the bin from about 0.5 m.
  const Eigen::Vector3d bin_C = s.X_BC.inverse() * s.X_B_bin_true.translation();
  EXPECT_GT(bin_C.z(), 0.3);
  EXPECT_LT(bin_C.z(), 0.8);
  ASSERT_EQ(s.parts.size(), 8u);
  int well_visible = 0;
  for (const TruePart& p : s.parts) {
    EXPECT_GE(p.visible_fraction, 0.0);
    EXPECT_LE(p.visible_fraction, 1.0);
    EXPECT_LE(p.visible_pixels, p.alone_pixels + p.alone_pixels / 10 + 20) << p.id;
    // In the bin, in the truth's base frame: within the bin's inner footprint.
    const Eigen::Vector3d in_bin = s.X_B_bin_true.inverse() * p.X_BP.translation();
    EXPECT_LT(std::abs(in_bin.x()), 0.21) << p.id;
    EXPECT_LT(std::abs(in_bin.y()), 0.31) << p.id;
    well_visible += p.visible_fraction >= 0.5;
    std::printf("%s visible %.3f (%d / %d px)\n", p.id.c_str(), p.visible_fraction,
                p.visible_pixels, p.alone_pixels);
  }
  EXPECT_GE(well_visible, 3);
  // The depth where a part is seen, back-projected through the true camera into the part's
  // true frame, lands on the part (its box, 5 mm of slack for noise): intrinsics, X_BC and
  // the part poses agree with what the renderer drew.
  auto parts = model::PartLibrary::Load(std::string(root) + "/sim/assets/parts");
  ASSERT_TRUE(parts.ok()) << parts.status();
  const model::PartType& bracket = *parts->Find("bracket");
  const Eigen::Vector3d slack = Eigen::Vector3d::Constant(0.005);
  const perception::Intrinsics& K = s.intrinsics;
  for (const TruePart& p : s.parts) {
    const Eigen::Isometry3d X_PC = p.X_BP.inverse() * s.X_BC;
    int valid = 0, inside = 0;
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const float d = s.image.depth[v * K.width + u];
        if (s.object_id[v * K.width + u] != p.object_id || !std::isfinite(d)) continue;
        ++valid;
        const Eigen::Vector3d p_P =
            X_PC * Eigen::Vector3d((u - K.cx) / K.fx * d, (v - K.cy) / K.fy * d, d);
        inside += (p_P.array() >= (bracket.bbox_min - slack).array()).all() &&
                  (p_P.array() <= (bracket.bbox_max + slack).array()).all();
      }
    }
    if (valid < 200) continue;
    EXPECT_GT(inside, 0.9 * valid) << p.id << ": " << inside << " of " << valid;
  }

  // Same seed, same scene.
  auto again = (*source)->Make(0);
  ASSERT_TRUE(again.ok());
  for (size_t i = 0; i < s.parts.size(); ++i) {
    EXPECT_TRUE(again->parts[i].X_BP.isApprox(s.parts[i].X_BP, 1e-12));
  }
}

}  // namespace
}  // namespace cell::bench::perception_bench
