// The PackML state machine against the standard's transition table (ISA-TR88.00.02-2015),
// written out here row by row rather than derived from the code: every listed transition is
// taken, and every other command in every state and mode is refused with FAILED_PRECONDITION
// and leaves the state as it was.
#include "services/supervisor/core/packml.h"

#include <map>
#include <set>
#include <tuple>
#include <variant>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::supervisor {
namespace {

using ::testing::HasSubstr;
using S = State;
using C = Command;

struct Row {
  S from;
  C command;
  S to;
};

// The standard's command transitions (mode PRODUCE).
const std::vector<Row>& CommandRows() {
  static const std::vector<Row> kRows = [] {
    std::vector<Row> r = {
        {S::kStopped, C::kReset, S::kResetting},
        {S::kComplete, C::kReset, S::kResetting},
        {S::kIdle, C::kStart, S::kStarting},
        {S::kExecute, C::kHold, S::kHolding},
        {S::kSuspended, C::kHold, S::kHolding},
        {S::kHeld, C::kUnhold, S::kUnholding},
        {S::kExecute, C::kSuspend, S::kSuspending},
        {S::kSuspended, C::kUnsuspend, S::kUnsuspending},
        {S::kAborted, C::kClear, S::kClearing},
    };
    for (S s :
         {S::kResetting, S::kIdle, S::kStarting, S::kExecute, S::kCompleting, S::kComplete,
          S::kHolding, S::kHeld, S::kUnholding, S::kSuspending, S::kSuspended, S::kUnsuspending}) {
      r.push_back({s, C::kStop, S::kStopping});
    }
    for (S s : {S::kClearing, S::kStopped, S::kStarting, S::kIdle, S::kSuspended, S::kExecute,
                S::kStopping, S::kHolding, S::kHeld, S::kUnholding, S::kSuspending,
                S::kUnsuspending, S::kResetting, S::kCompleting, S::kComplete}) {
      r.push_back({s, C::kAbort, S::kAborting});
    }
    return r;
  }();
  return kRows;
}

// The standard's state-complete (SC) transitions.
const std::map<S, S>& CompleteRows() {
  static const std::map<S, S> kRows = {
      {S::kStarting, S::kExecute},     {S::kExecute, S::kCompleting},
      {S::kCompleting, S::kComplete},  {S::kResetting, S::kIdle},
      {S::kHolding, S::kHeld},         {S::kUnholding, S::kExecute},
      {S::kSuspending, S::kSuspended}, {S::kUnsuspending, S::kExecute},
      {S::kStopping, S::kStopped},     {S::kAborting, S::kAborted},
      {S::kClearing, S::kStopped},
  };
  return kRows;
}

bool SuspendBranch(S s) {
  return s == S::kSuspending || s == S::kSuspended || s == S::kUnsuspending;
}

// Drives a machine from Stopped to `target` with commands and state completes, in `mode`.
PackmlMachine At(S target, Mode mode = Mode::kProduce) {
  PackmlMachine m(mode);
  // Paths from Stopped, as the commands and SCs a cell would see.
  const std::map<S, std::vector<std::variant<C, bool>>> paths = [] {
    using Step = std::variant<C, bool>;  // bool: state complete
    const Step sc = true;
    const std::vector<Step> idle = {C::kReset, sc};
    auto plus = [](std::vector<Step> a, const std::vector<Step>& b) {
      a.insert(a.end(), b.begin(), b.end());
      return a;
    };
    const std::vector<Step> execute = plus(idle, {C::kStart, sc});
    const std::vector<Step> held = plus(execute, {C::kHold, sc});
    const std::vector<Step> suspended = plus(execute, {C::kSuspend, sc});
    const std::vector<Step> aborted = {C::kAbort, sc};
    return std::map<S, std::vector<Step>>{
        {S::kStopped, {}},
        {S::kResetting, {C::kReset}},
        {S::kIdle, idle},
        {S::kStarting, plus(idle, {C::kStart})},
        {S::kExecute, execute},
        {S::kCompleting, plus(execute, {sc})},
        {S::kComplete, plus(execute, {sc, sc})},
        {S::kHolding, plus(execute, {C::kHold})},
        {S::kHeld, held},
        {S::kUnholding, plus(held, {C::kUnhold})},
        {S::kSuspending, plus(execute, {C::kSuspend})},
        {S::kSuspended, suspended},
        {S::kUnsuspending, plus(suspended, {C::kUnsuspend})},
        {S::kStopping, plus(idle, {C::kStop})},
        {S::kAborting, {C::kAbort}},
        {S::kAborted, aborted},
        {S::kClearing, plus(aborted, {C::kClear})},
    };
  }();
  for (const auto& step : paths.at(target)) {
    if (std::holds_alternative<C>(step)) {
      EXPECT_TRUE(m.Apply(std::get<C>(step)).ok()) << "on the way to " << StateName(target);
    } else {
      EXPECT_TRUE(m.Complete().ok()) << "on the way to " << StateName(target);
    }
  }
  EXPECT_EQ(m.state(), target);
  return m;
}

TEST(PackmlTest, EnumValuesArePackTagsNumbers) {
  EXPECT_EQ(static_cast<int>(S::kClearing), 1);
  EXPECT_EQ(static_cast<int>(S::kStopped), 2);
  EXPECT_EQ(static_cast<int>(S::kExecute), 6);
  EXPECT_EQ(static_cast<int>(S::kAborted), 9);
  EXPECT_EQ(static_cast<int>(S::kHeld), 11);
  EXPECT_EQ(static_cast<int>(S::kComplete), 17);
  EXPECT_EQ(static_cast<int>(C::kReset), 1);
  EXPECT_EQ(static_cast<int>(C::kClear), 9);
  EXPECT_EQ(static_cast<int>(Mode::kManual), 3);
  EXPECT_EQ(AllStates().size(), 17u);
  EXPECT_EQ(AllCommands().size(), 9u);
}

TEST(PackmlTest, EveryCommandInEveryStateAndModeFollowsTheTable) {
  std::set<std::tuple<S, C>> allowed;
  std::map<std::tuple<S, C>, S> target;
  for (const Row& r : CommandRows()) {
    allowed.insert({r.from, r.command});
    target[{r.from, r.command}] = r.to;
  }
  int taken = 0, refused = 0;
  for (Mode mode : AllModes()) {
    for (S from : AllStates()) {
      if (mode != Mode::kProduce && SuspendBranch(from)) continue;  // unreachable there
      for (C c : AllCommands()) {
        PackmlMachine m = At(from, mode);
        const auto key = std::make_tuple(from, c);
        const bool expect =
            allowed.count(key) != 0 && !(mode != Mode::kProduce && SuspendBranch(target[key]));
        const absl::StatusOr<S> r = m.Apply(c);
        if (expect) {
          ASSERT_TRUE(r.ok()) << StateName(from) << " " << CommandName(c) << " " << ModeName(mode)
                              << ": " << r.status();
          EXPECT_EQ(*r, target[key]);
          EXPECT_EQ(m.state(), target[key]);
          ++taken;
        } else {
          ASSERT_FALSE(r.ok()) << StateName(from) << " " << CommandName(c) << " " << ModeName(mode)
                               << " should be refused";
          EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
          EXPECT_THAT(r.status().message(), HasSubstr(CommandName(c)));
          EXPECT_THAT(r.status().message(), HasSubstr(StateName(from)));
          EXPECT_EQ(m.state(), from) << "a refused command changes nothing";
          ++refused;
        }
      }
    }
  }
  // 36 rows in PRODUCE; MAINTENANCE and MANUAL lose the 9 rows into or out of the Suspended
  // branch (SUSPEND, UNSUSPEND, HOLD from Suspended, STOP and ABORT from its three states).
  EXPECT_EQ(CommandRows().size(), 36u);
  EXPECT_EQ(taken, 36 + 2 * (36 - 9));
  EXPECT_GT(refused, 300);
}

TEST(PackmlTest, StateCompleteFollowsTheTableAndWaitStatesRefuseIt) {
  for (S from : AllStates()) {
    PackmlMachine m = At(from);
    const auto it = CompleteRows().find(from);
    const absl::StatusOr<S> r = m.Complete();
    if (it != CompleteRows().end()) {
      ASSERT_TRUE(r.ok()) << StateName(from) << ": " << r.status();
      EXPECT_EQ(*r, it->second) << StateName(from);
      EXPECT_TRUE(IsActingState(from));
    } else {
      ASSERT_FALSE(r.ok()) << StateName(from);
      EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
      EXPECT_THAT(r.status().message(), HasSubstr("wait state"));
      EXPECT_EQ(m.state(), from);
      EXPECT_FALSE(IsActingState(from));
    }
  }
}

TEST(PackmlTest, AStateCompleteOvertakenByACommandIsRefused) {
  PackmlMachine m = At(S::kExecute);
  ASSERT_TRUE(m.Apply(C::kHold).ok());  // the cycle's step finished after the HOLD arrived
  const absl::StatusOr<S> r = m.Complete(S::kExecute);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.status().message(), HasSubstr("HOLDING"));
  EXPECT_EQ(m.state(), S::kHolding);
  EXPECT_EQ(*m.Complete(S::kHolding), S::kHeld);
}

TEST(PackmlTest, UndefinedOrOutOfRangeCommandsAreInvalidArguments) {
  PackmlMachine m = At(S::kIdle);
  for (C c : {C::kUndefined, static_cast<C>(42)}) {
    const absl::StatusOr<S> r = m.Apply(c);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(r.status().message(), HasSubstr("command"));
    EXPECT_EQ(m.state(), S::kIdle);
  }
}

TEST(PackmlTest, RefusalListsTheAllowedCommands) {
  PackmlMachine m = At(S::kHeld);
  const absl::StatusOr<S> r = m.Apply(C::kStart);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("allowed: STOP, UNHOLD, ABORT"));
  EXPECT_EQ(m.AvailableCommands(), (std::vector<C>{C::kStop, C::kUnhold, C::kAbort}));
  EXPECT_EQ(At(S::kAborting).AvailableCommands().size(), 0u);
}

TEST(PackmlTest, ModeChangesOnlyInStoppedIdleOrAborted) {
  for (S from : AllStates()) {
    PackmlMachine m = At(from);
    const absl::Status st = m.SetMode(Mode::kManual);
    if (from == S::kStopped || from == S::kIdle || from == S::kAborted) {
      EXPECT_TRUE(st.ok()) << StateName(from) << ": " << st;
      EXPECT_EQ(m.mode(), Mode::kManual);
    } else {
      EXPECT_EQ(st.code(), absl::StatusCode::kFailedPrecondition) << StateName(from);
      EXPECT_THAT(st.message(), HasSubstr(StateName(from)));
      EXPECT_EQ(m.mode(), Mode::kProduce);
    }
    EXPECT_EQ(m.state(), from) << "a mode change never changes the state";
  }
  PackmlMachine m;
  const absl::Status st = m.SetMode(Mode::kInvalid);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("mode"));
  EXPECT_EQ(m.mode(), Mode::kProduce);
}

TEST(PackmlTest, ManualModeHasNoSuspendedBranch) {
  PackmlMachine m = At(S::kExecute, Mode::kManual);
  const absl::StatusOr<S> r = m.Apply(C::kSuspend);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.status().message(), HasSubstr("MANUAL"));
  EXPECT_EQ(*m.Apply(C::kHold), S::kHolding);
}

}  // namespace
}  // namespace cell::supervisor
