#pragma once
// gRPC adapter of cell.sim.v1.SimControl (tests and evaluation only): Reset, GetGroundTruth,
// InjectFault, ClearFaults, SetTimeMode, SetCameraCalibration, each calling
// cell::sim::RobotSim through the SimHandle it shares with the RobotService.
//
// Thread safety: thread-safe.

#include "cell/sim/v1/sim.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "sim/grpc/robot_service.h"

namespace cell::sim {

class SimControlService final : public sim::v1::SimControl::Service {
 public:
  /// `handle` must outlive the service.
  explicit SimControlService(SimHandle* handle) : handle_(*handle) {}

  grpc::Status Reset(grpc::ServerContext* context, const sim::v1::ResetRequest* request,
                     sim::v1::ResetResponse* response) override;
  grpc::Status GetGroundTruth(grpc::ServerContext* context,
                              const sim::v1::GetGroundTruthRequest* request,
                              sim::v1::GetGroundTruthResponse* response) override;
  grpc::Status InjectFault(grpc::ServerContext* context, const sim::v1::InjectFaultRequest* request,
                           sim::v1::InjectFaultResponse* response) override;
  grpc::Status ClearFaults(grpc::ServerContext* context, const sim::v1::ClearFaultsRequest* request,
                           sim::v1::ClearFaultsResponse* response) override;
  grpc::Status SetTimeMode(grpc::ServerContext* context, const sim::v1::SetTimeModeRequest* request,
                           sim::v1::SetTimeModeResponse* response) override;
  grpc::Status SetCameraCalibration(grpc::ServerContext* context,
                                    const sim::v1::SetCameraCalibrationRequest* request,
                                    sim::v1::SetCameraCalibrationResponse* response) override;

 private:
  SimHandle& handle_;
};

}  // namespace cell::sim
