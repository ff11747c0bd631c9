// The problems of suite `motion` (bench.md), as the cycle asks for them:
//  - bin_view:  home or safe -> bin_view at the bin station (PlanToJoints);
//  - pick:      PlanPick of a bracket lying at a random position and yaw on the bin's inner
//               floor, its points in the occupancy cloud, from bin_view, transfer goal safe;
//  - transfer:  safe -> bin_view or bin_view -> safe at the bin station (PlanToJoints);
//  - fixture:   PlanPlace of a held bracket into the cnc fixture, door open, depart to safe;
//  - conveyor:  PlanPlace of a held bracket onto the outfeed belt, depart to safe.
// Every problem stands the walking base at its station with a random stop error (up to 3 cm,
// 1 cm towards the station's front, 1 deg). The targets stay where
// services/common/model/test/reach_test.cc proves the humanoid reaches them: bin points inside
// its 5 x 5 grid's interior (both jaw directions proven), top-down grasps with the jaws closing
// along the bin axis nearest the part's grasp, the fixture with the jaws across the part along
// fixture y, the belt's near end with the jaws along it. The generated set depends on the seed
// only; nothing is filtered by the planner's outcome.
#include "tools/cell-bench/motion_problems.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>
#include <tuple>

namespace cell::bench::cell_motion {
namespace {

namespace fs = std::filesystem;
using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr const char* kPart = "bracket";
constexpr const char* kPartId = "held_bracket";
constexpr uint32_t kPartLabel = 1;
// The jaws reach 20 mm beyond the tcp (humanoid.urdf: finger boxes end at palm z 0.14, tcp at
// 0.12); a grasp must keep them above the surface the part rests on.
constexpr double kJawBeyondTcp = 0.020;
constexpr double kOpenWidth = 0.09;  // m, fully open jaws

Isometry3d Pose(const Vector3d& p, double yaw) {
  Isometry3d X = Isometry3d::Identity();
  X.translation() = p;
  X.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

// Top-down grasps of the part resting on its bottom face (P z up) whose jaws close across its
// long axis (a held part then hangs along y beside the body at "safe", limits.yaml), with the
// jaws above the resting face; each with the part's symmetric variants about P z.
std::vector<Grasp> TopGrasps(const model::PartType& part) {
  const Vector3d extent = part.bbox_max - part.bbox_min;
  const Vector3d long_axis = extent.x() >= extent.y() ? Vector3d::UnitX() : Vector3d::UnitY();
  const int order = std::max(1, part.symmetry_orders.z());
  std::vector<Grasp> out;
  for (const model::GraspAnnotation& g : part.grasps) {
    for (int k = 0; k < order; ++k) {
      Isometry3d X = Isometry3d::Identity();
      X.linear() = Eigen::AngleAxisd(2 * M_PI * k / order, Vector3d::UnitZ()).toRotationMatrix();
      X = X * g.X_P_tcp;
      const bool down = X.linear().col(2).dot(-Vector3d::UnitZ()) > 0.99;
      const bool across = std::abs(X.linear().col(1).dot(long_axis)) < 0.1;
      const bool clear = X.translation().z() - kJawBeyondTcp >= 0.005;
      if (down && across && clear) out.push_back({g.name, X, g.width});
    }
  }
  return out;
}

// The grasp whose closing direction (tcp y) is nearest one of `directions` (world, unit) for
// the part at X_W_P (the first one of equally near grasps).
const Grasp& ChooseGrasp(const Assets& a, const Isometry3d& X_W_P,
                         const std::vector<Vector3d>& directions) {
  double best = -2;
  const Grasp* out = &a.grasps.front();
  for (const Grasp& g : a.grasps) {
    const Vector3d y = (X_W_P * g.X_P_tcp).linear().col(1);
    for (const Vector3d& d : directions) {
      if (y.dot(d) > best + 1e-9) {
        best = y.dot(d);
        out = &g;
      }
    }
  }
  return *out;
}

motion::JointStateIn Full(const Assets& a, const Eigen::VectorXd& q) {
  motion::JointStateIn s;
  s.name = a.robot.actuated_joints();
  s.position.assign(q.data(), q.data() + q.size());
  return s;
}

motion::JointStateIn Arm(const Assets& a, const std::string& pose) {
  motion::JointStateIn s;
  const Eigen::VectorXd& q = a.robot.named_poses().at(pose);
  const auto& names = a.robot.actuated_joints();
  for (const std::string& j : a.robot.groups().at("arm")) {
    const auto it = std::find(names.begin(), names.end(), j);
    s.name.push_back(j);
    s.position.push_back(q[static_cast<int>(it - names.begin())]);
  }
  return s;
}

Eigen::VectorXd WithFinger(const Assets& a, Eigen::VectorXd q, double width) {
  const auto& names = a.robot.actuated_joints();
  const auto it = std::find(names.begin(), names.end(), "finger_left");
  if (it != names.end()) q[static_cast<int>(it - names.begin())] = width / 2;
  return q;
}

motion::AttachedIn HeldPart(const Isometry3d& X_P_tcp) {
  motion::AttachedIn part;
  part.id = kPartId;
  part.link = "tcp";
  part.part_type = kPart;
  part.X_link_object = X_P_tcp.inverse();
  part.touch_links = {"finger_left_link", "finger_right_link"};
  return part;
}

class Generator {
 public:
  Generator(const Assets& a, const motion::MotionPlanner& planner, double timeout_s)
      : a_(a), planner_(planner), timeout_s_(timeout_s) {}

  ProblemResult Run(Kind kind, uint64_t seed) {
    gen_.seed(seed);
    options_ = motion::PlanningOptions();
    options_.timeout_s = timeout_s_;
    options_.seed = seed;
    absl::StatusOr<motion::Plan> plan = absl::UnknownError("no plan");
    switch (kind) {
      case Kind::kBinView:
        plan = Joints("bin", U(0, 1) < 0.5 ? "home" : "safe", "bin_view");
        break;
      case Kind::kTransfer:
        plan =
            U(0, 1) < 0.5 ? Joints("bin", "safe", "bin_view") : Joints("bin", "bin_view", "safe");
        break;
      case Kind::kPick:
        plan = Pick();
        break;
      case Kind::kFixture:
        plan = Fixture();
        break;
      case Kind::kConveyor:
        plan = Conveyor();
        break;
    }
    ProblemResult out;
    out.kind = kind;
    if (!plan.ok()) {
      out.reason = "request rejected: " + std::string(plan.status().message());
      return out;
    }
    out.plan_ms = plan->planning_time_s * 1e3;
    out.success = plan->outcome == motion::Outcome::kSuccess;
    if (!out.success) {
      out.reason = std::string(motion::OutcomeName(plan->outcome)) + ": " + plan->reason;
    } else if (plan->lower_bound_s > 0) {
      out.ratio = plan->duration_s / plan->lower_bound_s;
    }
    return out;
  }

 private:
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }

  // The station's base pose with a walking stop error of up to 3 cm and 1 deg, except towards
  // the station's front (+x), where it stays within 1 cm: at the bin station "safe" keeps only
  // 13 mm from the loading table (its palm touches the table from 17 mm closer on).
  Isometry3d Base(const std::string& station) {
    const double r = 0.03 * std::sqrt(U(0, 1)), phi = U(-M_PI, M_PI);
    const double yaw = U(-1, 1) * M_PI / 180;
    const Vector3d offset(std::min(r * std::cos(phi), 0.01), r * std::sin(phi), 0);
    return a_.cell.FindStation(station)->X_W_base * Pose(offset, yaw);
  }

  motion::SceneIn Scene(const Isometry3d& X_W_base) {
    motion::SceneIn s;
    s.X_world_base = X_W_base;
    return s;
  }

  absl::StatusOr<motion::Plan> Joints(const std::string& station, const std::string& from,
                                      const std::string& to) {
    motion::PlanToJointsRequest r;
    r.group = "arm";
    r.start = Full(a_, a_.robot.named_poses().at(from));
    r.goal = Arm(a_, to);
    r.scene = Scene(Base(station));
    r.options = options_;
    return planner_.PlanToJoints(r);
  }

  absl::StatusOr<motion::Plan> Pick() {
    const Isometry3d X_W_base = Base("bin");
    const model::Bin& bin = a_.cell.bin;
    // Inside reach_test's grid interior (|x| <= 0.07, |y| <= 0.12 on the 0.40 x 0.60 floor).
    const double hx = (bin.inner_size.x() / 2 - 0.06) / 2, hy = (bin.inner_size.y() / 2 - 0.06) / 2;
    const Isometry3d X_W_P =
        bin.X_W_bin * Pose(Vector3d(U(-hx, hx), U(-hy, hy), 0), U(-M_PI, M_PI));
    const Eigen::Matrix3d& R = bin.X_W_bin.linear();
    const Grasp& grasp = ChooseGrasp(a_, X_W_P, {R.col(0), -R.col(0), R.col(1), -R.col(1)});
    const Isometry3d& X_P_tcp = grasp.X_P_tcp;
    const Isometry3d X_base_W = X_W_base.inverse();
    const Isometry3d X_W_tcp = X_W_P * X_P_tcp;
    motion::PlanPickRequest r;
    r.group = "arm";
    r.start = Full(a_, WithFinger(a_, a_.robot.named_poses().at("bin_view"), kOpenWidth));
    r.goal.X_base_tcp_grasp = X_base_W * X_W_tcp;
    r.goal.X_base_tcp_pregrasp = X_base_W * X_W_tcp * Pose(Vector3d(0, 0, -0.10), 0);
    r.goal.X_base_tcp_lift = X_base_W * Pose(Vector3d(0, 0, 0.15), 0) * X_W_tcp;
    r.goal.transfer_goal = Arm(a_, "safe");
    r.goal.open_width = kOpenWidth;
    r.goal.close = motion::GripperAction{true, grasp.width, 0.05, 40.0};
    r.goal.part = HeldPart(X_P_tcp);
    r.goal.part_cloud_labels = {kPartLabel};
    r.scene = Scene(X_W_base);
    r.scene.occupancy.frame = "world";
    for (const Vector3d& p : a_.part_points) {
      r.scene.occupancy.points.push_back(X_W_P * p);
      r.scene.occupancy.labels.push_back(kPartLabel);
    }
    r.options = options_;
    return planner_.PlanPick(r);
  }

  // A place of the held part at X_W_P, jaws along `jaws` (world), from safe at the cnc station.
  absl::StatusOr<motion::Plan> Place(const Isometry3d& X_W_P, const Vector3d& jaws,
                                     bool door_open) {
    const Isometry3d X_W_base = Base("cnc");
    const Grasp& grasp = ChooseGrasp(a_, X_W_P, {jaws});
    const Isometry3d& X_P_tcp = grasp.X_P_tcp;
    const double width = grasp.width;
    const Isometry3d X_base_W = X_W_base.inverse();
    const Isometry3d X_W_tcp = X_W_P * X_P_tcp;
    motion::PlanPlaceRequest r;
    r.group = "arm";
    r.start = Full(a_, WithFinger(a_, a_.robot.named_poses().at("safe"), width));
    r.goal.X_base_tcp_place = X_base_W * X_W_tcp;
    r.goal.X_base_tcp_preplace = X_base_W * Pose(Vector3d(0, 0, 0.08), 0) * X_W_tcp;
    r.goal.X_base_tcp_retreat = X_base_W * X_W_tcp * Pose(Vector3d(0, 0, -0.10), 0);
    r.goal.release = motion::GripperAction{false, kOpenWidth, 0.05, 0.0};
    r.goal.max_insertion_force = 20.0;
    r.goal.attached_object_id = kPartId;
    r.goal.depart_goal = Arm(a_, "safe");
    r.scene = Scene(X_W_base);
    r.scene.attached.push_back(HeldPart(X_P_tcp));
    r.scene.gripper_width = width;
    if (door_open) r.scene.articulations[a_.cell.door.solid] = a_.cell.door.travel;
    r.options = options_;
    return planner_.PlanPlace(r);
  }

  absl::StatusOr<motion::Plan> Fixture() {
    const Isometry3d& X_W_F = a_.cell.fixture.X_W_fixture;
    return Place(X_W_F * a_.part->X_fixture_P, X_W_F.linear().col(1), true);
  }

  absl::StatusOr<motion::Plan> Conveyor() {
    const model::Conveyor& c = a_.cell.conveyor;
    // reach_test: 0.20 .. 0.55 m from the belt's upstream end (near the robot), jaws along the
    // belt; the part lies across the belt, 3 mm above it (released, it drops onto the belt).
    const double s = U(0.20, 0.55);
    const double yaw = U(0, 1) < 0.5 ? M_PI / 2 : -M_PI / 2;
    const Isometry3d X_W_P = c.X_W_belt * Pose(Vector3d(-c.length / 2 + s, 0, 0.003), yaw);
    return Place(X_W_P, c.X_W_belt.linear().col(0), false);
  }

  const Assets& a_;
  const motion::MotionPlanner& planner_;
  double timeout_s_;
  std::mt19937_64 gen_;
  motion::PlanningOptions options_;
};

}  // namespace

const char* KindName(Kind k) {
  switch (k) {
    case Kind::kBinView:
      return "bin_view";
    case Kind::kPick:
      return "pick";
    case Kind::kTransfer:
      return "transfer";
    case Kind::kFixture:
      return "fixture";
    case Kind::kConveyor:
      return "conveyor";
  }
  return "?";
}

// The repository root: --root, $CELL_SOURCE_DIR, the working directory, or a parent of the
// binary's folder (build/bin/cell-bench), whichever holds sim/assets/cell/cell.yaml.
std::string FindRoot(const std::string& flag) {
  auto has = [](const fs::path& r) {
    std::error_code ec;
    return fs::exists(r / "sim/assets/cell/cell.yaml", ec);
  };
  if (!flag.empty()) return flag;
  if (const char* env = std::getenv("CELL_SOURCE_DIR"); env != nullptr && has(env)) return env;
  if (has(".")) return ".";
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (fs::path p = exe.parent_path(); !ec && !p.empty() && p != p.root_path();
       p = p.parent_path()) {
    if (has(p)) return p.string();
  }
  return ".";
}

absl::StatusOr<Assets> LoadAssets(const std::string& root) {
  const std::string assets = root + "/sim/assets";
  auto robot =
      model::RobotModel::Load(assets + "/robot/humanoid.urdf", assets + "/robot/limits.yaml");
  if (!robot.ok()) return robot.status();
  auto cell = model::LoadCellDescription(assets + "/cell/cell.yaml");
  if (!cell.ok()) return cell.status();
  auto parts = model::PartLibrary::Load(assets + "/parts");
  if (!parts.ok()) return parts.status();
  Assets a{std::move(*robot), std::move(*cell), std::move(*parts), nullptr, {}, {}};
  a.part = a.parts.Find(kPart);
  if (a.part == nullptr) return absl::NotFoundError(std::string("no part ") + kPart);
  auto mesh = model::LoadMesh(a.part->mesh_stl);
  if (!mesh.ok()) return mesh.status();
  std::set<std::tuple<int, int, int>> voxels;
  for (const Eigen::Vector3f& v : mesh->vertices) {
    const Vector3d p = v.cast<double>();
    const auto key = std::make_tuple(static_cast<int>(std::floor(p.x() / 0.005)),
                                     static_cast<int>(std::floor(p.y() / 0.005)),
                                     static_cast<int>(std::floor(p.z() / 0.005)));
    if (voxels.insert(key).second) a.part_points.push_back(p);
  }
  a.grasps = TopGrasps(*a.part);
  if (a.grasps.empty()) return absl::NotFoundError("the bracket has no top-down grasp across it");
  return a;
}

ProblemResult RunProblem(const Assets& assets, const motion::MotionPlanner& planner, Kind kind,
                         uint64_t seed, double timeout_s) {
  return Generator(assets, planner, timeout_s).Run(kind, seed);
}

}  // namespace cell::bench::cell_motion
