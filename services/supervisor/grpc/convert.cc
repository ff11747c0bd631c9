#include "services/supervisor/grpc/convert.h"

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/time_util.h"

namespace cell::supervisor {
namespace {

using google::protobuf::util::TimeUtil;

google::protobuf::Timestamp Wall(absl::Time t) {
  return TimeUtil::NanosecondsToTimestamp(absl::ToUnixNanos(t));
}

}  // namespace

common::v1::Stamp ToProto(const Stamp& s) {
  common::v1::Stamp out;
  out.set_robot_time_s(s.robot_time_s);
  *out.mutable_wall_time() = Wall(s.wall);
  return out;
}

v1::StopReason ToProto(const StopReason& r) {
  v1::StopReason out;
  out.set_code(static_cast<v1::StopReasonCode>(r.code));
  out.set_message(r.message);
  if (r.code != StopCode::kUnspecified) *out.mutable_stamp() = ToProto(r.stamp);
  return out;
}

v1::Alarm ToProto(const Alarm& a) {
  v1::Alarm out;
  out.set_alarm_id(a.alarm_id);
  out.set_code(a.code);
  out.set_severity(static_cast<v1::AlarmSeverity>(a.severity));
  out.set_message(a.message);
  out.set_source(a.source);
  out.set_active(a.active);
  out.set_acknowledged(a.acknowledged);
  *out.mutable_raised() = ToProto(a.raised);
  if (!a.active) *out.mutable_cleared_at() = Wall(a.cleared_at);
  if (a.acknowledged) {
    *out.mutable_acknowledged_at() = Wall(a.acknowledged_at);
    out.set_acknowledged_by(a.acknowledged_by);
    out.set_acknowledgement_comment(a.acknowledgement_comment);
  }
  return out;
}

v1::CellStatus ToProto(const StatusSnapshot& s) {
  v1::CellStatus out;
  out.set_cell_id(s.cell_id);
  out.set_state(static_cast<v1::PackmlState>(s.state));
  out.set_mode(static_cast<v1::PackmlMode>(s.mode));
  *out.mutable_state_entered() = ToProto(s.state_entered);
  for (Command c : s.available_commands) {
    out.add_available_commands(static_cast<v1::PackmlCommand>(c));
  }
  *out.mutable_stop_reason() = ToProto(s.stop_reason);
  out.set_equipment_blocked(s.equipment_blocked);
  out.set_equipment_starved(s.equipment_starved);
  v1::CycleProgress* c = out.mutable_cycle();
  c->set_cycle_id(s.cycle_id);
  c->set_step(static_cast<v1::CycleStep>(s.step));
  c->set_pick_attempt(s.pick_attempt);
  c->set_part_type(s.part_type);
  c->set_elapsed_s(s.cycle_elapsed_s);
  v1::Counters* n = out.mutable_counters();
  n->set_cycles_started(s.counters.cycles_started);
  n->set_cycles_succeeded(s.counters.cycles_succeeded);
  n->set_cycles_failed(s.counters.cycles_failed);
  n->set_parts_processed(s.counters.parts_processed);
  n->set_parts_defective(s.counters.parts_defective);
  for (const auto& [type, count] : s.counters.processed_by_part_type) {
    (*n->mutable_processed_by_part_type())[type] = count;
  }
  for (const auto& [type, count] : s.counters.defective_by_part_type) {
    (*n->mutable_defective_by_part_type())[type] = count;
  }
  n->set_picks_attempted(s.counters.picks_attempted);
  n->set_picks_succeeded(s.counters.picks_succeeded);
  n->set_bin_shakes(s.counters.bin_shakes);
  n->set_recoveries(s.counters.recoveries);
  v1::CycleTimes* t = out.mutable_cycle_times();
  t->set_last_s(s.cycle_times.last_s);
  t->set_mean_s(s.cycle_times.mean_s);
  t->set_p50_s(s.cycle_times.p50_s);
  t->set_p95_s(s.cycle_times.p95_s);
  t->set_last_compute_s(s.cycle_times.last_compute_s);
  v1::PartAccounting* p = out.mutable_parts();
  for (const PartRecord& r : s.parts) {
    v1::PartBelief* b = p->add_parts();
    b->set_part_id(r.part_id);
    b->set_part_type(r.part_type);
    b->set_location(static_cast<common::v1::PartLocation>(r.location));
    b->set_stage(static_cast<common::v1::PartStage>(r.stage));
  }
  for (const auto& [location, count] : s.part_counts) {
    v1::LocationCount* lc = p->add_counts();
    lc->set_location(static_cast<common::v1::PartLocation>(location));
    lc->set_count(static_cast<uint32_t>(count));
  }
  p->set_parts_lost(static_cast<uint32_t>(s.parts_lost));
  for (const Alarm& a : s.alarms) *out.add_alarms() = ToProto(a);
  v1::RunProgress* run = out.mutable_run();
  run->set_run_id(s.run.run_id);
  run->set_cycles_requested(s.run.cycles_requested);
  run->set_cycles_done(s.run.cycles_done);
  run->set_cycles_succeeded(s.run.cycles_succeeded);
  for (const std::string& down : s.services_down) {
    v1::ServiceHealth* h = out.add_services();
    h->set_service(down);
    h->set_serving(false);
  }
  common::v1::SafetyState* safety = out.mutable_robot_safety();
  const SafetyReport& r = s.robot_safety;
  safety->set_status(r.emergency_stop ? common::v1::SAFETY_STATUS_EMERGENCY_STOP
                     : r.protective_stop || r.light_curtain || r.door_open
                         ? common::v1::SAFETY_STATUS_PROTECTIVE_STOP
                         : common::v1::SAFETY_STATUS_NORMAL);
  safety->set_message(r.message);
  safety->set_emergency_stop_pressed(r.emergency_stop);
  safety->set_light_curtain_interrupted(r.light_curtain);
  safety->set_door_interlock_open(r.door_open);
  safety->set_reset_required(r.reset_required);
  *out.mutable_stamp() = ToProto(s.stamp);
  return out;
}

v1::Event ToProto(const Event& e, const StatusSnapshot* status) {
  v1::Event out;
  out.set_sequence(e.sequence);
  *out.mutable_stamp() = ToProto(e.stamp);
  out.set_gap(e.gap);
  struct V {
    v1::Event* out;
    const StatusSnapshot* status;
    void operator()(const StateChanged& s) const {
      v1::StateChanged* m = out->mutable_state_changed();
      m->set_previous_state(static_cast<v1::PackmlState>(s.previous));
      m->set_state(static_cast<v1::PackmlState>(s.state));
      m->set_command(static_cast<v1::PackmlCommand>(s.command));
      m->set_user(s.user);
      if (s.stop_reason.code != StopCode::kUnspecified) {
        *m->mutable_stop_reason() = ToProto(s.stop_reason);
      }
    }
    void operator()(const ModeChanged& s) const {
      v1::ModeChanged* m = out->mutable_mode_changed();
      m->set_previous_mode(static_cast<v1::PackmlMode>(s.previous));
      m->set_mode(static_cast<v1::PackmlMode>(s.mode));
      m->set_user(s.user);
    }
    void operator()(const StepChanged& s) const {
      v1::StepChanged* m = out->mutable_step_changed();
      m->set_cycle_id(s.cycle_id);
      m->set_step(static_cast<v1::CycleStep>(s.step));
      m->set_previous_step_duration_s(s.previous_step_duration_s);
    }
    void operator()(const PickResult& s) const {
      v1::PickResult* m = out->mutable_pick_result();
      m->set_cycle_id(s.cycle_id);
      m->set_attempt(s.attempt);
      m->set_result(static_cast<v1::PickResultKind>(s.result));
      m->set_reason(s.reason);
      m->set_part_type(s.part_type);
      m->set_recording_id(s.recording_id);
    }
    void operator()(const CycleResult& s) const {
      v1::CycleResult* m = out->mutable_cycle_result();
      m->set_cycle_id(s.cycle_id);
      m->set_result(static_cast<v1::CycleResultKind>(s.result));
      m->set_part_type(s.part_type);
      m->set_failed_step(static_cast<v1::CycleStep>(s.failed_step));
      m->set_reason(s.reason);
      m->set_duration_s(s.duration_s);
      m->set_compute_s(s.compute_s);
      m->set_pick_attempts(s.pick_attempts);
      m->set_recoveries(s.recoveries);
      m->mutable_started()->set_robot_time_s(s.started.robot_time_s);
      m->set_recording_id(s.recording_id);
    }
    void operator()(const AlarmEvent& s) const {
      v1::AlarmEvent* m = out->mutable_alarm();
      m->set_transition(static_cast<v1::AlarmTransition>(s.transition));
      *m->mutable_alarm() = ToProto(s.alarm);
    }
    void operator()(const RecoveryEvent& s) const {
      v1::RecoveryEvent* m = out->mutable_recovery();
      m->set_recovery_id(s.recovery_id);
      m->set_tier(static_cast<v1::RecoveryTier>(s.tier));
      m->set_phase(static_cast<v1::RecoveryPhase>(s.phase));
      m->set_cause(s.cause);
      m->set_action(s.action);
      m->set_duration_s(s.duration_s);
      m->set_cycle_id(s.cycle_id);
    }
    void operator()(const StatusMarker&) const {
      if (status != nullptr) *out->mutable_status() = ToProto(*status);
    }
  };
  std::visit(V{&out, status}, e.body);
  return out;
}

absl::StatusOr<Command> CommandFromProto(int value, const char* field) {
  if (value < 1 || value > 9) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": ", value == 0 ? "PACKML_COMMAND_UNSPECIFIED" : absl::StrCat(value),
        " is not a command (RESET, START, STOP, HOLD, UNHOLD, SUSPEND, UNSUSPEND, ABORT, "
        "CLEAR)"));
  }
  return static_cast<Command>(value);
}

absl::StatusOr<Mode> ModeFromProto(int value, const char* field) {
  if (value < 1 || value > 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", value == 0 ? "PACKML_MODE_UNSPECIFIED" : absl::StrCat(value),
                     " is not a mode (PRODUCE, MAINTENANCE, MANUAL)"));
  }
  return static_cast<Mode>(value);
}

absl::StatusOr<EventKind> EventKindFromProto(int value, const char* field) {
  if (value < 1 || value > 8) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", value == 0 ? "EVENT_KIND_UNSPECIFIED" : absl::StrCat(value),
                     " is not an event kind"));
  }
  return static_cast<EventKind>(value);
}

}  // namespace cell::supervisor
