// cell-grasp: grasp and placement candidates, gripper collision checks, ranking.
// Its RPCs answer UNIMPLEMENTED until the grasp core lands (issue 6).
#include "cell/grasp/v1/grasp.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "grasp",
       .description = "cell-grasp: plans collision-free, reachable grasps and placements",
       .default_grpc_port = 50053,
       .default_metrics_port = 9103,
       .add_options =
           [](cell::common::ConfigSchema& s) {
             s.Address("motion_address", "127.0.0.1:50054",
                       "motion service, for reachability and IK");
           },
       .create = cell::common::CreateNotBuiltYet<cell::grasp::v1::GraspPlanner>()});
}
