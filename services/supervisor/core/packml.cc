#include "services/supervisor/core/packml.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"

namespace cell::supervisor {
namespace {

bool ValidState(State s) {
  const int v = static_cast<int>(s);
  return v >= 1 && v <= 17;
}

bool ValidCommand(Command c) {
  const int v = static_cast<int>(c);
  return v >= 1 && v <= 9;
}

bool ValidMode(Mode m) {
  const int v = static_cast<int>(m);
  return v >= 1 && v <= 3;
}

// The states a STOP command leaves (PackML's "Stoppable" superstate).
bool Stoppable(State s) {
  switch (s) {
    case State::kResetting:
    case State::kIdle:
    case State::kStarting:
    case State::kExecute:
    case State::kCompleting:
    case State::kComplete:
    case State::kHolding:
    case State::kHeld:
    case State::kUnholding:
    case State::kSuspending:
    case State::kSuspended:
    case State::kUnsuspending:
      return true;
    default:
      return false;
  }
}

// Whether the mode disables the state (MAINTENANCE and MANUAL have no Suspended branch).
bool DisabledIn(Mode mode, State s) {
  if (mode == Mode::kProduce) return false;
  return s == State::kSuspending || s == State::kSuspended || s == State::kUnsuspending;
}

// The standard's command table, before the mode's disabled states.
std::optional<State> TableTarget(State from, Command command) {
  switch (command) {
    case Command::kReset:
      if (from == State::kStopped || from == State::kComplete) return State::kResetting;
      return std::nullopt;
    case Command::kStart:
      if (from == State::kIdle) return State::kStarting;
      return std::nullopt;
    case Command::kStop:
      if (Stoppable(from)) return State::kStopping;
      return std::nullopt;
    case Command::kHold:
      if (from == State::kExecute || from == State::kSuspended) return State::kHolding;
      return std::nullopt;
    case Command::kUnhold:
      if (from == State::kHeld) return State::kUnholding;
      return std::nullopt;
    case Command::kSuspend:
      if (from == State::kExecute) return State::kSuspending;
      return std::nullopt;
    case Command::kUnsuspend:
      if (from == State::kSuspended) return State::kUnsuspending;
      return std::nullopt;
    case Command::kAbort:
      if (ValidState(from) && from != State::kAborting && from != State::kAborted) {
        return State::kAborting;
      }
      return std::nullopt;
    case Command::kClear:
      if (from == State::kAborted) return State::kClearing;
      return std::nullopt;
    case Command::kUndefined:
      return std::nullopt;
  }
  return std::nullopt;
}

std::string CommandList(const std::vector<Command>& commands) {
  if (commands.empty()) return "none";
  return absl::StrJoin(commands, ", ",
                       [](std::string* out, Command c) { out->append(CommandName(c)); });
}

}  // namespace

const std::vector<State>& AllStates() {
  static const std::vector<State> kAll = [] {
    std::vector<State> v;
    for (int i = 1; i <= 17; ++i) v.push_back(static_cast<State>(i));
    return v;
  }();
  return kAll;
}

const std::vector<Command>& AllCommands() {
  static const std::vector<Command> kAll = [] {
    std::vector<Command> v;
    for (int i = 1; i <= 9; ++i) v.push_back(static_cast<Command>(i));
    return v;
  }();
  return kAll;
}

const std::vector<Mode>& AllModes() {
  static const std::vector<Mode> kAll = {Mode::kProduce, Mode::kMaintenance, Mode::kManual};
  return kAll;
}

const char* StateName(State s) {
  switch (s) {
    case State::kUndefined:
      return "UNDEFINED";
    case State::kClearing:
      return "CLEARING";
    case State::kStopped:
      return "STOPPED";
    case State::kStarting:
      return "STARTING";
    case State::kIdle:
      return "IDLE";
    case State::kSuspended:
      return "SUSPENDED";
    case State::kExecute:
      return "EXECUTE";
    case State::kStopping:
      return "STOPPING";
    case State::kAborting:
      return "ABORTING";
    case State::kAborted:
      return "ABORTED";
    case State::kHolding:
      return "HOLDING";
    case State::kHeld:
      return "HELD";
    case State::kUnholding:
      return "UNHOLDING";
    case State::kSuspending:
      return "SUSPENDING";
    case State::kUnsuspending:
      return "UNSUSPENDING";
    case State::kResetting:
      return "RESETTING";
    case State::kCompleting:
      return "COMPLETING";
    case State::kComplete:
      return "COMPLETE";
  }
  return "?";
}

const char* CommandName(Command c) {
  switch (c) {
    case Command::kUndefined:
      return "UNDEFINED";
    case Command::kReset:
      return "RESET";
    case Command::kStart:
      return "START";
    case Command::kStop:
      return "STOP";
    case Command::kHold:
      return "HOLD";
    case Command::kUnhold:
      return "UNHOLD";
    case Command::kSuspend:
      return "SUSPEND";
    case Command::kUnsuspend:
      return "UNSUSPEND";
    case Command::kAbort:
      return "ABORT";
    case Command::kClear:
      return "CLEAR";
  }
  return "?";
}

const char* ModeName(Mode m) {
  switch (m) {
    case Mode::kInvalid:
      return "INVALID";
    case Mode::kProduce:
      return "PRODUCE";
    case Mode::kMaintenance:
      return "MAINTENANCE";
    case Mode::kManual:
      return "MANUAL";
  }
  return "?";
}

bool IsActingState(State s) { return CompleteTarget(s).has_value(); }

std::optional<State> CommandTarget(State from, Mode mode, Command command) {
  if (!ValidMode(mode) || !ValidCommand(command)) return std::nullopt;
  const std::optional<State> to = TableTarget(from, command);
  if (!to || DisabledIn(mode, *to)) return std::nullopt;
  return to;
}

std::optional<State> CompleteTarget(State from) {
  switch (from) {
    case State::kStarting:
    case State::kUnholding:
    case State::kUnsuspending:
      return State::kExecute;
    case State::kExecute:
      return State::kCompleting;
    case State::kCompleting:
      return State::kComplete;
    case State::kResetting:
      return State::kIdle;
    case State::kHolding:
      return State::kHeld;
    case State::kSuspending:
      return State::kSuspended;
    case State::kStopping:
    case State::kClearing:
      return State::kStopped;
    case State::kAborting:
      return State::kAborted;
    default:
      return std::nullopt;
  }
}

PackmlMachine::PackmlMachine(Mode mode) : mode_(mode) { CELL_DEMAND(ValidMode(mode)); }

absl::StatusOr<State> PackmlMachine::Apply(Command command) {
  if (!ValidCommand(command)) {
    return absl::InvalidArgumentError(
        absl::StrCat("command: ", static_cast<int>(command), " (", CommandName(command),
                     ") is not a PackML command; one of ", CommandList(AllCommands())));
  }
  const std::optional<State> to = CommandTarget(state_, mode_, command);
  if (!to) {
    return absl::FailedPreconditionError(absl::StrCat(
        "command ", CommandName(command), " is not allowed in state ", StateName(state_), " (mode ",
        ModeName(mode_), "); allowed: ", CommandList(AvailableCommands())));
  }
  state_ = *to;
  return state_;
}

absl::StatusOr<State> PackmlMachine::Complete(std::optional<State> expected) {
  if (expected && *expected != state_) {
    return absl::FailedPreconditionError(absl::StrCat("state complete for ", StateName(*expected),
                                                      " but the state is now ", StateName(state_)));
  }
  const std::optional<State> to = CompleteTarget(state_);
  if (!to) {
    return absl::FailedPreconditionError(
        absl::StrCat("state ", StateName(state_), " is a wait state: nothing to complete"));
  }
  state_ = *to;
  return state_;
}

absl::Status PackmlMachine::SetMode(Mode mode) {
  if (!ValidMode(mode)) {
    return absl::InvalidArgumentError(absl::StrCat("mode: ", static_cast<int>(mode), " (",
                                                   ModeName(mode),
                                                   ") is not one of PRODUCE, MAINTENANCE, MANUAL"));
  }
  if (state_ != State::kStopped && state_ != State::kIdle && state_ != State::kAborted) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the mode changes only in STOPPED, IDLE or ABORTED; the state is ", StateName(state_)));
  }
  mode_ = mode;
  return absl::OkStatus();
}

std::vector<Command> PackmlMachine::AvailableCommands() const {
  std::vector<Command> out;
  for (Command c : AllCommands()) {
    if (CommandTarget(state_, mode_, c)) out.push_back(c);
  }
  return out;
}

}  // namespace cell::supervisor
