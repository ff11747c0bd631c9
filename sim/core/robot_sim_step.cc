// RobotSim: one control period, and the episode reset.
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
namespace {

double Smooth(double s) {  // quintic 0→1 with zero velocity and acceleration at the ends
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 + s * (-15 + 6 * s));
}

}  // namespace

absl::Status RobotSim::ResetLocked(const ResetCommand& c) {
  if (trajectory_ != nullptr) FinishTrajectoryLocked(ExecutionOutcome::kCancelled, "reset");
  if (walk_ != nullptr && walk_->active) {
    walk_->active = false;
    walk_->result.outcome = WalkOutcome::kSafetyStop;
    ++walk_->generation;
  }
  if (gripper_ != nullptr && gripper_->active) {
    gripper_->active = false;
    ++gripper_->generation;
  }
  shaker_ = BinShaker();  // the new world's bin rests where the cell puts it
  seed_ = c.seed;
  rng_.seed(c.seed);
  sensor_rng_.seed(c.seed ^ 0x9e3779b97f4a7c15ull);
  randomization_ = c.overrides.has_value()
                       ? *c.overrides
                       : (c.randomize ? configured_randomization_ : NoRandomization());
  const model::Station* station =
      cell_.FindStation(c.start_station.empty() ? options_.start_station : c.start_station);
  episode_ = Sample(randomization_, rng_, station->X_W_base.translation());

  PhysicsOptions physics;
  physics.time_step = 1.0 / options_.control_rate_hz;
  CELL_ASSIGN_OR_RETURN(world_, PhysicsWorld::Create(*robot_, cell_, parts_, physics));

  // Fill the bin with the robot out of the way, so that nothing but the parts moves.
  Eigen::Isometry3d parked = Eigen::Isometry3d::Identity();
  parked.translation() = Eigen::Vector3d(0, 0, -20);
  world_->SetBasePose(parked);
  std::vector<std::string> types;
  int count = 0;
  for (const PartCountSpec& p : c.parts.empty() ? options_.default_parts : c.parts) {
    for (int i = 0; i < p.count; ++i) types.push_back(p.type);
    count += p.count;
  }
  part_records_.clear();
  if (count > 0) {
    CELL_ASSIGN_OR_RETURN(std::vector<int> ids, FillBin(*world_, cell_, types, count, c.seed));
    for (size_t i = 0; i < ids.size(); ++i) {
      PartRecord r;
      r.id = absl::StrCat(i < 9 ? "part-0" : "part-", i + 1);
      r.type = types[i];
      r.body = ids[i];
      part_records_.push_back(r);
    }
  }

  station_ = station->name;
  X_W_base_odometry_ = station->X_W_base;
  X_W_base_true_ = station->X_W_base;
  X_W_base_true_.translation().z() +=
      station->name == "cnc" ? episode_.floor_height_at_cnc : episode_.floor_height_at_bin;
  world_->SetBasePose(X_W_base_true_);
  const Eigen::VectorXd q0 = robot_->named_poses().at("home");
  world_->SetJointState(q0);
  q_hold_ = q0;
  last_tau_ = Eigen::VectorXd::Zero(q0.size());
  controller_->SetPayload(std::nullopt);  // a new episode starts with empty jaws
  path_history_.clear();
  last_walk_end_ = -1e9;
  vibration_phase_ = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng_);

  ThermalParams thermal;
  thermal.damping_rise = randomization_.warm_damping_increase;
  thermal.ambient_c = 22.0;
  thermal_ = std::make_unique<ThermalModel>(static_cast<int>(q0.size()), thermal);
  thermal_->SetAll(randomization_.initial_joint_temperature_degc);
  MachineParams machine = options_.machine;
  if (cell_.door.travel > 0) machine.door_travel = cell_.door.travel;
  if (cell_.door.speed > 0) machine.door_speed = cell_.door.speed;
  if (cell_.conveyor.speed > 0) machine.conveyor_speed = cell_.conveyor.speed;
  machine_ = MachineModel(machine);
  safety_ = SafetyController();
  safety_inputs_ = SafetyInputs();
  faults_.clear();
  heartbeats_dropped_ = false;
  watchdog_.Disarm(options_.wall_clock());
  retreating_ = false;
  retreat_reason_.clear();
  PublishSafetyLocked();
  const uint64_t generation = gripper_ != nullptr ? gripper_->generation + 1 : 0;
  gripper_ = std::make_unique<GripperState>();
  gripper_->generation = generation;
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  if (finger >= 0) {
    gripper_->target = gripper_->ramp = q0[finger];
  }
  robot_collisions_ = 0;
  collision_pairs_.clear();
  max_penetration_ = 0.0;
  CELL_RETURN_IF_ERROR(BuildRenderSceneLocked());
  reanchor_ = true;
  return absl::OkStatus();
}

void RobotSim::UpdateFaultsLocked() {
  const double t = world_->time();
  const auto wall = options_.wall_clock();
  SafetyInputs inputs;
  for (auto it = faults_.begin(); it != faults_.end();) {
    const FaultCommand& f = it->command;
    if (t < it->starts) {
      ++it;
      continue;
    }
    const bool wall_timed = f.type == FaultType::kDroppedHeartbeats;
    const bool expired =
        f.duration_s > 0 &&
        (wall_timed ? std::chrono::duration<double>(wall - it->wall_start).count() >= f.duration_s
                    : t >= it->starts + f.duration_s);
    // One-shot faults act once, when they start.
    if (f.type == FaultType::kJointOverheat) {
      const double temp = f.magnitude > 0 ? f.magnitude : 80.0;
      for (int i = 0; i < thermal_->temperatures().size(); ++i) {
        if (f.joint < 0 || f.joint == i) thermal_->SetTemperature(i, temp);
      }
      it = faults_.erase(it);
      continue;
    }
    if (f.type == FaultType::kBaseOffset) {
      Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
      d.translation() = Eigen::Vector3d(f.offset.x(), f.offset.y(), 0);
      d.linear() = Eigen::AngleAxisd(f.offset.z(), Eigen::Vector3d::UnitZ()).matrix();
      X_W_base_true_ = X_W_base_true_ * d;
      it = faults_.erase(it);
      continue;
    }
    if (expired) {
      it = faults_.erase(it);
      continue;
    }
    if (f.type == FaultType::kEmergencyStop) inputs.estop_pressed = true;
    if (f.type == FaultType::kLightCurtainBreach) inputs.light_curtain_interrupted = true;
    if (f.type == FaultType::kDoorInterlock) inputs.door_interlock_open = true;
    ++it;
  }
  safety_inputs_ = inputs;
  heartbeats_dropped_ = FaultActiveLocked(FaultType::kDroppedHeartbeats);
}

void RobotSim::UpdateSafetyLocked() {
  const bool was_stopped = safety_.stopped();
  safety_.Update(safety_inputs_, world_->time());
  if (safety_.stopped() && !was_stopped) {
    // Protective stop, this very control period: hold where the arm is (brakes), keep the grip.
    q_hold_ = world_->JointPositions();
    if (trajectory_ != nullptr) {
      FinishTrajectoryLocked(ExecutionOutcome::kSafetyStop,
                             absl::StrCat("safety stop: ", SafetyCauseName(safety_.cause())));
    }
    retreating_ = false;
    if (walk_ != nullptr && walk_->active) {
      walk_->active = false;
      walk_->result.outcome = WalkOutcome::kSafetyStop;
      walk_->result.station.clear();
      walk_->result.X_W_base_odometry = X_W_base_odometry_;
      walk_->result.duration = world_->time() - walk_->start;
      ++walk_->generation;
      station_.clear();
    }
  }
}

void RobotSim::UpdateWalkLocked() {
  const double t = world_->time();
  if (walk_ != nullptr && walk_->active) {
    const double s = Smooth((t - walk_->start) / walk_->duration);
    X_W_base_true_ = InterpolateBase(walk_->from, walk_->to_true, s);
    X_W_base_odometry_ = InterpolateBase(walk_->from, walk_->to_odometry, s);
    if (s >= 1.0) {
      walk_->active = false;
      station_ = walk_->target;
      last_walk_end_ = t;
      path_history_.clear();
      walk_->result.outcome = WalkOutcome::kArrived;
      walk_->result.station = walk_->target;
      walk_->result.X_W_base_odometry = X_W_base_odometry_;
      walk_->result.duration = t - walk_->start;
      ++walk_->generation;
    }
  }
  Eigen::Isometry3d X = X_W_base_true_;
  X.translation() += VibrationOffset(randomization_, t - last_walk_end_, vibration_phase_);
  world_->SetBasePose(X);
}

void RobotSim::StepLocked() {
  const double dt = world_->time_step();
  UpdateFaultsLocked();
  UpdateSafetyLocked();
  if (!safety_.stopped() && watchdog_.CheckTripped(options_.wall_clock())) {
    StartRetreatLocked(absl::StrCat("no heartbeat for ", watchdog_.timeout().count(), " ms"));
  }
  UpdateWalkLocked();

  const Eigen::VectorXd q = world_->JointPositions();
  const Eigen::VectorXd qd = world_->JointVelocities();
  Eigen::VectorXd q_des = q_hold_;
  Eigen::VectorXd qd_des = Eigen::VectorXd::Zero(q.size());
  Eigen::VectorXd qdd_des = Eigen::VectorXd::Zero(q.size());
  bool feedforward = false;
  if (!safety_.stopped()) {
    UpdateMotionLocked(q_des, qd_des, qdd_des);
    if (trajectory_ != nullptr) feedforward = trajectory_->options.feedforward;
  }
  double finger_force = 0.0;
  UpdateGripperLocked(finger_force);

  Eigen::VectorXd tau = controller_->Command(q, qd, q_des, qd_des, qdd_des,
                                             thermal_->temperatures(), feedforward, X_W_base_true_);
  tau += controller_->PlantTorques(qd, thermal_->DampingFactors());
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  if (finger >= 0) tau[finger] = finger_force;
  world_->SetJointTorques(tau);
  world_->Step();
  last_tau_ = tau;
  thermal_->Step(tau, qd, dt);

  const double t = world_->time();
  machine_.Step(t, dt);
  world_->SetDoorOpening(machine_.door_opening());
  world_->SetConveyorSpeed(machine_.conveyor_speed());
  if (const std::optional<Eigen::Vector3d> shake = shaker_.Step(t)) world_->SetBinOffset(*shake);
  // Bookkeeping every 10 ms (deliveries off the conveyor's end, machined parts, collisions,
  // the trajectory's contacts): the contacts and the held parts are found once for all of it.
  const bool bookkeeping = std::fmod(t, 0.01) < dt;
  std::vector<Contact> contacts;
  std::set<int> held;
  if (bookkeeping) {
    contacts = world_->Contacts();
    held = HeldPartsLocked(contacts);
  }
  RecordProgressLocked(q_des, bookkeeping ? &contacts : nullptr, held);

  if (bookkeeping) {
    std::map<int, PartBody> bodies;
    for (const PartBody& b : world_->Parts()) bodies[b.id] = b;
    for (PartRecord& r : part_records_) {
      auto it = bodies.find(r.body);
      if (r.body < 0 || it == bodies.end()) continue;
      bool seated = false;
      double pe = 0, re = 0;
      const PartLocationKind where = ClassifyLocked(it->second, held, &seated, &pe, &re);
      if (where == PartLocationKind::kDelivered) {
        world_->RemovePart(r.body);
        r.body = -1;
        r.delivered = true;
      } else if (where == PartLocationKind::kFixture && machine_.machining() == Machining::kDone) {
        r.machined = true;
      }
    }
    for (const Contact& c : contacts) {
      const bool a_link = c.body_a.rfind("link:", 0) == 0;
      const bool b_link = c.body_b.rfind("link:", 0) == 0;
      const bool a_solid = c.body_a.rfind("solid:", 0) == 0;
      const bool b_solid = c.body_b.rfind("solid:", 0) == 0;
      if ((a_link && b_solid) || (b_link && a_solid) || (a_link && b_link)) {
        if (c.normal_force > 5.0) {
          ++robot_collisions_;
          collision_pairs_.insert(a_link ? c.body_a + " ~ " + c.body_b
                                         : c.body_b + " ~ " + c.body_a);
        }
      }
    }
  }
  PublishSafetyLocked();
}

}  // namespace cell::sim
