#pragma once
// Conversions between the supervisor core's value types (services/supervisor/core) and
// cell.supervisor.v1 / cell.common.v1 messages. The enums share their numbers, so the casts are
// one to one; values outside an enum are refused where they come from the network.
//
// Thread safety: pure functions.

#include "absl/status/statusor.h"
#include "cell/supervisor/v1/events.pb.h"
#include "cell/supervisor/v1/packml.pb.h"
#include "cell/supervisor/v1/status.pb.h"
#include "services/supervisor/core/supervisor.h"

namespace cell::supervisor {

common::v1::Stamp ToProto(const Stamp& s);
v1::StopReason ToProto(const StopReason& r);
v1::Alarm ToProto(const Alarm& a);
v1::CellStatus ToProto(const StatusSnapshot& s);
/// One event; the STATUS marker carries `status`.
v1::Event ToProto(const Event& e, const StatusSnapshot* status);

/// From the network: INVALID_ARGUMENT naming `field` for a value outside the enum.
absl::StatusOr<Command> CommandFromProto(int value, const char* field);
absl::StatusOr<Mode> ModeFromProto(int value, const char* field);
absl::StatusOr<EventKind> EventKindFromProto(int value, const char* field);

}  // namespace cell::supervisor
