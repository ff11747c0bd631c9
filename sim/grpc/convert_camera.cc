// Conversions of convert.h for the camera (intrinsics, RGB-D frames) and the machine IO.
#include <bit>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/grpc/convert.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
using internal::CheckFinite;

static_assert(std::endian::native == std::endian::little,
              "image payloads are little-endian and copied as they are in memory");

}  // namespace

// --- Camera ---------------------------------------------------------------------------------

absl::StatusOr<cpb::ImageEncoding> DepthEncodingFromProto(cpb::ImageEncoding e) {
  if (e == cpb::IMAGE_ENCODING_UNSPECIFIED) return cpb::IMAGE_ENCODING_DEPTH_F32_M;
  if (e == cpb::IMAGE_ENCODING_DEPTH_F32_M || e == cpb::IMAGE_ENCODING_DEPTH_U16_MM) return e;
  return absl::InvalidArgumentError(absl::StrCat(
      "depth_encoding = ", cpb::ImageEncoding_Name(e), " (", static_cast<int>(e),
      ") is not a depth encoding: IMAGE_ENCODING_DEPTH_F32_M or IMAGE_ENCODING_DEPTH_U16_MM"));
}

void IntrinsicsToProto(const CameraModel& c, cpb::CameraIntrinsics* out) {
  out->set_width(static_cast<uint32_t>(c.width));
  out->set_height(static_cast<uint32_t>(c.height));
  out->set_fx(c.fx);
  out->set_fy(c.fy);
  out->set_cx(c.cx);
  out->set_cy(c.cy);
  out->set_distortion_model(cpb::DISTORTION_MODEL_BROWN_CONRADY);
  for (double k : {c.k1, c.k2, c.p1, c.p2, c.k3}) out->add_distortion_coeffs(k);
}

absl::StatusOr<CameraModel> IntrinsicsFromProto(const cpb::CameraIntrinsics& in,
                                                const CameraModel& base, absl::string_view field) {
  CameraModel c = base;
  if (in.width() == 0 || in.height() == 0 || in.width() > 8192 || in.height() > 8192) {
    return absl::InvalidArgumentError(absl::StrCat(field, " size ", in.width(), "x", in.height(),
                                                   " must lie in [1, 8192] pixels"));
  }
  c.width = static_cast<int>(in.width());
  c.height = static_cast<int>(in.height());
  for (auto [name, v] : {std::pair{"fx", in.fx()}, std::pair{"fy", in.fy()},
                         std::pair{"cx", in.cx()}, std::pair{"cy", in.cy()}}) {
    CELL_RETURN_IF_ERROR(CheckFinite(absl::StrCat(field, ".", name), v));
  }
  if (in.fx() <= 0 || in.fy() <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".fx = ", in.fx(), ", ", field,
                                                   ".fy = ", in.fy(), ": both must be > 0"));
  }
  c.fx = in.fx();
  c.fy = in.fy();
  c.cx = in.cx();
  c.cy = in.cy();
  for (int i = 0; i < in.distortion_coeffs_size(); ++i) {
    CELL_RETURN_IF_ERROR(
        CheckFinite(absl::StrCat(field, ".distortion_coeffs[", i, "]"), in.distortion_coeffs(i)));
  }
  const int n = in.distortion_coeffs_size();
  switch (in.distortion_model()) {
    case cpb::DISTORTION_MODEL_NONE:
      if (n != 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".distortion_coeffs has ", n, " values, expected 0 for DISTORTION_MODEL_NONE"));
      }
      c.k1 = c.k2 = c.p1 = c.p2 = c.k3 = 0.0;
      break;
    case cpb::DISTORTION_MODEL_BROWN_CONRADY:
      if (n != 5) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".distortion_coeffs has ", n,
                         " values, expected 5 (k1, k2, p1, p2, k3) for BROWN_CONRADY"));
      }
      c.k1 = in.distortion_coeffs(0);
      c.k2 = in.distortion_coeffs(1);
      c.p1 = in.distortion_coeffs(2);
      c.p2 = in.distortion_coeffs(3);
      c.k3 = in.distortion_coeffs(4);
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".distortion_model = ", cpb::DistortionModel_Name(in.distortion_model()),
          ": the simulated camera takes DISTORTION_MODEL_NONE or DISTORTION_MODEL_BROWN_CONRADY"));
  }
  CELL_RETURN_IF_ERROR(c.Validate());
  return c;
}

void CameraCalibrationToProto(const CameraModel& camera, const Eigen::Isometry3d& X_flange_C,
                              cpb::CameraCalibration* out) {
  out->set_camera_id(kWristCameraId);
  IntrinsicsToProto(camera, out->mutable_intrinsics());
  out->set_mount_frame(kFlangeFrame);
  PoseToProto(X_flange_C, out->mutable_x_mount_camera());
}

void RgbdFrameToProto(const RgbdCapture& capture, const model::RobotModel& robot,
                      cpb::ImageEncoding depth_encoding, bool depth_only, uint64_t frame_id,
                      cpb::RgbdFrame* out) {
  const RgbdImage& image = capture.image;
  const size_t pixels = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  out->set_frame_id(frame_id);
  out->set_camera_id(kWristCameraId);
  if (!depth_only && image.rgb.size() == 3 * pixels) {
    cpb::Image* color = out->mutable_color();
    color->set_width(static_cast<uint32_t>(image.width));
    color->set_height(static_cast<uint32_t>(image.height));
    color->set_encoding(cpb::IMAGE_ENCODING_RGB8);
    color->set_row_step(static_cast<uint32_t>(3 * image.width));
    color->set_data(image.rgb.data(), image.rgb.size());
  }
  cpb::Image* depth = out->mutable_depth();
  depth->set_width(static_cast<uint32_t>(image.width));
  depth->set_height(static_cast<uint32_t>(image.height));
  depth->set_encoding(depth_encoding);
  if (image.depth.size() == pixels) {
    if (depth_encoding == cpb::IMAGE_ENCODING_DEPTH_U16_MM) {
      std::string data(2 * pixels, '\0');
      for (size_t i = 0; i < pixels; ++i) {
        const double units = std::round(image.depth[i] / kDepthScaleU16);
        // Holes (NaN), and depths a uint16 cannot hold, are 0.
        const uint16_t v =
            std::isfinite(units) && units >= 1 && units <= 65535 ? static_cast<uint16_t>(units) : 0;
        std::memcpy(&data[2 * i], &v, 2);
      }
      depth->set_row_step(static_cast<uint32_t>(2 * image.width));
      depth->set_depth_scale(kDepthScaleU16);
      depth->set_data(std::move(data));
    } else {
      depth->set_row_step(static_cast<uint32_t>(4 * image.width));
      depth->set_data(image.depth.data(), 4 * pixels);
    }
  }
  IntrinsicsToProto(capture.nominal_camera, out->mutable_intrinsics());
  PoseToProto(capture.X_base_C_nominal, out->mutable_x_base_camera());
  if (capture.q.size() == static_cast<int>(robot.actuated_joints().size())) {
    if (auto X_base_flange = robot.ForwardKinematics(capture.q, FlangeLink(robot));
        X_base_flange.ok()) {
      PoseToProto(*X_base_flange, out->mutable_x_base_flange());
    }
  }
  ArmJointStateToProto(robot, capture.q, Eigen::VectorXd(), Eigen::VectorXd(), Eigen::VectorXd(),
                       capture.sim_time, out->mutable_joint_state());
  StampToProto(capture.sim_time, out->mutable_stamp());
  out->set_depth_min(capture.nominal_camera.min_depth);
  out->set_depth_max(capture.nominal_camera.max_depth);
}

// --- Machine IO -----------------------------------------------------------------------------

rpb::DoorState DoorStateToProto(DoorMotion door) {
  switch (door) {
    case DoorMotion::kClosed:
      return rpb::DOOR_STATE_CLOSED;
    case DoorMotion::kOpening:
      return rpb::DOOR_STATE_OPENING;
    case DoorMotion::kOpen:
      return rpb::DOOR_STATE_OPEN;
    case DoorMotion::kClosing:
      return rpb::DOOR_STATE_CLOSING;
  }
  return rpb::DOOR_STATE_UNSPECIFIED;
}

rpb::MachiningState MachiningStateToProto(Machining machining) {
  switch (machining) {
    case Machining::kIdle:
      return rpb::MACHINING_STATE_IDLE;
    case Machining::kRunning:
      return rpb::MACHINING_STATE_RUNNING;
    case Machining::kDone:
      return rpb::MACHINING_STATE_DONE;
  }
  return rpb::MACHINING_STATE_UNSPECIFIED;
}

void ConveyorStateToProto(const MachineSnapshot& m, double belt_speed, rpb::ConveyorState* out) {
  out->set_running(m.conveyor_running);
  out->set_speed(m.conveyor_running ? belt_speed : 0.0);
  out->set_parts_on_belt(static_cast<uint32_t>(std::max(0, m.parts_on_conveyor)));
}

}  // namespace cell::sim
