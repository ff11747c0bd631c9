#include "services/supervisor/core/alarms.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::supervisor {

Alarm AlarmTable::Raise(uint32_t code, AlarmSeverity severity, const std::string& message,
                        const std::string& source, const Stamp& stamp, bool* raised) {
  for (const Alarm& a : alarms_) {
    if (a.active && a.code == code && a.source == source) {
      if (raised != nullptr) *raised = false;
      return a;
    }
  }
  Alarm a;
  a.alarm_id = absl::StrFormat("a-%06d", next_id_++);
  a.code = code;
  a.severity = severity;
  a.message = message;
  a.source = source;
  a.raised = stamp;
  alarms_.push_back(a);
  if (raised != nullptr) *raised = true;
  return a;
}

std::vector<Alarm> AlarmTable::Clear(uint32_t code, const std::string& source, absl::Time now) {
  std::vector<Alarm> cleared;
  for (Alarm& a : alarms_) {
    if (!a.active || a.code != code || (!source.empty() && a.source != source)) continue;
    a.active = false;
    a.cleared_at = now;
    cleared.push_back(a);
  }
  Prune();
  return cleared;
}

absl::StatusOr<Alarm> AlarmTable::Acknowledge(const std::string& alarm_id, const std::string& user,
                                              const std::string& comment, absl::Time now,
                                              bool* changed) {
  if (user.empty()) {
    return absl::InvalidArgumentError("user: empty; a person must acknowledge an alarm");
  }
  for (Alarm& a : alarms_) {
    if (a.alarm_id != alarm_id) continue;
    if (a.acknowledged) {
      if (changed != nullptr) *changed = false;
      return a;
    }
    a.acknowledged = true;
    a.acknowledged_at = now;
    a.acknowledged_by = user;
    a.acknowledgement_comment = comment;
    const Alarm out = a;
    Prune();
    if (changed != nullptr) *changed = true;
    return out;
  }
  return absl::NotFoundError(absl::StrCat("alarm_id: no listed alarm '", alarm_id, "'"));
}

std::vector<Alarm> AlarmTable::Listed() const {
  std::vector<Alarm> out(alarms_.rbegin(), alarms_.rend());
  return out;
}

std::optional<Alarm> AlarmTable::Active(uint32_t code) const {
  for (const Alarm& a : alarms_) {
    if (a.active && a.code == code) return a;
  }
  return std::nullopt;
}

void AlarmTable::Prune() {
  alarms_.erase(std::remove_if(alarms_.begin(), alarms_.end(),
                               [](const Alarm& a) { return !a.active && a.acknowledged; }),
                alarms_.end());
}

}  // namespace cell::supervisor
