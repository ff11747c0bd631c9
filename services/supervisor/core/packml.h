#pragma once
// The PackML state machine of the cell (ISA-TR88.00.02-2015, "PackML"): its 17 states, 9
// commands and the cell's three unit modes, with the PackTags numbers as enum values
// (Status.StateCurrent, Command.CntrlCmd, Status.UnitMode; the same numbers as
// cell.supervisor.v1 in protos/cell/supervisor/v1/packml.proto).
//
// Wait states (Stopped, Idle, Held, Suspended, Complete, Aborted) change only on a command.
// Acting states (Starting, Execute, Completing, Resetting, Holding, Unholding, Suspending,
// Unsuspending, Stopping, Aborting, Clearing) change on a command or when the cell reports
// their work done ("state complete", SC): Starting → Execute, Execute → Completing → Complete,
// Resetting → Idle, Holding → Held, Unholding → Execute, Suspending → Suspended,
// Unsuspending → Execute, Stopping → Stopped, Aborting → Aborted, Clearing → Stopped.
//
// Commands (the standard's table; the cell sends the same commands itself for its own
// conditions: a safety event ABORT, a recoverable fault HOLD, starved or blocked SUSPEND):
//   RESET      Stopped, Complete                         → Resetting
//   START      Idle                                      → Starting
//   STOP       the Stoppable states (Resetting, Idle, Starting, Execute, Completing, Complete,
//              Holding, Held, Unholding, Suspending, Suspended, Unsuspending) → Stopping
//   HOLD       Execute, Suspended                        → Holding
//   UNHOLD     Held                                      → Unholding
//   SUSPEND    Execute                                   → Suspending
//   UNSUSPEND  Suspended                                 → Unsuspending
//   ABORT      every state but Aborting and Aborted      → Aborting
//   CLEAR      Aborted                                   → Clearing
// Modes: PRODUCE uses every state. MAINTENANCE and MANUAL disable Suspending, Suspended and
// Unsuspending (starved and blocked are production conditions; PackML lets a mode disable
// states), so SUSPEND is refused there. The mode changes only in Stopped, Idle or Aborted.
//
// Thread safety: PackmlMachine is a value type, not thread-safe; the supervisor guards it.

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace cell::supervisor {

/// PackML state; the values are PackTags Status.StateCurrent.
enum class State : int {
  kUndefined = 0,
  kClearing = 1,
  kStopped = 2,
  kStarting = 3,
  kIdle = 4,
  kSuspended = 5,
  kExecute = 6,
  kStopping = 7,
  kAborting = 8,
  kAborted = 9,
  kHolding = 10,
  kHeld = 11,
  kUnholding = 12,
  kSuspending = 13,
  kUnsuspending = 14,
  kResetting = 15,
  kCompleting = 16,
  kComplete = 17,
};

/// PackML command; the values are PackTags Command.CntrlCmd.
enum class Command : int {
  kUndefined = 0,
  kReset = 1,
  kStart = 2,
  kStop = 3,
  kHold = 4,
  kUnhold = 5,
  kSuspend = 6,
  kUnsuspend = 7,
  kAbort = 8,
  kClear = 9,
};

/// PackML unit mode; the values are PackTags Status.UnitMode.
enum class Mode : int {
  kInvalid = 0,
  kProduce = 1,
  kMaintenance = 2,
  kManual = 3,
};

/// Every defined state, command and mode, in PackTags order (for tables and tests).
const std::vector<State>& AllStates();
const std::vector<Command>& AllCommands();
const std::vector<Mode>& AllModes();

/// Upper-case names as in the proto enums without prefix ("EXECUTE", "UNHOLD", "PRODUCE"); "?"
/// for a value outside the enum.
const char* StateName(State s);
const char* CommandName(Command c);
const char* ModeName(Mode m);

/// Whether the state completes by itself (SC) when the cell's work in it is done.
bool IsActingState(State s);

/// The state a command leads to from `from` in `mode`, or nullopt when the command is not
/// allowed there (the standard's table above, with the mode's disabled states).
std::optional<State> CommandTarget(State from, Mode mode, Command command);
/// The state an acting state goes to on state complete; nullopt for a wait state.
std::optional<State> CompleteTarget(State from);

/// One PackML unit: its state and mode.
class PackmlMachine {
 public:
  /// Starts in Stopped (the state after power-up in PackML) in `mode`.
  /// Precondition: mode is a defined mode other than kInvalid.
  explicit PackmlMachine(Mode mode = Mode::kProduce);

  State state() const { return state_; }
  Mode mode() const { return mode_; }

  /// Applies a command and returns the new state. INVALID_ARGUMENT for kUndefined or a value
  /// outside the enum; FAILED_PRECONDITION when the command is not allowed in the current state
  /// and mode, naming both and listing the commands that are. The state is unchanged on error.
  absl::StatusOr<State> Apply(Command command);
  /// The acting state's work is done (SC); returns the new state. FAILED_PRECONDITION in a wait
  /// state (nothing to complete). `expected`, when set, must be the current state (the caller's
  /// work may have been overtaken by a command: then FAILED_PRECONDITION and no change).
  absl::StatusOr<State> Complete(std::optional<State> expected = std::nullopt);
  /// Changes the unit mode. INVALID_ARGUMENT for kInvalid or a value outside the enum;
  /// FAILED_PRECONDITION unless the state is Stopped, Idle or Aborted.
  absl::Status SetMode(Mode mode);

  /// Commands accepted now, in PackTags order.
  std::vector<Command> AvailableCommands() const;

 private:
  State state_ = State::kStopped;
  Mode mode_ = Mode::kProduce;
};

}  // namespace cell::supervisor
