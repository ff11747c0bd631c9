#include "sim/core/robot_sim.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {

const char* PartLocationName(PartLocationKind kind) {
  switch (kind) {
    case PartLocationKind::kBin:
      return "bin";
    case PartLocationKind::kGripper:
      return "gripper";
    case PartLocationKind::kFixture:
      return "fixture";
    case PartLocationKind::kConveyor:
      return "conveyor";
    case PartLocationKind::kDelivered:
      return "delivered";
    case PartLocationKind::kFloor:
      return "floor";
    case PartLocationKind::kOther:
      return "other";
  }
  return "?";
}

Eigen::Isometry3d InterpolateBase(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                  double s) {
  const double ya = std::atan2(a.linear()(1, 0), a.linear()(0, 0));
  double yb = std::atan2(b.linear()(1, 0), b.linear()(0, 0));
  while (yb - ya > M_PI) yb -= 2 * M_PI;
  while (yb - ya < -M_PI) yb += 2 * M_PI;
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = (1 - s) * a.translation() + s * b.translation();
  out.linear() = Eigen::AngleAxisd((1 - s) * ya + s * yb, Eigen::Vector3d::UnitZ()).matrix();
  return out;
}

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

RobotSim::RobotSim(const RobotSimOptions& options)
    : options_(options), watchdog_(options.heartbeat_timeout) {}

absl::StatusOr<std::unique_ptr<RobotSim>> RobotSim::Create(const RobotSimOptions& options) {
  if (!(options.control_rate_hz >= 100 && options.control_rate_hz <= 5000)) {
    return absl::InvalidArgumentError(
        absl::StrCat("control_rate_hz = ", options.control_rate_hz, " must lie in [100, 5000]"));
  }
  std::unique_ptr<RobotSim> sim(new RobotSim(options));
  CELL_RETURN_IF_ERROR(sim->Init());
  if (options.start_thread) {
    sim->running_ = true;
    sim->thread_ = std::thread([s = sim.get()] { s->Loop(); });
  }
  return sim;
}

RobotSim::~RobotSim() {
  running_ = false;
  progress_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

absl::Status RobotSim::Init() {
  CELL_ASSIGN_OR_RETURN(model::RobotModel robot,
                        model::RobotModel::Load(options_.urdf_path, options_.limits_path));
  robot_ = std::make_unique<model::RobotModel>(std::move(robot));
  CELL_ASSIGN_OR_RETURN(cell_, model::LoadCellDescription(options_.cell_path));
  CELL_ASSIGN_OR_RETURN(parts_, model::PartLibrary::Load(options_.parts_dir));
  if (options_.randomization_path.empty()) {
    configured_randomization_ = RandomizationConfig{};
  } else {
    CELL_ASSIGN_OR_RETURN(configured_randomization_,
                          LoadRandomizationConfig(options_.randomization_path));
  }
  for (const char* frame : {"tcp", "camera_optical"}) {
    if (!robot_->ForwardKinematics(Eigen::VectorXd::Zero(robot_->actuated_joints().size()), frame)
             .ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(options_.urdf_path, ": the robot has no frame '", frame, "'"));
    }
  }
  if (robot_->named_poses().count("safe") == 0 || robot_->named_poses().count("home") == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(options_.limits_path, ": named poses 'home' and 'safe' are required"));
  }
  if (cell_.FindStation(options_.start_station) == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat("start_station '", options_.start_station,
                                                   "' is not a station of ", options_.cell_path));
  }
  ControllerGains gains;
  gains.control_period = 1.0 / options_.control_rate_hz;
  controller_ = std::make_unique<JointController>(*robot_, gains);
  // Nominal camera: what the robot reports until calibration writes its values back.
  factory_camera_.width = 640;
  factory_camera_.height = 480;
  factory_camera_.fx = factory_camera_.fy = 615.0;
  factory_camera_.cx = 319.5;
  factory_camera_.cy = 239.5;
  nominal_camera_ = factory_camera_;
  time_mode_ = options_.time_mode;
  ResetCommand first;
  first.seed = options_.seed;
  first.randomize = options_.randomize;
  std::lock_guard<std::mutex> lock(mu_);
  return ResetLocked(first);
}

void RobotSim::Loop() {
  using Clock = std::chrono::steady_clock;
  const double dt = 1.0 / options_.control_rate_hz;
  auto wall0 = Clock::now();
  double sim0 = sim_time();
  TimeMode mode = time_mode_;
  while (running_) {
    int steps = 0;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (time_mode_ != mode || reanchor_) {
        mode = time_mode_;
        reanchor_ = false;
        wall0 = Clock::now();
        sim0 = world_->time();
      }
      const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
      const double factor = mode == TimeMode::kFast ? options_.fast_max_real_time_factor : 1.0;
      const double target = sim0 + wall * factor;
      while (world_->time() + dt <= target && steps < 50) {
        StepLocked();
        ++steps;
      }
      if (steps == 50 && mode == TimeMode::kRealTime) {
        // Falling behind real time: do not try to catch up a backlog.
        wall0 = Clock::now();
        sim0 = world_->time();
      }
    }
    if (steps > 0) progress_cv_.notify_all();
    // std::mutex does not hand over to waiters: a loop that relocks at once (fast mode behind
    // its target) starved the gRPC handlers past their deadlines and the heartbeat past the
    // watchdog. A 50 us pause after each batch lets them in (fast mode: ~50x real time, 20 parts).
    std::this_thread::sleep_for(std::chrono::microseconds(steps < 50 ? 500 : 50));
  }
}

void RobotSim::AdvanceForTest(double seconds) {
  CELL_DEMAND(!options_.start_thread);
  std::lock_guard<std::mutex> lock(mu_);
  const int steps = static_cast<int>(std::llround(seconds * options_.control_rate_hz));
  for (int i = 0; i < steps; ++i) StepLocked();
}

double RobotSim::sim_time() const {
  std::lock_guard<std::mutex> lock(mu_);
  return world_->time();
}

void RobotSim::SetTimeMode(TimeMode mode) {
  std::lock_guard<std::mutex> lock(mu_);
  time_mode_ = mode;
}

absl::StatusOr<ResetResult> RobotSim::Reset(const ResetCommand& command) {
  std::unique_lock<std::mutex> lock(mu_);
  // Validate before anything changes.
  for (const auto& p : command.parts) {
    if (parts_.Find(p.type) == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("parts.part_type '", p.type, "' is not in the part library"));
    }
    if (p.count <= 0 || p.count > 60) {
      return absl::InvalidArgumentError(
          absl::StrCat("parts.count = ", p.count, " for '", p.type, "' must lie in [1, 60]"));
    }
  }
  if (!command.start_station.empty() && cell_.FindStation(command.start_station) == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("start_station_id '", command.start_station, "' is not a station"));
  }
  if (command.overrides.has_value())
    CELL_RETURN_IF_ERROR(ValidateRandomization(*command.overrides));
  CELL_RETURN_IF_ERROR(ResetLocked(command));
  ResetResult result;
  uint64_t h = 1469598103934665603ull;
  for (const PartBody& b : world_->Parts()) {
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(b.X_W_part.data());
    for (size_t i = 0; i < sizeof(double) * 16; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  }
  result.digest = h;
  result.parts = static_cast<int>(part_records_.size());
  result.settle_time = world_->time();
  lock.unlock();
  progress_cv_.notify_all();
  return result;
}

GroundTruth RobotSim::Truth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return TruthLocked();
}

}  // namespace cell::sim
