#include "sim/grpc/robot_service.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/grpc/convert.h"
#include "sim/grpc/service_util.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
using internal::CheckMayMove;
using internal::Interrupted;
using internal::MapInterrupted;
using internal::Run;
using internal::StopOf;

/// True when `id` is still running (a non-blocking look at the core's progress).
bool TrajectoryRunning(RobotSim& sim, const std::string& id) {
  if (id.empty()) return false;
  auto progress = sim.WaitProgress(id, std::numeric_limits<uint64_t>::max(), [] { return true; });
  return progress.ok() && !progress->has_value();
}

}  // namespace

// --- SimHandle ------------------------------------------------------------------------------

absl::Status SimHandle::Attach(std::unique_ptr<RobotSim> sim) {
  CELL_DEMAND(sim != nullptr && sim_.load() == nullptr);
  CELL_ASSIGN_OR_RETURN(model_digest_,
                        Sha256OfFiles({sim->options().urdf_path, sim->options().limits_path}));
  if (sim->options().randomization_path.empty()) {
    configured_ = RandomizationConfig{};
  } else {
    CELL_ASSIGN_OR_RETURN(configured_, LoadRandomizationConfig(sim->options().randomization_path));
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    time_mode_ = sim->options().time_mode;
  }
  owned_ = std::move(sim);
  sim_.store(owned_.get());
  return absl::OkStatus();
}

absl::StatusOr<RobotSim*> SimHandle::Get() const {
  RobotSim* sim = sim_.load();
  if (sim == nullptr) {
    return absl::UnavailableError("the simulator is loading (filling the bin); retry when SERVING");
  }
  return sim;
}

absl::StatusOr<SimHandle::Camera> SimHandle::nominal_camera() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (camera_.has_value()) return *camera_;
  }
  CELL_ASSIGN_OR_RETURN(RobotSim * sim, Get());
  CELL_ASSIGN_OR_RETURN(const RgbdCapture capture, sim->CaptureRgbd());
  LearnCamera(capture);
  std::lock_guard<std::mutex> lock(mu_);
  if (!camera_.has_value()) {
    return absl::InternalError(
        absl::StrCat("no flange frame '", FlangeLink(sim->robot()), "' for the camera's mounting"));
  }
  return *camera_;
}

void SimHandle::LearnCamera(const RgbdCapture& capture) {
  RobotSim* sim = sim_.load();
  if (sim == nullptr) return;
  const auto X_base_flange = sim->robot().ForwardKinematics(capture.q, FlangeLink(sim->robot()));
  if (!X_base_flange.ok()) return;
  std::lock_guard<std::mutex> lock(mu_);
  camera_ = Camera{capture.nominal_camera, X_base_flange->inverse() * capture.X_base_C_nominal};
}

void SimHandle::set_nominal_camera(const Camera& camera) {
  std::lock_guard<std::mutex> lock(mu_);
  camera_ = camera;
}

TimeMode SimHandle::time_mode() const {
  std::lock_guard<std::mutex> lock(mu_);
  return time_mode_;
}

void SimHandle::set_time_mode(TimeMode mode) {
  std::lock_guard<std::mutex> lock(mu_);
  time_mode_ = mode;
}

// --- Helpers --------------------------------------------------------------------------------

std::string RobotService::RunningTrajectory(RobotSim& sim, const RobotSnapshot& snapshot) {
  if (snapshot.safety.retreating) return "watchdog-retreat";
  std::string id;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = trajectory_id_;
  }
  return TrajectoryRunning(sim, id) ? id : "";
}

std::string RobotService::DynamicsModelId() {
  std::lock_guard<std::mutex> lock(mu_);
  return dynamics_model_id_;
}

void RobotService::FillState(RobotSim& sim, uint64_t sequence, rpb::RobotState* out) {
  const RobotSnapshot s = sim.Snapshot();
  RobotStateToProto(s, sim.robot(), RunningTrajectory(sim, s), DynamicsModelId(), sequence, out);
}

// --- Description and state ------------------------------------------------------------------

grpc::Status RobotService::GetRobotInfo(grpc::ServerContext*, const rpb::GetRobotInfoRequest*,
                                        rpb::GetRobotInfoResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    RobotDescriptionToProto(sim->robot(), sim->cell(), response);
    response->set_model_digest(handle_.model_digest());
    CELL_ASSIGN_OR_RETURN(const SimHandle::Camera camera, handle_.nominal_camera());
    CameraCalibrationToProto(camera.intrinsics, camera.X_flange_C, response->add_cameras());
    response->set_control_period_s(1.0 / sim->options().control_rate_hz);
    response->set_watchdog_timeout_s(
        std::chrono::duration<double>(sim->options().heartbeat_timeout).count());
    response->set_payload_max(RobotSim::kRatedPayload);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::StreamJointState(grpc::ServerContext* context,
                                            const rpb::StreamJointStateRequest* request,
                                            grpc::ServerWriter<rpb::RobotState>* writer) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const double control_rate = sim->options().control_rate_hz;
    const double rate = request->rate_hz();
    if (!std::isfinite(rate) || rate < 0 || rate > control_rate) {
      return absl::InvalidArgumentError(absl::StrCat("rate_hz = ", rate, " must lie in [0, ",
                                                     control_rate, "] Hz (0 means 100 Hz)"));
    }
    const double period = 1.0 / (rate == 0 ? std::min(100.0, control_rate) : rate);
    uint64_t sequence = 0;
    double next = -std::numeric_limits<double>::infinity();
    double last = next;
    while (!context->IsCancelled()) {
      const double now = sim->sim_time();
      if (now < last) next = now;  // SimControl.Reset: the sim clock restarted
      last = now;
      if (now >= next) {
        rpb::RobotState state;
        FillState(*sim, ++sequence, &state);
        if (!writer->Write(state)) break;
        next = std::isfinite(next) ? next + period : now + period;
        if (next <= now) next = now + period;  // fell behind: do not burst
      }
      // Robot time is paced by the sim thread: sleep about until the next sample is due.
      const double factor =
          handle_.time_mode() == TimeMode::kFast ? sim->options().fast_max_real_time_factor : 1.0;
      const double wall = std::clamp((next - now) / factor, 2e-4, 0.05);
      std::this_thread::sleep_for(std::chrono::duration<double>(wall));
    }
    return absl::OkStatus();
  });
}

grpc::Status RobotService::GetJointState(grpc::ServerContext*, const rpb::GetJointStateRequest*,
                                         rpb::RobotState* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    FillState(*sim, 0, response);
    return absl::OkStatus();
  });
}

// --- Motion ---------------------------------------------------------------------------------

grpc::Status RobotService::ExecuteTrajectory(
    grpc::ServerContext* context, const rpb::ExecuteTrajectoryRequest* request,
    grpc::ServerWriter<rpb::ExecuteTrajectoryProgress>* writer) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(const JointTrajectory trajectory,
                          TrajectoryFromProto(request->trajectory(), sim->robot()));
    CELL_ASSIGN_OR_RETURN(const ExecutionOptions options, ExecutionOptionsFromProto(*request));
    // Bad input is reported before the robot's state is looked at.
    CELL_RETURN_IF_ERROR(ValidateTrajectory(sim->robot(), trajectory));
    if (options.feedforward && !sim->Snapshot().dynamics_model) {
      return absl::FailedPreconditionError(
          "feedforward requested, but no dynamics model is installed (SetDynamicsModel)");
    }
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    CELL_ASSIGN_OR_RETURN(const std::string id, sim->StartTrajectory(trajectory, options));
    {
      std::lock_guard<std::mutex> lock(mu_);
      trajectory_id_ = id;
    }
    const StopPredicate stop = StopOf(context);
    uint64_t sequence = 0;
    while (true) {
      CELL_ASSIGN_OR_RETURN(const std::optional<ExecutionProgress> progress,
                            sim->WaitProgress(id, sequence, stop));
      if (!progress.has_value()) {
        // The client gave up (or the sim is going down): stop the arm, write nothing more.
        sim->CancelTrajectory(id);
        if (stop()) return Interrupted(context, absl::StrCat("trajectory '", id, "' cancelled"));
        return absl::UnavailableError("the simulator is shutting down");
      }
      if (progress->done && progress->outcome == ExecutionOutcome::kCancelled &&
          progress->message == "reset") {
        // The core ends running trajectories with this message on SimControl.Reset.
        return absl::AbortedError(absl::StrCat("SimControl.Reset ended trajectory '", id, "'"));
      }
      rpb::ExecuteTrajectoryProgress message;
      ProgressToProto(*progress, &message);
      if (!writer->Write(message)) {
        sim->CancelTrajectory(id);
        return absl::CancelledError(absl::StrCat("trajectory '", id, "': the client went away"));
      }
      if (progress->done) return absl::OkStatus();
      sequence = progress->sequence;
    }
  });
}

grpc::Status RobotService::CancelTrajectory(grpc::ServerContext*,
                                            const rpb::CancelTrajectoryRequest* request,
                                            rpb::CancelTrajectoryResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const std::string& id = request->trajectory_id();
    const std::string cancelled = sim->CancelTrajectory(id);
    if (cancelled.empty() && !id.empty()) {
      // Not running: known (finished) or never issued?
      auto known = sim->WaitProgress(id, std::numeric_limits<uint64_t>::max(), [] { return true; });
      if (absl::IsNotFound(known.status())) {
        return absl::NotFoundError(
            absl::StrCat("trajectory_id '", id, "' was never issued (or is long forgotten)"));
      }
    }
    response->set_was_running(!cancelled.empty());
    response->set_trajectory_id(cancelled);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::Gripper(grpc::ServerContext* context, const rpb::GripperRequest* request,
                                   rpb::GripperResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(const GripperCommand command, GripperCommandFromProto(*request));
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    const absl::StatusOr<GripperResult> result = sim->Gripper(command, StopOf(context));
    if (!result.ok()) return MapInterrupted(result.status(), context, "gripper");
    GripperResultToProto(*result, response);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::Walk(grpc::ServerContext* context, const rpb::WalkRequest* request,
                                rpb::WalkResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const double s = request->speed_scaling();
    // Unknown stations and bad speeds are the core's to report (NOT_FOUND listing the
    // stations, INVALID_ARGUMENT); the safety status only matters for a valid request.
    const bool valid = sim->cell().FindStation(request->station_id()) != nullptr &&
                       std::isfinite(s) && s >= 0 && s <= 1;
    if (valid) CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    const absl::StatusOr<WalkResult> result = sim->Walk(request->station_id(), s, StopOf(context));
    if (!result.ok()) return MapInterrupted(result.status(), context, "walk");
    const SafetySnapshot safety = sim->Safety();
    if (result->outcome == WalkOutcome::kSafetyStop && !safety.stopped) {
      // The core ends a walk this way on SimControl.Reset (which clears the safety stop).
      return absl::AbortedError("SimControl.Reset ended the walk");
    }
    const std::string message =
        result->outcome == WalkOutcome::kArrived ? "" : std::string(safety.reason);
    WalkResultToProto(*result, message, sim->sim_time(), response);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::SetDynamicsModel(grpc::ServerContext*,
                                            const rpb::SetDynamicsModelRequest* request,
                                            rpb::SetDynamicsModelResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(auto model, DynamicsModelFromProto(*request, sim->robot()));
    const RobotSnapshot snapshot = sim->Snapshot();
    if (const std::string running = RunningTrajectory(*sim, snapshot); !running.empty()) {
      return absl::FailedPreconditionError(
          absl::StrCat("trajectory '", running, "' is running: change the model when still"));
    }
    std::lock_guard<std::mutex> lock(mu_);
    CELL_RETURN_IF_ERROR(sim->SetDynamicsModel(std::move(model)));
    response->set_previous_model_id(snapshot.dynamics_model ? dynamics_model_id_ : "");
    dynamics_model_id_ = request->has_model() ? request->model().model_id() : "";
    response->set_model_id(dynamics_model_id_);
    return absl::OkStatus();
  });
}

// Unlike SetDynamicsModel, allowed while a trajectory runs: a payload is declared right after
// the grip, and a real controller (UR set_payload) takes it at any time.
grpc::Status RobotService::SetPayload(grpc::ServerContext*, const rpb::SetPayloadRequest* request,
                                      rpb::SetPayloadResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(std::optional<Payload> payload, PayloadFromProto(*request));
    std::lock_guard<std::mutex> lock(mu_);  // the previous payload is the one this call replaced
    const std::optional<Payload> previous = sim->Snapshot().payload;
    CELL_RETURN_IF_ERROR(sim->SetPayload(std::move(payload)));
    response->set_previous_mass(previous.has_value() ? previous->mass : 0.0);
    return absl::OkStatus();
  });
}

}  // namespace cell::sim
