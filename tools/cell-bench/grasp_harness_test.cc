// The harness of `cell-bench grasp` without the grasp planner: a grasp from the part library's
// annotation at the TRUE pose of an accessible part (true cloud, true base) is planned
// (PlanPick), executed in the simulator and judged held; the same grasp backed off 6 cm from the
// part is executed too and judged not held. The in-process reachability answers the grasp, its
// pre-grasp and lift on one IK branch and refuses a pose out of reach.
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <tuple>

#include "gtest/gtest.h"
#include "services/motion/core/motion_planner.h"
#include "tools/cell-bench/grasp_exec.h"
#include "tools/cell-bench/grasp_reach.h"
#include "tools/cell-bench/perception_scenes.h"

namespace cell::bench::grasp_bench {
namespace {

using perception_bench::BenchScene;
using perception_bench::SceneSource;

constexpr int kParts = 4;
constexpr uint64_t kSeed = 21;

struct Setup {
  std::unique_ptr<SceneSource> source;
  std::unique_ptr<motion::MotionPlanner> planner;
  std::unique_ptr<motion::MotionPlanner> gentle;  ///< carry scaling as config/motion.yaml
  const model::PartType* bracket = nullptr;
  const model::GraspAnnotation* annotation = nullptr;
};

Setup& Shared() {
  static Setup* s = [] {
    auto* setup = new Setup();
    const char* root = std::getenv("CELL_SOURCE_DIR");
    if (root == nullptr) return setup;
    auto source = SceneSource::Create(root, kParts, kSeed);
    if (!source.ok()) return setup;
    setup->source = std::move(*source);
    motion::MotionPlannerConfig config;
    config.urdf_path = std::string(root) + "/sim/assets/robot/humanoid.urdf";
    config.limits_path = std::string(root) + "/sim/assets/robot/limits.yaml";
    config.cell_path = std::string(root) + "/sim/assets/cell/cell.yaml";
    config.parts_path = std::string(root) + "/sim/assets/parts";
    auto planner = motion::MotionPlanner::Create(config);
    if (!planner.ok()) return setup;
    setup->planner = std::move(*planner);
    config.carry_velocity_scaling = 0.6;
    config.carry_acceleration_scaling = 0.25;
    auto gentle = motion::MotionPlanner::Create(config);
    if (!gentle.ok()) return setup;
    setup->gentle = std::move(*gentle);
    setup->bracket = setup->source->sim().parts().Find("bracket");
    for (const model::GraspAnnotation& g : setup->bracket->grasps) {
      if (g.name == "boss_top_across") setup->annotation = &g;
    }
    return setup;
  }();
  return *s;
}

// The scene cloud a perfect perception would label: the mesh vertices of every true part (one
// per 5 mm voxel), label = part index + 1, in the true base frame.
grasp::SceneCloud TrueCloud(const BenchScene& scene, const model::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> model_points;
  std::set<std::tuple<int, int, int>> voxels;
  for (const Eigen::Vector3f& v : mesh.vertices) {
    const auto key = std::make_tuple(static_cast<int>(std::floor(v.x() / 0.005f)),
                                     static_cast<int>(std::floor(v.y() / 0.005f)),
                                     static_cast<int>(std::floor(v.z() / 0.005f)));
    if (voxels.insert(key).second) model_points.push_back(v);
  }
  grasp::SceneCloud cloud;
  for (size_t i = 0; i < scene.parts.size(); ++i) {
    const Eigen::Isometry3f X = scene.parts[i].X_BP.cast<float>();
    for (const Eigen::Vector3f& p : model_points) {
      cloud.points.push_back(X * p);
      cloud.labels.push_back(static_cast<uint32_t>(i + 1));
    }
  }
  return cloud;
}

// An accessible part: lying flat, well visible, 16 cm from every other part, 10 cm inside the
// walls (the palm spans 13 cm across the jaws); -1 if none.
int AccessiblePart(const BenchScene& scene) {
  for (size_t i = 0; i < scene.parts.size(); ++i) {
    const Eigen::Isometry3d& X = scene.parts[i].X_BP;
    if (X.linear().col(2).z() < 0.97 || scene.parts[i].visible_fraction < 0.8) continue;
    const Eigen::Vector3d in_bin = scene.X_B_bin_true.inverse() * X.translation();
    if (std::abs(in_bin.x()) > 0.10 || std::abs(in_bin.y()) > 0.20) continue;
    bool alone = true;
    for (size_t j = 0; j < scene.parts.size(); ++j) {
      const Eigen::Vector3d d = scene.parts[j].X_BP.translation() - X.translation();
      if (j != i && d.head<2>().norm() < 0.16) alone = false;
    }
    if (alone) return static_cast<int>(i);
  }
  return -1;
}

struct Picked {
  BenchScene scene;
  int part = -1;
  grasp::Candidate grasp;
  ExecScene exec;
};

// The first scene (in seed order) with an accessible part, its annotation grasp and scene.
std::optional<Picked> FindScene(int* index) {
  Setup& s = Shared();
  for (int i = 0; i < 8; ++i) {
    auto scene = s.source->Make(i);
    if (!scene.ok()) return std::nullopt;
    const int part = AccessiblePart(*scene);
    if (part < 0) continue;
    Picked p;
    p.scene = std::move(*scene);
    p.part = part;
    p.grasp = AnnotationCandidate(*s.bracket, *s.annotation, p.scene.parts[part].X_BP);
    p.grasp.instance_id = p.scene.parts[part].id;
    p.grasp.cloud_label = static_cast<uint32_t>(part + 1);
    // A localized robot: the true base pose (planning with the odometry, 2-3 cm off, lets the
    // torso graze the bin when the waist turns; that is the bench's `--base` question).
    p.exec.X_world_base = s.source->sim().Truth().X_W_base;
    p.exec.cloud_B = TrueCloud(p.scene, s.source->mesh());
    *index = i;
    return p;
  }
  return std::nullopt;
}

class GraspHarnessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_NE(std::getenv("CELL_SOURCE_DIR"), nullptr) << "CELL_SOURCE_DIR unset";
    ASSERT_NE(Shared().source, nullptr);
    ASSERT_NE(Shared().planner, nullptr);
    ASSERT_NE(Shared().annotation, nullptr) << "bracket has no boss_top_across grasp";
  }
  ExecOptions Options() const {
    ExecOptions o;
    o.planning.timeout_s = 5.0;
    o.planning.seed = 3;
    // Back above the bin: "safe" touches the loading table when the walk stopped >= 17 mm
    // towards it (this scene's base did), which is not what the harness is about.
    o.transfer_pose = "bin_view";
    return o;
  }
};

TEST_F(GraspHarnessTest, AnnotatedGraspAtTruePoseIsHeldThroughTransfer) {
  int index = -1;
  std::optional<Picked> p = FindScene(&index);
  ASSERT_TRUE(p.has_value()) << "no scene with an accessible part";
  const Eigen::Vector3d p_B = p->scene.parts[p->part].X_BP.translation();
  auto result =
      ExecuteGrasp(Shared().source->sim(), *Shared().planner, p->grasp, p_B, p->exec, Options());
  ASSERT_TRUE(result.ok()) << result.status();
  for (const SegmentRun& run : result->segments) {
    std::printf("  %-9s %-40s %.2f s\n", run.name.c_str(), run.outcome.c_str(), run.sim_s);
  }
  std::printf("scene %d, %s: PlanPick %.0f ms, %s\n", index, p->grasp.instance_id.c_str(),
              result->plan_ms, result->reason.c_str());
  for (const std::string& c : result->new_collisions) std::printf("  contact %s\n", c.c_str());
  EXPECT_EQ(result->target.id, p->grasp.instance_id);
  EXPECT_LT(result->target.distance, 1e-6);
  EXPECT_EQ(result->failure, Failure::kNone) << result->reason;
  EXPECT_EQ(result->held_after_lift, p->grasp.instance_id);
  EXPECT_EQ(result->held_after_hold, p->grasp.instance_id);
  EXPECT_TRUE(result->new_collisions.empty());
  ASSERT_GE(result->segments.size(), 6u);
  EXPECT_EQ(result->segments.back().name, "transfer");
}

// PlanPick's carry scaling: the same pick planned with the lift and the transfer at 0.6 of the
// velocity and 0.25 of the acceleration limits takes longer to carry and still holds the part;
// the approach (empty jaws) keeps the full limits.
TEST_F(GraspHarnessTest, CarryScalingSlowsOnlyTheSegmentsWithThePartInHand) {
  auto seconds = [](const ExecResult& r, const std::string& name) {
    for (const SegmentRun& run : r.segments) {
      if (run.name == name) return run.sim_s;
    }
    return -1.0;
  };
  int index = -1;
  std::optional<Picked> fast = FindScene(&index);
  ASSERT_TRUE(fast.has_value());
  const Eigen::Vector3d p_B = fast->scene.parts[fast->part].X_BP.translation();
  auto full = ExecuteGrasp(Shared().source->sim(), *Shared().planner, fast->grasp, p_B, fast->exec,
                           Options());
  std::optional<Picked> again = FindScene(&index);  // the same scene, made again
  ASSERT_TRUE(again.has_value());
  auto gentle = ExecuteGrasp(Shared().source->sim(), *Shared().gentle, again->grasp, p_B,
                             again->exec, Options());
  ASSERT_TRUE(full.ok() && gentle.ok());
  ASSERT_EQ(full->failure, Failure::kNone) << full->reason;
  ASSERT_EQ(gentle->failure, Failure::kNone) << gentle->reason;
  std::printf(
      "full limits: lift %.2f s, transfer %.2f s; carry scaling: lift %.2f s, transfer "
      "%.2f s\n",
      seconds(*full, "lift"), seconds(*full, "transfer"), seconds(*gentle, "lift"),
      seconds(*gentle, "transfer"));
  EXPECT_GT(seconds(*gentle, "lift"), 1.2 * seconds(*full, "lift"));
  EXPECT_GT(seconds(*gentle, "transfer"), 1.2 * seconds(*full, "transfer"));
  EXPECT_NEAR(seconds(*gentle, "approach"), seconds(*full, "approach"), 0.05);
}

TEST_F(GraspHarnessTest, GraspSixCentimetresOffThePartIsNotHeld) {
  int index = -1;
  std::optional<Picked> p = FindScene(&index);
  ASSERT_TRUE(p.has_value()) << "no scene with an accessible part";
  // Backed off 6 cm along the approach: the jaws close above the boss, on nothing.
  grasp::Candidate off = p->grasp;
  const Eigen::Translation3d back(0, 0, -0.06);
  off.X_B_T_pregrasp = off.X_B_T_pregrasp * back;
  off.X_B_T_grasp = off.X_B_T_grasp * back;
  off.X_B_T_lift = off.X_B_T_lift * back;
  const Eigen::Vector3d p_B = p->scene.parts[p->part].X_BP.translation();
  auto result =
      ExecuteGrasp(Shared().source->sim(), *Shared().planner, off, p_B, p->exec, Options());
  ASSERT_TRUE(result.ok()) << result.status();
  std::printf("scene %d off grasp: %s\n", index, result->reason.c_str());
  for (const std::string& c : result->new_collisions) std::printf("  contact %s\n", c.c_str());
  EXPECT_EQ(result->failure, Failure::kNotHeldAfterLift) << result->reason;
  EXPECT_EQ(result->held_after_lift, "");
  ASSERT_GE(result->segments.size(), 5u) << "the pick was executed up to the lift";
}

TEST_F(GraspHarnessTest, ReachabilityKeepsOneBranchAndRefusesOutOfReach) {
  int index = -1;
  std::optional<Picked> p = FindScene(&index);
  ASSERT_TRUE(p.has_value());
  const sim::RobotSim& sim = Shared().source->sim();
  const sim::RobotSnapshot now = sim.Snapshot();
  motion::JointStateIn start;
  start.name = now.joint_names;
  start.position.assign(now.q.data(), now.q.data() + now.q.size());
  motion::SceneIn scene;
  scene.X_world_base = p->exec.X_world_base;
  EXPECT_EQ(ColumnLabel(p->exec.cloud_B.points, p->exec.cloud_B.labels, p->grasp.X_B_T_grasp,
                        p->grasp.open_width),
            p->grasp.cloud_label);
  EXPECT_EQ(ColumnLabel(p->exec.cloud_B.points, p->exec.cloud_B.labels, p->grasp.X_B_T_pregrasp,
                        p->grasp.open_width),
            p->grasp.cloud_label);
  ReachOptions options;
  options.open_width = p->grasp.open_width;
  MotionReachability reach(*Shared().planner, start, scene, p->exec.cloud_B, options);
  Eigen::Isometry3d far = p->grasp.X_B_T_grasp;
  far.translation() += Eigen::Vector3d(3.0, 0, 0);
  std::vector<grasp::Reachability::Query> q(4);
  q[0].X_B_T = p->grasp.X_B_T_grasp;
  q[1].X_B_T = p->grasp.X_B_T_pregrasp;
  q[1].seed_from = 0;
  q[2].X_B_T = p->grasp.X_B_T_lift;
  q[2].seed_from = 0;
  q[3].X_B_T = far;
  auto answers = reach.Solve(q);
  ASSERT_TRUE(answers.ok()) << answers.status();
  ASSERT_EQ(answers->size(), 4u);
  const std::vector<std::string>& arm = sim.robot().groups().at("arm");
  for (int i = 0; i < 3; ++i) {
    const grasp::Reachability::Answer& a = (*answers)[static_cast<size_t>(i)];
    ASSERT_TRUE(a.reachable) << "query " << i;
    ASSERT_EQ(a.positions.size(), arm.size());
    EXPECT_GT(a.manipulability, 0.0);
    // The solution puts the tcp at the query pose.
    Eigen::VectorXd full = now.q;
    for (size_t g = 0; g < arm.size(); ++g) {
      for (size_t j = 0; j < now.joint_names.size(); ++j) {
        if (now.joint_names[j] == arm[g]) full[static_cast<int>(j)] = a.positions[g];
      }
    }
    auto X = sim.robot().ForwardKinematics(full, "tcp");
    ASSERT_TRUE(X.ok());
    EXPECT_LT((X->translation() - q[static_cast<size_t>(i)].X_B_T.translation()).norm(), 1e-3);
  }
  // Pre-grasp and lift solved from the grasp stay near it (one branch), 8 and 12 cm away.
  for (int i = 1; i < 3; ++i) {
    double d = 0;
    for (size_t g = 0; g < arm.size(); ++g) {
      d = std::max(d, std::abs((*answers)[static_cast<size_t>(i)].positions[g] -
                               (*answers)[0].positions[g]));
    }
    EXPECT_LT(d, 0.6) << "query " << i;
  }
  EXPECT_FALSE((*answers)[3].reachable);
  // Wave 0: the grasp and the far pose in one call; wave 1: pre-grasp and lift in one call,
  // each seeded by the grasp's solution (more calls only when a further grasp solution must be
  // tried as their seed).
  EXPECT_GE(reach.stats().ik_calls, 2);
  EXPECT_LE(reach.stats().ik_calls, 1 + static_cast<int>(options.branch_alternatives));
  EXPECT_EQ(reach.stats().queries, 4);
  EXPECT_EQ(reach.stats().reachable, 3);
}

TEST(ClaimTargetPointsTest, TakesOnlyPointsNearTheModelAtItsPose) {
  // A model of two points 10 cm apart, placed 1 m up and turned 90 degrees about z.
  const std::vector<Eigen::Vector3f> model = {{0, 0, 0}, {0.1f, 0, 0}};
  Eigen::Isometry3d X_B_P = Eigen::Isometry3d::Identity();
  X_B_P.translation() = Eigen::Vector3d(0, 0, 1);
  X_B_P.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  grasp::SceneCloud cloud;
  cloud.points = {{0, 0.1f, 1.005f},   // 5 mm from the second model point: claimed
                  {0.1f, 0, 1.0f},     // where the model point would be unturned: not claimed
                  {0, 0.05f, 1.0f},    // between the two points, 5 cm from each: not claimed
                  {0.003f, 0, 1.0f}};  // already the target's
  cloud.labels = {6, 6, 0, 3};
  EXPECT_EQ(ClaimTargetPoints(model, X_B_P, 3, 0.008, &cloud), 1);
  EXPECT_EQ(cloud.labels, (std::vector<uint32_t>{3, 6, 0, 3}));
  // 6 cm: now the middle one too; the unturned one is 10 cm from the nearest model point.
  EXPECT_EQ(ClaimTargetPoints(model, X_B_P, 3, 0.06, &cloud), 1);
  EXPECT_EQ(cloud.labels, (std::vector<uint32_t>{3, 6, 3, 3}));
}

// The boss is round, so the annotated boss grasp turned about its approach holds at every turn.
// Bullet's multipoint contacts between the boss cylinder and the fingers once put points 11 mm
// off the boss, and every turn but 0° and 90° stopped on the way down (physics/world.cc).
TEST_F(GraspHarnessTest, TheBossGraspTurnedAboutItsApproachHoldsAtEveryTurn) {
  for (int deg : {30, 60, 120, 150}) {
    int index = -1;
    std::optional<Picked> p = FindScene(&index);  // the scene afresh, the part in the bin
    ASSERT_TRUE(p.has_value()) << "no scene with an accessible part";
    const Eigen::Isometry3d turn(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    grasp::Candidate c = p->grasp;
    c.X_B_T_grasp = c.X_B_T_grasp * turn;
    c.X_B_T_pregrasp = c.X_B_T_pregrasp * turn;
    c.X_B_T_lift = c.X_B_T_lift * turn;
    c.X_T_P = turn.inverse() * c.X_T_P;
    auto result = ExecuteGrasp(Shared().source->sim(), *Shared().planner, c,
                               p->scene.parts[p->part].X_BP.translation(), p->exec, Options());
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_EQ(result->failure, Failure::kNone) << "turned " << deg << "°: " << result->reason;
    EXPECT_EQ(result->held_after_hold, p->grasp.instance_id) << "turned " << deg << "°";
  }
}

}  // namespace
}  // namespace cell::bench::grasp_bench
