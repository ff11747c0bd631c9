#pragma once
// The fixture of the scripted pick tests (scripted_pick_test.cc, held_payload_test.cc): a
// RobotSim stepped by the test, moves planned and checked by the test planner
// (pick_planner.h), grips, and the held part declared as the controller's payload. Part poses
// come from the ground truth.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "sim/core/robot_sim.h"
#include "sim/core/test/pick_planner.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim::testing {

inline std::string Pairs(const GroundTruth& t) {
  std::string out;
  for (const auto& c : t.collision_pairs) out += c + "; ";
  return out;
}

// Clearance the coarse checker (spheres inscribed in the links) demands in free space, near
// the safe pose (it keeps the part close above the table) and inside the machine.
inline constexpr double kTransitMargin = 0.03;
inline constexpr double kSafeMargin = 0.012;
inline constexpr double kMachineMargin = 0.008;
inline constexpr double kCarrySpeed = 0.3;  // rad/s mean: the part is held by friction alone

inline Eigen::Isometry3d Raised(const Eigen::Isometry3d& X, double dz) {
  return Eigen::Translation3d(0, 0, dz) * X;
}

/// The simulator stepped by the test with three brackets in the bin, a test planner at the true
/// base, and the steps of a pick: planned and checked moves, grips, the held part.
class ScriptedPickTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RobotSimOptions o = TestOptions();
    o.default_parts = {{"bracket", 3}};
    fake_now_ = std::make_shared<std::chrono::steady_clock::time_point>(
        std::chrono::steady_clock::time_point{} + std::chrono::hours(1));
    o.wall_clock = [t = fake_now_] { return *t; };
    auto sim = RobotSim::Create(o);
    ASSERT_TRUE(sim.ok()) << sim.status();
    sim_ = std::move(*sim);
    planner_ = std::make_unique<PickPlanner>(sim_->robot(), sim_->cell());
    planner_->set_base(sim_->Truth().X_W_base);
    planner_->set_margin(0.03);
  }

  // Every part accounted for, none on the floor; returns the count per location.
  std::map<PartLocationKind, int> Check(const std::string& step) {
    const GroundTruth t = sim_->Truth();
    std::map<PartLocationKind, int> count;
    for (const auto& p : t.parts) {
      ++count[p.location];
      EXPECT_NE(p.location, PartLocationKind::kFloor) << step << ": " << p.id << " on the floor";
      EXPECT_NE(p.location, PartLocationKind::kOther) << step << ": " << p.id << " astray";
    }
    EXPECT_EQ(t.parts.size(), 3u) << step;
    return count;
  }

  Eigen::VectorXd Q() const { return sim_->Snapshot().q; }

  // Runs `t`: it must succeed and touch nothing.
  bool Run(const JointTrajectory& t, const std::string& step) {
    const uint32_t before = sim_->Truth().robot_collisions;
    // The robot's default goal tolerance (0.01 rad) with the part in the hand too: its payload
    // is declared (Hold), so the arm does not sag.
    ExecutionOptions options;
    const ExecutionProgress p = Execute(*sim_, t, options);
    EXPECT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << step << ": " << p.message;
    const GroundTruth truth = sim_->Truth();
    if (p.outcome != ExecutionOutcome::kSucceeded) {
      const Eigen::VectorXd q = Q();
      for (size_t k = 0; k < t.joint_names.size(); ++k) {
        std::printf("%s: %s want %.4f have %.4f\n", step.c_str(), t.joint_names[k].c_str(),
                    t.points.back().positions[k], q[testing::ArmIndices(sim_->robot())[k]]);
      }
      for (const auto& pt : truth.parts) {
        std::printf("  %s loc %d z %.3f\n", pt.id.c_str(), static_cast<int>(pt.location),
                    pt.X_W_part.translation().z());
      }
      std::printf("  max tcp err %.4f\n", p.max_tcp_error);
    }
    EXPECT_EQ(truth.robot_collisions, before) << step << ": " << Pairs(truth);
    return p.outcome == ExecutionOutcome::kSucceeded && truth.robot_collisions == before;
  }

  // A planned, checked joint-space move to q.
  bool MoveTo(const Eigen::VectorXd& q_goal, const std::string& step, double speed = 0.8) {
    Eigen::VectorXd goal = Q();
    for (int i : testing::ArmIndices(sim_->robot())) goal[i] = q_goal[i];
    auto path = planner_->Plan(Q(), goal);
    EXPECT_TRUE(path.has_value()) << step << ": no path; start " << planner_->Why(Q()) << " goal "
                                  << planner_->Why(goal);
    if (!path) return false;
    return Run(testing::PathTrajectory(sim_->robot(), *path, speed), step);
  }

  // The tcp along straight world lines through `waypoints`, every IK step checked.
  bool Line(const std::vector<Eigen::Isometry3d>& waypoints, const std::string& step,
            double seconds_per_line = 1.5) {
    const Eigen::Isometry3d X_base_W = sim_->Truth().X_W_base.inverse();
    std::vector<Eigen::Isometry3d> in_base;
    for (const auto& X : waypoints) in_base.push_back(X_base_W * X);
    auto t = testing::CartesianMove(sim_->robot(), Q(), in_base, seconds_per_line, 0.01);
    EXPECT_TRUE(t.has_value()) << step << ": no IK along the lines";
    if (!t) return false;
    const std::vector<int> arm = testing::ArmIndices(sim_->robot());
    Eigen::VectorXd prev = Q();
    for (const TrajectoryPoint& p : t->points) {
      Eigen::VectorXd q = prev;
      for (size_t k = 0; k < arm.size(); ++k) q[arm[k]] = p.positions[k];
      EXPECT_LT((q - prev).cwiseAbs().maxCoeff(), 0.2) << step << ": IK jumps";
      EXPECT_TRUE(planner_->SegmentFree(prev, q)) << step << ": " << planner_->Why(q);
      if ((q - prev).cwiseAbs().maxCoeff() >= 0.2 || !planner_->SegmentFree(prev, q)) {
        return false;
      }
      prev = q;
    }
    return Run(*t, step);
  }

  Eigen::Isometry3d TcpWorld() {
    return sim_->Truth().X_W_base * *sim_->robot().ForwardKinematics(Q(), "tcp");
  }

  GripperResult Grip(bool close) {
    GripperCommand g;
    g.action = close ? GripperAction::kClose : GripperAction::kOpen;
    g.width = close ? 0.0 : 0.09;
    g.speed = 0.1;
    g.force = 120;
    auto r = sim_->Gripper(g, [] { return false; });
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : GripperResult{};
  }

  const PartTruthValue* Find(const GroundTruth& t, const std::string& id) {
    for (const auto& p : t.parts) {
      if (p.id == id) return &p;
    }
    return nullptr;
  }

  // The part now held at X_tcp_part (the truth's, as a robot program would take it from the
  // grasp), or nothing: for the planner's checks and as the controller's payload.
  void Hold(const model::PartType* part, const Eigen::Isometry3d& X_tcp_part) {
    planner_->SetHeld(part, X_tcp_part);
    const absl::Status st = sim_->SetPayload(
        part != nullptr ? std::optional<Payload>(PartPayload(*part, X_tcp_part)) : std::nullopt);
    EXPECT_TRUE(st.ok()) << st;
  }

  // Opens the jaws and clears the payload at once (a declared payload the jaws no longer hold
  // would lift the arm).
  void Release() {
    Grip(false);
    Hold(nullptr, {});
  }

  struct Seat {
    Eigen::Isometry3d X_W_seat, X_W_place, X_W_above;  ///< part seated; tcp there, 10 cm above
    Eigen::VectorXd q_above;
  };

  // The fixture seat, or the same seat turned half a turn about the part's z (its symmetry):
  // whichever the arm reaches above with the part held at X_tcp_part.
  bool AimOverSeat(const model::PartType& part, const Eigen::Isometry3d& X_tcp_part, Seat* out) {
    for (double turn : {0.0, M_PI}) {
      out->X_W_seat = sim_->cell().fixture.X_W_fixture * part.X_fixture_P *
                      Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ());
      out->X_W_place = out->X_W_seat * X_tcp_part.inverse();
      out->X_W_above = Raised(out->X_W_place, 0.10);
      if (auto q = planner_->Ik(out->X_W_above, Q(), 300)) {
        out->q_above = *q;
        return true;
      }
    }
    return false;
  }

  // Holds the arm group still at q_goal (reached in 1 s from where it is) for 2 s and returns
  // its largest joint error then: the controller's steady error with what the jaws hold.
  double SteadyError(const Eigen::VectorXd& q_goal) {
    ExecutionOptions options;
    options.goal_tolerance = 1e-9;  // never met: the trajectory runs its settle time
    options.goal_time_tolerance_s = 2.0;
    const ExecutionProgress p =
        Execute(*sim_, testing::ArmMove(sim_->robot(), Q(), {q_goal}, 1.0), options);
    EXPECT_EQ(p.outcome, ExecutionOutcome::kGoalNotReached) << p.message;
    // Still at the end (the arm re-anchors its hold where it stopped, and sags again, after).
    for (double v : p.velocities) EXPECT_LT(std::abs(v), 1e-3) << "settled";
    double error = 0.0;
    for (double e : p.joint_error) error = std::max(error, std::abs(e));
    return error;
  }

  struct PickChoice {
    std::string part_id;
    Eigen::Isometry3d X_W_grasp = Eigen::Isometry3d::Identity();
    Eigen::VectorXd q_pre, q_grasp;
  };

  // The highest part with a downward grasp the arm reaches without touching the cell.
  std::optional<PickChoice> ChoosePick(const model::PartType& bracket) {
    const GroundTruth truth = sim_->Truth();
    std::vector<const PartTruthValue*> order;
    for (const auto& p : truth.parts) order.push_back(&p);
    std::sort(order.begin(), order.end(), [](auto* a, auto* b) {
      return a->X_W_part.translation().z() > b->X_W_part.translation().z();
    });
    const Eigen::VectorXd view = sim_->robot().named_poses().at("bin_view");
    for (const PartTruthValue* p : order) {
      // The annotated grasps in their order (the pinches across the central boss first): only
      // those of a part lying top up are placeable on the fixture plate (the edge pinches of a
      // part on its side hold it by its bottom face).
      for (const model::GraspAnnotation& g : bracket.grasps) {
        const Eigen::Isometry3d X = p->X_W_part * g.X_P_tcp;
        if (X.linear().col(2).z() > -0.95 || p->X_W_part.linear()(2, 2) < 0.95) continue;
        auto pre = planner_->Ik(Raised(X, 0.12), view);
        if (!pre) continue;
        planner_->set_margin(0.002);
        auto at = planner_->Ik(X, *pre, 5);
        planner_->set_margin(kTransitMargin);
        if (!at) continue;
        return PickChoice{p->id, X, *pre, *at};
      }
    }
    return std::nullopt;
  }

  // Over the chosen part, down, grip (declaring the payload), and 25 cm up.
  bool PickAndLift(const model::PartType& bracket, const PickChoice& pick) {
    if (!MoveTo(pick.q_pre, "over the part")) return false;
    planner_->set_margin(0.002);
    if (!Line({pick.X_W_grasp}, "down to the grasp")) return false;
    Check("at grasp");
    const GripperResult closed = Grip(true);
    EXPECT_EQ(closed.outcome, GripperOutcome::kObjectGripped);
    // The jaws press with the commanded grip force whatever the part's width (the servo alone
    // gave kp times the gap to the closed width: 44 N on the 44 mm boss).
    EXPECT_NEAR(closed.force, 120.0, 1.0) << "at width " << closed.width;
    if (!closed.object_held) return false;
    const GroundTruth truth = sim_->Truth();
    Hold(&bracket, Find(truth, pick.part_id)->X_tcp_part);
    planner_->set_part_ignore({sim_->cell().bin.solid, "loading_table"});
    const bool lifted = Line({Raised(pick.X_W_grasp, 0.25)}, "lift", 3.0);
    planner_->set_part_ignore({});
    planner_->set_margin(kTransitMargin);
    return lifted;
  }

  std::unique_ptr<RobotSim> sim_;
  std::unique_ptr<PickPlanner> planner_;
  std::shared_ptr<std::chrono::steady_clock::time_point> fake_now_;
};

}  // namespace cell::sim::testing
