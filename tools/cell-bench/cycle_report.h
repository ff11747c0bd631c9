#pragma once
// Figures and the HTML report of suite `cycle` (cycle_suite.cc): one record per cycle the
// supervisor ended, judged by the simulator's truth; the summary keys of bench.md; an HTML page
// with the cycle time over the run, its histogram and the failures by reason (inline SVG, no
// scripts, readable offline).

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "tools/cell-bench/report.h"

namespace cell::bench {

struct CycleRecord {
  uint64_t cycle_id = 0;
  int bin = 0;
  bool success = false;  ///< seated in the fixture, no person needed
  std::string supervisor_result;
  std::string reason;     ///< why not a success
  double duration_s = 0;  ///< robot time, pick start to cycle start pressed
  double compute_s = 0;   ///< wall
  uint32_t pick_attempts = 0;
  uint32_t recoveries = 0;
  double seat_error_mm = 0;
  /// The part in the gripper by the simulator's truth at each step change after the pick:
  /// "WALK_TO_CNC: part-07 held, 0.4 mm / 0.2 deg from the pick", "LOAD: part-07 left the
  /// gripper during LOCATE_FIXTURE (now FLOOR)".
  std::vector<std::string> in_hand;
};

struct CycleSummary {
  long cycles = 0, succeeded = 0;
  double success_rate = 0, cycle_s_p50 = 0, cycle_s_p95 = 0, compute_s_p50 = 0;
  int parts_lost = 0, parts_misplaced = 0, bins = 0, bins_cleared = 0, interventions = 0;
  int belief_mismatches = 0, robot_collisions = 0;
  uint64_t picks_attempted = 0, picks_succeeded = 0, bin_shakes = 0, recoveries = 0;
  double wall_s = 0, sim_s = 0;
};

/// The per-cycle figures of a run (cycle time and compute over the succeeded cycles).
CycleSummary Summarize(const std::vector<CycleRecord>& records);
/// The bench.md keys and the rest into the report.
void Fill(const CycleSummary& s, const std::vector<CycleRecord>& records, Report& report);
/// The HTML report. UNAVAILABLE when the file cannot be written.
absl::Status WriteHtml(const std::string& path, const CycleSummary& s,
                       const std::vector<CycleRecord>& records);

}  // namespace cell::bench
