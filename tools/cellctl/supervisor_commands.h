#pragma once
// cellctl's commands to the cell supervisor (cell.supervisor.v1.Supervisor):
//   cellctl start|stop|hold|unhold|suspend|unsuspend|reset|abort|clear [--reason TEXT]
//   cellctl mode produce|maintenance|manual
//   cellctl run --cycles N [--until-empty] [--detach]   cycles with a progress line and summary
//   cellctl watch [--kinds state,cycle,...] [--json]    the event stream, one line per event
//   cellctl ack ALARM_ID [--comment TEXT]
//   cellctl cell [--json]                               the cell's status
// Every command is sent as `--user` (default "cellctl:$USER"). Exit codes: 0 done, 1 refused or
// failed (the supervisor's message is printed), 2 bad options, 3 supervisor unreachable.

#include <string>
#include <vector>

namespace cell::cellctl {

struct SupervisorOptions {
  std::string address = "127.0.0.1:50051";
  std::string user;  ///< empty: "cellctl:$USER"
  int timeout_ms = 5000;
};

/// A PackML command by name ("start", "unhold", ...).
int RunPackmlCommand(const SupervisorOptions& o, const std::string& command,
                     const std::string& reason);
int RunSetMode(const SupervisorOptions& o, const std::string& mode);
int RunAcknowledge(const SupervisorOptions& o, const std::string& alarm_id,
                   const std::string& comment);
/// RESET when needed (STOPPED or COMPLETE), then RunCycles; unless `detach`, follows the run
/// with a progress line on stderr until it ends (COMPLETE, HELD, SUSPENDED, STOPPED, ABORTED)
/// and prints a summary. Exit 0 when the run completed.
int RunCycles(const SupervisorOptions& o, unsigned cycles, bool until_empty, bool detach);
/// Follows WatchEvents until interrupted (or `max_events` > 0 events were printed).
int RunWatch(const SupervisorOptions& o, const std::vector<std::string>& kinds, bool json,
             int max_events);
/// The cell's status as a summary or JSON.
int RunCellStatus(const SupervisorOptions& o, bool json);

}  // namespace cell::cellctl
