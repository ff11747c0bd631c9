// cell-perception: RGB-D frames to part instances with 6D poses; fixture localization.
// Its RPCs answer UNIMPLEMENTED until the perception core lands (issue 5).
#include "cell/perception/v1/perception.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "perception",
       .description = "cell-perception: finds parts in the bin from their CAD model (6D pose)",
       .default_grpc_port = 50052,
       .default_metrics_port = 9102,
       .add_options = {},
       .create = cell::common::CreateNotBuiltYet<cell::perception::v1::Perception>()});
}
