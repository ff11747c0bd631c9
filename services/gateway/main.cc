// cell-gateway: the MES view (PackML status, counters, OEE, alarms) for OPC UA and MQTT.
// Its RPCs answer UNIMPLEMENTED until the gateway core lands (issue 9).
#include "cell/gateway/v1/gateway.grpc.pb.h"
#include "services/common/grpc/not_built_yet.h"

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "gateway",
       .description = "cell-gateway: the cell's MES view over OPC UA and its MQTT alarms",
       .default_grpc_port = 50056,
       .default_metrics_port = 9106,
       .add_options =
           [](cell::common::ConfigSchema& s) {
             s.Address("supervisor_address", "127.0.0.1:50051", "cell supervisor")
                 .String("mqtt_url", "tcp://127.0.0.1:1883", "MQTT broker URL",
                         /*allow_empty=*/false);
           },
       .create = cell::common::CreateNotBuiltYet<cell::gateway::v1::Gateway>()});
}
