// Scoring of a detection frame against the simulator's truth.
#include "tools/cell-bench/perception_score.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"

namespace cell::bench::perception_bench {
namespace {

bool Within(const perception::PoseError& e, const Tolerance& t) {
  return e.translation <= t.translation && e.rotation <= t.rotation;
}

}  // namespace

std::string FormatError(double translation_m, double rotation_rad) {
  return absl::StrFormat("%.1f mm / %.1f°", translation_m * 1e3, rotation_rad * 180.0 / M_PI);
}

SceneScore ScoreScene(const std::vector<DetectedPose>& detected, const std::vector<TruePart>& truth,
                      const PoseErrorFn& error, const Tolerance& tolerance,
                      const std::string& empty_reason) {
  SceneScore s;
  const DetectedPose* top = nullptr;
  for (const DetectedPose& d : detected) {
    if (d.rejected || d.rank <= 0) {
      ++s.rejected;
      continue;
    }
    ++s.pickable;
    if (d.rank == 1 && top == nullptr) top = &d;
  }
  if (top == nullptr) {
    s.failure = empty_reason.empty() ? "none pickable" : empty_reason;
  } else {
    s.has_top = true;
    // The matching part if any (the closest in translation among those within tolerance),
    // else the part closest in translation, for the failure text.
    double best_ok = std::numeric_limits<double>::infinity();
    double best_any = std::numeric_limits<double>::infinity();
    for (const TruePart& p : truth) {
      const perception::PoseError e = error(top->X_BP, p.X_BP);
      if (Within(e, tolerance) && e.translation < best_ok) {
        best_ok = e.translation;
        s.top_ok = true;
        s.top_translation = e.translation;
        s.top_rotation = e.rotation;
        s.top_part = p.id;
      }
      if (!s.top_ok && e.translation < best_any) {
        best_any = e.translation;
        s.top_translation = e.translation;
        s.top_rotation = e.rotation;
        s.top_part = p.id;
      }
    }
    if (truth.empty()) {
      s.failure = "top pick returned but the bin is empty";
    } else if (!s.top_ok) {
      s.failure =
          "top pick " + FormatError(s.top_translation, s.top_rotation) + " off " + s.top_part;
    }
  }
  for (const TruePart& p : truth) {
    if (p.visible_fraction < tolerance.min_visible) continue;
    ++s.visible_parts;
    bool pickable = false, any = false;
    for (const DetectedPose& d : detected) {
      if (!Within(error(d.X_BP, p.X_BP), tolerance)) continue;
      any = true;
      pickable = pickable || !(d.rejected || d.rank <= 0);
    }
    s.found += pickable;
    s.found_with_rejected += any;
  }
  return s;
}

}  // namespace cell::bench::perception_bench
