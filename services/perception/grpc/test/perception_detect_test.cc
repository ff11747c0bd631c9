// DetectParts end to end on simulator frames: cell::sim::RobotSim in-process (seed 5, 20
// brackets settled in the bin, the arm teleported to "bin_view"), its capture converted as the
// robot service sends it, the bin ROI from the cell description at the odometry's base pose
// (refined), the calibrated camera taken from the simulator's truth (calibration is not under
// test here). The pickable brackets must match true ones; the call's deadline ends a detection
// with DEADLINE_EXCEEDED.
#include <algorithm>

#include "services/perception/core/part_model.h"
#include "services/perception/grpc/test/perception_service_fixture.h"
#include "sim/core/robot_sim.h"
#include "sim/grpc/convert.h"

namespace cell::perception::test {
namespace {

struct SimWorld {
  Served served;
  std::unique_ptr<sim::RobotSim> sim;
  ppb::DetectPartsRequest request;           // F32 depth
  cpb::Pose x_world_base_odometry;           // the robot's belief at capture
  std::vector<Eigen::Isometry3d> X_BP_true;  // brackets in the bin, base frame
  std::string error;
};

SimWorld* world = nullptr;

std::string SetUpWorld(SimWorld& w) {
  if (!common::SetupLogging("test", "warn", "text").ok()) return "logging";
  w.served.Start("detect", {}, "", /*with_cell=*/true);
  if (!w.served.error.empty()) return w.served.error;
  auto specs = internal::PreloadSpecs(*w.served.parts, {"bracket"}, EstimatorKind::kPpf);
  if (!specs.ok()) return specs.status().ToString();
  w.served.service->StartPreload(std::move(*specs));

  sim::RobotSimOptions o;
  o.urdf_path = Root() + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = Root() + "/sim/assets/robot/limits.yaml";
  o.cell_path = Root() + "/sim/assets/cell/cell.yaml";
  o.parts_dir = Root() + "/sim/assets/parts";
  o.randomization_path = Root() + "/sim/config/randomization.yaml";
  o.start_thread = false;
  o.seed = 5;
  o.default_parts = {{"bracket", 20}};
  auto created = sim::RobotSim::Create(o);
  if (!created.ok()) return created.status().ToString();
  w.sim = std::move(*created);
  sim::RobotSim& s = *w.sim;
  if (absl::Status st = s.TeleportArm(s.robot().named_poses().at("bin_view")); !st.ok()) {
    return st.ToString();
  }
  s.AdvanceForTest(0.5);
  auto capture = s.CaptureRgbd();
  if (!capture.ok()) return capture.status().ToString();
  const sim::GroundTruth truth = s.Truth();

  ppb::DetectPartsRequest& r = w.request;
  sim::RgbdFrameToProto(*capture, s.robot(), cpb::IMAGE_ENCODING_DEPTH_F32_M,
                        /*depth_only=*/false, /*frame_id=*/1, r.mutable_frame());
  sim::IntrinsicsToProto(truth.true_camera, r.mutable_intrinsics());
  PoseToProto(truth.X_base_C_true, r.mutable_x_base_camera());
  r.add_part_types("bracket");
  ppb::BinRegion* bin = r.mutable_roi()->mutable_bin();
  const model::Bin& cell_bin = s.cell().bin;
  PoseToProto(truth.X_W_base_odometry.inverse() * cell_bin.X_W_bin, bin->mutable_x_base_bin());
  bin->mutable_inner_size()->set_x(cell_bin.inner_size.x());
  bin->mutable_inner_size()->set_y(cell_bin.inner_size.y());
  bin->mutable_inner_size()->set_z(cell_bin.inner_size.z());
  bin->set_refine(true);
  PoseToProto(truth.X_W_base_odometry, &w.x_world_base_odometry);
  for (const sim::PartTruthValue& p : truth.parts) {
    if (p.type == "bracket" && p.location == sim::PartLocationKind::kBin) {
      w.X_BP_true.push_back(truth.X_W_base.inverse() * p.X_W_part);
    }
  }
  for (const std::string& e : w.served.service->WaitPreloaded()) return e;
  return "";
}

class DetectPartsSimTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (world != nullptr) return;
    world = new SimWorld;
    world->error = SetUpWorld(*world);
  }
  void SetUp() override { ASSERT_TRUE(world->error.empty()) << world->error; }

  ppb::Perception::Stub& stub() { return *world->served.stub; }

  /// Smallest symmetric pose error of X_BP against the true brackets.
  static PoseError NearestTruth(const Eigen::Isometry3d& X_BP) {
    const auto model = world->served.library->Find("bracket");
    PoseError best{1e9, 1e9};
    for (const Eigen::Isometry3d& X : world->X_BP_true) {
      const PoseError e = SymmetricPoseError(*model, X_BP, X);
      if (e.translation < best.translation) best = e;
    }
    return best;
  }
};

TEST_F(DetectPartsSimTest, FindsTrueBracketsInASimulatedBin) {
  ASSERT_GE(world->X_BP_true.size(), 15u);
  auto response = Call(stub(), &ppb::Perception::Stub::DetectParts, world->request, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  const ppb::DetectPartsResponse& r = *response;
  EXPECT_EQ(r.outcome(), ppb::DETECTION_OUTCOME_OK) << r.message();
  EXPECT_EQ(r.frame_id(), 1u);
  EXPECT_FALSE(r.used_nominal_intrinsics());
  EXPECT_TRUE(r.has_x_base_bin());
  // Dark cast iron and oil leave holes (the simulator's sensor model): some depth is valid.
  EXPECT_GT(r.valid_depth_fraction(), 0.2);
  EXPECT_LE(r.valid_depth_fraction(), 1.0);
  EXPECT_GT(r.timings().total_s(), 0);
  ASSERT_GE(r.instances_size(), 1) << r.message();

  int pickable = 0;
  for (const ppb::PartInstance& in : r.instances()) {
    SCOPED_TRACE(in.instance_id());
    EXPECT_EQ(in.part_type(), "bracket");
    EXPECT_EQ(in.rejection(), ppb::INSTANCE_REJECTION_NONE);  // include_rejected is off
    EXPECT_EQ(in.rank(), static_cast<uint32_t>(++pickable));
    EXPECT_GT(in.cloud_label(), 0u);
    absl::StatusOr<Eigen::Isometry3d> X_BP = PoseFromProto(in.x_base_part(), "x_base_part");
    ASSERT_TRUE(X_BP.ok()) << X_BP.status();
    const PoseError e = NearestTruth(*X_BP);
    // The best-ranked part is the one the robot picks: millimetre-accurate.
    const double max_t = in.rank() == 1 ? 0.005 : 0.01;
    const double max_r = in.rank() == 1 ? 0.09 : 0.18;
    EXPECT_LT(e.translation, max_t) << "rotation error " << e.rotation;
    EXPECT_LT(e.rotation, max_r) << "translation error " << e.translation;
    std::printf(
        "rank %u: pickability %.2f score %.2f, error to the nearest true bracket %.2f mm "
        "%.2f deg\n",
        in.rank(), in.pickability(), in.score(), 1e3 * e.translation, e.rotation * 180 / M_PI);
  }
  std::printf("%d pickable of %zu brackets in the bin (%s), %.1f ms\n", pickable,
              world->X_BP_true.size(), r.message().c_str(), 1e3 * r.timings().total_s());
  // Ranked by pickability.
  for (int i = 1; i < r.instances_size(); ++i) {
    EXPECT_GE(r.instances(i - 1).pickability(), r.instances(i).pickability());
  }

  const cpb::PointCloud& cloud = r.scene_cloud();
  EXPECT_EQ(cloud.frame(), "base");
  EXPECT_GT(cloud.num_points(), 1000u);
  EXPECT_EQ(cloud.xyz().size(), 12u * cloud.num_points());
  ASSERT_EQ(cloud.labels().size(), 4u * cloud.num_points());
  std::vector<uint32_t> labels(cloud.num_points());
  std::memcpy(labels.data(), cloud.labels().data(), cloud.labels().size());
  for (const ppb::PartInstance& in : r.instances()) {
    EXPECT_NE(std::find(labels.begin(), labels.end(), in.cloud_label()), labels.end())
        << "no scene point carries label " << in.cloud_label();
  }
  EXPECT_EQ(cloud.stamp().robot_time_s(), world->request.frame().stamp().robot_time_s());

  const std::string text = world->served.Scrape();
  EXPECT_GE(Sample(text, "cell_perception_stage_seconds_count{stage=\"total\"}"), 1) << text;
  EXPECT_GE(Sample(text, "cell_perception_stage_seconds_count{stage=\"pose\"}"), 1);
  EXPECT_GE(Sample(text, "cell_perception_detections_total{outcome=\"ok\"}"), 1);
  EXPECT_GE(Sample(text, "cell_perception_instances_total{part_type=\"bracket\"}"), pickable);
}

TEST_F(DetectPartsSimTest, U16DepthAndRejectedInstancesWithReasons) {
  ppb::DetectPartsRequest r = world->request;
  sim::RgbdFrameToProto(*world->sim->CaptureRgbd(), world->sim->robot(),
                        cpb::IMAGE_ENCODING_DEPTH_U16_MM, /*depth_only=*/true, 2,
                        r.mutable_frame());
  r.mutable_options()->set_include_rejected(true);
  r.mutable_options()->set_omit_scene_cloud(true);
  auto response = Call(stub(), &ppb::Perception::Stub::DetectParts, r, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  EXPECT_EQ(response->outcome(), ppb::DETECTION_OUTCOME_OK) << response->message();
  EXPECT_FALSE(response->has_scene_cloud());
  bool rejected_seen = false;
  for (const ppb::PartInstance& in : response->instances()) {
    if (in.rejection() == ppb::INSTANCE_REJECTION_NONE) {
      EXPECT_FALSE(rejected_seen) << "pickable instances come first";
      EXPECT_GT(in.rank(), 0u);
    } else {
      rejected_seen = true;
      EXPECT_EQ(in.rank(), 0u);
      EXPECT_FALSE(in.rejection_detail().empty()) << in.ShortDebugString();
    }
  }
  // 20 piled brackets: some are covered or occluded, and the metrics count them by reason.
  EXPECT_TRUE(rejected_seen) << response->message();
  EXPECT_NE(world->served.Scrape().find("cell_perception_rejected_instances_total{reason="),
            std::string::npos);
}

TEST_F(DetectPartsSimTest, LocalizationAnswersAnOutcomeAndNamesUnknownTargets) {
  ppb::LocateStationRequest station;
  ppb::LocalizationInput* in = station.mutable_input();
  *in->mutable_frame() = world->request.frame();
  *in->mutable_x_base_camera() = world->request.x_base_camera();
  *in->mutable_intrinsics() = world->request.intrinsics();
  *in->mutable_x_world_base_prior() = world->x_world_base_odometry;
  station.set_station_id("bin");
  auto located = Call(stub(), &ppb::Perception::Stub::LocateStation, station, Long());
  ASSERT_TRUE(located.ok()) << located.status();
  EXPECT_NE(located->outcome(), ppb::LOCALIZATION_OUTCOME_UNSPECIFIED);
  EXPECT_FALSE(located->message().empty());
  station.set_station_id("nowhere");
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateStation, station, absl::StatusCode::kNotFound,
                {"nowhere"});
  ppb::LocateFixtureRequest fixture;
  *fixture.mutable_input() = station.input();
  fixture.set_fixture_id("no_such_fixture");
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateFixture, fixture, absl::StatusCode::kNotFound,
                {"no_such_fixture"});
  fixture.mutable_input()->mutable_frame()->mutable_depth()->set_encoding(
      cpb::IMAGE_ENCODING_MONO8);
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateFixture, fixture,
                absl::StatusCode::kInvalidArgument, {"input.frame.depth.encoding"});
}

/// One DetectParts call with `deadline` on a server of its own (sharing the model cache), shut
/// down afterwards so that the code the server answered is recorded: "" when the handler never
/// ran (the call expired on the way), else the grpc_server_handled_total line of DetectParts.
/// `client` receives the code the client saw; `text` the server's metrics.
std::string DetectWithDeadline(std::chrono::milliseconds deadline, absl::StatusCode* client,
                               std::string* text) {
  Served s;
  s.Start("deadline", {}, world->served.cache_dir);
  EXPECT_TRUE(s.error.empty()) << s.error;
  auto specs = internal::PreloadSpecs(*s.parts, {"bracket"}, EstimatorKind::kPpf);
  EXPECT_TRUE(specs.ok());
  s.service->StartPreload(std::move(*specs));
  EXPECT_TRUE(s.service->WaitPreloaded().empty());
  auto response = Call(*s.stub, &ppb::Perception::Stub::DetectParts, world->request,
                       common::CallOptions{deadline});
  *client = response.status().code();
  s.server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(120));
  *text = s.Scrape();
  for (size_t at = text->find("grpc_server_handled_total{"); at != std::string::npos;
       at = text->find("grpc_server_handled_total{", at + 1)) {
    const std::string line = text->substr(at, text->find('\n', at) - at);
    if (line.find("DetectParts") != std::string::npos) return line;
  }
  return "";
}

TEST_F(DetectPartsSimTest, TheCallsDeadlineEndsTheDetection) {
  // Short deadlines, doubled until the handler runs before the call expires on its way (a
  // loaded machine can take longer than the shortest to deliver the frame); a call the handler
  // saw expire ends DEADLINE_EXCEEDED on the server too, with no result counted.
  bool server_deadline = false;
  for (int ms = 10; ms <= 640 && !server_deadline; ms *= 2) {
    SCOPED_TRACE(absl::StrCat("deadline ", ms, " ms"));
    absl::StatusCode client;
    std::string text;
    const std::string line = DetectWithDeadline(std::chrono::milliseconds(ms), &client, &text);
    ASSERT_EQ(client, absl::StatusCode::kDeadlineExceeded)
        << "the detection finished within " << ms << " ms before any deadline was seen";
    // A handler that ignored the deadline would have answered OK after the client gave up.
    EXPECT_THAT(line, ::testing::Not(HasSubstr("code=\"OK\"")));
    EXPECT_EQ(text.find("cell_perception_detections_total{"), std::string::npos) << text;
    // No line: the call expired before the handler ran; gRPC itself may also end such a call
    // with INTERNAL (its request could not be read). Only the handler answers DEADLINE_EXCEEDED.
    server_deadline = line.find("DEADLINE_EXCEEDED") != std::string::npos;
  }
  EXPECT_TRUE(server_deadline);
}

}  // namespace
}  // namespace cell::perception::test
