#include "tools/cellctl/detect.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "cell/perception/v1/perception.grpc.pb.h"
#include "cell/robot/v1/robot.grpc.pb.h"
#include "google/protobuf/util/json_util.h"
#include "services/common/core/config.h"
#include "services/common/grpc/client.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/overlay.h"
#include "services/perception/core/part_model.h"
#include "services/perception/grpc/convert.h"

namespace cell::cellctl {
namespace {

namespace cpb = ::cell::common::v1;
namespace ppb = ::cell::perception::v1;
namespace rpb = ::cell::robot::v1;
namespace fs = std::filesystem;

/// A file of the repository: `relative` under $CELL_SOURCE_DIR, next to the binary's
/// build/bin/.., or under the working directory, the first that exists.
std::string RepoFile(const std::string& relative) {
  std::vector<fs::path> roots;
  if (const char* dir = std::getenv("CELL_SOURCE_DIR"); dir != nullptr && *dir != '\0') {
    roots.emplace_back(dir);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) roots.push_back(exe.parent_path().parent_path().parent_path());
  roots.push_back(fs::current_path(ec));
  for (const fs::path& root : roots) {
    if (fs::exists(root / relative, ec)) return (root / relative).lexically_normal().string();
  }
  return relative;
}

std::string Rejection(ppb::InstanceRejection r) {
  std::string name = ppb::InstanceRejection_Name(r);
  const std::string prefix = "INSTANCE_REJECTION_";
  if (name.rfind(prefix, 0) == 0) name = name.substr(prefix.size());
  return name == "NONE" ? "-" : name;
}

/// Roll, pitch, yaw (rad) with R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Vector3d Rpy(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
          std::atan2(R(1, 0), R(0, 0))};
}

int Fail(const std::string& what, const absl::Status& status) {
  std::cerr << "cellctl detect: " << what << ": " << status << "\n";
  return 1;
}

void PrintTable(const ppb::DetectPartsResponse& r) {
  std::printf("%s (frame %llu): %s\n", ppb::DetectionOutcome_Name(r.outcome()).c_str(),
              static_cast<unsigned long long>(r.frame_id()), r.message().c_str());
  std::printf(
      "bin %s, valid depth %.0f %%, %.1f ms (preprocess %.1f, segmentation %.1f, "
      "pose %.1f, refine %.1f, verify %.1f)\n",
      r.bin_refined() ? "refined" : "as given", 100 * r.valid_depth_fraction(),
      1e3 * r.timings().total_s(), 1e3 * r.timings().preprocess_s(),
      1e3 * r.timings().segmentation_s(), 1e3 * r.timings().pose_s(), 1e3 * r.timings().refine_s(),
      1e3 * r.timings().verify_s());
  std::printf("%4s  %-10s %8s %8s %8s  %7s %7s %7s  %5s %5s %5s  %s\n", "RANK", "TYPE", "X_MM",
              "Y_MM", "Z_MM", "ROLL", "PITCH", "YAW", "SCORE", "VIS", "PICK", "REJECTION");
  for (const ppb::PartInstance& in : r.instances()) {
    const auto X = perception::PoseFromProto(in.x_base_part(), "x_base_part");
    const Eigen::Vector3d p =
        X.ok() ? Eigen::Vector3d(1e3 * X->translation()) : Eigen::Vector3d::Constant(NAN);
    const Eigen::Vector3d rpy = X.ok() ? Eigen::Vector3d(Rpy(X->rotation()) * 180.0 / M_PI)
                                       : Eigen::Vector3d::Constant(NAN);
    const std::string rank = in.rank() > 0 ? std::to_string(in.rank()) : "-";
    std::string rejection = Rejection(in.rejection());
    if (!in.rejection_detail().empty()) rejection += " (" + in.rejection_detail() + ")";
    std::printf("%4s  %-10s %8.1f %8.1f %8.1f  %7.1f %7.1f %7.1f  %5.2f %5.2f %5.2f  %s\n",
                rank.c_str(), in.part_type().c_str(), p.x(), p.y(), p.z(), rpy.x(), rpy.y(),
                rpy.z(), in.score(), in.visibility(), in.pickability(), rejection.c_str());
  }
}

/// Draws the instances on the frame's image and writes the PNG.
absl::Status WriteOverlay(const ppb::DetectPartsResponse& response, const cpb::RgbdFrame& frame,
                          const std::string& parts_dir, const std::string& path) {
  auto image = perception::RgbdImageFromProto(frame, "frame", int64_t{1} << 40);
  if (!image.ok()) return image.status();
  auto K = perception::IntrinsicsFromProto(frame.intrinsics(), "frame.intrinsics", image->width,
                                           image->height, "frame.depth");
  if (!K.ok()) return K.status();
  auto X_BC = perception::PoseFromProto(frame.x_base_camera(), "frame.x_base_camera");
  if (!X_BC.ok()) return X_BC.status();
  auto parts = model::PartLibrary::Load(parts_dir);
  if (!parts.ok()) return parts.status();
  std::map<std::string, std::unique_ptr<perception::PartModel>> models;
  std::vector<perception::DrawnPart> drawn;
  for (const ppb::PartInstance& in : response.instances()) {
    std::unique_ptr<perception::PartModel>& m = models[in.part_type()];
    if (m == nullptr) {
      const model::PartType* type = parts->Find(in.part_type());
      if (type == nullptr) {
        return absl::NotFoundError(absl::StrCat("part type '", in.part_type(),
                                                "' is not in the part library ", parts_dir));
      }
      auto mesh = model::LoadMesh(type->mesh_ply);
      if (!mesh.ok()) return mesh.status();
      m = std::make_unique<perception::PartModel>();
      m->part_type = in.part_type();
      m->mesh = std::move(*mesh);
      m->diameter = (type->bbox_max - type->bbox_min).norm();
    }
    auto X_BP = perception::PoseFromProto(in.x_base_part(), "x_base_part");
    if (!X_BP.ok()) return X_BP.status();
    perception::DrawnPart part;
    part.model = m.get();
    part.X_BP = *X_BP;
    part.rank = static_cast<int>(in.rank());
    part.rejected = in.rejection() != ppb::INSTANCE_REJECTION_NONE;
    char label[64];
    if (part.rejected) {
      std::snprintf(label, sizeof(label), "%s %.2f", Rejection(in.rejection()).c_str(), in.score());
    } else {
      std::snprintf(label, sizeof(label), "#%u %.2f", in.rank(), in.pickability());
    }
    part.label = label;
    drawn.push_back(part);
  }
  auto rgb = perception::DrawDetections(*image, *K, *X_BC, drawn);
  if (!rgb.ok()) return rgb.status();
  return perception::WritePng(*rgb, image->width, image->height, path);
}

}  // namespace

int RunDetect(const DetectOptions& o, const std::string& /*argv0*/) {
  for (const auto& [flag, address] :
       {std::pair{"--robot", o.robot}, std::pair{"--perception", o.perception}}) {
    if (!common::ValidateAddress(address).ok()) {
      std::cerr << "cellctl detect: " << flag << " '" << address << "' is not host:port\n";
      return 2;
    }
  }
  if (o.part_types.empty()) {
    std::cerr << "cellctl detect: --part-type needs at least one part type\n";
    return 2;
  }
  const std::string cell_path = o.cell.empty() ? RepoFile("sim/assets/cell/cell.yaml") : o.cell;
  const std::string parts_dir = o.parts_dir.empty() ? RepoFile("sim/assets/parts") : o.parts_dir;
  auto cell = model::LoadCellDescription(cell_path);
  if (!cell.ok()) return Fail(absl::StrCat("cell description ", cell_path), cell.status());

  const common::CallOptions call{std::chrono::milliseconds(o.timeout_ms)};
  auto robot = rpb::Robot::NewStub(common::MakeChannel(o.robot));
  auto state =
      common::Call(*robot, &rpb::Robot::Stub::GetJointState, rpb::GetJointStateRequest(), call);
  if (!state.ok()) return Fail(absl::StrCat("GetJointState at ", o.robot), state.status());
  if (state->station_id() != "bin") {
    std::cerr << "cellctl detect: warning: the robot stands at station '" << state->station_id()
              << "', not 'bin': the bin may be out of view\n";
  }
  auto X_W_base =
      perception::PoseFromProto(state->x_world_base_odometry(), "robot x_world_base_odometry");
  if (!X_W_base.ok()) return Fail("robot state", X_W_base.status());

  rpb::CaptureRgbdRequest capture;
  capture.set_camera_id("wrist");
  capture.set_depth_encoding(cpb::IMAGE_ENCODING_DEPTH_F32_M);
  auto frame = common::Call(*robot, &rpb::Robot::Stub::CaptureRgbd, capture, call);
  if (!frame.ok()) return Fail(absl::StrCat("CaptureRgbd at ", o.robot), frame.status());

  ppb::DetectPartsRequest request;
  *request.mutable_frame() = frame->frame();
  // Nominal camera pose of the frame: the calibrated X_base_camera comes with issue 8.
  *request.mutable_x_base_camera() = frame->frame().x_base_camera();
  for (const std::string& t : o.part_types) request.add_part_types(t);
  ppb::BinRegion* bin = request.mutable_roi()->mutable_bin();
  perception::PoseToProto(X_W_base->inverse() * cell->bin.X_W_bin, bin->mutable_x_base_bin());
  bin->mutable_inner_size()->set_x(cell->bin.inner_size.x());
  bin->mutable_inner_size()->set_y(cell->bin.inner_size.y());
  bin->mutable_inner_size()->set_z(cell->bin.inner_size.z());
  bin->set_refine(true);
  request.mutable_options()->set_include_rejected(!o.pickable_only);
  request.mutable_options()->set_omit_scene_cloud(true);
  std::cerr << "cellctl detect: X_base_camera is the frame's nominal pose (no hand-eye "
               "calibration yet, issue 8); bin ROI from "
            << cell_path << " at the odometry's base pose\n";

  auto perception = ppb::Perception::NewStub(common::MakeChannel(o.perception));
  auto response = common::Call(*perception, &ppb::Perception::Stub::DetectParts, request, call);
  if (!response.ok()) return Fail(absl::StrCat("DetectParts at ", o.perception), response.status());

  if (o.json) {
    std::string text;
    google::protobuf::util::JsonPrintOptions json;
    json.add_whitespace = true;
    json.preserve_proto_field_names = true;
    if (auto s = google::protobuf::util::MessageToJsonString(*response, &text, json); !s.ok()) {
      std::cerr << "cellctl detect: JSON: " << s.ToString() << "\n";
      return 1;
    }
    std::cout << text << "\n";
  } else {
    PrintTable(*response);
  }
  if (!o.png.empty()) {
    if (absl::Status s = WriteOverlay(*response, frame->frame(), parts_dir, o.png); !s.ok()) {
      return Fail(absl::StrCat("--png ", o.png), s);
    }
    std::cerr << "cellctl detect: wrote " << o.png << "\n";
  }
  return 0;
}

}  // namespace cell::cellctl
