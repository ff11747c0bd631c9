#include "tools/cell-bench/cycle_report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::bench {
namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Cycle time over the run: one dot per cycle (failed ones at the bottom, red).
std::string TimePlot(const std::vector<CycleRecord>& records) {
  const double w = 720, h = 240, m = 40;
  double top = 1;
  for (const CycleRecord& r : records) top = std::max(top, r.duration_s);
  top = std::ceil(top / 5) * 5;
  std::string svg = absl::StrFormat(
      "<svg width=\"%.0f\" height=\"%.0f\" xmlns=\"http://www.w3.org/2000/svg\">"
      "<rect x=\"%.0f\" y=\"10\" width=\"%.0f\" height=\"%.0f\" fill=\"none\" stroke=\"#888\"/>",
      w, h, m, w - m - 10, h - m - 10);
  for (double y = 0; y <= top; y += top / 5) {
    const double py = h - m - (h - m - 10) * y / top;
    absl::StrAppendFormat(&svg,
                          "<text x=\"%.0f\" y=\"%.1f\" font-size=\"10\" text-anchor=\"end\">%.0f"
                          "</text><line x1=\"%.0f\" x2=\"%.0f\" y1=\"%.1f\" y2=\"%.1f\" "
                          "stroke=\"#eee\"/>",
                          m - 4, py + 3, y, m, w - 10, py, py);
  }
  const size_t n = std::max<size_t>(records.size(), 2);
  for (size_t i = 0; i < records.size(); ++i) {
    const CycleRecord& r = records[i];
    const double px = m + (w - m - 20) * static_cast<double>(i) / static_cast<double>(n - 1);
    const double py = r.success ? h - m - (h - m - 10) * r.duration_s / top : h - m - 2;
    absl::StrAppendFormat(&svg,
                          "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"><title>cycle %d: "
                          "%.1f s %s</title></circle>",
                          px, py, r.success ? "#2a7" : "#d33", r.cycle_id, r.duration_s,
                          Escape(r.reason));
  }
  absl::StrAppendFormat(&svg,
                        "<text x=\"%.0f\" y=\"%.0f\" font-size=\"11\">cycle</text>"
                        "<text x=\"4\" y=\"20\" font-size=\"11\">s</text></svg>",
                        w / 2, h - 8);
  return svg;
}

// Histogram of the succeeded cycles' times, 1 s bins.
std::string Histogram(const std::vector<CycleRecord>& records) {
  std::map<int, int> bins;
  int most = 1;
  for (const CycleRecord& r : records) {
    if (!r.success) continue;
    most = std::max(most, ++bins[static_cast<int>(std::floor(r.duration_s))]);
  }
  if (bins.empty()) return "<p>No succeeded cycle.</p>";
  const int lo = bins.begin()->first, hi = bins.rbegin()->first;
  const double w = 720, h = 200, m = 40;
  const double bw = (w - m - 10) / (hi - lo + 1);
  std::string svg = absl::StrFormat(
      "<svg width=\"%.0f\" height=\"%.0f\" xmlns=\"http://www.w3.org/2000/svg\">", w, h);
  for (int b = lo; b <= hi; ++b) {
    const int c = bins.count(b) ? bins[b] : 0;
    const double bh = (h - m - 10) * c / most;
    const double x = m + bw * (b - lo);
    absl::StrAppendFormat(&svg,
                          "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                          "fill=\"#48c\"><title>%d-%d s: %d</title></rect>"
                          "<text x=\"%.1f\" y=\"%.0f\" font-size=\"10\" "
                          "text-anchor=\"middle\">%d</text>",
                          x + 1, h - m - bh, bw - 2, bh, b, b + 1, c, x + bw / 2, h - m + 12, b);
  }
  absl::StrAppendFormat(&svg,
                        "<text x=\"%.0f\" y=\"%.0f\" font-size=\"11\">cycle time, s</text></svg>",
                        w / 2, h - 8);
  return svg;
}

}  // namespace

CycleSummary Summarize(const std::vector<CycleRecord>& records) {
  CycleSummary s;
  std::vector<double> times, compute;
  for (const CycleRecord& r : records) {
    ++s.cycles;
    if (!r.success) continue;
    ++s.succeeded;
    times.push_back(r.duration_s);
    compute.push_back(r.compute_s);
  }
  s.success_rate = s.cycles > 0 ? static_cast<double>(s.succeeded) / s.cycles : 0.0;
  s.cycle_s_p50 = Percentile(times, 0.5);
  s.cycle_s_p95 = Percentile(times, 0.95);
  s.compute_s_p50 = Percentile(compute, 0.5);
  return s;
}

void Fill(const CycleSummary& s, const std::vector<CycleRecord>& records, Report& report) {
  report.Set("cycles", s.cycles);
  report.Set("success_rate", s.success_rate);
  report.Set("cycle_s_p50", s.cycle_s_p50);
  report.Set("cycle_s_p95", s.cycle_s_p95);
  report.Set("compute_s_p50", s.compute_s_p50);
  report.Set("parts_lost", s.parts_lost);
  report.Set("parts_misplaced", s.parts_misplaced);
  report.Set("bins", s.bins);
  report.Set("bins_cleared", s.bins_cleared);
  report.Set("interventions", s.interventions);
  report.Set("recoveries", s.recoveries);
  report.Set("bin_shakes", s.bin_shakes);
  report.Set("pick_success_rate", s.picks_attempted > 0
                                      ? static_cast<double>(s.picks_succeeded) / s.picks_attempted
                                      : 0.0);
  report.Set("belief_mismatches", s.belief_mismatches);
  report.Set("robot_collisions", s.robot_collisions);
  report.Set("wall_s", s.wall_s);
  report.Set("sim_s", s.sim_s);
  nlohmann::json failures = nlohmann::json::array();
  nlohmann::json per_cycle = nlohmann::json::array();
  std::map<std::string, int> by_reason;
  for (const CycleRecord& r : records) {
    per_cycle.push_back({{"cycle", r.cycle_id},
                         {"bin", r.bin},
                         {"success", r.success},
                         {"duration_s", r.duration_s},
                         {"compute_s", r.compute_s},
                         {"pick_attempts", r.pick_attempts},
                         {"recoveries", r.recoveries},
                         {"seat_error_mm", r.seat_error_mm},
                         {"in_hand", r.in_hand}});
    if (!r.success) {
      failures.push_back({{"cycle", r.cycle_id}, {"bin", r.bin}, {"reason", r.reason}});
      ++by_reason[r.reason.substr(0, r.reason.find(':'))];
    }
  }
  report.Set("failures", failures);
  report.Set("failures_by_reason", by_reason);
  report.json()["per_cycle"] = per_cycle;
}

absl::Status WriteHtml(const std::string& path, const CycleSummary& s,
                       const std::vector<CycleRecord>& records) {
  std::ofstream out(path);
  if (!out) return absl::UnavailableError(absl::StrCat("cannot write the HTML report ", path));
  out << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>Cell run</title>"
         "<style>body{font-family:sans-serif;margin:2em;max-width:60em}td,th{padding:2px 8px;"
         "text-align:left}th{background:#eee}</style></head><body>"
         "<h1>Machine-tending cell: simulated run</h1>";
  out << absl::StrFormat(
      "<table><tr><th>cycles</th><td>%d</td></tr><tr><th>success rate</th><td>%.3f (%d of "
      "%d)</td></tr><tr><th>cycle time p50 / p95 (robot time, pick start to cycle start)</th>"
      "<td>%.1f s / %.1f s</td></tr><tr><th>compute per cycle p50 (wall)</th><td>%.2f s</td>"
      "</tr><tr><th>parts lost</th><td>%d</td></tr><tr><th>bins cleared</th><td>%d of %d</td>"
      "</tr><tr><th>recoveries / interventions by a person</th><td>%d / %d</td></tr>"
      "<tr><th>wall time / robot time</th><td>%.0f s / %.0f s</td></tr></table>",
      s.cycles, s.success_rate, s.succeeded, s.cycles, s.cycle_s_p50, s.cycle_s_p95,
      s.compute_s_p50, s.parts_lost, s.bins_cleared, s.bins, s.recoveries, s.interventions,
      s.wall_s, s.sim_s);
  out << "<h2>Cycle time over the run</h2>" << TimePlot(records);
  out << "<h2>Cycle time histogram</h2>" << Histogram(records);
  out << "<h2>Failures by reason</h2>";
  std::map<std::string, int> by_reason;
  for (const CycleRecord& r : records) {
    if (!r.success) ++by_reason[r.reason];
  }
  if (by_reason.empty()) {
    out << "<p>None.</p>";
  } else {
    out << "<table><tr><th>reason</th><th>cycles</th></tr>";
    for (const auto& [reason, n] : by_reason) {
      out << "<tr><td>" << Escape(reason) << "</td><td>" << n << "</td></tr>";
    }
    out << "</table>";
  }
  out << "</body></html>\n";
  return out ? absl::OkStatus()
             : absl::UnavailableError(absl::StrCat("writing the HTML report ", path, " failed"));
}

}  // namespace cell::bench
