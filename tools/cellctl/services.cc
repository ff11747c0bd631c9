#include "tools/cellctl/services.h"

namespace cell::cellctl {

std::vector<ServiceAddress> DefaultServices() {
  return {{"robot-sim", "127.0.0.1:50060"}, {"calibration", "127.0.0.1:50055"},
          {"motion", "127.0.0.1:50054"},    {"perception", "127.0.0.1:50052"},
          {"grasp", "127.0.0.1:50053"},     {"supervisor", "127.0.0.1:50051"},
          {"gateway", "127.0.0.1:50056"}};
}

}  // namespace cell::cellctl
