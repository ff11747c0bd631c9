// RobotSim: the bin station's shaker (ShakeBin).
#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
namespace {

constexpr double kReachClearance = 0.10;  // m above the rim the tcp must stay while it shakes

}  // namespace

absl::StatusOr<RobotSim::ShakeResult> RobotSim::ShakeBin(const ShakeParams& params,
                                                         const StopPredicate& stop) {
  CELL_RETURN_IF_ERROR(ValidateShake(params));
  std::unique_lock<std::mutex> lock(mu_);
  if (safety_.stopped()) {
    return absl::FailedPreconditionError(
        absl::StrCat("safety stop (", SafetyCauseName(safety_.cause()), "): reset required"));
  }
  if (trajectory_ != nullptr || (walk_ != nullptr && walk_->active)) {
    return absl::FailedPreconditionError(
        "the robot is moving: the bin shakes only while it is "
        "still");
  }
  if (shaker_.active()) return absl::FailedPreconditionError("the bin is already shaking");
  // The robot must be out of the bin: its tcp above the rim, nothing of it touching the bin or
  // a part in it.
  const model::Bin& bin = cell_.bin;
  const Eigen::Vector3d p_bin_tcp = bin.X_W_bin.inverse() * world_->LinkPose("tcp").translation();
  if (std::abs(p_bin_tcp.x()) < bin.inner_size.x() / 2 + kReachClearance &&
      std::abs(p_bin_tcp.y()) < bin.inner_size.y() / 2 + kReachClearance &&
      p_bin_tcp.z() > -kReachClearance && p_bin_tcp.z() < bin.inner_size.z() + kReachClearance) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "the gripper is in or just above the bin (tcp %.3f m above its floor, the shaker needs "
        "it %.2f m above the rim): move it out first",
        p_bin_tcp.z(), kReachClearance));
  }
  // The parts that lie in the bin now.
  auto bin_parts = [&] {
    std::vector<PartBody> out;
    const std::set<int> held = HeldPartsLocked();
    for (const PartBody& b : world_->Parts()) {
      bool seated = false;
      double pe = 0, re = 0;
      if (ClassifyLocked(b, held, &seated, &pe, &re) == PartLocationKind::kBin) out.push_back(b);
    }
    return out;
  };
  std::set<std::string> in_bin = {"solid:" + bin.solid};
  for (const PartBody& b : bin_parts()) in_bin.insert(absl::StrCat("part:", b.id));
  for (const Contact& c : world_->Contacts()) {
    const bool a_robot = c.body_a.rfind("link:", 0) == 0;
    const bool b_robot = c.body_b.rfind("link:", 0) == 0;
    if ((a_robot && in_bin.count(c.body_b)) || (b_robot && in_bin.count(c.body_a))) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the robot touches the bin or a part in it (", c.body_a, " ~ ", c.body_b, ")"));
    }
  }

  // Shake, then wait for the parts in the bin to lie still.
  ShakeResult result;
  const double t0 = world_->time();
  shaker_.Start(params, t0);
  // The lock is released while waiting: a Reset meanwhile builds a new world (and a new,
  // resting bin), which ends this call.
  const PhysicsWorld* world = world_.get();
  auto wait = [&]() -> absl::Status {
    if (!options_.start_thread) {
      lock.unlock();
      AdvanceForTest(0.02);
      lock.lock();
    } else {
      progress_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
    if (world_.get() != world)
      return absl::AbortedError("the simulation was reset during the shake");
    return absl::OkStatus();
  };
  while (shaker_.active()) {
    if (stop()) return absl::DeadlineExceededError("shake call ended before the bin came to rest");
    CELL_RETURN_IF_ERROR(wait());
  }
  result.shake_s = world_->time() - t0;
  const double t1 = world_->time();
  for (;;) {
    const std::vector<PartBody> parts = bin_parts();
    const bool still =
        std::all_of(parts.begin(), parts.end(), [](const PartBody& b) { return b.sleeping; });
    result.parts_in_bin = static_cast<int>(parts.size());
    result.settle_s = world_->time() - t1;
    if (still || result.settle_s >= kShakeMaxSettle) {
      result.settled = still;
      return result;
    }
    if (stop()) return absl::DeadlineExceededError("shake call ended before the parts settled");
    CELL_RETURN_IF_ERROR(wait());
  }
}

}  // namespace cell::sim
