// cell-motion: IK, collision-free paths, Cartesian segments, time parameterization.
// Its RPCs answer UNIMPLEMENTED until the motion core lands (issue 4).
#include "cell/motion/v1/motion.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "motion",
       .description = "cell-motion: plans collision-free, time-optimal robot motions",
       .default_grpc_port = 50054,
       .default_metrics_port = 9104,
       .add_options = {},
       .create = cell::common::CreateNotBuiltYet<cell::motion::v1::MotionPlanner>()});
}
