// cell-robot-sim: the Bullet-simulated humanoid and workstation behind cell.robot.v1.Robot, with
// cell.sim.v1.SimControl for tests and evaluation. RPCs answer UNIMPLEMENTED until issue 3.
#include "cell/robot/v1/robot.grpc.pb.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "robot-sim",
       .description = "cell-robot-sim: simulated robot and workstation (Bullet physics, RGB-D)",
       .default_grpc_port = 50060,
       .default_metrics_port = 9107,
       .add_options = {},
       .create =
           cell::common::CreateNotBuiltYet<cell::robot::v1::Robot, cell::sim::v1::SimControl>()});
}
