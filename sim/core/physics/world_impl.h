#pragma once
// Internal: the Bullet implementation of PhysicsWorld. Split over world.cc (set-up, stepping,
// robot), workstation.cc (solids, door, conveyor, contact callback) and parts.cc (parts,
// contacts). FillBin uses the part geometry below.
// Thread safety: not thread-safe.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "BulletDynamics/Featherstone/btMultiBodyConstraint.h"
#include "BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h"
#include "BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h"
#include "btBulletDynamicsCommon.h"
#include "sim/core/physics/body_tag.h"
#include "sim/core/physics/dynamics_world.h"
#include "sim/core/physics/multibody_builder.h"
#include "sim/core/physics/shapes_to_bullet.h"
#include "sim/core/physics/world.h"

namespace cell::sim::internal {

/// Bodies fall asleep after this long below their sleeping thresholds (Bullet's global
/// gDeactivationTime; its default of 2 s keeps a settled bin awake far too long).
inline constexpr double kDeactivationTime = 0.4;  // s
inline constexpr double kPartLinearSleep = 0.05;  // m/s
inline constexpr double kPartAngularSleep = 0.3;  // rad/s
/// Rolling and spinning resistance (a length: the torque is this times the normal force) of
/// parts and solids. The primitives touch at points and edges, where rigid contacts keep
/// spinning and rocking forever; real castings on steel settle within a second.
inline constexpr double kRollingFriction = 0.002;  // m
inline constexpr double kSpinningFriction = 0.01;  // m
/// A base move larger than this within one step is a teleport (no velocity), not walking.
inline constexpr double kMaxBaseStep = 0.05;  // m
inline constexpr double kMaxBaseTurn = 0.1;   // rad
/// Contact points farther apart than this are not reported by Contacts().
inline constexpr double kContactDistance = 0.001;  // m

/// Contact-added callback: per-child friction of robot bodies and the conveyor belt's surface
/// velocity. Installed as Bullet's gContactAddedCallback.
bool OnContactAdded(btManifoldPoint& cp, const btCollisionObjectWrapper* wrap0, int part0,
                    int index0, const btCollisionObjectWrapper* wrap1, int part1, int index1);
/// Makes the friction of a contact point on the belt drive the other body toward the belt's
/// speed (Bullet's contact motion along a given friction direction).
void ApplyBeltMotion(const BeltSurface& belt, bool belt_is_body0, btManifoldPoint& cp);

/// Where a part type's bounding sphere is (FillBin spaces drops with it).
struct PartGeometry {
  Eigen::Vector3d p_P_centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

class PhysicsWorldImpl final : public PhysicsWorld {
 public:
  PhysicsWorldImpl(const model::RobotModel& robot, const model::CellDescription& cell,
                   const model::PartLibrary& parts, const PhysicsOptions& options);
  ~PhysicsWorldImpl() override;
  PhysicsWorldImpl(const PhysicsWorldImpl&) = delete;
  /// The Bullet collision world, read-only (motion planning's completeness test compares its
  /// solids with the planner's world).
  const btCollisionWorld& collision_world() const { return *world_; }
  PhysicsWorldImpl& operator=(const PhysicsWorldImpl&) = delete;

  /// Builds every body. INVALID_ARGUMENT naming the link, solid or part.
  absl::Status Init();

  double time() const override { return static_cast<double>(steps_) * options_.time_step; }
  double time_step() const override { return options_.time_step; }
  void Step() override;

  void SetBasePose(const Eigen::Isometry3d& X_W_base) override;
  Eigen::Isometry3d BasePose() const override;
  Eigen::VectorXd JointPositions() const override;
  Eigen::VectorXd JointVelocities() const override;
  void SetJointState(const Eigen::VectorXd& q) override;
  void SetJointTorques(const Eigen::VectorXd& tau) override;
  Eigen::Isometry3d LinkPose(const std::string& link) const override;

  void SetDoorOpening(double opening_m) override;
  void SetBinOffset(const Eigen::Vector3d& offset_W) override;
  void SetConveyorSpeed(double speed_mps) override;

  absl::StatusOr<int> AddPart(const std::string& type, const Eigen::Isometry3d& X_W_part) override;
  void RemovePart(int id) override;
  std::vector<PartBody> Parts() const override;
  void SetPartPose(int id, const Eigen::Isometry3d& X_W_part) override;
  std::vector<Contact> Contacts() const override;

  absl::StatusOr<PartGeometry> GeometryOf(const std::string& type);

 private:
  struct PartShape {
    btCompoundShape* shape = nullptr;
    Eigen::Isometry3d X_P_com = Eigen::Isometry3d::Identity();  ///< principal frame at COM
    double mass = 0.0;
    btVector3 inertia;
    double friction = 0.6;
    double restitution = 0.0;
    double ccd_radius = 0.0;
    PartGeometry geometry;
  };
  struct Part {
    std::string type;
    std::unique_ptr<btRigidBody> body;
    Eigen::Isometry3d X_com_P = Eigen::Isometry3d::Identity();
    std::unique_ptr<BodyTag> tag;
  };

  absl::Status InitRobot();
  absl::Status InitWorkstation();
  void DisableSelfCollisionsAtRest();
  /// Wakes every moving body in contact with `body`.
  void WakeTouching(const btCollisionObject* body);
  absl::StatusOr<const PartShape*> ShapeOf(const std::string& type);
  /// After a teleport of the base or the joints: collider poses and broadphase boxes.
  void RefreshRobotColliders();
  /// X_W_B of every robot body (index = multibody link + 1), cached until the state changes.
  const std::vector<btTransform>& BodyPoses() const;

  const model::RobotModel& robot_model_;
  const model::CellDescription& cell_;
  const model::PartLibrary& library_;
  const PhysicsOptions options_;

  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  std::unique_ptr<CellDynamicsWorld> world_;

  ShapeStore shapes_;
  RobotBuild robot_;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints_;
  std::vector<std::unique_ptr<btCollisionObject>> solids_;
  std::vector<std::unique_ptr<BodyTag>> solid_tags_;
  /// A solid moved by the world's own calls (door, bin): kinematic, asleep while still.
  struct KinematicSolid {
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
    Eigen::Isometry3d X_W_rest = Eigen::Isometry3d::Identity();  ///< closed door, cell's bin
  };
  /// Moves a kinematic solid to X_W and wakes it (the next step derives its velocity).
  static void MoveKinematic(KinematicSolid& k, const Eigen::Isometry3d& X_W);
  KinematicSolid door_;
  KinematicSolid bin_;
  std::unique_ptr<BeltSurface> belt_;
  btCollisionObject* belt_object_ = nullptr;

  std::map<std::string, PartShape> part_shapes_;
  std::map<int, Part> parts_;
  int next_part_id_ = 0;

  Eigen::VectorXd tau_;
  int64_t steps_ = 0;
  /// Base pose at the end of the last step: the base's velocity in a step is the change since.
  btTransform base_at_last_step_ = btTransform::getIdentity();
  mutable std::vector<btTransform> body_poses_;
  mutable bool body_poses_valid_ = false;
  btAlignedObjectArray<btQuaternion> scratch_q_;
  btAlignedObjectArray<btVector3> scratch_v_;
};

}  // namespace cell::sim::internal
