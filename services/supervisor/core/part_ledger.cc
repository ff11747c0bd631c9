#include "services/supervisor/core/part_ledger.h"

#include <algorithm>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::supervisor {

const char* LocationName(Location l) {
  switch (l) {
    case Location::kUnspecified:
      return "unspecified";
    case Location::kBin:
      return "bin";
    case Location::kGripper:
      return "gripper";
    case Location::kFixture:
      return "fixture";
    case Location::kConveyor:
      return "conveyor";
    case Location::kDelivered:
      return "delivered";
    case Location::kFloor:
      return "floor";
    case Location::kUnknown:
      return "unknown";
  }
  return "?";
}

PartLedger::PartLedger(int bin_parts) : bin_remaining_(std::max(0, bin_parts)) {}

void PartLedger::NewBin(int bin_parts) {
  bin_remaining_ = std::max(0, bin_parts);
  ++bin_number_;
  taken_from_bin_ = 0;
}

absl::StatusOr<std::string> PartLedger::TakeFromBin(const std::string& part_type) {
  if (const PartRecord* held = Find(Location::kGripper); held != nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("the gripper is believed to hold ", held->part_id, " already"));
  }
  PartRecord p;
  p.part_id = absl::StrFormat("b%d-p%02d", bin_number_, ++taken_from_bin_);
  p.part_type = part_type;
  p.location = Location::kGripper;
  p.stage = Stage::kBlank;
  parts_.push_back(p);
  bin_remaining_ = std::max(0, bin_remaining_ - 1);
  return p.part_id;
}

absl::Status PartLedger::ReturnGripperPartToBin() {
  PartRecord* held = Find(Location::kGripper);
  if (held == nullptr) return absl::FailedPreconditionError("the gripper holds no part");
  const std::string id = held->part_id;
  parts_.erase(std::remove_if(parts_.begin(), parts_.end(),
                              [&id](const PartRecord& p) { return p.part_id == id; }),
               parts_.end());
  ++bin_remaining_;
  return absl::OkStatus();
}

absl::Status PartLedger::Move(Location from, Location to, std::optional<Stage> stage) {
  PartRecord* p = Find(from);
  if (p == nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("no part is believed to be in the ", LocationName(from)));
  }
  if (to == Location::kGripper || to == Location::kFixture) {
    if (const PartRecord* q = Find(to); q != nullptr) {
      return absl::FailedPreconditionError(
          absl::StrCat("the ", LocationName(to), " is believed to hold ", q->part_id));
    }
  }
  p->location = to;
  if (stage) p->stage = *stage;
  return absl::OkStatus();
}

absl::Status PartLedger::SetStage(Location at, Stage stage) {
  PartRecord* p = Find(at);
  if (p == nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("no part is believed to be in the ", LocationName(at)));
  }
  p->stage = stage;
  return absl::OkStatus();
}

void PartLedger::DeliverConveyor() {
  for (PartRecord& p : parts_) {
    if (p.location == Location::kConveyor) p.location = Location::kDelivered;
  }
}

std::optional<PartRecord> PartLedger::At(Location l) const {
  for (const PartRecord& p : parts_) {
    if (p.location == l) return p;
  }
  return std::nullopt;
}

int PartLedger::Count(Location l) const {
  if (l == Location::kBin) return bin_remaining_;
  return static_cast<int>(std::count_if(parts_.begin(), parts_.end(),
                                        [l](const PartRecord& p) { return p.location == l; }));
}

PartRecord* PartLedger::Find(Location l) {
  for (PartRecord& p : parts_) {
    if (p.location == l) return &p;
  }
  return nullptr;
}

}  // namespace cell::supervisor
