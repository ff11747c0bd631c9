// The geometric segmenter: synthetic steps and creases with most depth missing, bad input, and
// the simulator's 20-part bin (oil stains and holes on, with and without a depth-hole burst)
// scored against the renderer's object ids.
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/core/scene.h"
#include "services/perception/core/segmenter.h"
#include "services/perception/core/test/scene_sim_util.h"

namespace cell::perception {
namespace {

using testing::Capture;
using ::testing::HasSubstr;
using testing::MakeSim;

// A camera 0.5 m above three regions: the floor (z = 0), a plate 22 mm high on the left and a
// roof-shaped part on the right (two faces meeting in a convex ridge), with `keep` of the
// depth pixels valid (random holes). Region ids in `truth`.
OrganizedCloud Synthetic(double keep, std::vector<int>* truth) {
  Intrinsics k;
  k.width = 320;
  k.height = 240;
  k.fx = k.fy = 300;
  k.cx = 159.5;
  k.cy = 119.5;
  RgbdImage image;
  image.width = k.width;
  image.height = k.height;
  image.depth.assign(static_cast<size_t>(k.width) * k.height, std::nanf(""));
  truth->assign(image.depth.size(), 0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> noise(0, 0.0003);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;  // ray (x, y, 1), camera down
      double height = 0;  // above the floor, along -z of the camera
      int id = 0;
      // Plate: x·z in [-0.15, -0.03] m at z ≈ 0.478.
      const double zp = 0.5 - 0.022;
      if (x * zp > -0.15 && x * zp < -0.03 && std::abs(y * zp) < 0.08) {
        height = 0.022;
        id = 1;
      }
      // Roof: height 0.04 - 0.5 |x_world - 0.08| (slopes of 27 deg), for x_world in [0.03, 0.13].
      for (int it = 0; it < 3 && id != 1; ++it) {
        const double z = 0.5 - height;
        const double xw = x * z, yw = y * z;
        const double roof = 0.04 - 0.5 * std::abs(xw - 0.08);
        if (xw > 0.03 && xw < 0.13 && std::abs(yw) < 0.08 && roof > 0.015) {
          height = roof;
          id = 2;
        } else {
          height = 0;
          id = 0;
        }
      }
      const size_t i = static_cast<size_t>(v) * k.width + u;
      (*truth)[i] = id;
      if (id != 0 && u01(rng) > keep) continue;
      image.depth[i] = static_cast<float>(0.5 - height + noise(rng));
    }
  }
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();  // looking down
  X_BC.translation() = Eigen::Vector3d(0, 0, 0.5);
  return *DepthToCloud(image, k, X_BC, 0.1f, 2.0f);
}

TEST(GeometricSegmenterTest, SplitsStepsAndKeepsConvexPartsWhole) {
  for (double keep : {1.0, 0.15}) {
    std::vector<int> truth;
    const OrganizedCloud cloud = Synthetic(keep, &truth);
    std::vector<uint8_t> fg(truth.size());
    for (size_t i = 0; i < fg.size(); ++i) {
      fg[i] = cloud.valid[i] && cloud.points[i].z() > 0.004f;
    }
    SegmentationInput in;
    in.cloud = &cloud;
    in.foreground = &fg;
    auto seg = MakeGeometricSegmenter()->Segment(in);
    ASSERT_TRUE(seg.ok()) << seg.status();
    EXPECT_EQ(seg->count, 2) << "keep " << keep;
    // Each segment is one region; each region is (mostly) one segment.
    std::map<int, std::map<int, int>> counts;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (seg->labels[i] > 0) ++counts[seg->labels[i]][truth[i]];
    }
    std::set<int> regions;
    for (const auto& [label, by_region] : counts) {
      EXPECT_EQ(by_region.size(), 1u) << "keep " << keep << " label " << label;
      regions.insert(by_region.begin()->first);
    }
    EXPECT_EQ(regions, (std::set<int>{1, 2})) << "keep " << keep;
  }
}

TEST(GeometricSegmenterTest, LabelsAreOrderedAndDeterministic) {
  std::vector<int> truth;
  const OrganizedCloud cloud = Synthetic(0.3, &truth);
  SegmentationInput in;
  in.cloud = &cloud;
  std::vector<uint8_t> fg(truth.size());
  for (size_t i = 0; i < fg.size(); ++i) fg[i] = cloud.valid[i] && cloud.points[i].z() > 0.004f;
  in.foreground = &fg;
  GeometricSegmenterParams params;
  params.min_segment_pixels = 50;
  auto seg = MakeGeometricSegmenter(params);
  EXPECT_EQ(seg->name(), "geometric");
  auto a = seg->Segment(in), b = seg->Segment(in);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->labels, b->labels);
  std::vector<int> sizes(a->count + 1, 0);
  for (size_t i = 0; i < a->labels.size(); ++i) {
    ASSERT_GE(a->labels[i], 0);
    ASSERT_LE(a->labels[i], a->count);
    if (a->labels[i] > 0) {
      EXPECT_TRUE(fg[i]);
    }
    ++sizes[a->labels[i]];
  }
  for (int l = 1; l <= a->count; ++l) {
    EXPECT_GE(sizes[l], 50);
    if (l > 1) {
      EXPECT_LE(sizes[l], sizes[l - 1]);
    }
  }
}

TEST(GeometricSegmenterTest, BadInputNamesTheField) {
  auto seg = MakeGeometricSegmenter();
  SegmentationInput in;
  EXPECT_EQ(seg->Segment(in).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(seg->Segment(in).status().message(), HasSubstr("cloud"));
  std::vector<int> truth;
  const OrganizedCloud cloud = Synthetic(1.0, &truth);
  in.cloud = &cloud;
  std::vector<uint8_t> fg(10, 1);
  in.foreground = &fg;
  EXPECT_THAT(seg->Segment(in).status().message(), HasSubstr("foreground"));
  in.foreground = nullptr;
  OrganizedCloud broken = cloud;
  broken.valid.pop_back();
  in.cloud = &broken;
  EXPECT_EQ(seg->Segment(in).status().code(), absl::StatusCode::kInvalidArgument);
}

// Purity, recall and pieces per part on the simulated bin at the bin view.
void ScoreBins(bool burst) {
  auto sim = MakeSim(true);  // randomization on: oil stains, dark spots, holes
  ASSERT_TRUE(sim);
  auto seg = MakeGeometricSegmenter();
  sim::FaultCommand fault;
  fault.type = sim::FaultType::kDepthHoleBurst;
  fault.magnitude = 0.3;
  for (uint64_t seed : {1, 2, 3, 4}) {
    auto f = Capture(*sim, seed, "bin_view", "", 0.0, burst ? &fault : nullptr);
    ASSERT_TRUE(f.ok()) << f.status();
    auto cloud =
        DepthToCloud(f->image, f->true_intrinsics, f->X_B_C_true, f->min_depth, f->max_depth);
    ASSERT_TRUE(cloud.ok());
    const std::vector<uint8_t> fg = BinForeground(*cloud, f->bin_true);
    SegmentationInput in;
    in.cloud = &*cloud;
    in.foreground = &fg;
    timespec c0, c1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    auto s = seg->Segment(in);
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    ASSERT_TRUE(s.ok()) << s.status();
    const double cpu_ms = (c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6;
    const auto visible = testing::VisibleFractions(*sim, *f);
    const testing::SegmentationScore score = testing::Score(*f, fg, s->labels, visible, 150);
    std::printf("seed %d%s: %d valid px, %d segments, %.1f ms cpu | %s\n", static_cast<int>(seed),
                burst ? " burst 0.3" : "", cloud->valid_count, s->count, cpu_ms,
                score.Summary().c_str());
    ASSERT_GE(score.segments, 8) << "seed " << seed;
    ASSERT_GE(score.parts, 5) << "seed " << seed;
    EXPECT_GE(score.pure_segments, 0.8 * score.segments) << "seed " << seed;
    EXPECT_GE(score.mean_purity, 0.85) << "seed " << seed;
    EXPECT_GE(score.mean_recall, 0.55) << "seed " << seed;
    EXPECT_LE(score.mean_pieces, 3.0) << "seed " << seed;
  }
}

TEST(GeometricSegmenterTest, SimulatedBinWithOilStains) { ScoreBins(false); }
TEST(GeometricSegmenterTest, SimulatedBinWithDepthHoleBurst) { ScoreBins(true); }

}  // namespace
}  // namespace cell::perception
