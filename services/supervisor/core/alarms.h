#pragma once
// The supervisor's alarms: raised when a condition needs a person (or tells one), cleared when
// the condition goes, acknowledged by a named person. An alarm stays listed until it is both
// cleared and acknowledged. One active alarm per (code, source): raising it again while active
// returns the existing one.
//
// Thread safety: not thread-safe; the Supervisor guards it.

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "services/supervisor/core/supervisor_types.h"

namespace cell::supervisor {

class AlarmTable {
 public:
  /// Raises an alarm; `raised` is true when it is new (false: the same code and source was
  /// already active, that alarm is returned unchanged).
  Alarm Raise(uint32_t code, AlarmSeverity severity, const std::string& message,
              const std::string& source, const Stamp& stamp, bool* raised = nullptr);
  /// Clears the active alarms with `code` (every source when `source` is empty); returns them.
  std::vector<Alarm> Clear(uint32_t code, const std::string& source, absl::Time now);
  /// Acknowledges an alarm. INVALID_ARGUMENT when `user` is empty; NOT_FOUND naming `alarm_id`
  /// when no listed alarm has it. Already acknowledged: OK, unchanged (`changed` false).
  absl::StatusOr<Alarm> Acknowledge(const std::string& alarm_id, const std::string& user,
                                    const std::string& comment, absl::Time now,
                                    bool* changed = nullptr);
  /// Alarms that are active or not yet acknowledged, newest first.
  std::vector<Alarm> Listed() const;
  /// The active alarm with this code, if any.
  std::optional<Alarm> Active(uint32_t code) const;

 private:
  void Prune();
  std::vector<Alarm> alarms_;  // oldest first
  uint64_t next_id_ = 1;
};

}  // namespace cell::supervisor
