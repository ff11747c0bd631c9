// The grasp service through a loopback channel with the real GraspPlanner: refused requests
// never reach the planner (core calls and metrics unchanged), PlanGrasps on a bracket lying in
// the bin with reachability skipped returns ranked grasps with their score terms, NO_GRASP is an
// OK outcome with complete rejection counts, reachability through the real motion service
// gives IK seeds and reachability terms, UNAVAILABLE names the motion address when nothing
// answers there, and PlanPlacement seats the part at the fixture's seat pose.
#include <cctype>
#include <cstring>
#include <numeric>

#include "services/grasp/grpc/test/grasp_service_fixture.h"

namespace cell::grasp::test {
namespace {

class GraspServiceTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(World::Get().error.empty()) << World::Get().error; }

  static gpb::GraspPlanner::Stub& Stub() { return *World::Get().grasp_stub; }
  static GraspService& Service() { return *World::Get().grasp.service; }
  static std::string Scrape() { return World::Get().grasp.Scrape(); }

  static absl::StatusOr<gpb::PlanGraspsResponse> Plan(const gpb::PlanGraspsRequest& r) {
    return Call(Stub(), &gpb::GraspPlanner::Stub::PlanGrasps, r, Long());
  }

  static gpb::PlanGraspsRequest Skipping(gpb::PlanGraspsRequest r) {
    r.mutable_options()->set_skip_reachability(true);
    return r;
  }
};

TEST_F(GraspServiceTest, RefusedRequestsNeverReachThePlanner) {
  const uint64_t calls = Service().core_calls();
  const std::string before = Scrape();
  struct Bad {
    gpb::PlanGraspsRequest request;
    std::string fragment;
  };
  std::vector<Bad> bad;
  bad.push_back({BracketInBin(0, 0, 0), "parts is empty"});
  bad.back().request.clear_parts();
  bad.push_back({BracketInBin(0, 0, 0), "parts[0].part_type = 'gear'"});
  bad.back().request.mutable_parts(0)->set_part_type("gear");
  bad.push_back({BracketInBin(0, 0, 0), "gripper.gripper_id = 'robotiq'"});
  bad.back().request.mutable_gripper()->set_gripper_id("robotiq");
  bad.push_back({BracketInBin(0, 0, 0), "bin is unset"});
  bad.back().request.clear_bin();
  bad.push_back({BracketInBin(0, 0, 0), "scene.x_world_base is unset"});
  bad.back().request.mutable_scene()->clear_x_world_base();
  for (const Bad& b : bad) {
    auto response = Plan(b.request);
    ASSERT_FALSE(response.ok()) << b.fragment;
    EXPECT_EQ(response.status().code(), absl::StatusCode::kInvalidArgument) << response.status();
    EXPECT_THAT(std::string(response.status().message()), HasSubstr(b.fragment));
  }
  gpb::PlanPlacementRequest placement = GoodPlacementRequest();
  placement.clear_target();
  auto placed = Call(Stub(), &gpb::GraspPlanner::Stub::PlanPlacement, placement, Long());
  ASSERT_FALSE(placed.ok());
  EXPECT_EQ(placed.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(placed.status().message()), HasSubstr("target is unset"));

  EXPECT_EQ(Service().core_calls(), calls);
  const std::string after = Scrape();
  for (const char* sample : {"cell_grasp_plan_seconds_count{rpc=\"PlanGrasps\"}",
                             "cell_grasp_plan_seconds_count{rpc=\"PlanPlacement\"}",
                             "cell_grasp_returned_total", "cell_grasp_no_grasp_total"}) {
    EXPECT_EQ(Sample(after, sample), Sample(before, sample)) << sample;
  }
}

TEST_F(GraspServiceTest, WithoutReachabilityABracketInTheBinGetsRankedScoredGrasps) {
  const double returned_before = Sample(Scrape(), "cell_grasp_returned_total");
  const gpb::PlanGraspsRequest request = Skipping(BracketInBin(0.02, -0.05, 0.4));
  auto response = Plan(request);
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->outcome(), gpb::GRASP_OUTCOME_OK) << response->message();
  ASSERT_GE(response->grasps_size(), 1) << response->ShortDebugString().substr(0, 2000);
  EXPECT_LE(response->grasps_size(), 5);  // options.max_grasps
  EXPECT_GT(response->candidates_generated(), 0u);
  const ScoreWeights w;  // the test planner's (default) weights
  const Eigen::Isometry3d X_B_P = FromProto(request.parts(0).x_base_part());
  double previous = 2;
  for (int i = 0; i < response->grasps_size(); ++i) {
    const gpb::Grasp& g = response->grasps(i);
    SCOPED_TRACE(g.ShortDebugString().substr(0, 600));
    EXPECT_EQ(g.grasp_id(), absl::StrCat("g", i));
    EXPECT_EQ(g.part_type(), "bracket");
    const gpb::ScoreTerms& t = g.terms();
    for (double term :
         {t.antipodality(), t.friction_margin(), t.slip_margin(), t.clearance(), t.pickability()}) {
      EXPECT_GE(term, 0);
      EXPECT_LE(term, 1);
    }
    EXPECT_EQ(t.reachability(), 0);  // skipped
    EXPECT_TRUE(g.grasp_joint_positions().empty());
    const double total = w.antipodality * t.antipodality() +
                         w.friction_margin * t.friction_margin() + w.slip_margin * t.slip_margin() +
                         w.clearance * t.clearance() + w.reachability * t.reachability() +
                         w.pickability * t.pickability();
    EXPECT_NEAR(g.score(), total, 1e-9);
    EXPECT_GT(g.score(), 0);
    EXPECT_LE(g.score(), previous);  // best first
    previous = g.score();
    if (g.source() != gpb::GRASP_SOURCE_MODEL_FREE) {
      EXPECT_EQ(g.instance_id(), "f1-i1");
      EXPECT_EQ(g.cloud_label(), 1u);
      // The part in the hand at the grasp is the detected part.
      const Eigen::Isometry3d X = FromProto(g.x_base_tcp_grasp()) * FromProto(g.x_tcp_part());
      EXPECT_LT((X.translation() - X_B_P.translation()).norm(), 1e-6);
    }
    // Pre-grasp behind the grasp along the approach, lift above it.
    const Eigen::Isometry3d pre = FromProto(g.x_base_tcp_pregrasp());
    const Eigen::Isometry3d grasp = FromProto(g.x_base_tcp_grasp());
    const Eigen::Vector3d back = grasp.translation() - pre.translation();
    EXPECT_GT(back.dot(grasp.linear().col(2)), 0.0);
    EXPECT_GT(FromProto(g.x_base_tcp_lift()).translation().z(), grasp.translation().z());
    EXPECT_GT(g.open_width(), g.grasp_width());
    EXPECT_GT(g.grip_force(), 0);
    EXPECT_GT(g.close_speed(), 0);
  }
  const std::string after = Scrape();
  EXPECT_EQ(Sample(after, "cell_grasp_returned_total"),
            std::max(0.0, returned_before) + response->grasps_size());
  // Candidates by source (PlanGraspsOut::candidates_by_source): the annotations at least.
  EXPECT_GT(Sample(after, "cell_grasp_candidates_total{source=\"annotation\"}"), 0);
  EXPECT_GE(Sample(after, "cell_grasp_plan_seconds_count{rpc=\"PlanGrasps\"}"), 1);
}

TEST_F(GraspServiceTest, NoGraspIsAnOkOutcomeWithCompleteRejectionCounts) {
  const double no_grasp_before = std::max(0.0, Sample(Scrape(), "cell_grasp_no_grasp_total"));
  // Sunk 55 mm into the bin floor (3 mm of its boss left): every finger would go through it.
  const gpb::PlanGraspsRequest request = Skipping(BracketInBin(0, 0, 0, /*sink=*/0.055));
  auto response = Plan(request);
  ASSERT_TRUE(response.ok()) << response.status();
  EXPECT_EQ(response->outcome(), gpb::GRASP_OUTCOME_NO_GRASP)
      << response->ShortDebugString().substr(0, 2000);
  EXPECT_EQ(response->grasps_size(), 0);
  EXPECT_FALSE(response->message().empty());
  uint32_t rejected = 0;
  for (const gpb::RejectionCount& c : response->rejection_counts()) rejected += c.count();
  EXPECT_GT(response->candidates_generated(), 0u);
  EXPECT_EQ(rejected, response->candidates_generated());
  ASSERT_GT(response->rejected_size(), 0);
  EXPECT_FALSE(response->rejected(0).detail().empty());
  EXPECT_NE(response->rejected(0).reason(), gpb::REJECTION_REASON_UNSPECIFIED);
  const std::string after = Scrape();
  EXPECT_EQ(Sample(after, "cell_grasp_no_grasp_total"), no_grasp_before + 1);
  // Every reason of the response is counted under its label.
  for (const gpb::RejectionCount& c : response->rejection_counts()) {
    std::string label = gpb::RejectionReason_Name(c.reason()).substr(strlen("REJECTION_REASON_"));
    for (char& ch : label) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    EXPECT_GE(Sample(after, absl::StrCat("cell_grasp_rejected_total{reason=\"", label, "\"}")),
              c.count())
        << label;
  }
}

TEST_F(GraspServiceTest, ReachabilityThroughTheMotionServiceGivesIkSeeds) {
  auto response = Plan(BracketInBin(0.0, 0.0, 0.3));
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->outcome(), gpb::GRASP_OUTCOME_OK)
      << response->ShortDebugString().substr(0, 2000);
  const size_t arm = Models::Get().robot->groups().at("arm").size();
  for (const gpb::Grasp& g : response->grasps()) {
    EXPECT_EQ(static_cast<size_t>(g.grasp_joint_positions_size()), arm);
    EXPECT_GT(g.terms().reachability(), 0);
  }
}

TEST_F(GraspServiceTest, WithoutTheMotionServiceReachabilityIsUnavailableNamingIt) {
  const gpb::PlanGraspsRequest request = BracketInBin(0.0, 0.0, 0.3);
  auto response =
      Call(*World::Get().orphan_stub, &gpb::GraspPlanner::Stub::PlanGrasps, request, Long());
  ASSERT_FALSE(response.ok()) << response->ShortDebugString().substr(0, 500);
  EXPECT_EQ(response.status().code(), absl::StatusCode::kUnavailable) << response.status();
  EXPECT_THAT(std::string(response.status().message()), HasSubstr("127.0.0.1:1"));
  // The same request without reachability needs no motion service.
  auto skipped = Call(*World::Get().orphan_stub, &gpb::GraspPlanner::Stub::PlanGrasps,
                      Skipping(request), Long());
  ASSERT_TRUE(skipped.ok()) << skipped.status();
  EXPECT_EQ(skipped->outcome(), gpb::GRASP_OUTCOME_OK);
}

TEST_F(GraspServiceTest, APlacementSeatsThePartAtTheFixturesSeatPose) {
  const Models& m = Models::Get();
  const BinStation station = BinStation::Get();
  gpb::PlanPlacementRequest request = GoodPlacementRequest();
  // A grasp of the part library: X_P_tcp of the first annotation, the part held by it.
  const model::PartType& bracket = *m.parts->Find("bracket");
  PoseToProto(bracket.grasps.front().X_P_tcp.inverse(), request.mutable_x_tcp_part());
  request.set_grasp_width(bracket.grasps.front().width);
  const Eigen::Isometry3d X_B_fixture = station.X_W_base.inverse() * m.cell->fixture.X_W_fixture;
  PoseToProto(X_B_fixture, request.mutable_fixture()->mutable_x_base_fixture());
  request.mutable_options()->set_skip_reachability(true);
  auto response = Call(Stub(), &gpb::GraspPlanner::Stub::PlanPlacement, request, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->outcome(), gpb::PLACEMENT_OUTCOME_OK) << response->message();
  const gpb::Placement& p = response->placement();
  const Eigen::Isometry3d want = X_B_fixture * bracket.X_fixture_P;
  const Eigen::Isometry3d X_B_P = FromProto(p.x_base_part());
  EXPECT_LT((X_B_P.translation() - want.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(X_B_P.linear().transpose() * want.linear()).angle(), 1e-4);
  // The TCP at the place pose holds the part there.
  const Eigen::Isometry3d held = FromProto(p.x_base_tcp_place()) * FromProto(request.x_tcp_part());
  EXPECT_LT((held.translation() - want.translation()).norm(), 1e-4);
  EXPECT_GT(p.insertion_distance(), 0);
  EXPECT_GT(p.release_width(), request.grasp_width());
  EXPECT_GE(response->planning_time_s(), 0);
  EXPECT_GE(Sample(Scrape(), "cell_grasp_placements_total{outcome=\"ok\"}"), 1);
}

TEST(GraspServiceLoadingTest, BeforeThePlannerIsAttachedEveryRpcIsUnavailable) {
  prometheus::Registry registry;
  GraspService service(registry, World::Options("127.0.0.1:1"));
  grpc::ServerContext context;
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  gpb::PlanGraspsResponse response;
  const grpc::Status status = service.PlanGrasps(&context, &request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(status.error_message(), HasSubstr("loading"));
  EXPECT_EQ(service.core_calls(), 0u);
}

}  // namespace
}  // namespace cell::grasp::test
