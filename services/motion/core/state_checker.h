#pragma once
// Internal: collision predicates over a planning group's joints, and the motion (edge) check
// at a metric step. A StateChecker binds the robot's kinematics, a collision predicate over
// link poses (our exact checker, its padded search variant, or the FCL baseline) and the
// positions of the joints outside the group.
//
// Metric step: the displacement bound of the collision model (largest motion of any robot
// point for a joint step) decides how many states an edge needs, so that no point of the robot
// moves more than `step` metres between two checked states.
//
// Thread safety: not thread-safe (scratch space); one per thread.
#include <functional>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/motion/core/kinematics.h"
#include "services/motion/core/scene_geometry.h"

namespace cell::motion::internal {

using LinkPosePredicate =
    std::function<bool(const std::vector<Eigen::Isometry3d>& X_base_link, Contact* contact)>;
using DisplacementBoundFn = std::function<double(const Eigen::VectorXd& dq_full)>;

class StateChecker {
 public:
  StateChecker(const Kinematics& kinematics, LinkPosePredicate is_free,
               DisplacementBoundFn displacement_bound, Eigen::VectorXd q_template,
               std::vector<int> group);

  int dof() const { return static_cast<int>(group_.size()); }
  const std::vector<int>& group() const { return group_; }
  /// Full actuated q for group positions (the other joints at the template's values).
  Eigen::VectorXd Full(const Eigen::VectorXd& q_group) const;
  Eigen::VectorXd GroupOf(const Eigen::VectorXd& q_full) const;

  bool IsFree(const Eigen::VectorXd& q_group, Contact* contact = nullptr);
  bool IsFreeFull(const Eigen::VectorXd& q_full, Contact* contact = nullptr);

  /// Number of intervals the straight group-space edge a→b needs at metric step `step`.
  int Intervals(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double step) const;
  /// Straight edge a→b (end points included unless `skip_ends`) checked at metric step
  /// `step`, in bisection order (collisions are found early). On a collision, `*fraction` (if
  /// given) is the colliding state's position along the edge in [0, 1].
  bool MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double step,
                  bool skip_ends = true, double* fraction = nullptr, Contact* contact = nullptr);

  /// States checked so far.
  long checks() const { return checks_; }

 private:
  const Kinematics& kinematics_;
  LinkPosePredicate is_free_;
  DisplacementBoundFn displacement_bound_;
  Eigen::VectorXd q_template_;
  std::vector<int> group_;
  std::vector<Eigen::Isometry3d> poses_;
  Eigen::VectorXd q_scratch_;
  Eigen::VectorXd dq_scratch_;
  long checks_ = 0;
};

}  // namespace cell::motion::internal
