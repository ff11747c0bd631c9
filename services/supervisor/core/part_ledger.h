#pragma once
// Part accounting: the supervisor's own belief of where every part is, from what it commanded
// and what the robot reported (never from the simulator's ground truth; evaluation tools and
// tests compare the two). The bin holds an estimated count; every part taken out gets an id
// ("b1-p07": bin 1, 7th part taken) and a location and stage from then on.
//
// Thread safety: not thread-safe; the Supervisor guards it.

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace cell::supervisor {

/// Where a part is believed to be (cell.common.v1.PartLocation numbers).
enum class Location : int {
  kUnspecified = 0,
  kBin = 1,
  kGripper = 2,
  kFixture = 3,
  kConveyor = 4,
  kDelivered = 5,
  kFloor = 6,
  kUnknown = 8,
};
const char* LocationName(Location l);  ///< "bin", "gripper", ... (metric labels)

/// cell.common.v1.PartStage numbers.
enum class Stage : int { kUnspecified = 0, kBlank = 1, kMachining = 2, kMachined = 3 };

struct PartRecord {
  std::string part_id;
  std::string part_type;
  Location location = Location::kUnspecified;
  Stage stage = Stage::kUnspecified;
};

class PartLedger {
 public:
  /// A first bin believed to hold `bin_parts` parts.
  explicit PartLedger(int bin_parts);

  /// A new bin replaces the old one (its remaining count is forgotten).
  void NewBin(int bin_parts);
  /// The gripper took a blank from the bin; returns its id. FAILED_PRECONDITION when the
  /// gripper is believed to hold a part already.
  absl::StatusOr<std::string> TakeFromBin(const std::string& part_type);
  /// The part in the gripper fell back into the bin (slipped over it): it is a bin part again.
  absl::Status ReturnGripperPartToBin();
  /// Moves the part at `from` (gripper or fixture, which hold one each) to `to`, with a new
  /// stage when given. FAILED_PRECONDITION when nothing is believed to be at `from`, or `to`
  /// (gripper or fixture) is believed occupied.
  absl::Status Move(Location from, Location to, std::optional<Stage> stage = std::nullopt);
  /// Sets the stage of the part at `at` (gripper or fixture).
  absl::Status SetStage(Location at, Stage stage);
  /// Parts on the conveyor are carried out of the cell.
  void DeliverConveyor();

  std::optional<PartRecord> At(Location l) const;  ///< the part in the gripper or fixture
  const std::vector<PartRecord>& parts() const { return parts_; }
  int bin_remaining() const { return bin_remaining_; }
  int bin_number() const { return bin_number_; }
  /// Parts believed at `l` (the bin's estimate for kBin).
  int Count(Location l) const;
  /// Parts on the floor or of unknown location.
  int lost() const { return Count(Location::kFloor) + Count(Location::kUnknown); }

 private:
  PartRecord* Find(Location l);
  std::vector<PartRecord> parts_;  // every part taken from a bin, in order
  int bin_remaining_ = 0;
  int bin_number_ = 1;
  int taken_from_bin_ = 0;
};

}  // namespace cell::supervisor
