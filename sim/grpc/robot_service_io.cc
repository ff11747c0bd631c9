// RobotService: camera, machine IO, safety and heartbeat (motion and state are in
// robot_service.cc).
#include <chrono>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/grpc/convert.h"
#include "sim/grpc/robot_service.h"
#include "sim/grpc/service_util.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
using internal::CheckMayMove;
using internal::FixturePartPresent;
using internal::MapInterrupted;
using internal::Run;
using internal::StopOf;

rpb::ClampState ClampStateOf(const MachineSnapshot& m) {
  return m.clamp_closed ? rpb::CLAMP_STATE_CLAMPED : rpb::CLAMP_STATE_RELEASED;
}

}  // namespace

grpc::Status RobotService::CaptureRgbd(grpc::ServerContext*, const rpb::CaptureRgbdRequest* request,
                                       rpb::CaptureRgbdResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    if (request->camera_id() != kWristCameraId) {
      return absl::NotFoundError(absl::StrCat("camera_id '", request->camera_id(),
                                              "' is not a camera of the robot (", kWristCameraId,
                                              ")"));
    }
    CELL_ASSIGN_OR_RETURN(const cpb::ImageEncoding encoding,
                          DepthEncodingFromProto(request->depth_encoding()));
    CELL_ASSIGN_OR_RETURN(const RgbdCapture capture, sim->CaptureRgbd());
    handle_.LearnCamera(capture);
    RgbdFrameToProto(capture, sim->robot(), encoding, request->depth_only(), ++frame_counter_,
                     response->mutable_frame());
    return absl::OkStatus();
  });
}

grpc::Status RobotService::SetDoor(grpc::ServerContext* context, const rpb::SetDoorRequest* request,
                                   rpb::SetDoorResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    if (request->target() != rpb::DOOR_STATE_OPEN && request->target() != rpb::DOOR_STATE_CLOSED) {
      return absl::InvalidArgumentError(absl::StrCat(
          "target = ", rpb::DoorState_Name(request->target()), " (",
          static_cast<int>(request->target()), "): DOOR_STATE_OPEN or DOOR_STATE_CLOSED required"));
    }
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    const bool open = request->target() == rpb::DOOR_STATE_OPEN;
    const bool already = DoorStateToProto(sim->Machine().door) == request->target();
    const double t0 = sim->sim_time();
    if (absl::Status s = sim->SetDoor(open, StopOf(context)); !s.ok()) {
      return MapInterrupted(s, context, "door");
    }
    response->set_state(DoorStateToProto(sim->Machine().door));
    response->set_duration_s(already ? 0.0 : sim->sim_time() - t0);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::SetClamp(grpc::ServerContext*, const rpb::SetClampRequest* request,
                                    rpb::SetClampResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    if (request->target() != rpb::CLAMP_STATE_CLAMPED &&
        request->target() != rpb::CLAMP_STATE_RELEASED) {
      return absl::InvalidArgumentError(
          absl::StrCat("target = ", rpb::ClampState_Name(request->target()), " (",
                       static_cast<int>(request->target()),
                       "): CLAMP_STATE_CLAMPED or CLAMP_STATE_RELEASED required"));
    }
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    CELL_RETURN_IF_ERROR(sim->SetClamp(request->target() == rpb::CLAMP_STATE_CLAMPED));
    response->set_state(ClampStateOf(sim->Machine()));
    response->set_part_present(FixturePartPresent(*sim));
    return absl::OkStatus();
  });
}

grpc::Status RobotService::PressCycleStart(grpc::ServerContext*, const rpb::PressCycleStartRequest*,
                                           rpb::PressCycleStartResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    CELL_RETURN_IF_ERROR(sim->PressCycleStart());
    response->set_machining(MachiningStateToProto(sim->Machine().machining));
    response->set_expected_duration_s(sim->options().machine.machining_time_s);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::SetConveyor(grpc::ServerContext*, const rpb::SetConveyorRequest* request,
                                       rpb::SetConveyorResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    CELL_RETURN_IF_ERROR(sim->SetConveyor(request->running()));
    ConveyorStateToProto(sim->Machine(), sim->options().machine.conveyor_speed,
                         response->mutable_conveyor());
    return absl::OkStatus();
  });
}

grpc::Status RobotService::ShakeBin(grpc::ServerContext* context,
                                    const rpb::ShakeBinRequest* request,
                                    rpb::ShakeBinResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    ShakeParams params;
    if (request->amplitude_m() != 0.0) params.amplitude_m = request->amplitude_m();
    if (request->frequency_hz() != 0.0) params.frequency_hz = request->frequency_hz();
    if (request->duration_s() != 0.0) params.duration_s = request->duration_s();
    CELL_RETURN_IF_ERROR(ValidateShake(params));
    CELL_RETURN_IF_ERROR(CheckMayMove(*sim));
    absl::StatusOr<RobotSim::ShakeResult> shook = sim->ShakeBin(params, StopOf(context));
    if (!shook.ok()) return MapInterrupted(shook.status(), context, "bin shake");
    response->set_shake_s(shook->shake_s);
    response->set_settle_s(shook->settle_s);
    response->set_settled(shook->settled);
    return absl::OkStatus();
  });
}

grpc::Status RobotService::GetMachineState(grpc::ServerContext*, const rpb::GetMachineStateRequest*,
                                           rpb::GetMachineStateResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const MachineSnapshot m = sim->Machine();
    const bool running = m.machining == Machining::kRunning;
    response->set_door(DoorStateToProto(m.door));
    response->set_door_locked(running);
    response->set_clamp(ClampStateOf(m));
    response->set_fixture_part_present(FixturePartPresent(*sim));
    response->set_machining(MachiningStateToProto(m.machining));
    response->set_machining_elapsed_s(
        running ? sim->options().machine.machining_time_s - m.machining_remaining_s : 0.0);
    response->set_machining_remaining_s(running ? m.machining_remaining_s : 0.0);
    response->set_machining_cycles_total(
        static_cast<uint64_t>(std::max(0, m.cycles_started - (running ? 1 : 0))));
    ConveyorStateToProto(m, sim->options().machine.conveyor_speed, response->mutable_conveyor());
    response->set_bin_present(true);  // the simulated bin never leaves the loading table
    StampToProto(sim->sim_time(), response->mutable_stamp());
    return absl::OkStatus();
  });
}

grpc::Status RobotService::GetSafetyState(grpc::ServerContext*, const rpb::GetSafetyStateRequest*,
                                          rpb::GetSafetyStateResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const RobotSnapshot s = sim->Snapshot();
    SafetyStateToProto(s.safety, s.sim_time, response->mutable_safety());
    return absl::OkStatus();
  });
}

grpc::Status RobotService::ResetSafety(grpc::ServerContext*, const rpb::ResetSafetyRequest* request,
                                       rpb::ResetSafetyResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_RETURN_IF_ERROR(sim->ResetSafety(request->operator_id()));
    const RobotSnapshot s = sim->Snapshot();
    SafetyStateToProto(s.safety, s.sim_time, response->mutable_safety());
    return absl::OkStatus();
  });
}

grpc::Status RobotService::Heartbeat(
    grpc::ServerContext*,
    grpc::ServerReaderWriter<rpb::HeartbeatResponse, rpb::HeartbeatRequest>* stream) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    bool expected = false;
    if (!heartbeat_open_.compare_exchange_strong(expected, true)) {
      return absl::FailedPreconditionError(
          "another heartbeat stream is open: one supervisor feeds the watchdog at a time");
    }
    struct Close {
      std::atomic<bool>& open;
      ~Close() { open = false; }
    } close{heartbeat_open_};
    const double timeout_s =
        std::chrono::duration<double>(sim->options().heartbeat_timeout).count();
    rpb::HeartbeatRequest request;
    // A stream that ends (or breaks) without `disarm` simply stops beating: the watchdog
    // trips by itself after its timeout.
    while (stream->Read(&request)) {
      if (request.client_id().empty()) {
        return absl::InvalidArgumentError("client_id is empty: name the heartbeat's sender");
      }
      if (request.disarm()) {
        sim->DisarmWatchdog();
      } else {
        sim->Heartbeat(request.client_id());
      }
      // Without the simulation's lock: the sender waits for this answer before its next beat.
      double sim_time = 0.0;
      const SafetySnapshot safety = sim->PublishedSafety(&sim_time);
      rpb::HeartbeatResponse response;
      response.set_sequence(request.sequence());
      response.set_watchdog(safety.watchdog_tripped ? rpb::WATCHDOG_STATE_TRIPPED
                            : safety.watchdog_armed ? rpb::WATCHDOG_STATE_ARMED
                                                    : rpb::WATCHDOG_STATE_DISARMED);
      response.set_timeout_s(timeout_s);
      response.set_safety_status(SafetyStatusOf(safety));
      StampToProto(sim_time, response.mutable_stamp());
      if (!stream->Write(response)) break;
    }
    return absl::OkStatus();
  });
}

}  // namespace cell::sim
