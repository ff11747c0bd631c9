// cell-supervisor: the PackML state machine and the machine-tending cycle.
// Its RPCs answer UNIMPLEMENTED until the supervisor core lands (issue 7).
#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "supervisor",
       .description = "cell-supervisor: runs the machine-tending cycle and its recovery",
       .default_grpc_port = 50051,
       .default_metrics_port = 9101,
       .add_options =
           [](cell::common::ConfigSchema& s) {
             s.Address("robot_address", "127.0.0.1:50060", "robot (or robot-sim) service")
                 .Address("perception_address", "127.0.0.1:50052", "perception service")
                 .Address("grasp_address", "127.0.0.1:50053", "grasp planning service")
                 .Address("motion_address", "127.0.0.1:50054", "motion planning service")
                 .Address("calibration_address", "127.0.0.1:50055", "calibration service");
           },
       .create = cell::common::CreateNotBuiltYet<cell::supervisor::v1::Supervisor>()});
}
