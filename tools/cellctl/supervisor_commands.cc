#include "tools/cellctl/supervisor_commands.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "google/protobuf/util/json_util.h"
#include "services/common/grpc/client.h"

namespace cell::cellctl {
namespace {

namespace pb = cell::supervisor::v1;

std::string User(const SupervisorOptions& o) {
  if (!o.user.empty()) return o.user;
  const char* u = std::getenv("USER");
  return absl::StrCat("cellctl:", u != nullptr && *u != '\0' ? u : "unknown");
}

std::unique_ptr<pb::Supervisor::Stub> Stub(const SupervisorOptions& o) {
  return pb::Supervisor::NewStub(common::MakeChannel(o.address));
}

common::CallOptions Timeout(const SupervisorOptions& o) {
  return {.timeout = std::chrono::milliseconds(o.timeout_ms)};
}

// Prints a failed call and returns its exit code (3 unreachable, 1 otherwise).
int Failed(const SupervisorOptions& o, const absl::Status& st) {
  if (st.code() == absl::StatusCode::kUnavailable ||
      st.code() == absl::StatusCode::kDeadlineExceeded) {
    std::cerr << "cellctl: supervisor at " << o.address << " unreachable: " << st.message() << "\n";
    return 3;
  }
  std::cerr << "cellctl: " << absl::StatusCodeToString(st.code()) << ": " << st.message() << "\n";
  return 1;
}

std::string Name(const std::string& enum_name, const std::string& prefix) {
  return enum_name.rfind(prefix, 0) == 0 ? enum_name.substr(prefix.size()) : enum_name;
}
std::string StateName(pb::PackmlState s) { return Name(pb::PackmlState_Name(s), "PACKML_STATE_"); }
std::string ModeName(pb::PackmlMode m) { return Name(pb::PackmlMode_Name(m), "PACKML_MODE_"); }
std::string StepName(pb::CycleStep s) { return Name(pb::CycleStep_Name(s), "CYCLE_STEP_"); }

absl::StatusOr<pb::CellStatus> GetStatus(const SupervisorOptions& o, pb::Supervisor::Stub& stub) {
  auto r = common::Call(stub, &pb::Supervisor::Stub::GetStatus, pb::GetStatusRequest{}, Timeout(o));
  if (!r.ok()) return r.status();
  return r->status();
}

// One line for a person.
std::string Describe(const pb::Event& e) {
  std::string what;
  if (e.has_state_changed()) {
    const auto& s = e.state_changed();
    what = absl::StrCat("state ", StateName(s.previous_state()), " -> ", StateName(s.state()));
    if (s.command() != pb::PACKML_COMMAND_UNSPECIFIED) {
      absl::StrAppend(&what, " (", Name(pb::PackmlCommand_Name(s.command()), "PACKML_COMMAND_"),
                      " by ", s.user(), ")");
    }
    if (s.has_stop_reason() && !s.stop_reason().message().empty()) {
      absl::StrAppend(&what, ": ", s.stop_reason().message());
    }
  } else if (e.has_mode_changed()) {
    what = absl::StrCat("mode ", ModeName(e.mode_changed().previous_mode()), " -> ",
                        ModeName(e.mode_changed().mode()), " by ", e.mode_changed().user());
  } else if (e.has_step_changed()) {
    what = absl::StrFormat("cycle %d step %s (previous %.1f s)", e.step_changed().cycle_id(),
                           StepName(e.step_changed().step()),
                           e.step_changed().previous_step_duration_s());
  } else if (e.has_pick_result()) {
    const auto& p = e.pick_result();
    what =
        absl::StrFormat("cycle %d pick %d %s: %s", p.cycle_id(), p.attempt(),
                        Name(pb::PickResultKind_Name(p.result()), "PICK_RESULT_KIND_"), p.reason());
  } else if (e.has_cycle_result()) {
    const auto& c = e.cycle_result();
    what = absl::StrFormat("cycle %d %s in %.1f s (compute %.2f s, %d picks, %d recoveries)%s",
                           c.cycle_id(),
                           Name(pb::CycleResultKind_Name(c.result()), "CYCLE_RESULT_KIND_"),
                           c.duration_s(), c.compute_s(), c.pick_attempts(), c.recoveries(),
                           c.reason().empty() ? "" : absl::StrCat(": ", c.reason()));
  } else if (e.has_alarm()) {
    const auto& a = e.alarm();
    what = absl::StrFormat("alarm %s %s %s (%s): %s", a.alarm().alarm_id(),
                           Name(pb::AlarmTransition_Name(a.transition()), "ALARM_TRANSITION_"),
                           Name(pb::AlarmSeverity_Name(a.alarm().severity()), "ALARM_SEVERITY_"),
                           a.alarm().source(), a.alarm().message());
  } else if (e.has_recovery()) {
    const auto& r = e.recovery();
    what = absl::StrFormat("recovery %s %s %s: %s -> %s%s", r.recovery_id(),
                           Name(pb::RecoveryTier_Name(r.tier()), "RECOVERY_TIER_"),
                           Name(pb::RecoveryPhase_Name(r.phase()), "RECOVERY_PHASE_"), r.cause(),
                           r.action(),
                           r.duration_s() > 0 ? absl::StrFormat(" (%.1f s)", r.duration_s()) : "");
  } else if (e.has_status()) {
    what = absl::StrCat("status ", StateName(e.status().state()), " ", ModeName(e.status().mode()));
  }
  return absl::StrFormat("%6d %9.2f %s%s", e.sequence(), e.stamp().robot_time_s(),
                         e.gap() ? "(gap) " : "", what);
}

const std::map<std::string, pb::EventKind>& KindNames() {
  static const std::map<std::string, pb::EventKind> k = {
      {"state", pb::EVENT_KIND_STATE_CHANGED}, {"mode", pb::EVENT_KIND_MODE_CHANGED},
      {"step", pb::EVENT_KIND_STEP_CHANGED},   {"pick", pb::EVENT_KIND_PICK_RESULT},
      {"cycle", pb::EVENT_KIND_CYCLE_RESULT},  {"alarm", pb::EVENT_KIND_ALARM},
      {"recovery", pb::EVENT_KIND_RECOVERY},   {"status", pb::EVENT_KIND_STATUS}};
  return k;
}

void PrintSummary(const pb::CellStatus& s) {
  const auto& n = s.counters();
  std::printf("cell %s: %s (%s)", s.cell_id().c_str(), StateName(s.state()).c_str(),
              ModeName(s.mode()).c_str());
  if (!s.stop_reason().message().empty()) std::printf(", %s", s.stop_reason().message().c_str());
  std::printf("\n");
  if (s.cycle().cycle_id() != 0) {
    std::printf("  cycle %lu: %s, pick attempt %u, %.1f s\n",
                static_cast<unsigned long>(s.cycle().cycle_id()),
                StepName(s.cycle().step()).c_str(), s.cycle().pick_attempt(),
                s.cycle().elapsed_s());
  }
  std::printf("  cycles %lu started, %lu succeeded, %lu failed; parts processed %lu\n",
              static_cast<unsigned long>(n.cycles_started()),
              static_cast<unsigned long>(n.cycles_succeeded()),
              static_cast<unsigned long>(n.cycles_failed()),
              static_cast<unsigned long>(n.parts_processed()));
  std::printf("  picks %lu/%lu held, %lu shakes, %lu recoveries\n",
              static_cast<unsigned long>(n.picks_succeeded()),
              static_cast<unsigned long>(n.picks_attempted()),
              static_cast<unsigned long>(n.bin_shakes()),
              static_cast<unsigned long>(n.recoveries()));
  std::printf("  cycle time p50 %.1f s, p95 %.1f s, last %.1f s (compute %.2f s)\n",
              s.cycle_times().p50_s(), s.cycle_times().p95_s(), s.cycle_times().last_s(),
              s.cycle_times().last_compute_s());
  std::vector<std::string> counts;
  for (const auto& c : s.parts().counts()) {
    if (c.count() == 0) continue;
    counts.push_back(absl::StrCat(
        absl::AsciiStrToLower(Name(common::v1::PartLocation_Name(c.location()), "PART_LOCATION_")),
        " ", c.count()));
  }
  std::printf("  parts: %s; lost %u\n", absl::StrJoin(counts, ", ").c_str(),
              s.parts().parts_lost());
  for (const auto& a : s.alarms()) {
    std::printf("  alarm %s %s%s%s: %s\n", a.alarm_id().c_str(),
                Name(pb::AlarmSeverity_Name(a.severity()), "ALARM_SEVERITY_").c_str(),
                a.active() ? " active" : "", a.acknowledged() ? " acknowledged" : "",
                a.message().c_str());
  }
}

}  // namespace

int RunPackmlCommand(const SupervisorOptions& o, const std::string& command,
                     const std::string& reason) {
  pb::PackmlCommand c;
  if (!pb::PackmlCommand_Parse(absl::StrCat("PACKML_COMMAND_", absl::AsciiStrToUpper(command)),
                               &c) ||
      c == pb::PACKML_COMMAND_UNSPECIFIED) {
    std::cerr << "cellctl: '" << command << "' is not a PackML command\n";
    return 2;
  }
  pb::SendCommandRequest r;
  r.set_command(c);
  r.set_user(User(o));
  r.set_reason(reason);
  auto stub = Stub(o);
  auto out = common::Call(*stub, &pb::Supervisor::Stub::SendCommand, r, Timeout(o));
  if (!out.ok()) return Failed(o, out.status());
  std::cout << StateName(out->previous_state()) << " -> " << StateName(out->state()) << "\n";
  return 0;
}

int RunSetMode(const SupervisorOptions& o, const std::string& mode) {
  pb::PackmlMode m;
  if (!pb::PackmlMode_Parse(absl::StrCat("PACKML_MODE_", absl::AsciiStrToUpper(mode)), &m) ||
      m == pb::PACKML_MODE_UNSPECIFIED) {
    std::cerr << "cellctl: mode '" << mode << "' is not produce, maintenance or manual\n";
    return 2;
  }
  pb::SetModeRequest r;
  r.set_mode(m);
  r.set_user(User(o));
  auto stub = Stub(o);
  auto out = common::Call(*stub, &pb::Supervisor::Stub::SetMode, r, Timeout(o));
  if (!out.ok()) return Failed(o, out.status());
  std::cout << ModeName(out->previous_mode()) << " -> " << ModeName(out->mode()) << "\n";
  return 0;
}

int RunAcknowledge(const SupervisorOptions& o, const std::string& alarm_id,
                   const std::string& comment) {
  pb::AcknowledgeAlarmRequest r;
  r.set_alarm_id(alarm_id);
  r.set_user(User(o));
  r.set_comment(comment);
  auto stub = Stub(o);
  auto out = common::Call(*stub, &pb::Supervisor::Stub::AcknowledgeAlarm, r, Timeout(o));
  if (!out.ok()) return Failed(o, out.status());
  std::cout << out->alarm().alarm_id() << " acknowledged by " << out->alarm().acknowledged_by()
            << (out->alarm().active() ? " (still active)" : "") << "\n";
  return 0;
}

int RunCycles(const SupervisorOptions& o, unsigned cycles, bool until_empty, bool detach) {
  auto stub = Stub(o);
  absl::StatusOr<pb::CellStatus> s = GetStatus(o, *stub);
  if (!s.ok()) return Failed(o, s.status());
  // Watch before anything changes, so no event of the run is missed.
  grpc::ClientContext watch;
  pb::WatchEventsRequest w;
  for (auto k :
       {pb::EVENT_KIND_STATE_CHANGED, pb::EVENT_KIND_CYCLE_RESULT, pb::EVENT_KIND_STEP_CHANGED}) {
    w.add_kinds(k);
  }
  std::unique_ptr<grpc::ClientReader<pb::Event>> reader;
  if (!detach) reader = stub->WatchEvents(&watch, w);
  if (s->state() == pb::PACKML_STATE_STOPPED || s->state() == pb::PACKML_STATE_COMPLETE) {
    if (int rc = RunPackmlCommand(o, "reset", "before a run"); rc != 0) return rc;
    // RESET moves the arm to its safe pose; the run starts from IDLE.
    pb::Event e;
    bool idle = false;
    while (!detach && reader->Read(&e)) {
      if (e.has_state_changed() && e.state_changed().state() == pb::PACKML_STATE_IDLE) {
        idle = true;
        break;
      }
      if (e.has_state_changed() && e.state_changed().state() == pb::PACKML_STATE_STOPPED) break;
    }
    if (!detach && !idle) {
      std::cerr << "cellctl: RESET did not reach IDLE\n";
      return 1;
    }
  }
  pb::RunCyclesRequest r;
  r.set_cycles(cycles);
  r.set_stop_when_bin_empty(until_empty);
  r.set_user(User(o));
  auto started = common::Call(*stub, &pb::Supervisor::Stub::RunCycles, r, Timeout(o));
  if (!started.ok()) return Failed(o, started.status());
  std::cerr << "cellctl: " << started->run_id() << " started: "
            << (cycles == 0 ? std::string("until stopped") : absl::StrCat(cycles, " cycles"))
            << "\n";
  if (detach) return 0;
  unsigned done = 0, succeeded = 0;
  std::string step = "-";
  pb::Event e;
  pb::PackmlState final_state = pb::PACKML_STATE_UNSPECIFIED;
  while (reader->Read(&e)) {
    if (e.has_step_changed()) step = StepName(e.step_changed().step());
    if (e.has_cycle_result()) {
      ++done;
      succeeded += e.cycle_result().result() == pb::CYCLE_RESULT_KIND_SUCCEEDED;
      if (e.cycle_result().result() != pb::CYCLE_RESULT_KIND_SUCCEEDED) {
        std::cerr << "\n" << Describe(e) << "\n";
      }
    }
    std::fprintf(stderr, "\rcycles %u/%s, %u succeeded, step %-18s", done,
                 cycles == 0 ? "-" : absl::StrCat(cycles).c_str(), succeeded, step.c_str());
    if (e.has_state_changed()) {
      const pb::PackmlState st = e.state_changed().state();
      if (st == pb::PACKML_STATE_HELD || st == pb::PACKML_STATE_SUSPENDED) {
        std::cerr << "\n" << Describe(e) << "\n";
      }
      if (st == pb::PACKML_STATE_COMPLETE || st == pb::PACKML_STATE_STOPPED ||
          st == pb::PACKML_STATE_ABORTED) {
        final_state = st;
        break;
      }
    }
  }
  std::fprintf(stderr, "\n");
  watch.TryCancel();
  (void)reader->Finish();
  s = GetStatus(o, *stub);
  if (s.ok()) PrintSummary(*s);
  return final_state == pb::PACKML_STATE_COMPLETE ? 0 : 1;
}

int RunWatch(const SupervisorOptions& o, const std::vector<std::string>& kinds, bool json,
             int max_events) {
  pb::WatchEventsRequest w;
  w.set_send_status_first(true);
  for (const std::string& k : kinds) {
    const auto it = KindNames().find(k);
    if (it == KindNames().end()) {
      std::cerr << "cellctl: --kinds '" << k
                << "' is not one of state, mode, step, pick, cycle, alarm, recovery, status\n";
      return 2;
    }
    w.add_kinds(it->second);
  }
  auto stub = Stub(o);
  grpc::ClientContext ctx;
  auto reader = stub->WatchEvents(&ctx, w);
  pb::Event e;
  int n = 0;
  while (reader->Read(&e)) {
    if (json) {
      std::string text;
      google::protobuf::util::JsonPrintOptions p;
      (void)google::protobuf::util::MessageToJsonString(e, &text, p);
      std::cout << text << "\n";
    } else {
      std::cout << Describe(e) << "\n";
    }
    std::cout.flush();
    if (max_events > 0 && ++n >= max_events) {
      ctx.TryCancel();
      break;
    }
  }
  const grpc::Status st = reader->Finish();
  if (!st.ok() && st.error_code() != grpc::StatusCode::CANCELLED) {
    return Failed(o, common::FromGrpcStatus(st));
  }
  return 0;
}

int RunCellStatus(const SupervisorOptions& o, bool json) {
  auto stub = Stub(o);
  absl::StatusOr<pb::CellStatus> s = GetStatus(o, *stub);
  if (!s.ok()) return Failed(o, s.status());
  if (json) {
    std::string text;
    google::protobuf::util::JsonPrintOptions p;
    p.add_whitespace = true;
    (void)google::protobuf::util::MessageToJsonString(*s, &text, p);
    std::cout << text << "\n";
  } else {
    PrintSummary(*s);
  }
  return 0;
}

}  // namespace cell::cellctl
