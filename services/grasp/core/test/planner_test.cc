// GraspPlanner end to end on a known block in a bin (a part library the test writes) and on
// the real bracket: antipodal above glancing, centred above off-centre, the bin wall named,
// reachability failures and bad input.
#include "services/grasp/core/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "services/common/model/robot_model.h"
#include "services/grasp/core/gripper.h"

namespace cell::grasp {
namespace {

std::string Src() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return d != nullptr ? d : ".";
}

Gripper RobotGripper() {
  auto robot = model::RobotModel::Load(Src() + "/sim/assets/robot/humanoid.urdf",
                                       Src() + "/sim/assets/robot/limits.yaml");
  EXPECT_TRUE(robot.ok()) << robot.status();
  auto g = GripperFromRobot(*robot);
  EXPECT_TRUE(g.ok()) << g.status();
  return *g;
}

// A 0.16 x 0.05 x 0.04 m block of 2.3 kg, frame at the centre of its bottom face, with three
// annotated top grasps across its 0.05 m width: centred, 6 cm off-centre and centred but turned
// 15° about the approach (a glancing contact, inside the friction cone).
std::string WriteBlockLibrary() {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("grasp_planner_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir / "block");
  model::Shape box;
  box.type = model::ShapeType::kBox;
  box.size = {0.16, 0.05, 0.04};
  auto mesh = model::Tessellate(box);
  EXPECT_TRUE(mesh.ok());
  const model::TriangleMesh shifted =
      model::Transformed(*mesh, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.02)));
  EXPECT_TRUE(model::WritePly(shifted, (dir / "block/mesh.ply").string()).ok());
  EXPECT_TRUE(model::WriteStl(shifted, (dir / "block/mesh.stl").string()).ok());
  const double m = 2.3;
  const double ixx = m / 12 * (0.05 * 0.05 + 0.04 * 0.04);
  const double iyy = m / 12 * (0.16 * 0.16 + 0.04 * 0.04);
  const double izz = m / 12 * (0.16 * 0.16 + 0.05 * 0.05);
  std::ofstream y(dir / "block/part.yaml");
  y << "name: block\nmesh_stl: mesh.stl\nmesh_ply: mesh.ply\nmass: " << m
    << "\ncom: [0, 0, 0.02]\ninertia: [[" << ixx << ", 0, 0], [0, " << iyy << ", 0], [0, 0, " << izz
    << "]]\nbbox_min: [-0.08, -0.025, 0]\nbbox_max: [0.08, 0.025, 0.04]\n"
    << "material: {name: cast_iron, albedo: [0.1, 0.1, 0.1], specular: 0.2, shininess: 20, "
       "friction: 0.45, restitution: 0.05}\n"
    << "collision:\n  - {type: box, size: [0.16, 0.05, 0.04], pose: {xyz: [0, 0, 0.02], rpy: "
       "[0, 0, 0]}}\n"
    << "grasps:\n"
    << "  - {name: centred, pose: {xyz: [0, 0, 0.035], rpy: [3.14159265, 0, 3.14159265]}, "
       "width: 0.05, quality: 0.5}\n"
    << "  - {name: off_centre, pose: {xyz: [0.06, 0, 0.035], rpy: [3.14159265, 0, "
       "3.14159265]}, width: 0.05, quality: 0.5}\n"
    << "  - {name: slightly_off, pose: {xyz: [0.012, 0, 0.035], rpy: [3.14159265, 0, "
       "3.14159265]}, width: 0.05, quality: 0.5}\n"
    << "  - {name: glancing, pose: {xyz: [0, 0, 0.035], rpy: [3.14159265, 0, 2.87979327]}, "
       "width: 0.0518, quality: 0.4}\n"
    << "fixture_seat: {xyz: [0, 0, 0], rpy: [0, 0, 0]}\nsymmetry_orders: [2, 2, 2]\n";
  return dir.string();
}

/// Answers every query as reachable with a fixed manipulability (a test double of the
/// motion service), or refuses the queries whose height is above `max_z`.
class FakeReach : public Reachability {
 public:
  double max_z = 10.0;
  int calls = 0;
  std::vector<Query> asked;
  absl::StatusOr<std::vector<Answer>> Solve(const std::vector<Query>& queries) override {
    ++calls;
    asked.insert(asked.end(), queries.begin(), queries.end());
    std::vector<Answer> out;
    for (const Query& q : queries) {
      Answer a;
      a.reachable = q.X_B_T.translation().z() <= max_z;
      a.positions = {0, 0, 0, 0, 0, 0, 0};
      a.manipulability = 0.05;
      out.push_back(a);
    }
    return out;
  }
};

class PlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GraspPlannerConfig config;
    config.parts_dir = WriteBlockLibrary();
    config.grippers["parallel_90"] = RobotGripper();
    config.model_sampling.max_grasps = 0;  // annotations only: the test names every grasp
    auto cell = model::LoadCellDescription(Src() + "/sim/assets/cell/cell.yaml");
    ASSERT_TRUE(cell.ok()) << cell.status();
    auto planner = GraspPlanner::Create(config, *cell);
    ASSERT_TRUE(planner.ok()) << planner.status();
    planner_ = std::move(*planner);
  }

  /// The block lying flat at (x, y) in a 0.4 x 0.6 bin, turned by yaw, with its top face and
  /// the bin floor as the scene cloud.
  PlanGraspsIn Request(double x, double y, double yaw) const {
    PlanGraspsIn in;
    in.gripper = planner_->config().grippers.at("parallel_90");
    in.bin.X_B_bin = Eigen::Translation3d(0.45, 0.0, 0.9) * Eigen::Isometry3d::Identity();
    in.bin.inner_size = {0.4, 0.6, 0.2};
    in.bin.wall_thickness = 0.004;
    PartIn p;
    p.instance_id = "i1";
    p.cloud_label = 1;
    p.part_type = "block";
    p.X_B_P = in.bin.X_B_bin * Eigen::Translation3d(x, y, 0.0) *
              Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    p.pickability = 0.9;
    p.pickable = true;
    in.parts.push_back(p);
    // The top face, and the long sides as a camera sees them from two views.
    for (double u = -0.075; u <= 0.075; u += 0.005) {
      for (double v = -0.02; v <= 0.02; v += 0.005) {
        in.cloud.points.push_back((p.X_B_P * Eigen::Vector3d(u, v, 0.04)).cast<float>());
        in.cloud.labels.push_back(1);
      }
      for (double w = 0.01; w <= 0.035; w += 0.005) {
        for (double side : {-0.025, 0.025}) {
          in.cloud.points.push_back((p.X_B_P * Eigen::Vector3d(u, side, w)).cast<float>());
          in.cloud.labels.push_back(1);
        }
      }
    }
    for (double u = -0.19; u <= 0.19; u += 0.01) {
      for (double v = -0.29; v <= 0.29; v += 0.01) {
        const Eigen::Vector3d q = in.bin.X_B_bin * Eigen::Vector3d(u, v, 0.0);
        const Eigen::Vector3d in_part = p.X_B_P.inverse() * q;
        if (std::abs(in_part.x()) < 0.085 && std::abs(in_part.y()) < 0.03) continue;
        in.cloud.points.push_back(q.cast<float>());
        in.cloud.labels.push_back(0);
      }
    }
    in.max_rejected_reported = 100;
    return in;
  }

  /// The block standing on its -x end face at the bin's centre (P x up, the annotated top
  /// grasps approaching horizontally), with its faces the camera sees (all but the one it
  /// stands on) and the bin floor around it as the scene cloud.
  PlanGraspsIn RequestOnEnd() const {
    PlanGraspsIn in = Request(0.0, 0.0, 0.0);
    PartIn& p = in.parts[0];
    p.X_B_P = in.bin.X_B_bin * Eigen::Translation3d(0.0, 0.0, 0.08) *
              Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY());
    in.cloud = SceneCloud();
    const Eigen::Vector3d half(0.08, 0.025, 0.02), centre(0, 0, 0.02);
    for (int axis = 0; axis < 3; ++axis) {
      for (double side : {-1.0, 1.0}) {
        if (axis == 0 && side < 0) continue;  // the face it stands on
        const int a = (axis + 1) % 3, b = (axis + 2) % 3;
        for (double u = -half[a]; u <= half[a] + 1e-9; u += 0.005) {
          for (double v = -half[b]; v <= half[b] + 1e-9; v += 0.005) {
            Eigen::Vector3d q = centre;
            q[axis] += side * half[axis];
            q[a] += u;
            q[b] += v;
            in.cloud.points.push_back((p.X_B_P * q).cast<float>());
            in.cloud.labels.push_back(1);
          }
        }
      }
    }
    for (double u = -0.19; u <= 0.19; u += 0.01) {
      for (double v = -0.29; v <= 0.29; v += 0.01) {
        const Eigen::Vector3d q = in.bin.X_B_bin * Eigen::Vector3d(u, v, 0.0);
        if (u > -0.05 && u < 0.01 && std::abs(v) < 0.035) continue;  // under the block
        in.cloud.points.push_back(q.cast<float>());
        in.cloud.labels.push_back(0);
      }
    }
    return in;
  }

  static const Candidate* Named(const std::vector<Candidate>& v, const std::string& name) {
    for (const Candidate& c : v) {
      if (c.name == name) return &c;
    }
    return nullptr;
  }

  std::unique_ptr<GraspPlanner> planner_;
};

TEST_F(PlannerTest, AntipodalAboveGlancingAndCentredAboveOffCentre) {
  FakeReach reach;
  PlanGraspsIn in = Request(0.0, 0.0, 0.0);
  in.reachability = &reach;
  in.max_grasps = 20;  // every passing grasp, to compare them
  auto out = planner_->PlanGrasps(in);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_TRUE(out->ok) << out->message;
  const Candidate* centred = Named(out->grasps, "centred");
  const Candidate* glancing = Named(out->grasps, "glancing");
  ASSERT_NE(centred, nullptr) << out->message;
  ASSERT_NE(glancing, nullptr) << out->message;
  EXPECT_GT(centred->terms.antipodality, glancing->terms.antipodality);
  EXPECT_GT(centred->score, glancing->score);
  EXPECT_NEAR(centred->grasp_width, 0.05, 1e-4);
  // The weight 6 cm from the closing axis: lower slip margin and score, or refused outright.
  const Candidate* off = Named(out->grasps, "off_centre");
  if (off != nullptr) {
    EXPECT_LT(off->terms.slip_margin, centred->terms.slip_margin);
    EXPECT_LT(off->score, centred->score);
  } else {
    ASSERT_GT(out->rejection_counts.count(Rejection::kSlipTorque), 0u) << out->message;
  }
  EXPECT_EQ(out->grasps.front().name.rfind("centred", 0), 0u) << out->grasps.front().name;
  // 12 mm off the centre of mass still holds, with less margin, and ranks below.
  const Candidate* slightly = Named(out->grasps, "slightly_off");
  ASSERT_NE(slightly, nullptr) << out->message;
  EXPECT_LT(slightly->terms.slip_margin, centred->terms.slip_margin);
  EXPECT_LT(slightly->score, centred->score);
  // One of the backed-off variants of a passing grasp is enough.
  EXPECT_EQ(Named(out->grasps, "centred@6mm"), nullptr);
  EXPECT_GT(reach.calls, 0);
  EXPECT_EQ(centred->grasp_joint_positions.size(), 7u);
  // Pre-grasp above the grasp along the approach, lift straight up.
  EXPECT_NEAR((centred->X_B_T_pregrasp.translation() - centred->X_B_T_grasp.translation()).z(),
              planner_->config().approach_distance, 1e-9);
  EXPECT_NEAR((centred->X_B_T_lift.translation() - centred->X_B_T_grasp.translation()).z(),
              planner_->config().lift_height, 1e-9);
  // Reachability checks the jaws as they will be: open to the approach opening at pre-grasp
  // and grasp, closed on the part at the lift.
  int found = 0;
  for (size_t i = 0; i + 2 < reach.asked.size(); ++i) {
    if (!reach.asked[i].X_B_T.isApprox(centred->X_B_T_pregrasp, 1e-9)) continue;
    ++found;
    EXPECT_NEAR(reach.asked[i].open_width, centred->open_width, 1e-12);
    EXPECT_NEAR(reach.asked[i + 1].open_width, centred->open_width, 1e-12);
    EXPECT_NEAR(reach.asked[i + 2].open_width, centred->grasp_width, 1e-12);
  }
  EXPECT_EQ(found, 1);
  EXPECT_LT(centred->open_width, RobotGripper().width_max);
}

// A part standing on its end: every annotated grasp approaches sideways, through what the part
// stands among, and is refused; the same grasps turned about their closing axis (same contacts)
// come from above. Without turns (roll_steps 0) the outcome is NO_GRASP.
// The pick's slip check again where the part is put down: the block held 6 cm off its centre
// of mass by a top grasp would turn in the jaws over the belt (weight torque m g 0.06 =
// 1.35 N·m about the closing axis, far above the pads' torsional friction), so PlanPlacement
// refuses that hold with SLIP_TORQUE; the centred hold is placed.
TEST_F(PlannerTest, PlacementRefusesAHoldThatWouldTurnInTheJawsAtThePlacePose) {
  const std::vector<ModelGrasp>* grasps = planner_->ModelGrasps("block", "parallel_90");
  ASSERT_NE(grasps, nullptr);
  auto place = [&](const std::string& name) -> absl::StatusOr<PlacementOut> {
    for (const ModelGrasp& g : *grasps) {
      if (g.name != name) continue;
      GraspPlanner::PlacementIn in;
      in.part_type = "block";
      in.gripper = planner_->config().grippers.at("parallel_90");
      in.request.X_T_P = g.X_P_T.inverse();
      in.request.grasp_width = g.contact.width;
      in.request.target = PlacementRequestIn::Target::kConveyor;
      in.request.X_B_conveyor =
          Eigen::Translation3d(0.1, 0.6, 0.85) * Eigen::Isometry3d::Identity();
      return planner_->PlanPlacement(in);
    }
    return absl::NotFoundError(name);
  };
  auto centred = place("centred");
  ASSERT_TRUE(centred.ok()) << centred.status();
  EXPECT_TRUE(centred->ok) << centred->message;
  auto off = place("off_centre");
  ASSERT_TRUE(off.ok()) << off.status();
  EXPECT_FALSE(off->ok);
  EXPECT_NE(std::find(off->reasons.begin(), off->reasons.end(), Rejection::kSlipTorque),
            off->reasons.end());
  EXPECT_NE(off->message.find("turn in the jaws at the place pose: slip torque"), std::string::npos)
      << off->message;
}

TEST_F(PlannerTest, GraspsTurnedAboutTheirClosingAxisTakeAPartOnItsEndFromAbove) {
  FakeReach reach;
  PlanGraspsIn in = RequestOnEnd();
  in.reachability = &reach;
  in.max_grasps = 20;
  auto out = planner_->PlanGrasps(in);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_TRUE(out->ok) << out->message;
  double best_tilt = M_PI;
  for (const Candidate& c : out->grasps) {
    EXPECT_NE(c.name.find("~r"), std::string::npos) << c.name << " is not turned";
    const double tilt = std::acos(std::clamp(-c.X_B_T_grasp.linear()(2, 2), -1.0, 1.0));
    EXPECT_LE(tilt, planner_->config().max_approach_tilt) << c.name;
    best_tilt = std::min(best_tilt, tilt);
    // The contacts are the annotation's, at the part's pose: across the 5 cm width.
    EXPECT_NEAR(c.grasp_width, 0.05, 2e-3) << c.name;
  }
  EXPECT_LT(best_tilt, 1e-6) << "no grasp turned to straight down";
  EXPECT_GT(out->rejection_counts[Rejection::kCollisionApproach], 0u);

  in.model_free_fallback = false;  // the unturned annotations alone
  GraspPlannerConfig config = planner_->config();
  config.roll_steps = 0;
  auto cell = model::LoadCellDescription(Src() + "/sim/assets/cell/cell.yaml");
  ASSERT_TRUE(cell.ok()) << cell.status();
  auto unturned = GraspPlanner::Create(config, *cell);
  ASSERT_TRUE(unturned.ok()) << unturned.status();
  auto none = (*unturned)->PlanGrasps(in);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_FALSE(none->ok) << none->message;
  EXPECT_GT(none->rejection_counts[Rejection::kCollisionApproach], 0u);
}

TEST_F(PlannerTest, FingerThroughTheBinWallIsRejectedWithThatReason) {
  // The block's long side 1.5 cm from the +x wall, closing axis across it towards the wall.
  PlanGraspsIn in = Request(0.2 - 0.025 - 0.006, 0.0, M_PI / 2);
  auto out = planner_->PlanGrasps(in);
  ASSERT_TRUE(out.ok()) << out.status();
  bool named = false;
  for (const Candidate& r : out->rejected) {
    if (r.name.rfind("centred", 0) == 0 && r.rejection == Rejection::kCollisionBinWall) {
      named = r.detail.find("wall") != std::string::npos;
    }
  }
  EXPECT_TRUE(named) << out->message;
  EXPECT_GT(out->rejection_counts[Rejection::kCollisionBinWall], 0u);
}

TEST_F(PlannerTest, UnreachableGraspsAreRejectedAndNoGraspIsAnOutcome) {
  FakeReach reach;
  reach.max_z = 0.0;  // nothing is reachable
  PlanGraspsIn in = Request(0.0, 0.0, 0.0);
  in.reachability = &reach;
  auto out = planner_->PlanGrasps(in);
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_FALSE(out->ok);
  EXPECT_TRUE(out->grasps.empty());
  EXPECT_GT(out->rejection_counts[Rejection::kUnreachable], 0u);
  EXPECT_NE(out->message.find("UNREACHABLE"), std::string::npos) << out->message;
}

TEST_F(PlannerTest, UncertainPoseFallsBackToModelFreeGrasps) {
  PlanGraspsIn in = Request(0.0, 0.0, 0.0);
  in.parts[0].position_stddev = 0.02;
  auto out = planner_->PlanGrasps(in);
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_GT(out->rejection_counts[Rejection::kPoseUncertain], 0u);
  ASSERT_FALSE(out->grasps.empty()) << out->message;
  for (const Candidate& g : out->grasps) {
    EXPECT_EQ(g.source, Source::kModelFree);
    EXPECT_NEAR(g.grasp_width, 0.05, 0.004);  // across the block's top face
  }
  in.model_free_fallback = false;
  auto none = planner_->PlanGrasps(in);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->ok);
}

TEST_F(PlannerTest, BadInputIsRefusedNamingTheField) {
  struct Case {
    std::string field;
    std::function<void(PlanGraspsIn&)> spoil;
  };
  const std::vector<Case> cases = {
      {"parts: empty", [](PlanGraspsIn& in) { in.parts.clear(); }},
      {"parts[0].part_type", [](PlanGraspsIn& in) { in.parts[0].part_type = "nope"; }},
      {"parts[0].x_base_part",
       [](PlanGraspsIn& in) { in.parts[0].X_B_P.translation().x() = std::nan(""); }},
      {"target_instance_ids[0]", [](PlanGraspsIn& in) { in.target_instance_ids = {"zz"}; }},
      {"scene_cloud", [](PlanGraspsIn& in) { in.cloud = {}; }},
      {"scene_cloud.labels", [](PlanGraspsIn& in) { in.cloud.labels.pop_back(); }},
      {"gripper.width_max", [](PlanGraspsIn& in) { in.gripper.width_max = 0.0; }},
      {"gripper.finger", [](PlanGraspsIn& in) { in.gripper.finger.clear(); }},
      {"bin.inner_size", [](PlanGraspsIn& in) { in.bin.inner_size.x() = 0.0; }},
  };
  for (const Case& c : cases) {
    FakeReach reach;
    PlanGraspsIn in = Request(0.0, 0.0, 0.0);
    in.reachability = &reach;
    c.spoil(in);
    auto out = planner_->PlanGrasps(in);
    ASSERT_FALSE(out.ok()) << c.field;
    EXPECT_EQ(out.status().code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(out.status().message().find(c.field), std::string::npos) << out.status();
    EXPECT_EQ(reach.calls, 0) << c.field << ": refused requests plan nothing";
  }
}

}  // namespace
}  // namespace cell::grasp
