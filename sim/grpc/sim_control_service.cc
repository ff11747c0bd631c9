#include "sim/grpc/sim_control_service.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/grpc/convert.h"
#include "sim/grpc/service_util.h"
#include "spdlog/spdlog.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace spb = ::cell::sim::v1;
using internal::Run;

}  // namespace

grpc::Status SimControlService::Reset(grpc::ServerContext*, const spb::ResetRequest* request,
                                      spb::ResetResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    RandomizationConfig effective;
    CELL_ASSIGN_OR_RETURN(const ResetCommand command,
                          ResetCommandFromProto(*request, handle_.configured_randomization(),
                                                sim->parts(), sim->cell(), &effective));
    CELL_ASSIGN_OR_RETURN(const ResetResult result, sim->Reset(command));
    response->set_seed(command.seed);
    response->set_parts_spawned(static_cast<uint32_t>(result.parts));
    response->set_settle_time_s(result.settle_time);
    response->set_bin_digest(absl::StrCat(absl::Hex(result.digest, absl::kZeroPad16)));
    response->set_randomization_yaml(RandomizationYaml(effective));
    StampToProto(sim->sim_time(), response->mutable_stamp());
    return absl::OkStatus();
  });
}

grpc::Status SimControlService::GetGroundTruth(grpc::ServerContext*,
                                               const spb::GetGroundTruthRequest*,
                                               spb::GetGroundTruthResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    const GroundTruth truth = sim->Truth();
    // The true mounting relative to the flange. GroundTruth has no joint state: take it right
    // after (the mounting is rigid; a moving arm makes this off by the motion in between).
    const RobotSnapshot snapshot = sim->Snapshot();
    Eigen::Isometry3d X_flange_C = Eigen::Isometry3d::Identity();
    if (auto X_base_flange = sim->robot().ForwardKinematics(snapshot.q, FlangeLink(sim->robot()));
        X_base_flange.ok()) {
      X_flange_C = X_base_flange->inverse() * truth.X_base_C_true;
    }
    GroundTruthToProto(truth, sim->Machine().machining == Machining::kRunning, X_flange_C,
                       response);
    return absl::OkStatus();
  });
}

grpc::Status SimControlService::InjectFault(grpc::ServerContext*,
                                            const spb::InjectFaultRequest* request,
                                            spb::InjectFaultResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(const FaultCommand fault, FaultFromProto(*request, sim->robot()));
    if (fault.type == FaultType::kPartSlip && !sim->Snapshot().object_held) {
      return absl::FailedPreconditionError(
          "FAULT_TYPE_PART_SLIP needs a held part: the gripper holds nothing");
    }
    const double now = sim->sim_time();
    CELL_ASSIGN_OR_RETURN(const std::string id, sim->InjectFault(fault));
    response->set_fault_id(id);
    StampToProto(now + fault.delay_s, response->mutable_starts_at());
    if (handle_.time_mode() == TimeMode::kRealTime) {
      // One sim second per wall second: the wall start is the delay from now.
      const auto wall = std::chrono::system_clock::now().time_since_epoch() +
                        std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::duration<double>(fault.delay_s));
      const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count();
      response->mutable_starts_at()->mutable_wall_time()->set_seconds(ns / 1000000000);
      response->mutable_starts_at()->mutable_wall_time()->set_nanos(
          static_cast<int32_t>(ns % 1000000000));
    } else {
      response->mutable_starts_at()->clear_wall_time();  // unknown as fast as possible
    }
    return absl::OkStatus();
  });
}

grpc::Status SimControlService::ClearFaults(grpc::ServerContext*,
                                            const spb::ClearFaultsRequest* request,
                                            spb::ClearFaultsResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(const std::vector<std::string> cleared,
                          sim->ClearFaults(request->fault_id()));
    for (const std::string& id : cleared) response->add_cleared_fault_ids(id);
    return absl::OkStatus();
  });
}

grpc::Status SimControlService::SetTimeMode(grpc::ServerContext*,
                                            const spb::SetTimeModeRequest* request,
                                            spb::SetTimeModeResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    CELL_ASSIGN_OR_RETURN(const TimeMode mode, TimeModeFromProto(*request));
    response->set_previous_mode(TimeModeToProto(handle_.time_mode()));
    sim->SetTimeMode(mode);
    handle_.set_time_mode(mode);
    response->set_mode(TimeModeToProto(mode));
    return absl::OkStatus();
  });
}

grpc::Status SimControlService::SetCameraCalibration(
    grpc::ServerContext*, const spb::SetCameraCalibrationRequest* request,
    spb::SetCameraCalibrationResponse* response) {
  return Run([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(RobotSim * sim, handle_.Get());
    if (!request->has_calibration()) return absl::InvalidArgumentError("calibration is required");
    const cpb::CameraCalibration& c = request->calibration();
    if (c.camera_id() != kWristCameraId) {
      return absl::NotFoundError(absl::StrCat("calibration.camera_id '", c.camera_id(),
                                              "' is not a camera of the robot (", kWristCameraId,
                                              ")"));
    }
    if (!c.has_intrinsics()) {
      return absl::InvalidArgumentError("calibration.intrinsics is required");
    }
    CELL_ASSIGN_OR_RETURN(const SimHandle::Camera previous, handle_.nominal_camera());
    CELL_ASSIGN_OR_RETURN(
        const CameraModel camera,
        IntrinsicsFromProto(c.intrinsics(), previous.intrinsics, "calibration.intrinsics"));
    if (camera.width != previous.intrinsics.width || camera.height != previous.intrinsics.height) {
      return absl::InvalidArgumentError(
          absl::StrCat("calibration.intrinsics size ", camera.width, "x", camera.height,
                       " differs from the sensor's ", previous.intrinsics.width, "x",
                       previous.intrinsics.height));
    }
    if (c.mount_frame() != kFlangeFrame) {
      return absl::InvalidArgumentError(absl::StrCat("calibration.mount_frame '", c.mount_frame(),
                                                     "' is not the camera's mount frame '",
                                                     kFlangeFrame, "'"));
    }
    if (!c.has_x_mount_camera()) {
      return absl::InvalidArgumentError("calibration.x_mount_camera is required");
    }
    CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_flange_C,
                          PoseFromProto(c.x_mount_camera(), "calibration.x_mount_camera"));
    // The core takes the optical frame relative to the URDF's camera_optical frame.
    const Eigen::Isometry3d X_link_C =
        FlangeToFrame(sim->robot(), "camera_optical").inverse() * X_flange_C;
    CELL_RETURN_IF_ERROR(sim->SetNominalCamera(camera, X_link_C));
    handle_.set_nominal_camera({camera, X_flange_C});
    CameraCalibrationToProto(previous.intrinsics, previous.X_flange_C,
                             response->mutable_previous());
    spdlog::info("nominal camera '{}' replaced by calibration version '{}'", c.camera_id(),
                 request->calibration_version());
    return absl::OkStatus();
  });
}

}  // namespace cell::sim
