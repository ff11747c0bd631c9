#pragma once
// gRPC adapter of the simulated robot: cell.robot.v1.Robot implemented by calling
// cell::sim::RobotSim (validate, convert, call the core, convert back, map the status).
// Deadlines and cancellation enter the core as a StopPredicate built from the ServerContext.
//
// Thread safety: SimHandle and RobotService are thread-safe (gRPC calls them from many
// threads).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "Eigen/Geometry"
#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "cell/robot/v1/robot.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "sim/core/robot_sim.h"

namespace cell::sim {

/// The engine both services of cell-robot-sim call, and what the adapter knows about it that
/// the engine does not report. Empty until Attach(): the service is loading and every RPC
/// answers UNAVAILABLE.
class SimHandle {
 public:
  /// The camera as the robot reports it: intrinsics and X_flange_C, the optical frame in the
  /// flange frame.
  struct Camera {
    CameraModel intrinsics;
    Eigen::Isometry3d X_flange_C = Eigen::Isometry3d::Identity();
  };

  /// Takes the loaded engine: reads the model digest and the configured randomization.
  /// Errors leave the handle empty.
  absl::Status Attach(std::unique_ptr<RobotSim> sim);
  /// The engine; UNAVAILABLE while the service is loading.
  absl::StatusOr<RobotSim*> Get() const;
  /// The engine or null (tests).
  RobotSim* sim() const { return sim_.load(); }

  /// Valid once attached.
  const std::string& model_digest() const { return model_digest_; }
  const RandomizationConfig& configured_randomization() const { return configured_; }

  /// The nominal camera. The engine reports it with every frame only, so the first call
  /// before any capture renders one (UNAVAILABLE during a camera dropout fault).
  absl::StatusOr<Camera> nominal_camera();
  /// Records the nominal camera of a capture (every CaptureRgbd) or of a new calibration.
  void LearnCamera(const RgbdCapture& capture);
  void set_nominal_camera(const Camera& camera);
  TimeMode time_mode() const;
  void set_time_mode(TimeMode mode);

 private:
  std::unique_ptr<RobotSim> owned_;
  std::atomic<RobotSim*> sim_{nullptr};
  std::string model_digest_;        // written before sim_ is published
  RandomizationConfig configured_;  // idem
  mutable std::mutex mu_;
  std::optional<Camera> camera_ ABSL_GUARDED_BY(mu_);
  TimeMode time_mode_ ABSL_GUARDED_BY(mu_) = TimeMode::kRealTime;
};

class RobotService final : public robot::v1::Robot::Service {
 public:
  /// `handle` must outlive the service.
  explicit RobotService(SimHandle* handle) : handle_(*handle) {}

  grpc::Status GetRobotInfo(grpc::ServerContext* context,
                            const robot::v1::GetRobotInfoRequest* request,
                            robot::v1::GetRobotInfoResponse* response) override;
  grpc::Status StreamJointState(grpc::ServerContext* context,
                                const robot::v1::StreamJointStateRequest* request,
                                grpc::ServerWriter<robot::v1::RobotState>* writer) override;
  grpc::Status GetJointState(grpc::ServerContext* context,
                             const robot::v1::GetJointStateRequest* request,
                             robot::v1::RobotState* response) override;
  grpc::Status ExecuteTrajectory(
      grpc::ServerContext* context, const robot::v1::ExecuteTrajectoryRequest* request,
      grpc::ServerWriter<robot::v1::ExecuteTrajectoryProgress>* writer) override;
  grpc::Status CancelTrajectory(grpc::ServerContext* context,
                                const robot::v1::CancelTrajectoryRequest* request,
                                robot::v1::CancelTrajectoryResponse* response) override;
  grpc::Status Gripper(grpc::ServerContext* context, const robot::v1::GripperRequest* request,
                       robot::v1::GripperResponse* response) override;
  grpc::Status Walk(grpc::ServerContext* context, const robot::v1::WalkRequest* request,
                    robot::v1::WalkResponse* response) override;
  grpc::Status CaptureRgbd(grpc::ServerContext* context,
                           const robot::v1::CaptureRgbdRequest* request,
                           robot::v1::CaptureRgbdResponse* response) override;
  grpc::Status SetDoor(grpc::ServerContext* context, const robot::v1::SetDoorRequest* request,
                       robot::v1::SetDoorResponse* response) override;
  grpc::Status SetClamp(grpc::ServerContext* context, const robot::v1::SetClampRequest* request,
                        robot::v1::SetClampResponse* response) override;
  grpc::Status PressCycleStart(grpc::ServerContext* context,
                               const robot::v1::PressCycleStartRequest* request,
                               robot::v1::PressCycleStartResponse* response) override;
  grpc::Status ShakeBin(grpc::ServerContext* context, const robot::v1::ShakeBinRequest* request,
                        robot::v1::ShakeBinResponse* response) override;
  grpc::Status SetConveyor(grpc::ServerContext* context,
                           const robot::v1::SetConveyorRequest* request,
                           robot::v1::SetConveyorResponse* response) override;
  grpc::Status GetMachineState(grpc::ServerContext* context,
                               const robot::v1::GetMachineStateRequest* request,
                               robot::v1::GetMachineStateResponse* response) override;
  grpc::Status GetSafetyState(grpc::ServerContext* context,
                              const robot::v1::GetSafetyStateRequest* request,
                              robot::v1::GetSafetyStateResponse* response) override;
  grpc::Status ResetSafety(grpc::ServerContext* context,
                           const robot::v1::ResetSafetyRequest* request,
                           robot::v1::ResetSafetyResponse* response) override;
  grpc::Status Heartbeat(grpc::ServerContext* context,
                         grpc::ServerReaderWriter<robot::v1::HeartbeatResponse,
                                                  robot::v1::HeartbeatRequest>* stream) override;
  grpc::Status SetDynamicsModel(grpc::ServerContext* context,
                                const robot::v1::SetDynamicsModelRequest* request,
                                robot::v1::SetDynamicsModelResponse* response) override;
  grpc::Status SetPayload(grpc::ServerContext* context, const robot::v1::SetPayloadRequest* request,
                          robot::v1::SetPayloadResponse* response) override;

 private:
  /// Id of the trajectory running now ("" when none): the last one this adapter started, or
  /// the watchdog retreat.
  std::string RunningTrajectory(RobotSim& sim, const RobotSnapshot& snapshot);
  std::string DynamicsModelId();
  void FillState(RobotSim& sim, uint64_t sequence, robot::v1::RobotState* out);

  SimHandle& handle_;
  std::mutex mu_;
  std::string trajectory_id_ ABSL_GUARDED_BY(mu_);      ///< last started here
  std::string dynamics_model_id_ ABSL_GUARDED_BY(mu_);  ///< of the installed model
  std::atomic<bool> heartbeat_open_{false};
  std::atomic<uint64_t> frame_counter_{0};
};

}  // namespace cell::sim
