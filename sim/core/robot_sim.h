#pragma once
// The simulated robot and workstation behind cell.robot.v1.Robot and cell.sim.v1.SimControl:
// Bullet physics (PhysicsWorld), Embree RGB-D (Renderer), the joint controller with warming
// joints, the CNC machine's IO, the robot-side safety controller and heartbeat watchdog, the
// walking base with its stop error and vibration, fault injection and ground truth.
//
// A simulation thread steps physics at the control rate (500 Hz by default), in real time or as
// fast as possible (TimeMode). Every public method is thread-safe and may block the calling
// (gRPC) thread until the simulated action ends, the `stop` predicate says so (deadline or
// cancellation) or the sim is destroyed.
//
// Frames: W world (cell floor), base = robot root link; X_W_base true vs odometry; camera
// optical frame C. Units SI, times in sim seconds unless named wall.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "sim/core/controller.h"
#include "sim/core/machine.h"
#include "sim/core/randomization.h"
#include "sim/core/render/renderer.h"
#include "sim/core/safety.h"
#include "sim/core/shaker.h"
#include "sim/core/sim_types.h"
#include "sim/core/thermal.h"
#include "sim/core/trajectory.h"
#include "sim/core/watchdog.h"

namespace cell::sim {

class PhysicsWorld;
struct PartBody;
struct Contact;

/// The payload of a part of the library held at X_tcp_part (the part frame in the tcp frame):
/// its mass, its centre of mass and inertia carried into the tcp frame.
Payload PartPayload(const model::PartType& part, const Eigen::Isometry3d& X_tcp_part);

/// Returns true when the caller gives up (deadline passed, call cancelled).
using StopPredicate = std::function<bool()>;

class RobotSim {
 public:
  static absl::StatusOr<std::unique_ptr<RobotSim>> Create(const RobotSimOptions& options);
  ~RobotSim();

  RobotSim(const RobotSim&) = delete;
  RobotSim& operator=(const RobotSim&) = delete;

  const model::RobotModel& robot() const { return *robot_; }
  const model::CellDescription& cell() const { return cell_; }
  const model::PartLibrary& parts() const { return parts_; }
  const RobotSimOptions& options() const { return options_; }

  // --- Robot API -----------------------------------------------------------------------------
  RobotSnapshot Snapshot() const;
  /// The safety state as of the last simulation step (the watchdog's fields live) and that
  /// step's sim time, without mu_: the answer to each heartbeat. The supervisor sends its next
  /// beat only after this answer, so an answer waiting on mu_ behind the fast-mode stepping
  /// thread (a bin shake is one long batch) starved the watchdog into a retreat.
  SafetySnapshot PublishedSafety(double* sim_time) const;

  /// Validates and starts a trajectory. INVALID_ARGUMENT (names, NaN, limits, times, speed
  /// scaling), FAILED_PRECONDITION (safety stop, another trajectory or a walk running, first
  /// point too far from the current state). Nothing moves when it fails.
  absl::StatusOr<std::string> StartTrajectory(const JointTrajectory& trajectory,
                                              const ExecutionOptions& options);
  /// Waits until a progress sample newer than `after_sequence` exists (or the trajectory ended)
  /// and returns it; nullopt when `stop` said so first. NOT_FOUND for an unknown id.
  absl::StatusOr<std::optional<ExecutionProgress>> WaitProgress(const std::string& id,
                                                                uint64_t after_sequence,
                                                                const StopPredicate& stop);
  /// Cancels `id` (or whatever runs when empty); returns the id that was running, "" if none.
  std::string CancelTrajectory(const std::string& id);

  /// INVALID_ARGUMENT for widths/speeds/forces out of range; FAILED_PRECONDITION in a
  /// safety stop. Blocks until the fingers stop.
  absl::StatusOr<GripperResult> Gripper(const GripperCommand& command, const StopPredicate& stop);

  /// NOT_FOUND for an unknown station, INVALID_ARGUMENT for speed scaling outside [0, 1];
  /// FAILED_PRECONDITION during a safety stop or a running trajectory. Blocks until arrival;
  /// when `stop` says so first, the base stops where it is (station unknown) and the call
  /// returns CANCELLED.
  absl::StatusOr<WalkResult> Walk(const std::string& station, double speed_scaling,
                                  const StopPredicate& stop);

  /// Renders the wrist camera. UNAVAILABLE during a camera dropout fault.
  absl::StatusOr<RgbdCapture> CaptureRgbd();

  /// Opens or closes the CNC door and waits until it has stopped.
  absl::Status SetDoor(bool open, const StopPredicate& stop);
  /// An ideal (noise-free) render of the cell from any camera in the world, for people.
  RgbdImage RenderView(const CameraModel& camera, const Eigen::Isometry3d& X_W_C);
  absl::Status SetClamp(bool closed);
  absl::Status PressCycleStart();
  absl::Status SetConveyor(bool running);
  MachineSnapshot Machine() const;

  /// What ShakeBin did.
  struct ShakeResult {
    double shake_s = 0.0;   ///< sim seconds the bin shook
    double settle_s = 0.0;  ///< sim seconds after it until the parts in the bin lay still
    bool settled = false;   ///< false: some still moved after kShakeMaxSettle
    int parts_in_bin = 0;   ///< parts in the bin afterwards (the station's own count: truth)
  };
  static constexpr double kShakeMaxSettle = 3.0;  ///< s
  /// Shakes the bin (the bin station's shaker, shaker.h) and waits until the parts in it lie
  /// still again (or kShakeMaxSettle passes). INVALID_ARGUMENT naming the parameter out of
  /// range; FAILED_PRECONDITION in a safety stop, while the robot moves (trajectory or walk),
  /// or while it reaches into the bin (the tcp within 10 cm above its rim, or a robot body
  /// touching the bin or a part in it): nothing moves then. While the bin shakes, trajectories,
  /// walks and arm teleports are refused (FAILED_PRECONDITION "the bin is shaking").
  /// DEADLINE_EXCEEDED when `stop` ends the wait (the shake runs on to its end as the simulation
  /// steps); ABORTED when a Reset comes during it.
  absl::StatusOr<ShakeResult> ShakeBin(const ShakeParams& params, const StopPredicate& stop);

  SafetySnapshot Safety() const;
  /// The camera the robot reports: intrinsics and X_link_C (optical frame relative to the
  /// URDF's camera_optical frame).
  std::pair<CameraModel, Eigen::Isometry3d> NominalCamera() const;
  absl::Status ResetSafety(const std::string& operator_id);

  /// Heartbeat from `client` (wall clock now); Disarm ends supervision gracefully.
  void Heartbeat(const std::string& client);
  void DisarmWatchdog();
  bool watchdog_armed() const { return watchdog_.armed(); }

  /// Installs the identified friction model (one per actuated joint, RobotModel order), or
  /// clears it. INVALID_ARGUMENT for a wrong count or non-finite values.
  absl::Status SetDynamicsModel(std::optional<std::vector<JointFrictionModel>> model);

  /// The robot's rated payload, kg. Neither the URDF nor limits.yaml carries a rating (and the
  /// limits loader refuses keys it does not know), so it is the simulator's: the URDF's drives
  /// are sized for the 2.3 kg bracket at full reach with a margin.
  static constexpr double kRatedPayload = 5.0;
  /// Largest distance of a declared payload's centre of mass from the tcp, m.
  static constexpr double kMaxPayloadComDistance = 0.5;

  /// Declares what the tool holds (mass, centre of mass in the tcp frame, inertia about it), or
  /// that it holds nothing (nullopt): the controller's model, like a real robot's payload
  /// setting (UR set_payload). Applied from the next control step; allowed at any time, during
  /// a trajectory or a safety stop too, since it moves nothing. Reset() clears it.
  /// INVALID_ARGUMENT naming the field and value: mass non-finite, negative or above
  /// kRatedPayload; p_tcp_com non-finite or farther than kMaxPayloadComDistance from the tcp;
  /// inertia_com non-finite, not symmetric or with a negative principal moment. Nothing
  /// changes when it is refused.
  absl::Status SetPayload(std::optional<Payload> payload);

  // --- SimControl ----------------------------------------------------------------------------
  /// New episode: seed, randomization, bin contents, start station. Fills and settles the bin.
  /// INVALID_ARGUMENT for an unknown part type or station, a count of 0 or > 60, bad
  /// randomization values. Returns a digest of the settled bin (same seed → same digest).
  absl::StatusOr<ResetResult> Reset(const ResetCommand& command);
  GroundTruth Truth() const;
  /// Schedules a fault; returns its id. INVALID_ARGUMENT for bad parameters.
  absl::StatusOr<std::string> InjectFault(const FaultCommand& fault);
  /// Ends one fault (NOT_FOUND for an unknown id) or all (id ""); returns the ids ended.
  absl::StatusOr<std::vector<std::string>> ClearFaults(const std::string& id);
  void SetTimeMode(TimeMode mode);
  /// Replaces the camera the robot reports as nominal (calibration written back): intrinsics,
  /// and X_link_C, the optical frame relative to the URDF's camera_optical frame.
  absl::Status SetNominalCamera(const CameraModel& camera, const Eigen::Isometry3d& X_link_C);

  /// Steps the simulation synchronously by `seconds` of sim time (tests; the sim thread is
  /// paused meanwhile). Only when created with options.start_thread = false.
  void AdvanceForTest(double seconds);
  /// Puts the arm at `q` at rest, without moving through the space between (viewers and
  /// evaluation set-ups only; never the cell's pipeline). INVALID_ARGUMENT for a wrong size or
  /// a value outside the limits; FAILED_PRECONDITION while anything moves.
  absl::Status TeleportArm(const Eigen::VectorXd& q);
  double sim_time() const;

 private:
  explicit RobotSim(const RobotSimOptions& options);
  absl::Status Init();
  void Loop();
  void StepLocked();  // one control period; mu_ held

  // Pieces of StepLocked (robot_sim_step.cc).
  void UpdateSafetyLocked();
  void UpdateMotionLocked(Eigen::VectorXd& q_des, Eigen::VectorXd& qd_des,
                          Eigen::VectorXd& qdd_des);
  void UpdateGripperLocked(double& finger_force);
  void UpdateWalkLocked();
  void UpdateFaultsLocked();
  /// `contacts` (and `held`, HeldPartsLocked of them): this step's, on the steps of the 10 ms
  /// bookkeeping; null otherwise.
  void RecordProgressLocked(const Eigen::VectorXd& q_des, const std::vector<Contact>* contacts,
                            const std::set<int>& held);
  void FinishTrajectoryLocked(ExecutionOutcome outcome, const std::string& message);
  void StartRetreatLocked(const std::string& why);
  bool QuiescentLocked() const;

  // Scene and rendering (robot_sim_render.cc).
  absl::Status BuildRenderSceneLocked();
  void SyncRenderPosesLocked();
  Eigen::Isometry3d TrueCameraPoseLocked() const;
  Eigen::Isometry3d NominalCameraPoseInBaseLocked() const;
  CameraModel TrueCameraLocked() const;

  // Ground truth (robot_sim_truth.cc).
  GroundTruth TruthLocked() const;
  /// `held`: the parts between both jaws (HeldPartsLocked()).
  PartLocationKind ClassifyLocked(const PartBody& part, const std::set<int>& held, bool* seated,
                                  double* seat_pos_error, double* seat_rot_error) const;
  /// Ids of the parts both jaws touch in the last step's contacts (or in `contacts`).
  std::set<int> HeldPartsLocked() const;
  std::set<int> HeldPartsLocked(const std::vector<Contact>& contacts) const;
  /// Adds what the robot presses on in `contacts` to `strongest` (the largest force per pair):
  /// links against solids, parts other than the `held` ones and other links, and a held part
  /// against anything but the robot; over 5 N. Keys: "finger_left_link ~ part-12",
  /// "held part-03 ~ part-12".
  struct StrongestContact {
    double force = 0.0;                             ///< N
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< where, at that force
  };
  void AddRobotContactsLocked(const std::vector<Contact>& contacts, const std::set<int>& held,
                              std::map<std::string, StrongestContact>* strongest) const;
  /// The running trajectory's contacts, strongest first ("; on the way the robot pressed on
  /// finger_left_link ~ part-12 (41 N at most, at (0.61, -0.12, 0.85) m in world)"), "" when
  /// none. Appended to tracking failures
  /// so a blocked motion names its obstacle.
  std::string RobotContactsLocked() const;
  /// " (joint_3 off by 0.02 at 1.1, effort 40 of 87, limits [-2.9, 2.9])": the joint furthest
  /// from the running trajectory's last sample.
  std::string WorstJointLocked() const;

  absl::Status ResetLocked(const ResetCommand& command);

  RobotSimOptions options_;
  std::unique_ptr<model::RobotModel> robot_;
  model::CellDescription cell_;
  model::PartLibrary parts_;
  RandomizationConfig configured_randomization_;

  mutable std::mutex mu_;
  std::condition_variable progress_cv_;
  std::unique_ptr<PhysicsWorld> world_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<JointController> controller_;
  std::unique_ptr<ThermalModel> thermal_;
  MachineModel machine_{MachineParams{}};
  BinShaker shaker_;
  SafetyController safety_;
  HeartbeatWatchdog watchdog_;
  SafetyInputs safety_inputs_;
  RandomizationConfig randomization_;
  EpisodeRandomization episode_;
  std::mt19937_64 rng_{1};
  std::mt19937_64 sensor_rng_{2};
  uint64_t seed_ = 1;
  TimeMode time_mode_ = TimeMode::kRealTime;

  // Robot state.
  Eigen::VectorXd q_hold_;  ///< brake/hold target
  Eigen::VectorXd last_tau_;
  struct ActiveTrajectory;
  std::unique_ptr<ActiveTrajectory> trajectory_;
  std::map<std::string, ExecutionProgress> finished_;  ///< last progress of ended trajectories
  std::deque<std::string> finished_order_;  ///< their ids, oldest first (bounded history)
  uint64_t trajectory_counter_ = 0;
  std::vector<Eigen::VectorXd> path_history_;  ///< for the watchdog retreat
  struct GripperState;
  std::unique_ptr<GripperState> gripper_;
  struct WalkState;
  std::unique_ptr<WalkState> walk_;
  std::string station_;  ///< current station, "" while walking
  Eigen::Isometry3d X_W_base_true_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_W_base_odometry_ = Eigen::Isometry3d::Identity();
  double vibration_phase_ = 0.0;
  double last_walk_end_ = -1e9;
  std::string retreat_reason_;
  bool retreating_ = false;

  // Camera. X_optical_C_nominal_ corrects the URDF's camera_optical frame (identity until a
  // calibration is written back).
  CameraModel factory_camera_;  ///< the datasheet camera: the true one is this plus the errors
  CameraModel nominal_camera_;  ///< what the robot reports
  Eigen::Isometry3d X_link_C_nominal_ = Eigen::Isometry3d::Identity();
  std::map<std::string, model::TriangleMesh> part_meshes_;  ///< by part type

  // Parts and faults.
  std::vector<PartRecord> part_records_;
  std::vector<ActiveFault> faults_;
  uint64_t fault_counter_ = 0;
  bool FaultActiveLocked(FaultType type) const;
  uint32_t robot_collisions_ = 0;
  std::set<std::string> collision_pairs_;
  double max_penetration_ = 0.0;

  // Render objects: id per robot link / solid / part.
  std::map<std::string, int> link_objects_;
  std::map<std::string, int> solid_objects_;
  std::map<int, int> part_objects_;

  bool reanchor_ = false;  ///< the loop re-anchors its pacing (after Reset)
  std::atomic<bool> running_{false};
  /// FaultActiveLocked(kDroppedHeartbeats), kept by every change of faults_ and every step, so
  /// that Heartbeat() needs no lock: a heartbeat waiting on mu_ behind the fast-mode stepping
  /// thread arrived late on a loaded machine and tripped the 500 ms watchdog.
  std::atomic<bool> heartbeats_dropped_{false};
  /// SafetyLocked() and the sim time after every step, for PublishedSafety().
  void PublishSafetyLocked();
  SafetySnapshot SafetyLocked() const;
  mutable std::mutex published_mu_;
  SafetySnapshot published_safety_;
  double published_time_ = 0.0;
  std::thread thread_;
};

}  // namespace cell::sim
