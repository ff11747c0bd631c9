// Conversions of convert.h for SimControl: reset and randomization, faults, time mode,
// ground truth.
#include <cmath>
#include <map>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "sim/grpc/convert.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace spb = ::cell::sim::v1;
using internal::CheckFinite;

std::string Names(const std::vector<std::string>& names) { return absl::StrJoin(names, ", "); }

}  // namespace

// --- SimControl -----------------------------------------------------------------------------

absl::StatusOr<ResetCommand> ResetCommandFromProto(const spb::ResetRequest& request,
                                                   const RandomizationConfig& configured,
                                                   const model::PartLibrary& parts,
                                                   const model::CellDescription& cell,
                                                   RandomizationConfig* effective) {
  ResetCommand c;
  c.seed = request.seed();
  const spb::Randomization& r = request.randomization();
  if (r.preset() != spb::RANDOMIZATION_PRESET_NONE &&
      r.preset() != spb::RANDOMIZATION_PRESET_CONFIG) {
    return absl::InvalidArgumentError(
        absl::StrCat("randomization.preset = ", spb::RandomizationPreset_Name(r.preset()), " (",
                     static_cast<int>(r.preset()),
                     "): RANDOMIZATION_PRESET_NONE or RANDOMIZATION_PRESET_CONFIG required"));
  }
  c.randomize = r.preset() == spb::RANDOMIZATION_PRESET_CONFIG;
  RandomizationConfig cfg = c.randomize ? configured : NoRandomization();
  bool overridden = false;
  auto set = [&](bool has, const char* name, double value, double* target) -> absl::Status {
    if (!has) return absl::OkStatus();
    CELL_RETURN_IF_ERROR(CheckFinite(absl::StrCat("randomization.", name), value));
    if (value < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("randomization.", name, " = ", value, " must be >= 0"));
    }
    *target = value;
    overridden = true;
    return absl::OkStatus();
  };
  CELL_RETURN_IF_ERROR(set(r.has_light_temperature_min_k(), "light_temperature_min_k",
                           r.light_temperature_min_k(), &cfg.light_temperature_min_k));
  CELL_RETURN_IF_ERROR(set(r.has_light_temperature_max_k(), "light_temperature_max_k",
                           r.light_temperature_max_k(), &cfg.light_temperature_max_k));
  CELL_RETURN_IF_ERROR(set(r.has_light_intensity_min(), "light_intensity_min",
                           r.light_intensity_min(), &cfg.light_intensity_min));
  CELL_RETURN_IF_ERROR(set(r.has_light_intensity_max(), "light_intensity_max",
                           r.light_intensity_max(), &cfg.light_intensity_max));
  CELL_RETURN_IF_ERROR(set(r.has_depth_hole_scale(), "depth_hole_scale", r.depth_hole_scale(),
                           &cfg.depth_hole_scale));
  CELL_RETURN_IF_ERROR(set(r.has_floor_unevenness(), "floor_unevenness", r.floor_unevenness(),
                           &cfg.floor_unevenness));
  CELL_RETURN_IF_ERROR(set(r.has_walk_stop_error_min(), "walk_stop_error_min",
                           r.walk_stop_error_min(), &cfg.walk_stop_error_min));
  CELL_RETURN_IF_ERROR(set(r.has_walk_stop_error_max(), "walk_stop_error_max",
                           r.walk_stop_error_max(), &cfg.walk_stop_error_max));
  CELL_RETURN_IF_ERROR(set(r.has_vibration_amplitude(), "vibration_amplitude",
                           r.vibration_amplitude(), &cfg.vibration_amplitude));
  CELL_RETURN_IF_ERROR(set(r.has_vibration_decay_s(), "vibration_decay_s", r.vibration_decay_s(),
                           &cfg.vibration_decay_s));
  CELL_RETURN_IF_ERROR(set(r.has_warm_damping_increase(), "warm_damping_increase",
                           r.warm_damping_increase(), &cfg.warm_damping_increase));
  CELL_RETURN_IF_ERROR(set(r.has_camera_error_scale(), "camera_error_scale", r.camera_error_scale(),
                           &cfg.camera_error_scale));
  if (r.has_initial_joint_temperature_degc()) {
    CELL_RETURN_IF_ERROR(CheckFinite("randomization.initial_joint_temperature_degc",
                                     r.initial_joint_temperature_degc()));
    cfg.initial_joint_temperature_degc = r.initial_joint_temperature_degc();
    overridden = true;
  }
  if (r.has_oil_stains()) {
    cfg.oil_stains = r.oil_stains();
    if (!cfg.oil_stains) cfg.stain_coverage_min = cfg.stain_coverage_max = 0.0;
    overridden = true;
  }
  for (auto [name, lo, hi] :
       {std::tuple{"light_temperature", cfg.light_temperature_min_k, cfg.light_temperature_max_k},
        std::tuple{"light_intensity", cfg.light_intensity_min, cfg.light_intensity_max},
        std::tuple{"walk_stop_error", cfg.walk_stop_error_min, cfg.walk_stop_error_max}}) {
    if (lo > hi) {
      return absl::InvalidArgumentError(
          absl::StrCat("randomization.", name, " range: min ", lo, " > max ", hi));
    }
  }
  if (overridden) {
    CELL_RETURN_IF_ERROR(ValidateRandomization(cfg));
    c.overrides = cfg;
  }
  *effective = cfg;

  std::vector<std::string> known;
  for (const model::PartType& p : parts.parts()) known.push_back(p.name);
  for (int i = 0; i < request.parts_size(); ++i) {
    const spb::PartCount& p = request.parts(i);
    if (parts.Find(p.part_type()) == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("parts[", i, "].part_type '", p.part_type(),
                                                     "' is not in the part library (", Names(known),
                                                     ")"));
    }
    if (p.count() == 0 || p.count() > 60) {
      return absl::InvalidArgumentError(
          absl::StrCat("parts[", i, "].count = ", p.count(), " must lie in [1, 60]"));
    }
    c.parts.push_back({p.part_type(), static_cast<int>(p.count())});
  }
  if (!request.start_station_id().empty()) {
    if (cell.FindStation(request.start_station_id()) == nullptr) {
      std::vector<std::string> stations;
      for (const model::Station& s : cell.stations) stations.push_back(s.name);
      return absl::NotFoundError(absl::StrCat("start_station_id '", request.start_station_id(),
                                              "' is not a station (", Names(stations), ")"));
    }
    c.start_station = request.start_station_id();
  }
  return c;
}

std::string RandomizationYaml(const RandomizationConfig& c) {
  std::string out;
  auto line = [&out](const char* key, auto value) {
    absl::StrAppend(&out, key, ": ", value, "\n");
  };
  line("lights_min", c.lights_min);
  line("lights_max", c.lights_max);
  line("light_temperature_min_k", c.light_temperature_min_k);
  line("light_temperature_max_k", c.light_temperature_max_k);
  line("light_intensity_min", c.light_intensity_min);
  line("light_intensity_max", c.light_intensity_max);
  line("oil_stains", c.oil_stains ? "true" : "false");
  line("stain_coverage_min", c.stain_coverage_min);
  line("stain_coverage_max", c.stain_coverage_max);
  line("depth_hole_scale", c.depth_hole_scale);
  line("floor_unevenness", c.floor_unevenness);
  line("walk_stop_error_min", c.walk_stop_error_min);
  line("walk_stop_error_max", c.walk_stop_error_max);
  line("walk_yaw_error_max", c.walk_yaw_error_max);
  line("vibration_amplitude", c.vibration_amplitude);
  line("vibration_frequency_hz", c.vibration_frequency_hz);
  line("vibration_decay_s", c.vibration_decay_s);
  line("warm_damping_increase", c.warm_damping_increase);
  line("initial_joint_temperature_degc", c.initial_joint_temperature_degc);
  line("camera_error_scale", c.camera_error_scale);
  line("camera_focal_error", c.camera_focal_error);
  line("camera_center_error_px", c.camera_center_error_px);
  line("camera_k1", c.camera_k1);
  line("camera_mount_error_m", c.camera_mount_error_m);
  line("camera_mount_error_rad", c.camera_mount_error_rad);
  return out;
}

absl::StatusOr<FaultCommand> FaultFromProto(const spb::InjectFaultRequest& request,
                                            const model::RobotModel& robot) {
  using P = spb::InjectFaultRequest;
  FaultCommand f;
  P::ParametersCase expected = P::kNoParameters;
  switch (request.type()) {
    case spb::FAULT_TYPE_CAMERA_DROPOUT:
      f.type = FaultType::kCameraDropout;
      expected = P::kCameraDropout;
      break;
    case spb::FAULT_TYPE_DEPTH_HOLE_BURST:
      f.type = FaultType::kDepthHoleBurst;
      expected = P::kDepthHoleBurst;
      break;
    case spb::FAULT_TYPE_PART_SLIP:
      f.type = FaultType::kPartSlip;
      expected = P::kPartSlip;
      break;
    case spb::FAULT_TYPE_BASE_OFFSET:
      f.type = FaultType::kBaseOffset;
      expected = P::kBaseOffset;
      break;
    case spb::FAULT_TYPE_JOINT_OVERHEAT:
      f.type = FaultType::kJointOverheat;
      expected = P::kJointOverheat;
      break;
    case spb::FAULT_TYPE_LIGHT_CURTAIN_BREACH:
      f.type = FaultType::kLightCurtainBreach;
      break;
    case spb::FAULT_TYPE_EMERGENCY_STOP:
      f.type = FaultType::kEmergencyStop;
      break;
    case spb::FAULT_TYPE_DROPPED_HEARTBEATS:
      f.type = FaultType::kDroppedHeartbeats;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat("type = ", spb::FaultType_Name(request.type()),
                                                     " (", static_cast<int>(request.type()),
                                                     "): a fault type is required"));
  }
  const char* names[] = {"(none)",    "(none)",      "camera_dropout", "depth_hole_burst",
                         "part_slip", "base_offset", "joint_overheat", "no_parameters"};
  const P::ParametersCase given = request.parameters_case();
  const bool ok =
      given == expected || (expected == P::kNoParameters && given == P::PARAMETERS_NOT_SET);
  if (!ok) {
    return absl::InvalidArgumentError(
        absl::StrCat("parameters: ", given == P::PARAMETERS_NOT_SET ? "none given" : names[given],
                     " does not match type ", spb::FaultType_Name(request.type()), ", which takes ",
                     names[expected]));
  }
  for (auto [name, v] :
       {std::pair{"delay_s", request.delay_s()}, std::pair{"duration_s", request.duration_s()}}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(absl::StrCat(name, " = ", v, " must be finite and >= 0"));
    }
  }
  f.delay_s = request.delay_s();
  f.duration_s = request.duration_s();
  auto camera = [](const char* field, const std::string& id) -> absl::Status {
    if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ".camera_id is empty"));
    if (id != kWristCameraId) {
      return absl::NotFoundError(absl::StrCat(
          field, ".camera_id '", id, "' is not a camera of the robot (", kWristCameraId, ")"));
    }
    return absl::OkStatus();
  };
  auto frames = [](const char* field, uint32_t n) -> absl::StatusOr<int> {
    if (n > 1000000) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".frames = ", n, " is above 1e6"));
    }
    return static_cast<int>(n);
  };
  switch (given) {
    case P::kCameraDropout: {
      const spb::CameraDropout& p = request.camera_dropout();
      CELL_RETURN_IF_ERROR(camera("camera_dropout", p.camera_id()));
      CELL_ASSIGN_OR_RETURN(f.frames, frames("camera_dropout", p.frames()));
      break;
    }
    case P::kDepthHoleBurst: {
      const spb::DepthHoleBurst& p = request.depth_hole_burst();
      CELL_RETURN_IF_ERROR(camera("depth_hole_burst", p.camera_id()));
      if (!(p.hole_fraction() > 0 && p.hole_fraction() <= 1)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "depth_hole_burst.hole_fraction = ", p.hole_fraction(), " must lie in (0, 1]"));
      }
      f.magnitude = p.hole_fraction();
      CELL_ASSIGN_OR_RETURN(f.frames, frames("depth_hole_burst", p.frames()));
      break;
    }
    case P::kPartSlip: {
      const spb::PartSlip& p = request.part_slip();
      CELL_RETURN_IF_ERROR(CheckFinite("part_slip.distance", p.distance()));
      CELL_RETURN_IF_ERROR(CheckFinite("part_slip.angle", p.angle()));
      if (p.distance() < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("part_slip.distance = ", p.distance(), " must be >= 0"));
      }
      // The core weakens the grip (magnitude 0 = its default slip force) or drops the part.
      f.drop = p.drop();
      break;
    }
    case P::kBaseOffset: {
      const spb::BaseOffset& p = request.base_offset();
      CELL_RETURN_IF_ERROR(CheckFinite("base_offset.offset.x", p.offset().x()));
      CELL_RETURN_IF_ERROR(CheckFinite("base_offset.offset.y", p.offset().y()));
      CELL_RETURN_IF_ERROR(CheckFinite("base_offset.yaw", p.yaw()));
      f.offset = Eigen::Vector3d(p.offset().x(), p.offset().y(), p.yaw());  // x, y, yaw
      break;
    }
    case P::kJointOverheat: {
      const spb::JointOverheat& p = request.joint_overheat();
      if (p.joint_name().empty()) {
        return absl::InvalidArgumentError("joint_overheat.joint_name is empty");
      }
      const auto& actuated = robot.actuated_joints();
      for (size_t i = 0; i < actuated.size(); ++i) {
        if (actuated[i] == p.joint_name()) f.joint = static_cast<int>(i);
      }
      if (f.joint < 0) {
        return absl::NotFoundError(absl::StrCat("joint_overheat.joint_name '", p.joint_name(),
                                                "' is not an actuated joint (", Names(actuated),
                                                ")"));
      }
      if (!(p.temperature_degc() > 0 && p.temperature_degc() <= 150)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "joint_overheat.temperature_degc = ", p.temperature_degc(), " must lie in (0, 150]"));
      }
      f.magnitude = p.temperature_degc();
      break;
    }
    default:
      break;
  }
  return f;
}

absl::StatusOr<TimeMode> TimeModeFromProto(const spb::SetTimeModeRequest& request) {
  const double factor = request.real_time_factor();
  switch (request.mode()) {
    case spb::TIME_MODE_REAL_TIME:
      if (!(factor >= 0 && factor <= 10)) {
        return absl::InvalidArgumentError(
            absl::StrCat("real_time_factor = ", factor, " must lie in (0, 10] (0 means 1)"));
      }
      if (factor != 0 && factor != 1) {
        return absl::UnimplementedError(absl::StrCat(
            "real_time_factor = ", factor, ": the simulator paces real time at factor 1 only"));
      }
      return TimeMode::kRealTime;
    case spb::TIME_MODE_FAST:
      if (factor != 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            "real_time_factor = ", factor, " applies to TIME_MODE_REAL_TIME only (set 0)"));
      }
      return TimeMode::kFast;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "mode = ", spb::TimeMode_Name(request.mode()), " (", static_cast<int>(request.mode()),
          "): TIME_MODE_REAL_TIME or TIME_MODE_FAST required"));
  }
}

spb::TimeMode TimeModeToProto(TimeMode mode) {
  return mode == TimeMode::kFast ? spb::TIME_MODE_FAST : spb::TIME_MODE_REAL_TIME;
}

void GroundTruthToProto(const GroundTruth& g, bool machining_running,
                        const Eigen::Isometry3d& X_flange_C_true,
                        spb::GetGroundTruthResponse* out) {
  std::map<cpb::PartLocation, uint32_t> counts;
  for (const PartTruthValue& p : g.parts) {
    spb::PartTruth* t = out->add_parts();
    t->set_part_id(p.id);
    t->set_part_type(p.type);
    cpb::PartLocation location = cpb::PART_LOCATION_UNSPECIFIED;
    switch (p.location) {
      case PartLocationKind::kBin:
        location = cpb::PART_LOCATION_BIN;
        break;
      case PartLocationKind::kGripper:
        location = cpb::PART_LOCATION_GRIPPER;
        break;
      case PartLocationKind::kFixture:
        location = cpb::PART_LOCATION_FIXTURE;
        break;
      case PartLocationKind::kConveyor:
        location = cpb::PART_LOCATION_CONVEYOR;
        break;
      case PartLocationKind::kDelivered:
        location = cpb::PART_LOCATION_DELIVERED;
        break;
      case PartLocationKind::kFloor:
        location = cpb::PART_LOCATION_FLOOR;
        break;
      case PartLocationKind::kOther:
        location = cpb::PART_LOCATION_OTHER;
        break;
    }
    t->set_location(location);
    ++counts[location];
    if (p.machined) {
      t->set_stage(cpb::PART_STAGE_MACHINED);
    } else if (p.location == PartLocationKind::kFixture && machining_running) {
      t->set_stage(cpb::PART_STAGE_MACHINING);
    } else {
      t->set_stage(cpb::PART_STAGE_BLANK);
    }
    if (p.location != PartLocationKind::kDelivered) {
      PoseToProto(p.X_W_part, t->mutable_x_world_part());
    }
    if (p.location == PartLocationKind::kFixture) {
      t->set_seated(p.seated);
      t->set_seat_position_error(p.seat_position_error);
      t->set_seat_rotation_error(p.seat_rotation_error);
    }
    if (p.location == PartLocationKind::kGripper) {
      PoseToProto(p.X_tcp_part, t->mutable_x_tcp_part());
    }
  }
  for (const auto& [location, count] : counts) {
    spb::LocationCount* c = out->add_counts();
    c->set_location(location);
    c->set_count(count);
  }
  PoseToProto(g.X_W_base, out->mutable_x_world_base());
  PoseToProto(g.X_W_base_odometry, out->mutable_x_world_base_odometry());
  CameraCalibrationToProto(g.true_camera, X_flange_C_true, out->add_true_cameras());
  out->set_robot_collisions_total(g.robot_collisions);
  out->set_max_penetration(g.max_penetration);
  StampToProto(g.sim_time, out->mutable_stamp());
}

}  // namespace cell::sim
