#pragma once
// Test fixture of the perception service tests: the service with the repo's part library
// (bracket preloaded, model cache in a fresh temporary folder) behind a real loopback server
// (CellServer on 127.0.0.1:0), shared by every test of the suite, and helpers that build frames
// and requests. Frames of the simulator come from cell::sim::RobotSim in-process (fixed seed,
// arm teleported to "bin_view").
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cell/perception/v1/perception.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "prometheus/text_serializer.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/perception/grpc/perception_service.h"

namespace cell::perception::test {

namespace cpb = ::cell::common::v1;
namespace ppb = ::cell::perception::v1;
using common::Call;
using ::testing::HasSubstr;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string Root() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

/// A fresh folder under the system temp dir, removed by the caller.
inline std::string FreshDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    absl::StrCat("cell-perception-", name, "-", getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// A service with its own library, segmenter and server.
struct Served {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<model::PartLibrary> parts;
  std::unique_ptr<ModelLibrary> library;
  std::unique_ptr<Segmenter> segmenter;
  std::unique_ptr<model::CellDescription> cell;
  std::unique_ptr<Localizer> localizer;
  std::unique_ptr<PerceptionService> service;
  common::ServerMetrics server_metrics{registry};
  common::ProcessInfo info;
  std::unique_ptr<common::CellServer> server;
  std::unique_ptr<ppb::Perception::Stub> stub;
  std::string cache_dir;
  bool owns_cache_dir = true;
  std::string error;  // why setting up failed

  /// Builds everything but preloading. `limits` for the frame size limit; `shared_cache_dir`
  /// another world's model cache (kept), else a fresh one (removed at the end); `with_cell`:
  /// the repo's cell description for localization (else none).
  void Start(const std::string& name, ConvertLimits limits = {},
             const std::string& shared_cache_dir = "", bool with_cell = false) {
    auto loaded = model::PartLibrary::Load(Root() + "/sim/assets/parts");
    if (!loaded.ok()) {
      error = loaded.status().ToString();
      return;
    }
    parts = std::make_unique<model::PartLibrary>(std::move(*loaded));
    owns_cache_dir = shared_cache_dir.empty();
    cache_dir = owns_cache_dir ? FreshDir(name) : shared_cache_dir;
    ModelLibraryOptions options;
    options.cache_dir = cache_dir;
    library = std::make_unique<ModelLibrary>(options);
    segmenter = MakeGeometricSegmenter();
    if (with_cell) {
      auto described = model::LoadCellDescription(Root() + "/sim/assets/cell/cell.yaml");
      if (!described.ok()) {
        error = described.status().ToString();
        return;
      }
      cell = std::make_unique<model::CellDescription>(std::move(*described));
      localizer = std::make_unique<Localizer>(*cell);
    }
    PerceptionServiceOptions service_options;
    service_options.limits = limits;
    service = std::make_unique<PerceptionService>(*registry, *library, *segmenter, DetectorConfig{},
                                                  service_options, parts.get(), localizer.get());
    info.service = "perception";
    auto started = common::CellServer::Start("127.0.0.1:0",
                                             {common::Registered<ppb::Perception>(service.get())},
                                             &server_metrics, &info);
    if (!started.ok()) {
      error = started.status().ToString();
      return;
    }
    server = std::move(*started);
    stub = ppb::Perception::NewStub(common::MakeChannel(server->address()));
  }

  ~Served() {
    if (server != nullptr) server->Shutdown(std::chrono::system_clock::now());
    service.reset();
    if (owns_cache_dir && !cache_dir.empty()) std::filesystem::remove_all(cache_dir);
  }

  std::string Scrape() const { return prometheus::TextSerializer().Serialize(registry->Collect()); }
};

inline std::string Floats(const std::vector<float>& v) {
  std::string s(4 * v.size(), '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

inline void Identity(cpb::Pose* pose) { pose->mutable_rotation()->set_w(1); }

/// A small valid request: 64 x 48, a flat surface 0.5 m in front of the camera, no bin.
inline ppb::DetectPartsRequest FlatRequest(const std::string& part_type = "bracket") {
  constexpr int kW = 64, kH = 48;
  ppb::DetectPartsRequest r;
  cpb::RgbdFrame* f = r.mutable_frame();
  f->set_frame_id(7);
  cpb::Image* d = f->mutable_depth();
  d->set_width(kW);
  d->set_height(kH);
  d->set_encoding(cpb::IMAGE_ENCODING_DEPTH_F32_M);
  d->set_data(Floats(std::vector<float>(kW * kH, 0.5f)));
  cpb::CameraIntrinsics* k = f->mutable_intrinsics();
  k->set_width(kW);
  k->set_height(kH);
  k->set_fx(60);
  k->set_fy(60);
  k->set_cx(31.5);
  k->set_cy(23.5);
  k->set_distortion_model(cpb::DISTORTION_MODEL_NONE);
  Identity(r.mutable_x_base_camera());
  r.add_part_types(part_type);
  return r;
}

inline common::CallOptions Long() { return {std::chrono::milliseconds(300000)}; }

template <typename Request, typename Response>
using Method = grpc::Status (ppb::Perception::Stub::*)(grpc::ClientContext*, const Request&,
                                                       Response*);

/// Expects `request` refused with `code` and every fragment in the message.
template <typename Request, typename Response>
void ExpectRefused(ppb::Perception::Stub& stub, Method<Request, Response> method,
                   const Request& request, absl::StatusCode code,
                   const std::vector<std::string>& fragments) {
  auto response = Call(stub, method, request, Long());
  ASSERT_FALSE(response.ok()) << "accepted: " << response->ShortDebugString().substr(0, 300);
  EXPECT_EQ(response.status().code(), code) << response.status();
  for (const std::string& f : fragments) {
    EXPECT_THAT(std::string(response.status().message()), HasSubstr(f));
  }
}

/// The value of the sample `name{labels}` in Prometheus text, or -1 when absent.
inline double Sample(const std::string& text, const std::string& name_and_labels) {
  const size_t at = text.find(name_and_labels + " ");
  if (at == std::string::npos) return -1;
  return std::strtod(text.c_str() + at + name_and_labels.size() + 1, nullptr);
}

}  // namespace cell::perception::test
