// cell-calibration: camera intrinsics, hand-eye, joint dynamics, calibration store.
// Its RPCs answer UNIMPLEMENTED until the calibration core lands (issue 8).
#include "cell/calibration/v1/calibration.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "calibration",
       .description = "cell-calibration: intrinsics, hand-eye and joint-dynamics calibration",
       .default_grpc_port = 50055,
       .default_metrics_port = 9105,
       .add_options = {},
       .create = cell::common::CreateNotBuiltYet<cell::calibration::v1::Calibration>()});
}
