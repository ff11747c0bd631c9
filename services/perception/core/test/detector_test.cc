// The DetectParts pipeline on simulated bins (oil stains, depth holes, piled parts), scored
// against the simulator's truth; and every kind of bad input.
#include "services/perception/core/detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "services/common/model/part_library.h"
#include "services/perception/core/test/scene_sim_util.h"

namespace cell::perception {
namespace {

using testing::Capture;
using testing::MakeSim;
using testing::SimFrame;

class DetectorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string root = testing::SourceDir();
    ModelLibraryOptions options;
    options.cache_dir = (std::filesystem::temp_directory_path() / "cell-detector-test").string();
    library_ = new ModelLibrary(options);
    auto parts = model::PartLibrary::Load(root + "/sim/assets/parts");
    ASSERT_TRUE(parts.ok()) << parts.status();
    const model::PartType* bracket = parts->Find("bracket");
    ASSERT_NE(bracket, nullptr);
    PartModelSpec spec;
    spec.part_type = "bracket";
    spec.mesh_path = bracket->mesh_ply;
    for (const auto& g : bracket->grasps) {
      spec.grasp_approaches_P.push_back(g.X_P_tcp.linear().col(2));
    }
    auto loaded = library_->Load(spec);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    segmenter_ = MakeGeometricSegmenter().release();
    detector_ = new Detector(*library_, *segmenter_, DetectorConfig{});
    sim_ = MakeSim(true).release();
  }
  static void TearDownTestSuite() {
    delete detector_;
    delete segmenter_;
    delete library_;
    delete sim_;
  }

  static DetectRequest RequestFor(const SimFrame& f) {
    DetectRequest r;
    r.image = f.image;
    r.intrinsics = f.true_intrinsics;
    r.X_BC = f.X_B_C_true;
    r.depth_min = f.min_depth;
    r.depth_max = f.max_depth;
    r.part_types = {"bracket"};
    r.bin = f.bin_prior;
    r.refine_bin = true;
    return r;
  }

  // Pose error of an instance against the nearest true part in the bin (modulo symmetry).
  static PoseError NearestTruth(const SimFrame& f, const Instance& in) {
    const PartModel& m = *library_->Find("bracket");
    PoseError best{1e9, 1e9};
    for (const sim::PartTruthValue& p : f.truth.parts) {
      if (p.location != sim::PartLocationKind::kBin) continue;
      const Eigen::Isometry3d X_BP = f.truth.X_W_base.inverse() * p.X_W_part;
      const PoseError e = SymmetricPoseError(m, in.X_BP, X_BP);
      if (e.translation < best.translation) best = e;
    }
    return best;
  }

  static ModelLibrary* library_;
  static Segmenter* segmenter_;
  static Detector* detector_;
  static sim::RobotSim* sim_;
};
ModelLibrary* DetectorTest::library_ = nullptr;
Segmenter* DetectorTest::segmenter_ = nullptr;
Detector* DetectorTest::detector_ = nullptr;
sim::RobotSim* DetectorTest::sim_ = nullptr;

TEST_F(DetectorTest, TopPickIsWithinTwoMillimetresAndOneDegreeOfTheTruth) {
  int correct = 0;
  constexpr int kScenes = 6;
  for (int seed = 1; seed <= kScenes; ++seed) {
    auto frame = Capture(*sim_, seed);
    ASSERT_TRUE(frame.ok()) << frame.status();
    auto result = detector_->Detect(RequestFor(*frame));
    ASSERT_TRUE(result.ok()) << result.status();
    ASSERT_EQ(result->outcome, Outcome::kOk) << "seed " << seed << ": " << result->message;
    ASSERT_FALSE(result->instances.empty());
    const Instance& top = result->instances.front();
    EXPECT_EQ(top.rank, 1);
    const PoseError e = NearestTruth(*frame, top);
    const bool ok = e.translation <= 0.002 && e.rotation <= M_PI / 180.0;
    correct += ok ? 1 : 0;
    EXPECT_TRUE(ok) << "seed " << seed << ": top pick " << 1e3 * e.translation << " mm, "
                    << e.rotation * 180.0 / M_PI << " deg off; " << result->message;
    // At bin_view the camera sees the floor but no wall: the bin pose cannot be refined in x, y
    // from this frame, and the detector says so instead of inventing a fit.
    EXPECT_FALSE(result->bin_fit.empty()) << "seed " << seed;
    // Ranks are consecutive and pickability never increases down the list.
    for (size_t i = 1; i < result->instances.size(); ++i) {
      EXPECT_EQ(result->instances[i].rank, static_cast<int>(i + 1));
      EXPECT_LE(result->instances[i].pickability, result->instances[i - 1].pickability);
    }
  }
  EXPECT_EQ(correct, kScenes);
}

TEST_F(DetectorTest, SurvivesADepthHoleBurst) {
  sim::FaultCommand burst;
  burst.type = sim::FaultType::kDepthHoleBurst;
  burst.magnitude = 0.3;
  burst.frames = 1;
  auto frame = Capture(*sim_, 11);
  ASSERT_TRUE(frame.ok()) << frame.status();
  ASSERT_TRUE(sim_->InjectFault(burst).ok());
  auto captured = sim_->CaptureRgbd();
  ASSERT_TRUE(captured.ok());
  SimFrame holed = *frame;
  holed.image = testing::ToImage(captured->image);
  int holes_before = 0, holes_after = 0;
  for (size_t i = 0; i < holed.image.depth.size(); ++i) {
    holes_before += std::isfinite(frame->image.depth[i]) ? 0 : 1;
    holes_after += std::isfinite(holed.image.depth[i]) ? 0 : 1;
  }
  ASSERT_GT(holes_after, holes_before + static_cast<int>(0.1 * holed.image.depth.size()));
  auto result = detector_->Detect(RequestFor(holed));
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->outcome, Outcome::kOk) << result->message;
  const PoseError e = NearestTruth(holed, result->instances.front());
  EXPECT_LE(e.translation, 0.002);
  EXPECT_LE(e.rotation, M_PI / 180.0);
}

TEST_F(DetectorTest, SceneCloudIsLabelledByInstance) {
  auto frame = Capture(*sim_, 3);
  ASSERT_TRUE(frame.ok());
  DetectRequest r = RequestFor(*frame);
  r.include_rejected = true;
  auto result = detector_->Detect(r);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->scene_cloud.size(), result->scene_labels.size());
  ASSERT_TRUE(result->scene_cloud.has_normals());
  // The points labelled as instance 1 lie on its model surface, and most points are labelled.
  const PartModel& m = *library_->Find("bracket");
  const Cloud placed = Transformed(m.points, result->instances.front().X_BP);
  NeighbourGrid grid(placed.points, 0.02f);
  int labelled = 0, on_surface = 0;
  for (size_t i = 0; i < result->scene_cloud.size(); ++i) {
    if (result->scene_labels[i] != result->instances.front().label) continue;
    ++labelled;
    on_surface += grid.Nearest(result->scene_cloud.points[i], 0.015f) >= 0 ? 1 : 0;
  }
  EXPECT_GT(labelled, 20);
  EXPECT_EQ(on_surface, labelled);
  bool any_rejected_with_reason = false;
  for (const Instance& in : result->instances) {
    if (in.rejection != Rejection::kNone) {
      EXPECT_EQ(in.rank, 0);
      EXPECT_FALSE(in.rejection_detail.empty());
      any_rejected_with_reason = true;
    }
  }
  EXPECT_TRUE(any_rejected_with_reason) << "a bin of 20 always has covered parts";
}

// The camera at bin_view sees less than the whole bin: parts cut by the image border have
// unseen neighbours beyond it. With max_out_of_view 0.3, every instance with more than 30 % of
// its model beyond the border (less the margin) is OUT_OF_VIEW and none of the pickable is.
TEST_F(DetectorTest, PartsMostlyBeyondTheImageBorderAreOutOfView) {
  DetectorConfig config;
  config.max_out_of_view = 0.3;
  const Detector detector(*library_, *segmenter_, config);
  auto frame = Capture(*sim_, 3);
  ASSERT_TRUE(frame.ok());
  DetectRequest r = RequestFor(*frame);
  r.include_rejected = true;
  auto result = detector.Detect(r);
  ASSERT_TRUE(result.ok()) << result.status();
  const PartModel& m = *library_->Find("bracket");
  auto beyond = [&](const Instance& in) {
    const Eigen::Isometry3d X_CP = r.X_BC.inverse() * in.X_BP;
    int out = 0;
    for (const Eigen::Vector3f& p : m.points.points) {
      const auto px = ProjectToPixel(r.intrinsics, X_CP * p.cast<double>(), 1e-3);
      const double margin = config.view_margin_px;
      out += !px || px->x() < margin || px->y() < margin ||
             px->x() > r.intrinsics.width - 1 - margin ||
             px->y() > r.intrinsics.height - 1 - margin;
    }
    return static_cast<double>(out) / static_cast<double>(m.points.size());
  };
  int out_of_view = 0, pickable = 0;
  for (const Instance& in : result->instances) {
    if (in.rejection == Rejection::kOutOfView) {
      ++out_of_view;
      EXPECT_GT(beyond(in), 0.3);
      EXPECT_NE(in.rejection_detail.find("beyond the image border"), std::string::npos)
          << in.rejection_detail;
    }
    if (in.rejection == Rejection::kNone) {
      ++pickable;
      EXPECT_LE(beyond(in), 0.3);
    }
  }
  EXPECT_GT(out_of_view, 0);
  EXPECT_GT(pickable, 0);
}

TEST_F(DetectorTest, AnEmptyBinIsAResultNotAnError) {
  auto empty = MakeSim(true, 0);
  ASSERT_NE(empty, nullptr);
  auto frame = Capture(*empty, 5);
  ASSERT_TRUE(frame.ok()) << frame.status();
  auto result = detector_->Detect(RequestFor(*frame));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->outcome, Outcome::kNoPartFound) << result->message;
  EXPECT_TRUE(result->instances.empty());
}

TEST_F(DetectorTest, StopsWhenTheDeadlinePasses) {
  auto frame = Capture(*sim_, 2);
  ASSERT_TRUE(frame.ok());
  DetectRequest r = RequestFor(*frame);
  r.stop = [] { return true; };
  auto result = detector_->Detect(r);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kDeadlineExceeded);
}

TEST_F(DetectorTest, BadInputIsRejectedNamingTheField) {
  auto frame = Capture(*sim_, 2);
  ASSERT_TRUE(frame.ok());
  const DetectRequest good = RequestFor(*frame);
  struct Case {
    const char* what;
    std::function<void(DetectRequest&)> spoil;
    const char* field;
  };
  const std::vector<Case> cases = {
      {"intrinsics size", [](DetectRequest& r) { r.intrinsics.width += 1; }, "intrinsics"},
      {"depth size", [](DetectRequest& r) { r.image.depth.pop_back(); }, "frame.depth.data"},
      {"colour size", [](DetectRequest& r) { r.image.rgb.resize(5); }, "frame.color.data"},
      {"all holes",
       [](DetectRequest& r) { std::fill(r.image.depth.begin(), r.image.depth.end(), NAN); },
       "frame.depth.data"},
      {"NaN fx", [](DetectRequest& r) { r.intrinsics.fx = NAN; }, "intrinsics.fx"},
      {"zero fy", [](DetectRequest& r) { r.intrinsics.fy = 0.0; }, "intrinsics.fy"},
      {"distortion count",
       [](DetectRequest& r) {
         r.intrinsics.distortion = {0.1, 0.0};
       },
       "intrinsics.distortion_coeffs"},
      {"no part types", [](DetectRequest& r) { r.part_types.clear(); }, "part_types"},
      {"unknown part type",
       [](DetectRequest& r) {
         r.part_types = {"bracket", "sprocket"};
       },
       "part_types[1]"},
      {"camera pose", [](DetectRequest& r) { r.X_BC.translation().x() = NAN; }, "x_base_camera"},
      {"bin size", [](DetectRequest& r) { r.bin->inner_size.y() = 0.0; }, "roi.bin.inner_size"},
      {"min score", [](DetectRequest& r) { r.min_score = 1.5; }, "options.min_score"},
      {"voxel", [](DetectRequest& r) { r.scene_voxel = -0.001f; }, "options.scene_voxel_size"},
  };
  for (const Case& c : cases) {
    DetectRequest r = good;
    c.spoil(r);
    auto result = detector_->Detect(r);
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << c.what;
    EXPECT_NE(result.status().message().find(c.field), std::string::npos)
        << c.what << ": " << result.status();
  }
}

}  // namespace
}  // namespace cell::perception
