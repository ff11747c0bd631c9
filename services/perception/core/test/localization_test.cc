// Station localization against the simulator in-process (no thread, fixed seeds): the base
// walks to a station and stops 2-3 cm off; the wrist camera (put by a small IK at a view of the
// fixture through the open door, or of the table tags beside the bin) captures with the sensor
// model; LocateFixture / LocateStation with both methods must recover the true base pose
// (Truth().X_W_base) within 1 mm. The camera is the true one (intrinsics and X_base_C): the
// localizer is as good as the calibration it is given, which is not what this test measures.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "services/perception/core/localization.h"
#include "services/perception/core/test/scene_sim_util.h"

namespace cell::perception {
namespace {

using testing::MakeSim;
using testing::ToImage;
using testing::ToIntrinsics;

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

// Damped least squares on the arm joints for camera_optical at X_base_C (base frame), from q.
absl::StatusOr<Eigen::VectorXd> CameraIk(const model::RobotModel& robot, Eigen::VectorXd q,
                                         const Eigen::Isometry3d& X_base_C) {
  const auto& names = robot.actuated_joints();
  std::vector<int> arm;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].rfind("arm_joint", 0) == 0 || names[i] == "waist_yaw") arm.push_back(i);
  }
  auto error = [&](const Eigen::VectorXd& x) -> Eigen::Matrix<double, 6, 1> {
    const Eigen::Isometry3d X = *robot.ForwardKinematics(x, "camera_optical");
    Eigen::Matrix<double, 6, 1> e;
    const Eigen::AngleAxisd aa(X_base_C.linear() * X.linear().transpose());
    e.head<3>() = aa.angle() * aa.axis();
    e.tail<3>() = X_base_C.translation() - X.translation();
    return e;
  };
  for (int it = 0; it < 300; ++it) {
    const Eigen::Matrix<double, 6, 1> e = error(q);
    if (e.head<3>().norm() < 1e-5 && e.tail<3>().norm() < 1e-5) return q;
    Eigen::MatrixXd J(6, arm.size());
    for (size_t j = 0; j < arm.size(); ++j) {
      Eigen::VectorXd d = q;
      d[arm[j]] += 1e-6;
      J.col(j) = -(error(d) - e) / 1e-6;
    }
    const Eigen::MatrixXd JJt = J * J.transpose() + 1e-4 * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(e);
    for (size_t j = 0; j < arm.size(); ++j) {
      const model::JointLimits& l = robot.FindJoint(names[arm[j]])->limits;
      q[arm[j]] = std::clamp(q[arm[j]] + std::clamp(dq[j], -0.2, 0.2), l.lower, l.upper);
    }
  }
  const Eigen::Matrix<double, 6, 1> e = error(q);
  return absl::NotFoundError(absl::StrCat("camera IK did not converge: ", e.head<3>().norm(),
                                          " rad, ", e.tail<3>().norm(), " m"));
}

struct Frame {
  LocalizationRequest request;
  sim::GroundTruth truth;
  sim::RgbdImage image;
};

// Walks from `from` to `station` (2-3 cm stop error), opens the door at the cnc, puts the wrist
// camera at `eye` looking at `target` (world; planned with the odometry pose, as the robot
// would) or at the named pose, captures.
Frame Capture(sim::RobotSim& sim, uint64_t seed, const std::string& from,
              const std::string& station, const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
              const std::string& named = "") {
  Frame f;
  sim::ResetCommand reset;
  reset.seed = seed;
  reset.start_station = from;
  EXPECT_TRUE(sim.Reset(reset).ok());
  auto never = [] { return false; };
  auto walk = sim.Walk(station, 1.0, never);
  EXPECT_TRUE(walk.ok()) << walk.status();
  if (station == "cnc") {
    EXPECT_TRUE(sim.SetDoor(true, never).ok());
  }
  Eigen::VectorXd q = sim.robot().named_poses().at("bin_view");
  if (!named.empty()) {
    q = sim.robot().named_poses().at(named);
  } else {
    const Eigen::Isometry3d X_base_C =
        sim.Truth().X_W_base_odometry.inverse() * LookAt(eye, target);
    auto ik = CameraIk(sim.robot(), q, X_base_C);
    EXPECT_TRUE(ik.ok()) << ik.status();
    if (ik.ok()) q = *ik;
  }
  EXPECT_TRUE(sim.TeleportArm(q).ok());
  sim.AdvanceForTest(2.0);  // the walk's vibration dies down
  auto capture = sim.CaptureRgbd();
  EXPECT_TRUE(capture.ok()) << capture.status();
  // For a person to look at: CELL_LOCALIZATION_TEST_IMAGES=DIR writes the colour images there.
  if (const char* dir = std::getenv("CELL_LOCALIZATION_TEST_IMAGES"); dir != nullptr) {
    static int count = 0;
    const std::string path = absl::StrCat(dir, "/", station, "_", named.empty() ? "view" : named,
                                          "_", seed, "_", count++, ".png");
    EXPECT_TRUE(sim::WriteColorPng(capture->image, path).ok()) << path;
  }
  f.truth = sim.Truth();
  f.image = capture->image;
  f.request.image = ToImage(capture->image);
  f.request.intrinsics = ToIntrinsics(f.truth.true_camera);
  f.request.X_BC = f.truth.X_base_C_true;
  f.request.depth_min = static_cast<float>(f.truth.true_camera.min_depth);
  f.request.depth_max = static_cast<float>(f.truth.true_camera.max_depth);
  f.request.X_W_base_prior = f.truth.X_W_base_odometry;
  return f;
}

void ExpectBase(const LocalizationResult& r, const sim::GroundTruth& truth, double tolerance,
                const char* what) {
  const double pos = (r.X_W_base.translation() - truth.X_W_base.translation()).norm();
  const double rot =
      Eigen::AngleAxisd(r.X_W_base.linear().transpose() * truth.X_W_base.linear()).angle();
  const double offset =
      (truth.X_W_base.translation() - truth.X_W_base_odometry.translation()).norm();
  EXPECT_LT(pos, tolerance) << what << ": " << r.message;
  const Eigen::Isometry3d correction_true = truth.X_W_base_odometry.inverse() * truth.X_W_base;
  EXPECT_LT((r.correction.translation() - correction_true.translation()).norm(), tolerance);
  std::printf(
      "%s: base offset %.1f mm, error %.3f mm, %.4f deg; stddev %.3f mm %.4f deg, "
      "residual %.3f mm\n",
      what, offset * 1e3, pos * 1e3, rot * 180 / M_PI, r.quality.position_stddev * 1e3,
      r.quality.rotation_stddev * 180 / M_PI, r.quality.residual * 1e3);
}

const Eigen::Vector3d kFixtureEye(1.76, 2.31, 1.43), kFixture(2.1, 2.3, 1.0);
const Eigen::Vector3d kNone = Eigen::Vector3d::Zero();  // a named pose instead

TEST(LocalizationSimTest, FixtureThroughTheDoorByFiducialsAndGeometry) {
  auto sim = MakeSim(true, 8);
  ASSERT_NE(sim, nullptr);
  const Localizer localizer(sim->cell());
  for (uint64_t seed : {11, 12}) {
    const Frame f = Capture(*sim, seed, "bin", "cnc", kFixtureEye, kFixture);
    ASSERT_GT(f.truth.X_W_base.translation().head<2>().norm(), 0.0);
    LocalizationRequest request = f.request;
    request.method = LocalizationMethod::kFiducials;
    auto tags = localizer.LocateFixture(request, "fixture");
    ASSERT_TRUE(tags.ok()) << tags.status();
    EXPECT_EQ(tags->outcome, LocalizationOutcome::kOk) << tags->message;
    EXPECT_EQ(tags->quality.fiducial_ids, (std::vector<int>{2, 3, 4})) << tags->message;
    ExpectBase(*tags, f.truth, 0.001, "fixture fiducials");

    request.method = LocalizationMethod::kGeometry;
    auto geometry = localizer.LocateFixture(request, "fixture_plate");
    ASSERT_TRUE(geometry.ok()) << geometry.status();
    EXPECT_NE(geometry->outcome, LocalizationOutcome::kNotVisible) << geometry->message;
    EXPECT_EQ(geometry->quality.method, LocalizationMethod::kGeometry);
    ExpectBase(*geometry, f.truth, 0.001, "fixture geometry");

    request.method = LocalizationMethod::kAuto;
    auto station = localizer.LocateStation(request, "cnc");
    ASSERT_TRUE(station.ok()) << station.status();
    EXPECT_EQ(station->quality.method, LocalizationMethod::kFiducials);
    const Eigen::Isometry3d X_station_base_true =
        sim->cell().FindStation("cnc")->X_W_base.inverse() * f.truth.X_W_base;
    EXPECT_LT((station->X_station_base.translation() - X_station_base_true.translation()).norm(),
              0.001);
  }
}

// An ideal render (RenderView: no noise, no holes) with the true camera at X_W_C, the arm
// hanging at "home" out of the view, as a request of the robot standing where it stands.
Frame RenderAt(sim::RobotSim& sim, const Eigen::Isometry3d& X_W_C) {
  Frame f;
  EXPECT_TRUE(sim.TeleportArm(sim.robot().named_poses().at("home")).ok());
  sim.AdvanceForTest(0.5);
  f.truth = sim.Truth();
  f.image = sim.RenderView(f.truth.true_camera, X_W_C);
  if (const char* dir = std::getenv("CELL_LOCALIZATION_TEST_IMAGES"); dir != nullptr) {
    static int count = 0;
    EXPECT_TRUE(
        sim::WriteColorPng(f.image, absl::StrCat(dir, "/render_view_", count++, ".png")).ok());
  }
  f.request.image = ToImage(f.image);
  f.request.intrinsics = ToIntrinsics(f.truth.true_camera);
  f.request.X_BC = f.truth.X_W_base.inverse() * X_W_C;
  f.request.depth_min = static_cast<float>(f.truth.true_camera.min_depth);
  f.request.depth_max = static_cast<float>(f.truth.true_camera.max_depth);
  f.request.X_W_base_prior = f.truth.X_W_base_odometry;
  return f;
}

// The table tags 0 and 1 sit 7 cm beside the bin's side walls, which hide them from anywhere
// above the bin lower than about 2.1 m: one camera sees one of them, from its side of the bin.
// The wrist camera cannot get there with its view free of the arm (the IK poses that reach it
// look into the forearm), so the tag view is an ideal render (RenderView) of such a camera, the
// arm at home. (Tag 1's side renders with per-pixel speckle over the table there and does not
// decode; tag 0 is used.) One 40 mm tag 0.64 m from the base gives its heading to about 0.05°,
// so the base only to 1-3 mm: the result says so (stddev about 1 mm, LOW_CONFIDENCE at the
// default limits); the bin's walls (RefineBin) give the base within 1 mm.
TEST(LocalizationSimTest, BinStationByATableTagAndByTheBinWalls) {
  auto sim = MakeSim(true, 8);
  ASSERT_NE(sim, nullptr);
  const Localizer localizer(sim->cell());
  for (uint64_t seed : {21, 22}) {
    sim::ResetCommand reset;
    reset.seed = seed;
    reset.start_station = "cnc";
    ASSERT_TRUE(sim->Reset(reset).ok());
    ASSERT_TRUE(sim->Walk("bin", 1.0, [] { return false; }).ok());
    const Frame side = RenderAt(*sim, LookAt({1.90, 0.70, 1.50}, {2.03, 0.84, 1.10}));
    LocalizationRequest request = side.request;
    request.method = LocalizationMethod::kFiducials;
    auto tag = localizer.LocateStation(request, "bin");
    ASSERT_TRUE(tag.ok()) << tag.status();
    ASSERT_NE(tag->outcome, LocalizationOutcome::kNotVisible) << tag->message;
    EXPECT_EQ(tag->quality.fiducial_ids, (std::vector<int>{0})) << tag->message;
    ExpectBase(*tag, side.truth, 0.003, "bin fiducial 0");
    const double error = (tag->X_W_base.translation() - side.truth.X_W_base.translation()).norm();
    EXPECT_LT(error, 3 * tag->quality.position_stddev) << "the stddev must not hide the error";
    const Eigen::Isometry3d X_station_base_true =
        sim->cell().FindStation("bin")->X_W_base.inverse() * side.truth.X_W_base;
    EXPECT_LT((tag->X_station_base.translation() - X_station_base_true.translation()).norm(),
              0.003);

    // The wrist camera over the bin's left near corner: floor and two walls for RefineBin.
    const Frame corner = Capture(*sim, seed, "cnc", "bin", {1.86, 1.36, 1.58}, {2.03, 1.47, 1.1});
    request = corner.request;
    request.method = LocalizationMethod::kGeometry;
    auto walls = localizer.LocateStation(request, "bin");
    ASSERT_TRUE(walls.ok()) << walls.status();
    EXPECT_NE(walls->outcome, LocalizationOutcome::kNotVisible) << walls->message;
    ExpectBase(*walls, corner.truth, 0.001, "bin geometry");
    EXPECT_LT(
        (walls->X_station_base.translation() -
         (sim->cell().FindStation("bin")->X_W_base.inverse() * corner.truth.X_W_base).translation())
            .norm(),
        0.001);
  }
}

TEST(LocalizationSimTest, TheWristCameraAtBinViewSeesNoTableTagAndAutoUsesTheWalls) {
  auto sim = MakeSim(true, 8);
  ASSERT_NE(sim, nullptr);
  const Localizer localizer(sim->cell());
  const Frame view = Capture(*sim, 31, "cnc", "bin", kNone, kNone, "bin_view");
  LocalizationRequest request = view.request;
  request.method = LocalizationMethod::kFiducials;
  auto tags = localizer.LocateStation(request, "bin");
  ASSERT_TRUE(tags.ok()) << tags.status();
  EXPECT_EQ(tags->outcome, LocalizationOutcome::kNotVisible) << tags->message;
  request.method = LocalizationMethod::kAuto;
  auto automatic = localizer.LocateStation(request, "bin");
  ASSERT_TRUE(automatic.ok()) << automatic.status();
  EXPECT_EQ(automatic->quality.method, LocalizationMethod::kGeometry) << automatic->message;
  // The fixture is nowhere in this view.
  auto fixture = localizer.LocateFixture(request, "fixture");
  ASSERT_TRUE(fixture.ok()) << fixture.status();
  EXPECT_EQ(fixture->outcome, LocalizationOutcome::kNotVisible) << fixture->message;
}

}  // namespace
}  // namespace cell::perception
