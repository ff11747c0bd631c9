// RobotSim: the rendered scene, the cameras and the ground truth.
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/render/fiducial.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
namespace {

absl::StatusOr<model::TriangleMesh> MergeShapes(const std::vector<model::PlacedShape>& shapes) {
  model::TriangleMesh out;
  for (const model::PlacedShape& s : shapes) {
    CELL_ASSIGN_OR_RETURN(model::TriangleMesh m, model::Tessellate(s.shape));
    const model::TriangleMesh t = model::Transformed(m, s.X_parent_shape);
    const int base = static_cast<int>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), t.vertices.begin(), t.vertices.end());
    out.normals.insert(out.normals.end(), t.normals.begin(), t.normals.end());
    for (const auto& tri : t.triangles)
      out.triangles.push_back(tri + Eigen::Vector3i::Constant(base));
  }
  if (out.normals.size() != out.vertices.size()) {
    out.normals.clear();
    model::ComputeVertexNormals(out);
  }
  return out;
}

// The printed tag of a marker plate: the cell's fiducial whose id the plate's name carries
// ("tag_<id>"), placed where the cell description puts it relative to the plate. None for
// other solids, plates without a matching fiducial, or families the renderer cannot print.
FiducialTexture MarkerTexture(const model::CellDescription& cell, const model::Solid& solid) {
  if (solid.category != "marker" || solid.name.rfind("tag_", 0) != 0) return {};
  for (const model::Fiducial& f : cell.fiducials) {
    if (solid.name != absl::StrCat("tag_", f.id)) continue;
    auto t = AprilTagTexture(f.family, f.id, f.size, solid.X_W_solid.inverse() * f.X_W_tag);
    if (t.ok()) return *std::move(t);
  }
  return {};
}

}  // namespace

absl::Status RobotSim::BuildRenderSceneLocked() {
  CELL_ASSIGN_OR_RETURN(renderer_, Renderer::Create(options_.render_threads));
  link_objects_.clear();
  solid_objects_.clear();
  part_objects_.clear();
  for (const model::Link& link : robot_->links()) {
    if (link.visual.empty()) continue;
    CELL_ASSIGN_OR_RETURN(model::TriangleMesh mesh, MergeShapes(link.visual));
    Surface surface;
    surface.material = link.material;
    CELL_ASSIGN_OR_RETURN(link_objects_[link.name], renderer_->AddObject(mesh, surface));
  }
  for (const model::Solid& solid : cell_.solids) {
    if (solid.shapes.empty()) continue;
    CELL_ASSIGN_OR_RETURN(model::TriangleMesh mesh, MergeShapes(solid.shapes));
    Surface surface;
    surface.material = solid.material;
    surface.fiducial = MarkerTexture(cell_, solid);
    CELL_ASSIGN_OR_RETURN(const int id, renderer_->AddObject(mesh, surface));
    solid_objects_[solid.name] = id;
    renderer_->SetPose(id, solid.X_W_solid);
  }
  std::uniform_int_distribution<uint32_t> seed(1, 1u << 30);
  for (const PartRecord& r : part_records_) {
    const model::PartType* type = parts_.Find(r.type);
    if (part_meshes_.count(r.type) == 0) {
      CELL_ASSIGN_OR_RETURN(part_meshes_[r.type], model::LoadMesh(type->mesh_ply));
    }
    Surface surface;
    surface.material = type->material;
    surface.stain_coverage = episode_.stain_coverage;
    surface.stain_seed = seed(rng_);
    CELL_ASSIGN_OR_RETURN(part_objects_[r.body],
                          renderer_->AddObject(part_meshes_.at(r.type), surface));
  }
  SyncRenderPosesLocked();
  return absl::OkStatus();
}

void RobotSim::SyncRenderPosesLocked() {
  const Eigen::Isometry3d X_W_base = world_->BasePose();
  const auto poses = robot_->LinkPoses(world_->JointPositions());
  for (const auto& [link, id] : link_objects_) {
    auto it = poses.find(link);
    if (it != poses.end()) renderer_->SetPose(id, X_W_base * it->second);
  }
  if (const model::Solid* door = cell_.FindSolid(cell_.door.solid); door != nullptr) {
    if (auto it = solid_objects_.find(door->name); it != solid_objects_.end()) {
      Eigen::Isometry3d X = door->X_W_solid;
      X.translation() += cell_.door.open_direction_W * machine_.door_opening();
      renderer_->SetPose(it->second, X);
    }
  }
  std::map<int, const PartBody*> bodies;
  const std::vector<PartBody> parts = world_->Parts();
  for (const PartBody& b : parts) bodies[b.id] = &b;
  for (const auto& [body, id] : part_objects_) {
    auto it = bodies.find(body);
    renderer_->SetVisible(id, it != bodies.end());
    if (it != bodies.end()) renderer_->SetPose(id, it->second->X_W_part);
  }
}

Eigen::Isometry3d RobotSim::TrueCameraPoseLocked() const {
  const Eigen::Isometry3d X_base_optical =
      *robot_->ForwardKinematics(world_->JointPositions(), "camera_optical");
  Eigen::Isometry3d err = Eigen::Isometry3d::Identity();
  err.translation() = episode_.camera.mount_translation;
  const Eigen::Vector3d r = episode_.camera.mount_rotation;
  if (r.norm() > 0) err.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).matrix();
  return world_->BasePose() * X_base_optical * err;
}

Eigen::Isometry3d RobotSim::NominalCameraPoseInBaseLocked() const {
  return *robot_->ForwardKinematics(world_->JointPositions(), "camera_optical") * X_link_C_nominal_;
}

CameraModel RobotSim::TrueCameraLocked() const {
  // The true camera is the factory nominal with the episode's errors (not the written-back one).
  CameraModel c = factory_camera_;
  c.fx *= episode_.camera.fx_scale;
  c.fy *= episode_.camera.fy_scale;
  c.cx += episode_.camera.cx_offset;
  c.cy += episode_.camera.cy_offset;
  c.k1 += episode_.camera.k1;
  return c;
}

std::set<int> RobotSim::HeldPartsLocked() const { return HeldPartsLocked(world_->Contacts()); }

std::set<int> RobotSim::HeldPartsLocked(const std::vector<Contact>& contacts) const {
  std::set<int> held;
  const model::Joint* left = robot_->FindJoint("finger_left");
  const model::Joint* right = robot_->FindJoint("finger_right");
  if (left == nullptr || right == nullptr) return held;
  const std::string left_link = "link:" + left->child_link;
  const std::string right_link = "link:" + right->child_link;
  std::map<int, int> mask;  // part id -> 1 left jaw, 2 right jaw
  for (const Contact& c : contacts) {
    for (const auto& [jaw, other] :
         {std::pair{&c.body_a, &c.body_b}, std::pair{&c.body_b, &c.body_a}}) {
      if (other->rfind("part:", 0) != 0) continue;
      const int id = std::atoi(other->c_str() + 5);
      if (*jaw == left_link) mask[id] |= 1;
      if (*jaw == right_link) mask[id] |= 2;
    }
  }
  for (const auto& [id, m] : mask) {
    if (m == 3) held.insert(id);
  }
  return held;
}

PartLocationKind RobotSim::ClassifyLocked(const PartBody& b, const std::set<int>& held,
                                          bool* seated, double* pe, double* re) const {
  *seated = false;
  *pe = *re = 0.0;
  if (held.count(b.id) > 0) return PartLocationKind::kGripper;
  const Eigen::Vector3d p = b.X_W_part.translation();
  const model::PartType* type = nullptr;
  for (const PartRecord& r : part_records_) {
    if (r.body == b.id) type = parts_.Find(r.type);
  }
  if (type != nullptr) {
    const Eigen::Isometry3d X_W_seat = cell_.fixture.X_W_fixture * type->X_fixture_P;
    const double d = (X_W_seat.translation() - p).norm();
    if (d < 0.05) {
      *pe = d;
      // Up to the part's rotational symmetries about P's axes (the bracket turned 180° about
      // its z sits on the pins as well).
      *re = std::numeric_limits<double>::infinity();
      for (const Eigen::Matrix3d& R_sym : model::SymmetryRotations(*type)) {
        *re = std::min(*re, RotationAngle(X_W_seat.linear() * R_sym, b.X_W_part.linear()));
      }
      *seated = d <= cell_.fixture.seat_tolerance_m && *re <= cell_.fixture.seat_tolerance_rad;
      return PartLocationKind::kFixture;
    }
  }
  const model::Conveyor& cv = cell_.conveyor;
  const Eigen::Vector3d p_belt = cv.X_W_belt.inverse() * p;
  if (std::abs(p_belt.y()) < cv.width / 2 + 0.05 && p_belt.z() > -0.05 && p_belt.z() < 0.25) {
    if (p_belt.x() > cv.length / 2 + 0.02) return PartLocationKind::kDelivered;
    if (std::abs(p_belt.x()) <= cv.length / 2 + 0.02) return PartLocationKind::kConveyor;
  }
  const Eigen::Vector3d p_bin = cell_.bin.X_W_bin.inverse() * p;
  const Eigen::Vector3d& s = cell_.bin.inner_size;
  if (std::abs(p_bin.x()) < s.x() / 2 + 0.01 && std::abs(p_bin.y()) < s.y() / 2 + 0.01 &&
      p_bin.z() > -0.03 && p_bin.z() < s.z() + 0.1) {
    return PartLocationKind::kBin;
  }
  if (p.z() < 0.25) return PartLocationKind::kFloor;
  return PartLocationKind::kOther;
}

GroundTruth RobotSim::TruthLocked() const {
  GroundTruth g;
  g.sim_time = world_->time();
  g.X_W_base = world_->BasePose();
  g.X_W_base_odometry = X_W_base_odometry_;
  g.true_camera = TrueCameraLocked();
  g.X_base_C_true = g.X_W_base.inverse() * TrueCameraPoseLocked();
  g.robot_collisions = robot_collisions_;
  g.max_penetration = max_penetration_;
  g.collision_pairs.assign(collision_pairs_.begin(), collision_pairs_.end());
  std::map<int, PartBody> bodies;
  for (const PartBody& b : world_->Parts()) bodies[b.id] = b;
  const std::set<int> held = HeldPartsLocked();
  const Eigen::Isometry3d X_W_tcp =
      g.X_W_base * *robot_->ForwardKinematics(world_->JointPositions(), "tcp");
  for (const PartRecord& r : part_records_) {
    PartTruthValue t;
    t.id = r.id;
    t.type = r.type;
    t.machined = r.machined;
    if (r.delivered || r.body < 0) {
      t.location = PartLocationKind::kDelivered;
    } else {
      const PartBody& b = bodies.at(r.body);
      t.X_W_part = b.X_W_part;
      t.location =
          ClassifyLocked(b, held, &t.seated, &t.seat_position_error, &t.seat_rotation_error);
      if (t.location == PartLocationKind::kGripper) t.X_tcp_part = X_W_tcp.inverse() * b.X_W_part;
    }
    g.parts.push_back(t);
  }
  return g;
}

}  // namespace cell::sim
