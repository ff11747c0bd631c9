#pragma once
// The robot's collision geometry, built once per robot: per link the FCL geometry of its URDF
// collision shapes (fcl::BVHModel<OBBRSS> for OBJ/STL meshes, fcl primitives for boxes,
// cylinders and spheres) and a conservative sphere cover (sphere_cover.h); which link pairs
// never need checking; and a configuration-independent bound of how far any robot point moves
// for a joint step (DisplacementBound), which makes validation at a metric step rigorous.
//
// Frames: link geometry in the link frame; link poses X_base_link in the robot's root frame,
// indexed like RobotModel::links(). Joint steps dq over RobotModel::actuated_joints().
// Thread safety: immutable after Create; share by const reference across threads. Keeps a
// reference to the RobotModel, which must outlive it.

#include <string>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"
#include "services/motion/core/collision_geometry.h"
#include "services/motion/core/sphere_cover.h"

namespace cell::motion {

class RobotCollisionModel {
 public:
  struct Options {
    SphereCoverOptions cover;
  };

  /// Builds the geometry of every link. `disabled_pairs` (link names, e.g. the SRDF's
  /// disable_collisions) are never checked against each other; neither are adjacent links:
  /// links rigidly joined through fixed joints, and links whose rigid groups are joined by one
  /// moving joint. INVALID_ARGUMENT naming the link for an unknown link in a pair or bad
  /// geometry; NOT_FOUND for a missing mesh file.
  static absl::StatusOr<RobotCollisionModel> Create(
      const model::RobotModel& robot,
      const std::vector<std::pair<std::string, std::string>>& disabled_pairs,
      const Options& options);
  static absl::StatusOr<RobotCollisionModel> Create(
      const model::RobotModel& robot,
      const std::vector<std::pair<std::string, std::string>>& disabled_pairs) {
    return Create(robot, disabled_pairs, Options());
  }

  const model::RobotModel& robot() const { return *robot_; }
  int num_links() const { return static_cast<int>(links_.size()); }
  /// -1 for an unknown link.
  int LinkIndex(const std::string& name) const;
  /// Geometry of link `i` (empty for links without collision shapes).
  const internal::BodyGeometry& link(int i) const { return links_[i]; }
  const SphereCover& cover(int i) const { return links_[i].cover; }
  /// Number of cover spheres over all links.
  int num_spheres() const;

  /// True when the pair is never checked (SRDF, adjacency, or the same link).
  bool IsDisabled(int a, int b) const { return disabled_[a * num_links() + b] != 0; }
  /// Link pairs (a < b) that both have geometry and are not disabled: the self-collision pairs.
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }

  /// Self pairs (of self_pairs()) whose geometry is in contact (FCL) at the link poses
  /// X_base_link, as link names: pairs that touch at rest can be disabled for a second model, as
  /// the simulator does for pairs overlapping at q = 0 and at "home".
  std::vector<std::pair<std::string, std::string>> CollidingPairs(
      const std::vector<Eigen::Isometry3d>& X_base_link) const;

  /// Upper bound, m, of the distance any point of the robot's collision geometry moves along
  /// the straight joint-space segment q -> q + dq, for any q: sum_i |dq_i| R_i with R_i the
  /// largest distance from joint i's axis of geometry it moves (from the joint-origin chain
  /// lengths, prismatic strokes and link extents; a prismatic joint counts 1 per metre; a
  /// mimicking joint adds to its master's term). A body held by any link and reaching at most
  /// `attached_extent` m from that link's origin is included. Precondition: dq.size() ==
  /// actuated joints.
  double DisplacementBound(const Eigen::VectorXd& dq, double attached_extent = 0.0) const;
  /// R_i per actuated joint for links reaching at most reach[link] from their origin (the
  /// link's own reach is used where larger). reach.size() == num_links().
  Eigen::VectorXd LeverArms(const std::vector<double>& reach) const;

 private:
  RobotCollisionModel() = default;

  const model::RobotModel* robot_ = nullptr;
  std::vector<internal::BodyGeometry> links_;
  std::vector<char> disabled_;
  std::vector<std::pair<int, int>> self_pairs_;
  /// A joint that an actuated joint moves: the joint itself, or one mimicking it.
  struct Term {
    int joint = -1;  ///< index into RobotModel::joints()
    bool prismatic = false;
  };
  std::vector<std::vector<Term>> terms_;  // per actuated joint
  /// chain_[j][l]: bound over configurations of the distance from joint j's origin to link l's
  /// origin, for links below joint j (-1 for the others).
  std::vector<std::vector<double>> chain_;
  Eigen::VectorXd lever_;  // LeverArms of the links' own reach
};

}  // namespace cell::motion
