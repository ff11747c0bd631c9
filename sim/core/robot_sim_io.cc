// RobotSim: walking, camera, machine IO, safety, heartbeat, dynamics model, payload and faults.
#include <cmath>

#include "Eigen/Eigenvalues"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
namespace {

std::string Vec(const Eigen::Vector3d& v) {
  return absl::StrFormat("(%g, %g, %g)", v.x(), v.y(), v.z());
}

absl::Status ValidatePayloadMass(double mass) {
  if (!std::isfinite(mass)) {
    return absl::InvalidArgumentError(absl::StrCat("mass: ", mass, " kg is not finite"));
  }
  if (mass < 0) return absl::InvalidArgumentError(absl::StrCat("mass: ", mass, " kg is negative"));
  if (mass > RobotSim::kRatedPayload) {
    return absl::InvalidArgumentError(absl::StrCat("mass: ", mass,
                                                   " kg is above the robot's rated payload of ",
                                                   RobotSim::kRatedPayload, " kg"));
  }
  return absl::OkStatus();
}

absl::Status ValidatePayloadCom(const Eigen::Vector3d& p_tcp_com) {
  if (!p_tcp_com.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat("p_tcp_com: ", Vec(p_tcp_com), " m is not finite"));
  }
  if (p_tcp_com.norm() > RobotSim::kMaxPayloadComDistance) {
    return absl::InvalidArgumentError(absl::StrCat("p_tcp_com: ", Vec(p_tcp_com), " m is ",
                                                   p_tcp_com.norm(), " m from the tcp, more than ",
                                                   RobotSim::kMaxPayloadComDistance, " m"));
  }
  return absl::OkStatus();
}

// A body's inertia about its com: symmetric and positive semi-definite (zero for a point mass).
absl::Status ValidatePayloadInertia(const Eigen::Matrix3d& I) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(I(r, c))) {
        return absl::InvalidArgumentError(
            absl::StrCat("inertia_com: element (", r, ", ", c, ") = ", I(r, c), " is not finite"));
      }
    }
  }
  // Tolerances relative to the largest element: a rotated library inertia is symmetric only
  // to rounding.
  const double tol = 1e-12 + 1e-9 * I.cwiseAbs().maxCoeff();
  for (int r = 0; r < 3; ++r) {
    for (int c = r + 1; c < 3; ++c) {
      if (std::abs(I(r, c) - I(c, r)) > tol) {
        return absl::InvalidArgumentError(absl::StrCat("inertia_com: not symmetric, (", r, ", ", c,
                                                       ") = ", I(r, c), " but (", c, ", ", r,
                                                       ") = ", I(c, r), " kg·m²"));
      }
    }
  }
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I, Eigen::EigenvaluesOnly)
                              .eigenvalues()
                              .minCoeff();
  if (smallest < -tol) {
    return absl::InvalidArgumentError(absl::StrCat("inertia_com: principal moment ", smallest,
                                                   " kg·m² is negative (not a body's inertia)"));
  }
  return absl::OkStatus();
}

}  // namespace

Payload PartPayload(const model::PartType& part, const Eigen::Isometry3d& X_tcp_part) {
  const Eigen::Matrix3d& R = X_tcp_part.linear();
  return {part.mass, X_tcp_part * part.p_P_com, R * part.inertia_com * R.transpose()};
}

absl::StatusOr<WalkResult> RobotSim::Walk(const std::string& station_name, double speed_scaling,
                                          const StopPredicate& stop) {
  if (!std::isfinite(speed_scaling) || speed_scaling < 0 || speed_scaling > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("speed_scaling = ", speed_scaling, " must lie in [0, 1]"));
  }
  const model::Station* station = cell_.FindStation(station_name);
  if (station == nullptr) {
    std::string known;
    for (const auto& s : cell_.stations) known += (known.empty() ? "" : ", ") + s.name;
    return absl::NotFoundError(
        absl::StrCat("station_id '", station_name, "' is not a station (", known, ")"));
  }
  std::unique_lock<std::mutex> lock(mu_);
  if (safety_.stopped()) {
    return absl::FailedPreconditionError(
        absl::StrCat("safety stop (", SafetyCauseName(safety_.cause()), "): reset required"));
  }
  if (trajectory_ != nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("trajectory '", trajectory_->id, "' is running: the arm must be still"));
  }
  if (retreating_) return absl::FailedPreconditionError("the robot is retreating");
  if (shaker_.active()) return absl::FailedPreconditionError("the bin is shaking");
  if (walk_ == nullptr) walk_ = std::make_unique<WalkState>();
  WalkState& w = *walk_;
  w.active = true;
  w.target = station->name;
  w.from = X_W_base_true_;
  w.to_odometry = station->X_W_base;
  const StopError e = SampleStopError(randomization_, rng_);
  Eigen::Isometry3d err = Eigen::Isometry3d::Identity();
  err.translation() = Eigen::Vector3d(e.dxy.x(), e.dxy.y(), 0);
  err.linear() = Eigen::AngleAxisd(e.dyaw, Eigen::Vector3d::UnitZ()).matrix();
  w.to_true = station->X_W_base * err;
  w.to_true.translation().z() +=
      station->name == "cnc" ? episode_.floor_height_at_cnc : episode_.floor_height_at_bin;
  const double distance = (w.to_true.translation() - w.from.translation()).head<2>().norm();
  const double speed = options_.walk_speed * (speed_scaling > 0 ? speed_scaling : 1.0);
  w.duration = std::max(1.0, 1.875 * distance / speed + 0.5);
  w.start = world_->time();
  station_.clear();
  const uint64_t generation = ++w.generation;
  while (walk_->generation == generation) {
    if (stop()) {
      // The caller gave up: stop the base where it is (its station is unknown now).
      walk_->active = false;
      walk_->result.outcome = WalkOutcome::kSafetyStop;
      ++walk_->generation;
      return absl::CancelledError("walk cancelled: the base stopped before the station");
    }
    if (!options_.start_thread) {
      lock.unlock();
      AdvanceForTest(0.02);
      lock.lock();
    } else {
      progress_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }
  return walk_->result;
}

absl::StatusOr<RgbdCapture> RobotSim::CaptureRgbd() {
  std::lock_guard<std::mutex> lock(mu_);
  double extra_holes = 0.0;
  const double now = world_->time();
  for (ActiveFault& f : faults_) {
    if (now < f.starts) continue;
    if (f.command.frames > 0 && f.frames_used >= f.command.frames) continue;
    if (f.command.type == FaultType::kCameraDropout) {
      ++f.frames_used;
      return absl::UnavailableError("camera dropout: no frame from the wrist camera");
    }
    if (f.command.type == FaultType::kDepthHoleBurst) {
      ++f.frames_used;
      extra_holes = std::max(extra_holes, f.command.magnitude > 0 ? f.command.magnitude : 0.3);
    }
  }
  SyncRenderPosesLocked();
  std::vector<Light> lights;
  for (const LightSample& l : episode_.lights) lights.push_back({l.p_W, l.kelvin, l.intensity});
  SensorModel sensor;
  sensor.hole_probability *= std::min(1.0, episode_.depth_hole_scale);
  if (episode_.depth_hole_scale <= 0) {
    sensor.dark_albedo_hole = 0.0;
    sensor.specular_hole = 1e9;
    sensor.grazing_cos = 0.0;
    sensor.flying_pixel_probability = 0.0;
  }
  RgbdCapture capture;
  // The lens looks out of the camera's housing: the housing itself is not in its view.
  auto housing = link_objects_.find("camera_link");
  if (housing != link_objects_.end()) renderer_->SetVisible(housing->second, false);
  capture.image =
      renderer_->Render(TrueCameraLocked(), TrueCameraPoseLocked(), lights, sensor, sensor_rng_);
  if (housing != link_objects_.end()) renderer_->SetVisible(housing->second, true);
  if (extra_holes > 0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (float& d : capture.image.depth) {
      if (u(sensor_rng_) < extra_holes) d = std::nanf("");
    }
  }
  capture.nominal_camera = nominal_camera_;
  capture.X_base_C_nominal = NominalCameraPoseInBaseLocked();
  capture.q = world_->JointPositions();
  capture.sim_time = world_->time();
  return capture;
}

absl::Status RobotSim::SetDoor(bool open, const StopPredicate& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  if (safety_.stopped()) {
    return absl::FailedPreconditionError(
        absl::StrCat("safety stop (", SafetyCauseName(safety_.cause()), "): reset required"));
  }
  CELL_RETURN_IF_ERROR(machine_.SetDoor(open));
  const DoorMotion target = open ? DoorMotion::kOpen : DoorMotion::kClosed;
  while (machine_.door() != target) {
    if (stop()) return absl::DeadlineExceededError("door call ended before the door stopped");
    if (!options_.start_thread) {
      lock.unlock();
      AdvanceForTest(0.02);
      lock.lock();
    } else {
      progress_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }
  return absl::OkStatus();
}

RgbdImage RobotSim::RenderView(const CameraModel& camera, const Eigen::Isometry3d& X_W_C) {
  std::lock_guard<std::mutex> lock(mu_);
  SyncRenderPosesLocked();
  std::vector<Light> lights;
  for (const LightSample& l : episode_.lights) lights.push_back({l.p_W, l.kelvin, l.intensity});
  return renderer_->RenderIdeal(camera, X_W_C, lights);
}

absl::Status RobotSim::TeleportArm(const Eigen::VectorXd& q) {
  const auto& names = robot_->actuated_joints();
  if (q.size() != static_cast<int>(names.size())) {
    return absl::InvalidArgumentError(
        absl::StrCat("q has ", q.size(), " values, the robot ", names.size(), " joints"));
  }
  for (size_t i = 0; i < names.size(); ++i) {
    const model::JointLimits& l = robot_->FindJoint(names[i])->limits;
    if (!std::isfinite(q[i]) || q[i] < l.lower || q[i] > l.upper) {
      return absl::InvalidArgumentError(absl::StrCat("q[", i, "] (", names[i], ") = ", q[i],
                                                     " outside [", l.lower, ", ", l.upper, "]"));
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (trajectory_ != nullptr || (walk_ != nullptr && walk_->active) || shaker_.active()) {
    return absl::FailedPreconditionError("the robot is moving or the bin is shaking");
  }
  world_->SetJointState(q);
  q_hold_ = q;
  return absl::OkStatus();
}

absl::Status RobotSim::SetClamp(bool closed) {
  std::lock_guard<std::mutex> lock(mu_);
  return machine_.SetClamp(closed);
}

absl::Status RobotSim::PressCycleStart() {
  std::lock_guard<std::mutex> lock(mu_);
  bool part_in_fixture = false;
  for (const PartTruthValue& p : TruthLocked().parts) {
    part_in_fixture |= p.location == PartLocationKind::kFixture;
  }
  if (!part_in_fixture) {
    return absl::FailedPreconditionError("cycle start refused: no part in the fixture");
  }
  return machine_.PressCycleStart(world_->time());
}

absl::Status RobotSim::SetConveyor(bool running) {
  std::lock_guard<std::mutex> lock(mu_);
  machine_.SetConveyor(running);
  return absl::OkStatus();
}

MachineSnapshot RobotSim::Machine() const {
  std::lock_guard<std::mutex> lock(mu_);
  MachineSnapshot m;
  m.door = machine_.door();
  m.door_opening = machine_.door_opening();
  m.clamp_closed = machine_.clamp_closed();
  m.machining = machine_.machining();
  m.machining_remaining_s = machine_.machining_remaining_s(world_->time());
  m.conveyor_running = machine_.conveyor_running();
  m.cycles_started = machine_.cycles_started();
  for (const PartTruthValue& p : TruthLocked().parts) {
    if (p.location == PartLocationKind::kConveyor) ++m.parts_on_conveyor;
    if (p.location == PartLocationKind::kDelivered) ++m.parts_delivered;
  }
  return m;
}

SafetySnapshot RobotSim::Safety() const { return Snapshot().safety; }

std::pair<CameraModel, Eigen::Isometry3d> RobotSim::NominalCamera() const {
  std::lock_guard<std::mutex> lock(mu_);
  return {nominal_camera_, X_link_C_nominal_};
}

absl::Status RobotSim::ResetSafety(const std::string& operator_id) {
  std::lock_guard<std::mutex> lock(mu_);
  CELL_RETURN_IF_ERROR(safety_.Reset(operator_id, safety_inputs_));
  q_hold_ = world_->JointPositions();
  return absl::OkStatus();
}

bool RobotSim::FaultActiveLocked(FaultType type) const {
  const double now = world_->time();
  for (const ActiveFault& f : faults_) {
    if (f.command.type == type && now >= f.starts) return true;
  }
  return false;
}

void RobotSim::Heartbeat(const std::string& client) {
  // Stamped on arrival, without mu_ (the stepping thread holds it for whole step batches).
  const auto now = options_.wall_clock();
  if (heartbeats_dropped_.load()) return;  // lost on the way (fault)
  watchdog_.Beat(client, now);
}

void RobotSim::DisarmWatchdog() { watchdog_.Disarm(options_.wall_clock()); }

absl::Status RobotSim::SetDynamicsModel(std::optional<std::vector<JointFrictionModel>> model) {
  if (model.has_value()) {
    if (model->size() != robot_->actuated_joints().size()) {
      return absl::InvalidArgumentError(absl::StrCat("dynamics model has ", model->size(),
                                                     " joints, the robot ",
                                                     robot_->actuated_joints().size()));
    }
    for (size_t i = 0; i < model->size(); ++i) {
      const JointFrictionModel& m = (*model)[i];
      for (double v : {m.viscous_at_ref, m.viscous_per_c, m.coulomb, m.ref_temperature_c}) {
        if (!std::isfinite(v)) {
          return absl::InvalidArgumentError(
              absl::StrCat("dynamics model joint ", i, " has a non-finite value"));
        }
      }
      if (m.viscous_at_ref < 0 || m.coulomb < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("dynamics model joint ", i, ": friction must be >= 0"));
      }
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  controller_->SetDynamicsModel(std::move(model));
  return absl::OkStatus();
}

absl::Status RobotSim::SetPayload(std::optional<Payload> payload) {
  if (payload.has_value()) {
    if (robot_->FindLink("tcp") == nullptr) {
      return absl::FailedPreconditionError(
          "the robot has no \"tcp\" link to carry a payload (URDF)");
    }
    CELL_RETURN_IF_ERROR(ValidatePayloadMass(payload->mass));
    CELL_RETURN_IF_ERROR(ValidatePayloadCom(payload->p_tcp_com));
    CELL_RETURN_IF_ERROR(ValidatePayloadInertia(payload->inertia_com));
  }
  // Under the lock the simulation thread steps with: the next control step uses it.
  std::lock_guard<std::mutex> lock(mu_);
  controller_->SetPayload(std::move(payload));
  return absl::OkStatus();
}

absl::StatusOr<std::string> RobotSim::InjectFault(const FaultCommand& fault) {
  for (auto [name, v] :
       std::vector<std::pair<const char*, double>>{{"delay_s", fault.delay_s},
                                                   {"duration_s", fault.duration_s},
                                                   {"magnitude", fault.magnitude}}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(absl::StrCat(name, " = ", v, " must be finite and >= 0"));
    }
  }
  if (fault.frames < 0) {
    return absl::InvalidArgumentError(absl::StrCat("frames = ", fault.frames, " must be >= 0"));
  }
  const int joints = static_cast<int>(robot_->actuated_joints().size());
  if (fault.type == FaultType::kJointOverheat && (fault.joint < -1 || fault.joint >= joints)) {
    return absl::InvalidArgumentError(
        absl::StrCat("joint = ", fault.joint, " outside [-1, ", joints - 1, "]"));
  }
  if (fault.type == FaultType::kJointOverheat && fault.magnitude > 150) {
    return absl::InvalidArgumentError(
        absl::StrCat("temperature_degc = ", fault.magnitude, " above 150"));
  }
  if (fault.type == FaultType::kDepthHoleBurst && fault.magnitude > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("hole_fraction = ", fault.magnitude, " must lie in (0, 1]"));
  }
  if (fault.type == FaultType::kBaseOffset &&
      (!fault.offset.allFinite() || fault.offset.head<2>().norm() > 0.2)) {
    return absl::InvalidArgumentError("base offset must be finite and at most 0.2 m");
  }
  std::lock_guard<std::mutex> lock(mu_);
  ActiveFault f;
  f.id = absl::StrCat("fault-", ++fault_counter_);
  f.command = fault;
  f.starts = world_->time() + fault.delay_s;
  f.wall_start =
      options_.wall_clock() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(fault.delay_s));
  faults_.push_back(f);
  heartbeats_dropped_ = FaultActiveLocked(FaultType::kDroppedHeartbeats);
  return f.id;
}

absl::StatusOr<std::vector<std::string>> RobotSim::ClearFaults(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::string> cleared;
  for (auto it = faults_.begin(); it != faults_.end();) {
    if (id.empty() || it->id == id) {
      cleared.push_back(it->id);
      it = faults_.erase(it);
    } else {
      ++it;
    }
  }
  if (!id.empty() && cleared.empty()) {
    return absl::NotFoundError(absl::StrCat("fault_id '", id, "' is not active or scheduled"));
  }
  UpdateFaultsLocked();  // the safety inputs reflect the cleared faults at once
  return cleared;
}

absl::Status RobotSim::SetNominalCamera(const CameraModel& camera,
                                        const Eigen::Isometry3d& X_link_C) {
  for (double v : {camera.fx, camera.fy, camera.cx, camera.cy}) {
    if (!std::isfinite(v) || v <= 0) {
      return absl::InvalidArgumentError("camera intrinsics must be finite and > 0");
    }
  }
  if (camera.width != nominal_camera_.width || camera.height != nominal_camera_.height) {
    return absl::InvalidArgumentError(absl::StrCat(
        "camera size ", camera.width, "x", camera.height, " differs from the sensor's ",
        nominal_camera_.width, "x", nominal_camera_.height));
  }
  std::lock_guard<std::mutex> lock(mu_);
  nominal_camera_ = camera;
  X_link_C_nominal_ = X_link_C;
  return absl::OkStatus();
}

}  // namespace cell::sim
