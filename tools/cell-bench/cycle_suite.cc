// Suite `cycle` (bench.md): the whole cell, every service running (tools/cell up, or
// tools/cell demo which wraps this suite). The suite is the plant around the cell: it puts the
// simulator in fast time, brings a fresh bin of --parts brackets (SimControl.Reset, seed
// --seed + bin index) whenever the last one is done, asks the supervisor for the cycles
// (RESET, RunCycles with stop_when_bin_empty), and acts as the person on call: a cell HELD for
// a reason that needs a person (failed picks, a failed step, a robot fault) is acknowledged and
// unheld, and that cycle counts as a failure. Every cycle the supervisor reports SUCCEEDED is
// judged by the simulator's ground truth right then: the blank seated in the fixture within
// its tolerance. Parts lost are the ground truth's parts on the floor at the end.
//
// The camera: until calibration lands (issue 8) the true camera equals the nominal one
// (camera_error_scale 0); every other randomization is the simulator's configured one.
//
// Keys: cycles, success_rate, cycle_s_p50, cycle_s_p95 (robot time, pick start to cycle start
// pressed, succeeded cycles), compute_s_p50 (wall, perception + grasp + motion per cycle),
// parts_lost, bins_cleared, bins, interventions, recoveries, pick_success_rate, bin_shakes,
// belief_mismatches, failures [{cycle, bin, reason}], per_cycle, wall_s, sim_s.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "Eigen/Geometry"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "services/common/grpc/client.h"
#include "tools/cell-bench/cycle_report.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

namespace spb = cell::supervisor::v1;
namespace simpb = cell::sim::v1;
using Clock = std::chrono::steady_clock;

struct CycleOptions {
  long cycles = 50;
  long parts = 20;
  std::string supervisor = "127.0.0.1:50051";
  std::string sim = "127.0.0.1:50060";
  double cycle_timeout_s = 900;  // wall, per cycle
  std::string html;              // also write the HTML report here
  bool real_time = false;
};

class CycleBench {
 public:
  CycleBench(const CycleOptions& o, const CommonOptions& c)
      : o_(o),
        c_(c),
        sup_(spb::Supervisor::NewStub(common::MakeChannel(o.supervisor))),
        sim_(simpb::SimControl::NewStub(common::MakeChannel(o.sim))) {}

  int Run(Report& report);

 private:
  absl::Status Prepare();
  absl::Status NewBin(int bin);
  absl::StatusOr<spb::CellStatus> Status();
  absl::Status Command(spb::PackmlCommand c, const std::string& reason);
  absl::Status WaitForState(const std::set<spb::PackmlState>& states, double timeout_s,
                            spb::PackmlState* reached);
  // Runs one bin; returns when its run ended (COMPLETE) or the cell cannot go on.
  absl::Status RunBin(int bin, long cycles);
  void Judge(const spb::CycleResult& r, int bin);
  // At a step change: where the part the robot picked is, by the simulator's truth.
  void TrackInHand(uint64_t cycle, spb::CycleStep step);

  const CycleOptions o_;
  const CommonOptions c_;
  std::unique_ptr<spb::Supervisor::Stub> sup_;
  std::unique_ptr<simpb::SimControl::Stub> sim_;
  std::vector<CycleRecord> records_;
  std::set<uint64_t> intervened_;  // cycle ids during which a person was needed
  std::map<uint64_t, int> holds_in_cycle_;
  static constexpr int kMaxHoldsPerCycle = 3;  // then the person on call stops the run
  int interventions_ = 0;
  int mismatches_ = 0;
  int bins_ = 0, bins_cleared_ = 0, collisions_ = 0;
  double sim_s_ = 0;
  // TrackInHand's state: the part picked in this cycle, its pose in the tcp after the pick,
  // the step it was last seen held in, and the notes per cycle.
  std::string held_part_;
  Eigen::Isometry3d X_tcp_part_at_pick_ = Eigen::Isometry3d::Identity();
  std::string held_since_step_;
  std::map<uint64_t, std::vector<std::string>> in_hand_;
};

common::CallOptions Short() { return {.timeout = std::chrono::seconds(10)}; }

Eigen::Isometry3d FromPose(const common::v1::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(p.translation().x(), p.translation().y(), p.translation().z());
  X.linear() =
      Eigen::Quaterniond(p.rotation().w(), p.rotation().x(), p.rotation().y(), p.rotation().z())
          .normalized()
          .toRotationMatrix();
  return X;
}

void CycleBench::TrackInHand(uint64_t cycle, spb::CycleStep step) {
  auto truth = common::Call(*sim_, &simpb::SimControl::Stub::GetGroundTruth,
                            simpb::GetGroundTruthRequest{}, Short());
  if (!truth.ok()) return;
  const std::string step_name = spb::CycleStep_Name(step).substr(strlen("CYCLE_STEP_"));
  const simpb::PartTruth* held = nullptr;
  for (const simpb::PartTruth& p : truth->parts()) {
    if (p.location() == common::v1::PART_LOCATION_GRIPPER) held = &p;
  }
  std::vector<std::string>& notes = in_hand_[cycle];
  if (held_part_.empty()) {
    if (held == nullptr) return;
    held_part_ = held->part_id();  // just picked
    X_tcp_part_at_pick_ = FromPose(held->x_tcp_part());
    held_since_step_ = step_name;
    notes.push_back(absl::StrCat(step_name, ": ", held_part_, " picked"));
    std::fprintf(stderr, "\ncell-bench cycle: %s\n", notes.back().c_str());
    return;
  }
  const simpb::PartTruth* mine = nullptr;
  for (const simpb::PartTruth& p : truth->parts()) {
    if (p.part_id() == held_part_) mine = &p;
  }
  if (held != nullptr && held->part_id() == held_part_) {
    const Eigen::Isometry3d d = X_tcp_part_at_pick_.inverse() * FromPose(held->x_tcp_part());
    notes.push_back(absl::StrFormat("%s: %s held, %.1f mm / %.1f deg from the pick", step_name,
                                    held_part_, 1e3 * d.translation().norm(),
                                    Eigen::AngleAxisd(d.linear()).angle() * 180.0 / M_PI));
    std::fprintf(stderr, "\ncell-bench cycle: %s\n", notes.back().c_str());
    held_since_step_ = step_name;
    return;
  }
  notes.push_back(absl::StrFormat(
      "%s: %s left the gripper during %s (now %s)", step_name, held_part_, held_since_step_,
      mine != nullptr ? common::v1::PartLocation_Name(mine->location()).substr(14) : "gone"));
  std::fprintf(stderr, "\ncell-bench cycle: %s\n", notes.back().c_str());
  held_part_.clear();
}

absl::StatusOr<spb::CellStatus> CycleBench::Status() {
  auto r = common::Call(*sup_, &spb::Supervisor::Stub::GetStatus, spb::GetStatusRequest{}, Short());
  if (!r.ok()) return r.status();
  return r->status();
}

absl::Status CycleBench::Command(spb::PackmlCommand c, const std::string& reason) {
  spb::SendCommandRequest r;
  r.set_command(c);
  r.set_user("cell-bench:operator");
  r.set_reason(reason);
  return common::Call(*sup_, &spb::Supervisor::Stub::SendCommand, r, Short()).status();
}

absl::Status CycleBench::WaitForState(const std::set<spb::PackmlState>& states, double timeout_s,
                                      spb::PackmlState* reached) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < end) {
    absl::StatusOr<spb::CellStatus> s = Status();
    if (!s.ok()) return s.status();
    if (states.count(s->state()) != 0) {
      if (reached != nullptr) *reached = s->state();
      return absl::OkStatus();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return absl::DeadlineExceededError(
      absl::StrFormat("the cell did not reach the state in %.0f s", timeout_s));
}

absl::Status CycleBench::Prepare() {
  absl::StatusOr<spb::CellStatus> s = Status();
  if (!s.ok()) {
    return absl::UnavailableError(
        absl::StrCat("supervisor at ", o_.supervisor, " unreachable (", s.status().message(),
                     "): start the cell first (tools/cell up), or run tools/cell demo"));
  }
  if (!o_.real_time) {
    simpb::SetTimeModeRequest t;
    t.set_mode(simpb::TIME_MODE_FAST);
    auto r = common::Call(*sim_, &simpb::SimControl::Stub::SetTimeMode, t, Short());
    if (!r.ok()) {
      return absl::UnavailableError(
          absl::StrCat("robot-sim at ", o_.sim, ": SetTimeMode: ", r.status().message()));
    }
  }
  // From wherever the cell is to STOPPED, in PRODUCE.
  if (s->state() == spb::PACKML_STATE_ABORTED) {
    if (absl::Status st = Command(spb::PACKML_COMMAND_CLEAR, "bench start"); !st.ok()) return st;
  } else if (s->state() != spb::PACKML_STATE_STOPPED) {
    if (absl::Status st = Command(spb::PACKML_COMMAND_STOP, "bench start"); !st.ok()) return st;
  }
  if (absl::Status st = WaitForState({spb::PACKML_STATE_STOPPED}, 120, nullptr); !st.ok()) {
    return st;
  }
  spb::SetModeRequest m;
  m.set_mode(spb::PACKML_MODE_PRODUCE);
  m.set_user("cell-bench:operator");
  return common::Call(*sup_, &spb::Supervisor::Stub::SetMode, m, Short()).status();
}

absl::Status CycleBench::NewBin(int bin) {
  simpb::ResetRequest r;
  r.set_seed(c_.seed + static_cast<uint64_t>(bin));
  r.mutable_randomization()->set_preset(simpb::RANDOMIZATION_PRESET_CONFIG);
  r.mutable_randomization()->set_camera_error_scale(0.0);  // calibration: issue 8
  simpb::PartCount* p = r.add_parts();
  p->set_part_type("bracket");
  p->set_count(static_cast<uint32_t>(o_.parts));
  auto done = common::Call(*sim_, &simpb::SimControl::Stub::Reset, r,
                           {.timeout = std::chrono::seconds(120)});
  if (!done.ok()) return done.status();
  ++bins_;
  return absl::OkStatus();
}

void CycleBench::Judge(const spb::CycleResult& r, int bin) {
  // The cycle that looked into a bin with nothing left is the end of the bin, not a cycle.
  if (r.result() == spb::CYCLE_RESULT_KIND_INTERRUPTED && r.reason().rfind("bin empty", 0) == 0) {
    return;
  }
  CycleRecord rec;
  rec.cycle_id = r.cycle_id();
  rec.bin = bin;
  rec.duration_s = r.duration_s();
  rec.compute_s = r.compute_s();
  rec.pick_attempts = r.pick_attempts();
  rec.recoveries = r.recoveries();
  rec.supervisor_result = spb::CycleResultKind_Name(r.result());
  rec.in_hand = in_hand_[r.cycle_id()];
  if (r.result() != spb::CYCLE_RESULT_KIND_SUCCEEDED) {
    rec.reason = absl::StrCat(spb::CycleStep_Name(r.failed_step()), ": ", r.reason());
  } else {
    auto truth = common::Call(*sim_, &simpb::SimControl::Stub::GetGroundTruth,
                              simpb::GetGroundTruthRequest{}, Short());
    if (!truth.ok()) {
      rec.reason = absl::StrCat("ground truth: ", truth.status().message());
    } else {
      const simpb::PartTruth* in_fixture = nullptr;
      for (const simpb::PartTruth& p : truth->parts()) {
        if (p.location() == common::v1::PART_LOCATION_FIXTURE) in_fixture = &p;
      }
      if (in_fixture == nullptr) {
        rec.reason = "cycle start pressed, but no part in the fixture";
      } else if (!in_fixture->seated()) {
        rec.reason = absl::StrFormat("%s in the fixture, not seated (%.2f mm, %.2f deg)",
                                     in_fixture->part_id(), 1e3 * in_fixture->seat_position_error(),
                                     in_fixture->seat_rotation_error() * 57.29578);
      } else if (intervened_.count(r.cycle_id()) != 0) {
        rec.reason = "a person had to unhold the cell";
      } else {
        rec.success = true;
        rec.seat_error_mm = 1e3 * in_fixture->seat_position_error();
      }
    }
  }
  records_.push_back(rec);
}

absl::Status CycleBench::RunBin(int bin, long cycles) {
  if (absl::Status st = NewBin(bin); !st.ok()) return st;
  if (absl::Status st = Command(spb::PACKML_COMMAND_RESET, "new bin"); !st.ok()) return st;
  if (absl::Status st = WaitForState({spb::PACKML_STATE_IDLE}, 120, nullptr); !st.ok()) return st;

  grpc::ClientContext watch;
  spb::WatchEventsRequest w;
  for (auto k : {spb::EVENT_KIND_STATE_CHANGED, spb::EVENT_KIND_CYCLE_RESULT,
                 spb::EVENT_KIND_STEP_CHANGED}) {
    w.add_kinds(k);
  }
  auto reader = sup_->WatchEvents(&watch, w);
  spb::RunCyclesRequest r;
  r.set_cycles(static_cast<uint32_t>(cycles));
  r.set_stop_when_bin_empty(true);
  r.set_user("cell-bench:operator");
  auto started = common::Call(*sup_, &spb::Supervisor::Stub::RunCycles, r, Short());
  if (!started.ok()) return started.status();

  uint64_t current_cycle = 0;
  spb::Event e;
  absl::Status result = absl::OkStatus();
  auto deadline = Clock::now() + std::chrono::duration<double>(o_.cycle_timeout_s);
  // A watchdog cancels the stream when a cycle takes longer than the timeout.
  std::atomic<bool> finished{false};
  std::thread timer([&] {
    while (!finished) {
      if (Clock::now() > deadline) {
        watch.TryCancel();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  while (reader->Read(&e)) {
    if (e.has_step_changed()) {
      TrackInHand(e.step_changed().cycle_id(), e.step_changed().step());
      continue;
    }
    if (e.has_cycle_result()) {
      Judge(e.cycle_result(), bin);
      held_part_.clear();
      deadline = Clock::now() + std::chrono::duration<double>(o_.cycle_timeout_s);
      Progress("cycle", static_cast<long>(records_.size()), o_.cycles);
      continue;
    }
    if (!e.has_state_changed()) continue;
    const spb::StateChanged& s = e.state_changed();
    if (s.state() == spb::PACKML_STATE_EXECUTE) {
      absl::StatusOr<spb::CellStatus> st = Status();
      if (st.ok()) current_cycle = st->cycle().cycle_id();
    }
    if (s.state() == spb::PACKML_STATE_HELD) {
      // The reason came with the transition into HOLDING; the status keeps it.
      absl::StatusOr<spb::CellStatus> st = Status();
      const spb::StopReason why = st.ok() ? st->stop_reason() : spb::StopReason();
      const auto code = why.code();
      if (code == spb::STOP_REASON_CODE_SERVICE_UNAVAILABLE) continue;  // resumes by itself
      // The person on call: acknowledge, unhold; the cycle does not count as a success.
      if (st.ok()) {
        intervened_.insert(st->cycle().cycle_id() != 0 ? st->cycle().cycle_id()
                                                       : current_cycle + 1);
        for (const spb::Alarm& a : st->alarms()) {
          spb::AcknowledgeAlarmRequest ack;
          ack.set_alarm_id(a.alarm_id());
          ack.set_user("cell-bench:operator");
          (void)common::Call(*sup_, &spb::Supervisor::Stub::AcknowledgeAlarm, ack, Short());
        }
      }
      ++interventions_;
      const uint64_t held_cycle = *intervened_.rbegin();
      if (++holds_in_cycle_[held_cycle] > kMaxHoldsPerCycle) {
        // The person on call gives up: the cell stays where it is, the run ends.
        (void)Command(spb::PACKML_COMMAND_STOP, "bench: held repeatedly");
        CycleRecord rec;
        rec.cycle_id = held_cycle;
        rec.bin = bin;
        rec.reason = absl::StrCat("held ", kMaxHoldsPerCycle + 1, " times: ", why.message());
        rec.in_hand = in_hand_[held_cycle];
        records_.push_back(rec);
        result = absl::AbortedError(absl::StrCat("cycle ", held_cycle, " ", rec.reason));
        break;
      }
      std::fprintf(stderr, "\ncell-bench cycle: HELD (%s): %s; unholding\n",
                   spb::StopReasonCode_Name(code).c_str(), why.message().c_str());
      if (absl::Status u = Command(spb::PACKML_COMMAND_UNHOLD, "bench operator"); !u.ok()) {
        result = u;
        break;
      }
    }
    if (s.state() == spb::PACKML_STATE_SUSPENDED) {
      (void)Command(spb::PACKML_COMMAND_STOP, "bench: bin empty");
    }
    if (s.state() == spb::PACKML_STATE_COMPLETE || s.state() == spb::PACKML_STATE_STOPPED) break;
    if (s.state() == spb::PACKML_STATE_ABORTED) {
      result = absl::AbortedError(absl::StrCat("the cell aborted: ", s.stop_reason().message()));
      break;
    }
  }
  finished = true;
  timer.join();
  watch.TryCancel();
  (void)reader->Finish();
  if (Clock::now() > deadline) {
    return absl::DeadlineExceededError(
        absl::StrFormat("no cycle ended within %.0f s (wall)", o_.cycle_timeout_s));
  }
  // The bin's part count and the supervisor's belief against the truth.
  auto truth = common::Call(*sim_, &simpb::SimControl::Stub::GetGroundTruth,
                            simpb::GetGroundTruthRequest{}, Short());
  absl::StatusOr<spb::CellStatus> belief = Status();
  if (truth.ok()) {
    int in_bin = 0;
    for (const auto& p : truth->parts()) in_bin += p.location() == common::v1::PART_LOCATION_BIN;
    if (in_bin == 0) ++bins_cleared_;
    sim_s_ += truth->stamp().robot_time_s();
    collisions_ += static_cast<int>(truth->robot_collisions_total());
    if (belief.ok()) {
      std::map<int, int> truth_counts, belief_counts;
      for (const auto& c : truth->counts())
        truth_counts[c.location()] = static_cast<int>(c.count());
      for (const auto& c : belief->parts().counts()) {
        belief_counts[c.location()] = static_cast<int>(c.count());
      }
      for (int loc : {common::v1::PART_LOCATION_GRIPPER, common::v1::PART_LOCATION_FIXTURE}) {
        if (truth_counts[loc] != belief_counts[loc]) ++mismatches_;
      }
    }
  }
  return result;
}

int CycleBench::Run(Report& report) {
  const auto t0 = Clock::now();
  if (absl::Status st = Prepare(); !st.ok()) {
    std::fprintf(stderr, "cell-bench cycle: %s\n", std::string(st.message()).c_str());
    return st.code() == absl::StatusCode::kUnavailable ? 2 : 1;
  }
  int bin = 0;
  absl::Status failure = absl::OkStatus();
  while (static_cast<long>(records_.size()) < o_.cycles) {
    const long left = o_.cycles - static_cast<long>(records_.size());
    const size_t before = records_.size();
    failure = RunBin(bin++, std::min(left, o_.parts));
    if (!failure.ok()) break;
    if (records_.size() == before) {
      failure = absl::InternalError("a bin ended without a single cycle");
      break;
    }
  }
  std::fprintf(stderr, "\n");
  double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  CycleSummary sum = Summarize(records_);
  sum.bins = bins_;
  sum.bins_cleared = bins_cleared_;
  sum.interventions = interventions_;
  sum.belief_mismatches = mismatches_;
  sum.robot_collisions = collisions_;
  sum.wall_s = wall_s;
  sum.sim_s = sim_s_;
  auto truth = common::Call(*sim_, &simpb::SimControl::Stub::GetGroundTruth,
                            simpb::GetGroundTruthRequest{}, Short());
  if (truth.ok()) {
    for (const auto& p : truth->parts()) {
      sum.parts_lost += p.location() == common::v1::PART_LOCATION_FLOOR;
      sum.parts_misplaced += p.location() == common::v1::PART_LOCATION_OTHER;
    }
  }
  absl::StatusOr<spb::CellStatus> s = Status();
  if (s.ok()) {
    sum.picks_attempted = s->counters().picks_attempted();
    sum.picks_succeeded = s->counters().picks_succeeded();
    sum.bin_shakes = s->counters().bin_shakes();
    sum.recoveries = s->counters().recoveries();
  }
  Fill(sum, records_, report);
  report.Set("camera", "true camera = nominal (calibration assumed perfect until issue 8)");
  if (!failure.ok()) report.Set("error", std::string(failure.message()));
  if (!o_.html.empty()) {
    if (absl::Status h = WriteHtml(o_.html, sum, records_); !h.ok()) {
      std::fprintf(stderr, "cell-bench cycle: %s\n", std::string(h.message()).c_str());
      return 1;
    }
  }
  if (!failure.ok()) {
    std::fprintf(stderr, "cell-bench cycle: stopped early: %s\n",
                 std::string(failure.message()).c_str());
    return 1;
  }
  return 0;
}

}  // namespace

SuiteRun AddCycleSuite(CLI::App& suite) {
  auto o = std::make_shared<CycleOptions>();
  suite.add_option("--cycles", o->cycles, "cycles to run")->capture_default_str();
  suite.add_option("--parts", o->parts, "brackets per bin")->capture_default_str();
  suite.add_option("--supervisor", o->supervisor, "supervisor host:port")->capture_default_str();
  suite.add_option("--sim", o->sim, "robot-sim host:port (SimControl)")->capture_default_str();
  suite
      .add_option("--cycle-timeout-s", o->cycle_timeout_s,
                  "wall time after which a cycle that has not ended stops the run")
      ->capture_default_str();
  suite.add_option("--html", o->html, "also write an HTML report with plots to FILE");
  suite.add_flag("--real-time", o->real_time, "leave the simulator's time mode as it is");
  return [o](const CommonOptions& c, Report& r) {
    if (o->cycles < 1 || o->parts < 1) {
      std::fprintf(stderr, "cell-bench cycle: --cycles %ld and --parts %ld must be >= 1\n",
                   o->cycles, o->parts);
      return 2;
    }
    CycleBench bench(*o, c);
    return bench.Run(r);
  };
}

}  // namespace cell::bench
