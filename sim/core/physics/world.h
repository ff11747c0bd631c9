#pragma once
// The simulated robot and workstation in Bullet (double precision): the robot as a btMultiBody
// built from the RobotModel (URDF via urdfdom; no hand-written dynamics), every Solid of the
// CellDescription as a static or kinematic body (the door and the bin move), parts as dynamic rigid
// bodies with their collision primitives, mass and friction. Contact and friction decide whether a
// part is held.
//
// The robot's base is kinematic: Walk moves it by SetBasePose(). Joints are driven by torques
// (the controller in sim/core/control computes them); Bullet integrates at a fixed step.
// Joint damping and friction of the model are not applied here: the controller applies them
// (they change with temperature). Links fixed to each other are one body; adjacent links and
// links that already overlap at q = 0 or at the "home" pose do not collide with each other.
// Friction between two surfaces with coefficients a and b is 2ab/(a+b) (Drake's rule); parts
// and solids also have a little rolling and spinning resistance, the robot none.
// A part sleeps once slower than 5 cm/s and 0.3 rad/s for 0.4 s together with everything it
// touches (a settled bin costs almost nothing per step); a touch wakes it.
// Frames: W is the cell's world frame (floor, z up). Units SI.
// Determinism: single-threaded; the same calls in the same order give bit-identical states.
// Thread safety: not thread-safe; owned by the simulation thread. Create() also sets Bullet's
// process-wide settings (contact callbacks, deactivation time), always to the same values.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"

namespace cell::sim {

struct PhysicsOptions {
  double time_step = 0.002;  ///< s (500 Hz)
  int solver_iterations = 50;
  Eigen::Vector3d gravity_W = Eigen::Vector3d(0, 0, -9.81);
};

/// A part body in the world.
struct PartBody {
  int id = -1;
  std::string type;
  Eigen::Isometry3d X_W_part = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  ///< linear velocity of the part frame origin
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();  ///< angular velocity
  bool sleeping = false;
};

/// One contact between two bodies this step.
struct Contact {
  std::string body_a;  ///< "link:<name>", "solid:<name>", "part:<id>"
  std::string body_b;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double normal_force = 0.0;  ///< N
};

class PhysicsWorld {
 public:
  /// Builds the world. The models must outlive it. INVALID_ARGUMENT when a model cannot be
  /// turned into bodies (the message names the link, solid or part).
  static absl::StatusOr<std::unique_ptr<PhysicsWorld>> Create(const model::RobotModel& robot,
                                                              const model::CellDescription& cell,
                                                              const model::PartLibrary& parts,
                                                              const PhysicsOptions& options);
  virtual ~PhysicsWorld() = default;

  virtual double time() const = 0;  ///< simulated seconds since creation
  virtual double time_step() const = 0;
  /// Advances one time step.
  virtual void Step() = 0;

  // Robot. Vectors are over RobotModel::actuated_joints() (order), fingers included.
  /// Moves the base (root link frame). A move of at most 5 cm and 0.1 rad since the last step
  /// is walking: the base's velocity for the next step is derived from it, so a part held in
  /// the gripper is carried by friction (call it once per step for smooth motion). A larger
  /// move is a teleport: the base arrives at rest. Precondition: a finite pose.
  virtual void SetBasePose(const Eigen::Isometry3d& X_W_base) = 0;
  virtual Eigen::Isometry3d BasePose() const = 0;
  virtual Eigen::VectorXd JointPositions() const = 0;
  virtual Eigen::VectorXd JointVelocities() const = 0;
  /// Resets joints to `q` at rest (teleport; for Reset only); mimic joints follow their master.
  /// Precondition: q.size() == actuated_joints().size(), finite.
  virtual void SetJointState(const Eigen::VectorXd& q) = 0;
  /// Torques (forces for prismatic joints) applied during every following Step() until set
  /// again, clamped to the effort limits. A mimic joint (finger_right) gets its master's force
  /// as well and a gear constraint keeps it symmetric, so the finger entry is the force each
  /// jaw pushes with (negative closes the gripper when q is the opening).
  /// Precondition: tau.size() == actuated_joints().size(), finite.
  virtual void SetJointTorques(const Eigen::VectorXd& tau) = 0;
  /// X_W_link of a robot link (or fixed frame such as "tcp", "camera_optical").
  /// Precondition: `link` is a link or frame of the robot model.
  virtual Eigen::Isometry3d LinkPose(const std::string& link) const = 0;

  // Workstation.
  /// Door opening in [0, travel] m (kinematic slide).
  virtual void SetDoorOpening(double opening_m) = 0;
  /// Belt surface speed, m/s (parts on the belt are carried).
  virtual void SetConveyorSpeed(double speed_mps) = 0;
  /// Displaces the bin (the cell's bin solid, kinematic like the door) by `offset_W` from where
  /// the cell puts it: the bin station's shaker. The world derives the bin's velocity from the
  /// change, so the moving floor and walls push and toss the parts in it. No-op without a bin
  /// solid or for a non-finite offset.
  virtual void SetBinOffset(const Eigen::Vector3d& offset_W) = 0;

  // Parts.
  /// Adds a part of a library type at X_W_part (part frame P) at rest; ids count up from 0.
  /// NOT_FOUND for an unknown type, INVALID_ARGUMENT for a non-finite pose or a type Bullet
  /// cannot simulate.
  virtual absl::StatusOr<int> AddPart(const std::string& type,
                                      const Eigen::Isometry3d& X_W_part) = 0;
  /// Precondition (also for SetPartPose): `id` is a part of this world.
  virtual void RemovePart(int id) = 0;
  /// Every part, in id order.
  virtual std::vector<PartBody> Parts() const = 0;
  /// Teleports a part, at rest, and wakes it.
  virtual void SetPartPose(int id, const Eigen::Isometry3d& X_W_part) = 0;

  /// Contacts of the last Step() (resting contacts of sleeping bodies included), one per pair
  /// of bodies; a robot body is named by the URDF link its touching shape belongs to. The
  /// normal force is the solver's impulse / time_step; p_W the force-weighted centre.
  virtual std::vector<Contact> Contacts() const = 0;
};

/// Drops `count` parts (part i of type types[i % types.size()]) into the bin, one every 0.08 s,
/// each at a random orientation and place inside the walls, 8 cm above the parts already down
/// (and clear of those still falling), then steps until every part sleeps or `max_seconds`
/// pass (20 brackets settle in about 3 s). Deterministic for a given seed: the same calls on a
/// fresh world give bit-identical poses. Returns the parts' ids (OK also when some are still
/// moving at max_seconds). INVALID_ARGUMENT for bad arguments (or a world not made by Create),
/// NOT_FOUND for an unknown type, DEADLINE_EXCEEDED when max_seconds is too short to drop them
/// all, INTERNAL when a part came to rest outside the bin.
absl::StatusOr<std::vector<int>> FillBin(PhysicsWorld& world, const model::CellDescription& cell,
                                         const std::vector<std::string>& types, int count,
                                         uint64_t seed, double max_seconds = 6.0);

}  // namespace cell::sim
