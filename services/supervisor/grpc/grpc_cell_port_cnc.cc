// GrpcCellPort at the cnc station: locating the fixture, loading the blank into it, unloading
// the finished part and putting it on the outfeed conveyor.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

using internal::ExecResult;
using internal::Held;
using internal::kGrasp;
using internal::kMotion;
using internal::kPerception;
using internal::kRobot;
using internal::Unary;

namespace {}  // namespace

absl::StatusOr<StepReport> GrpcCellPort::LocateFixture(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_W_base, m.BaseOrOdometry());
  (void)X_W_base;
  if (m.station != m.o.cnc_station) {
    r.ok = false;
    r.reason = absl::StrCat("the robot stands at '", m.station, "', not at the cnc station");
    return r;
  }
  CELL_RETURN_IF_ERROR(m.PingPerception(false));  // before anything moves
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  auto finish = [&]() -> absl::StatusOr<StepReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  // The fixture's tags and plate are seen only through the open door.
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse machine, m.MachineState());
  std::string notes;
  if (machine.door() != rpb::DOOR_STATE_OPEN) {
    if (machine.door_locked()) {
      r.ok = false;
      r.reason = "the fixture is not visible: the door is locked while machining runs";
      return finish();
    }
    CELL_ASSIGN_OR_RETURN(const StepReport opened, SetDoor(true, stop));
    if (!opened.ok) {
      r.ok = false;
      r.reason = absl::StrCat("the fixture is not visible: ", opened.reason);
      return finish();
    }
    notes = "opened the door to see the fixture; ";
  }
  // A held part can hide tags from the wrist camera: each configured view in turn, by the tags
  // (and the fixture's geometry on the same frame when configured).
  std::string failures;
  std::optional<ppb::LocateFixtureResponse> found;
  for (size_t v = 0; v < m.o.fixture_views.size() && !found.has_value(); ++v) {
    CELL_ASSIGN_OR_RETURN(
        const std::string view,
        m.MoveCameraTo(m.o.fixture_views[v], m.cell.fixture.X_W_fixture.translation(), stop));
    if (!view.empty()) {
      absl::StrAppend(&failures, "view ", v, ": ", view, "; ");
      continue;
    }
    CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
    CELL_ASSIGN_OR_RETURN(cpb::RgbdFrame frame, m.Capture(stop));
    ppb::LocateFixtureRequest locate;
    ppb::LocalizationInput* in = locate.mutable_input();
    *in->mutable_x_base_camera() = frame.x_base_camera();  // nominal: no hand-eye calibration
    *in->mutable_frame() = std::move(frame);
    *in->mutable_x_world_base_prior() = state.x_world_base_odometry();
    locate.set_fixture_id(m.cell.fixture.solid);
    std::vector<ppb::LocalizationMethod> methods = {ppb::LOCALIZATION_METHOD_FIDUCIALS};
    if (m.o.fixture_geometry_fallback) methods.push_back(ppb::LOCALIZATION_METHOD_GEOMETRY);
    for (const ppb::LocalizationMethod method : methods) {
      in->set_method(method);
      CELL_ASSIGN_OR_RETURN(
          const ppb::LocateFixtureResponse located,
          Unary(kPerception, "LocateFixture", *m.perception, &ppb::Perception::Stub::LocateFixture,
                locate, m.o.perception_deadline_s, stop, &m.compute_s));
      if (located.outcome() == ppb::LOCALIZATION_OUTCOME_OK) {
        found = located;
        break;
      }
      absl::StrAppend(&failures, "view ", v, " ", ppb::LocalizationMethod_Name(method), ": ",
                      ppb::LocalizationOutcome_Name(located.outcome()), ": ", located.message(),
                      "; ");
    }
  }
  if (!found.has_value()) {
    r.ok = false;
    r.reason = absl::StrCat(notes, "fixture not located: ", failures);
    return finish();
  }
  const ppb::LocateFixtureResponse& located = *found;
  CELL_ASSIGN_OR_RETURN(
      m.X_B_fixture, internal::PoseFromProto(located.x_base_fixture(), located.has_x_base_fixture(),
                                             "LocateFixture x_base_fixture"));
  CELL_ASSIGN_OR_RETURN(m.X_W_B,
                        internal::PoseFromProto(located.x_world_base(), located.has_x_world_base(),
                                                "LocateFixture x_world_base"));
  m.localized = true;
  r.reason = absl::StrCat(notes, located.message());
  return finish();
}

absl::StatusOr<StepReport> GrpcCellPort::Load(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse machine, m.MachineState());
  if (!m.held.has_value()) {
    r.ok = false;
    r.reason = "nothing held to load";
  } else if (!m.X_B_fixture.has_value()) {
    r.ok = false;
    r.reason = "the fixture is not located at this stop (LocateFixture first)";
  } else if (machine.door() != rpb::DOOR_STATE_OPEN) {
    r.ok = false;
    r.reason = "the machine's door is not open";
  } else if (machine.fixture_part_present()) {
    r.ok = false;
    r.reason = "the fixture is occupied (part-present sensor)";
  }
  if (!r.ok) return r;
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  auto finish = [&]() -> absl::StatusOr<StepReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  gpb::PlanPlacementRequest request;
  request.mutable_fixture()->set_fixture_id(m.cell.fixture.solid);
  internal::PoseToProto(*m.X_B_fixture, request.mutable_fixture()->mutable_x_base_fixture());
  CELL_ASSIGN_OR_RETURN(const gpb::PlanPlacementResponse placement, m.Placement(request, stop));
  if (placement.outcome() != gpb::PLACEMENT_OUTCOME_OK) {
    r.ok = false;
    r.reason = absl::StrCat("no placement in the fixture: ", placement.message());
    return finish();
  }
  const Held blank = *m.held;
  auto stiff = [&] {
    return m.o.insertion == InsertionMode::kStiff ||
           (m.o.insertion == InsertionMode::kAuto && !m.compliance_supported);
  };
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::string why;
    CELL_ASSIGN_OR_RETURN(
        const std::optional<mpb::MotionPlan> plan,
        m.PlanPlace(placement.placement(), stiff() ? m.o.stiff_release_height : 0.0, stop, &why));
    if (!plan.has_value()) {
      r.ok = false;
      r.reason = why;
      return finish();
    }
    CELL_ASSIGN_OR_RETURN(const ExecResult run, m.ExecutePlan(*plan, nullptr, stop));
    if (run.compliance_refused && m.o.insertion == InsertionMode::kAuto && attempt == 0) {
      // Nothing moved in the refused insert: plan again, stiff, from where the arm stands.
      m.compliance_supported = false;
      absl::StrAppend(&r.reason, run.reason, "; inserted stiffly, released ",
                      m.o.stiff_release_height * 1e3, " mm above the seat; ");
      continue;
    }
    if (!run.ok) {
      r.ok = false;
      absl::StrAppend(&r.reason, "load failed at '", run.stopped_at, "': ", run.reason);
      if (m.held.has_value() && run.stopped_at == "insert") {
        // Still holding the blank where the insertion stopped (on the pins): back out along the
        // insertion line, the part still held.
        CELL_ASSIGN_OR_RETURN(
            const std::string back,
            m.CartesianTo(internal::PoseFromProto(placement.placement().x_base_tcp_preplace(), true,
                                                  "placement x_base_tcp_preplace"),
                          m.FixtureSolids(), stop));
        absl::StrAppend(&r.reason, back.empty() ? "; backed out to the pre-place, part held"
                                                : absl::StrCat("; backing out failed: ", back));
      }
      return finish();
    }
    break;
  }
  if (!m.compliance_supported && r.reason.empty()) {
    r.reason = absl::StrFormat(
        "inserted stiffly (the robot has no compliance), released %.1f mm "
        "above the seat",
        m.o.stiff_release_height * 1e3);
  }
  m.loaded = blank;
  return finish();
}

absl::StatusOr<PickReport> GrpcCellPort::Unload(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  PickReport r;
  r.outcome = HoldOutcome::kExecutionFailed;
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse machine, m.MachineState());
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  if (m.held.has_value() || state.gripper().object_held()) {
    r.reason = "the gripper already holds a part";
  } else if (!m.X_B_fixture.has_value()) {
    r.reason = "the fixture is not located at this stop (LocateFixture first)";
  } else if (machine.door() != rpb::DOOR_STATE_OPEN) {
    r.reason = "the machine's door is not open";
  } else if (machine.clamp() != rpb::CLAMP_STATE_RELEASED) {
    r.reason = "the fixture clamp is not released";
  }
  if (!r.reason.empty()) {
    r.ok = false;
    return r;
  }
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  auto finish = [&]() -> absl::StatusOr<PickReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  const std::string type = m.loaded.has_value() ? m.loaded->part_type : m.o.part_types.front();
  const model::PartType* part = m.parts.Find(type);
  if (part == nullptr) return absl::InvalidArgumentError("part type '" + type + "' unknown");
  CELL_ASSIGN_OR_RETURN(const rpb::GripperInfo gripper, m.GripperLimits());
  // The finished part lies at its seat; the grasp it was loaded with first (it reached the
  // seat), then the part library's annotations nearest straight down.
  const Eigen::Isometry3d X_B_P = *m.X_B_fixture * part->X_fixture_P;
  struct Choice {
    Eigen::Isometry3d X_P_T;
    double width;
    double tilt;
  };
  std::vector<Choice> choices;
  if (m.loaded.has_value()) choices.push_back({m.loaded->X_T_P.inverse(), m.loaded->width, 0});
  std::vector<Choice> annotated;
  for (const model::GraspAnnotation& g : part->grasps) {
    const Eigen::Vector3d z = (X_B_P * g.X_P_tcp).linear().col(2);
    const double tilt = std::acos(std::clamp(-z.z(), -1.0, 1.0));
    if (tilt <= m.o.max_unload_tilt) annotated.push_back({g.X_P_tcp, g.width, tilt});
  }
  std::stable_sort(annotated.begin(), annotated.end(),
                   [](const Choice& a, const Choice& b) { return a.tilt < b.tilt; });
  choices.insert(choices.end(), annotated.begin(), annotated.end());
  std::string failures;
  for (const Choice& c : choices) {
    const Eigen::Isometry3d X_B_T = X_B_P * c.X_P_T;
    mpb::PlanPickRequest request;
    request.set_group(m.o.group);
    CELL_ASSIGN_OR_RETURN(const rpb::RobotState now, m.State());
    *request.mutable_start() = m.StartOf(now);
    mpb::PickGoal* goal = request.mutable_goal();
    internal::PoseToProto(X_B_T * Eigen::Translation3d(0, 0, -m.o.unload_approach),
                          goal->mutable_x_base_tcp_pregrasp());
    internal::PoseToProto(X_B_T, goal->mutable_x_base_tcp_grasp());
    internal::PoseToProto(Eigen::Translation3d(0, 0, m.o.unload_lift) * X_B_T,
                          goal->mutable_x_base_tcp_lift());
    CELL_ASSIGN_OR_RETURN(*goal->mutable_transfer_goal(), m.NamedPose(m.o.safe_pose));
    goal->set_open_width(std::min(c.width + m.o.unload_open_margin, gripper.width_max()));
    mpb::GripperCommand* close = goal->mutable_close();
    close->set_close(true);
    close->set_width(c.width);
    close->set_speed(m.o.close_speed);
    close->set_force(m.o.grip_force);
    mpb::AttachedObject* a = goal->mutable_part();
    a->set_id(internal::kHeldPartId);
    a->set_link("tcp");
    a->set_part_type(type);
    internal::PoseToProto(c.X_P_T.inverse(), a->mutable_pose());
    for (const std::string& l : m.o.finger_links) a->add_touch_links(l);
    // The part rests on the plate and the pins when the lift starts: PlanPick lets the held
    // part touch the fixture on the lift (a scene pair naming it was refused: the part is not
    // in the request's scene, only in the goal).
    CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), m.Scene());
    *request.mutable_options() = m.Planning(m.o.plan_budget_s);
    CELL_ASSIGN_OR_RETURN(const mpb::PlanPickResponse planned,
                          Unary(kMotion, "PlanPick", *m.motion, &mpb::MotionPlanner::Stub::PlanPick,
                                request, m.PlanDeadline(m.o.plan_budget_s), stop, &m.compute_s));
    const mpb::MotionPlan& plan = planned.plan();
    if (plan.outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
      absl::StrAppend(&failures, failures.empty() ? "" : "; ",
                      internal::OutcomeName(plan.outcome()), " at '", plan.failed_segment(), "'");
      continue;
    }
    Held h;
    h.part_type = type;
    h.X_T_P = c.X_P_T.inverse();
    h.width = c.width;
    CELL_ASSIGN_OR_RETURN(const ExecResult run, m.ExecutePlan(plan, &h, stop));
    r.ok = run.ok;
    r.outcome = run.outcome;
    r.reason = run.reason;
    if (run.ok) {
      CELL_ASSIGN_OR_RETURN(const rpb::RobotState after, m.State());
      if (!after.gripper().object_held()) {
        m.held.reset();
        CELL_RETURN_IF_ERROR(m.ClearPayload());
        r.ok = false;
        r.outcome = HoldOutcome::kSlipped;
        r.reason = "the gripper holds nothing after taking the part out";
      } else {
        m.loaded.reset();
      }
    }
    return finish();
  }
  r.ok = false;
  r.reason = absl::StrCat("no unload motion for any of ", choices.size(), " grasps: ", failures);
  return finish();
}

absl::StatusOr<StepReport> GrpcCellPort::PlaceOnConveyor(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse machine, m.MachineState());
  if (!m.held.has_value()) {
    r.reason = "nothing held to put on the conveyor";
  } else if (machine.conveyor().place_position_occupied()) {
    r.reason = "the conveyor's place position is occupied";
  } else if (machine.conveyor().full()) {
    r.reason = "the conveyor is full";
  }
  if (!r.reason.empty()) {
    r.ok = false;
    return r;
  }
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  auto finish = [&]() -> absl::StatusOr<StepReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_W_base, m.BaseOrOdometry());
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  CELL_ASSIGN_OR_RETURN(
      const Eigen::Isometry3d X_B_T_hold,
      internal::PoseFromProto(state.x_base_tcp(), state.has_x_base_tcp(), "robot x_base_tcp"));
  const Eigen::Isometry3d X_B_place = X_W_base.inverse() * m.ConveyorPlaceFrame();
  const double yaw0 = internal::YawClosestTo(X_B_place.linear(), m.held->X_T_P.inverse().linear(),
                                             X_B_T_hold.linear());
  std::string failures;
  for (double dyaw : {0.0, M_PI, M_PI / 2, -M_PI / 2}) {
    const Eigen::Isometry3d X_B_conveyor =
        X_B_place * Eigen::AngleAxisd(yaw0 + dyaw, Eigen::Vector3d::UnitZ());
    gpb::PlanPlacementRequest request;
    internal::PoseToProto(X_B_conveyor, request.mutable_conveyor()->mutable_x_base_conveyor());
    request.mutable_conveyor()->set_release_height(m.o.conveyor_release_height);
    CELL_ASSIGN_OR_RETURN(const gpb::PlanPlacementResponse placement, m.Placement(request, stop));
    const std::string turn = absl::StrFormat("yaw %+.0f deg", (yaw0 + dyaw) * 180 / M_PI);
    if (placement.outcome() != gpb::PLACEMENT_OUTCOME_OK) {
      absl::StrAppend(&failures, failures.empty() ? "" : "; ", turn, ": ", placement.message());
      continue;
    }
    std::string why;
    CELL_ASSIGN_OR_RETURN(const std::optional<mpb::MotionPlan> plan,
                          m.PlanPlace(placement.placement(), 0.0, stop, &why));
    if (!plan.has_value()) {
      absl::StrAppend(&failures, failures.empty() ? "" : "; ", turn, ": ", why);
      continue;
    }
    CELL_ASSIGN_OR_RETURN(ExecResult run, m.ExecutePlan(*plan, nullptr, stop));
    if (run.compliance_refused && m.o.insertion != InsertionMode::kCompliant) {
      // The belt is not touched until the release: the same motion without compliance.
      m.compliance_supported = false;
      CELL_ASSIGN_OR_RETURN(const std::optional<mpb::MotionPlan> again,
                            m.PlanPlace(placement.placement(), 0.0, stop, &why));
      if (!again.has_value()) {
        r.ok = false;
        r.reason = why;
        return finish();
      }
      CELL_ASSIGN_OR_RETURN(run, m.ExecutePlan(*again, nullptr, stop));
    }
    r.ok = run.ok;
    r.reason = run.ok ? turn : absl::StrCat("place failed at '", run.stopped_at, "': ", run.reason);
    return finish();
  }
  r.ok = false;
  r.reason = absl::StrCat("no place on the conveyor: ", failures);
  return finish();
}

}  // namespace cell::supervisor
