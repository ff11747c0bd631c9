// Request checks and scene construction for every planning RPC.
#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/planner_impl.h"
#include "services/motion/core/scene_sources.h"

namespace cell::motion::internal {
namespace {

absl::Status Invalid(const std::string& message) { return absl::InvalidArgumentError(message); }

double Scaling(double value) { return value > 0.0 ? value : 1.0; }

absl::Status CheckScaling(double value, const std::string& field) {
  if (!std::isfinite(value) || value < 0.0 || value > 1.0) {
    return Invalid(absl::StrFormat("%s = %g outside (0, 1] (0 means 1)", field, value));
  }
  return absl::OkStatus();
}

}  // namespace

std::string DescribeContact(const Contact& c) {
  return absl::StrFormat("%s with %s, %.1f mm", c.link, c.obstacle, c.penetration * 1e3);
}

void SetGripperWidth(const MotionPlanner::Impl& impl, double width, Eigen::VectorXd* q) {
  const Kinematics& k = *impl.kinematics;
  for (int j : impl.gripper_joints) {
    (*q)[j] = std::clamp(width / 2.0, k.lower()[j], k.upper()[j]);
  }
}

absl::StatusOr<int> TipLink(const MotionPlanner::Impl& impl, const std::string& name,
                            const std::string& field) {
  const std::string link = name.empty() ? "tcp" : name;
  const int index = impl.kinematics->LinkIndex(link);
  if (index < 0)
    return Invalid(absl::StrCat(field, " = \"", link, "\" is not a link of ", impl.robot->name()));
  return index;
}

absl::StatusOr<Eigen::VectorXd> GroupPositions(const MotionPlanner::Impl& impl,
                                               const std::vector<int>& group,
                                               const JointStateIn& state, const std::string& field,
                                               double bounds_tolerance) {
  const auto& names = impl.robot->actuated_joints();
  const Kinematics& k = *impl.kinematics;
  if (state.position.size() != state.name.size()) {
    return Invalid(absl::StrFormat("%s.positions has %d values for %d names", field,
                                   state.position.size(), state.name.size()));
  }
  Eigen::VectorXd out = Eigen::VectorXd::Constant(static_cast<int>(group.size()), NAN);
  std::set<std::string> seen;
  for (size_t i = 0; i < state.name.size(); ++i) {
    const std::string& n = state.name[i];
    if (!seen.insert(n).second) {
      return Invalid(absl::StrFormat("%s.names[%d] = \"%s\" is given twice", field, i, n));
    }
    int qi = -1;
    for (size_t a = 0; a < names.size(); ++a) {
      if (names[a] == n) qi = static_cast<int>(a);
    }
    if (qi < 0) {
      return Invalid(absl::StrFormat("%s.names[%d] = \"%s\" is not an actuated joint of %s", field,
                                     i, n, impl.robot->name()));
    }
    const double v = state.position[i];
    if (!std::isfinite(v)) {
      return Invalid(absl::StrFormat("%s.positions[%d] (%s) = %g is not finite", field, i, n, v));
    }
    for (size_t g = 0; g < group.size(); ++g) {
      if (group[g] != qi) continue;
      if (v < k.lower()[qi] - bounds_tolerance || v > k.upper()[qi] + bounds_tolerance) {
        return Invalid(absl::StrFormat("%s.positions[%d] (%s) = %g outside the limits [%g, %g]",
                                       field, i, n, v, k.lower()[qi], k.upper()[qi]));
      }
      out[static_cast<int>(g)] = std::clamp(v, k.lower()[qi], k.upper()[qi]);
    }
  }
  for (size_t g = 0; g < group.size(); ++g) {
    if (std::isnan(out[static_cast<int>(g)])) {
      return Invalid(
          absl::StrFormat("%s is missing joint \"%s\" of the group", field, names[group[g]]));
    }
  }
  return out;
}

absl::Status AttachObject(const MotionPlanner::Impl& impl, const AttachedIn& in,
                          const std::string& field, SceneGeometry* scene) {
  if (in.id.empty()) return Invalid(field + ".id is empty");
  const int link = impl.kinematics->LinkIndex(in.link);
  if (link < 0) {
    return Invalid(
        absl::StrCat(field, ".link = \"", in.link, "\" is not a link of ", impl.robot->name()));
  }
  AttachedBody body;
  body.id = in.id;
  body.link = link;
  body.X_link_body = in.X_link_object;
  body.touch_links = in.touch_links;
  for (size_t i = 0; i < in.touch_links.size(); ++i) {
    if (impl.kinematics->LinkIndex(in.touch_links[i]) < 0) {
      return Invalid(absl::StrFormat("%s.touch_links[%d] = \"%s\" is not a link", field, i,
                                     in.touch_links[i]));
    }
  }
  if (!in.part_type.empty()) {
    const model::PartType* part = impl.parts ? impl.parts->Find(in.part_type) : nullptr;
    if (part == nullptr) {
      return Invalid(
          absl::StrCat(field, ".part_type = \"", in.part_type, "\" is not in the part library"));
    }
    model::PlacedShape shape;
    shape.shape.type = model::ShapeType::kMesh;
    shape.shape.mesh_path = part->mesh_stl;
    body.shapes.push_back(shape);
  } else {
    if (in.shapes.empty()) return Invalid(field + " has neither part_type nor shapes");
    body.shapes = in.shapes;
  }
  scene->attached.push_back(std::move(body));
  return absl::OkStatus();
}

absl::StatusOr<SceneGeometry> BuildScene(const MotionPlanner::Impl& impl, const SceneIn& in,
                                         Eigen::Isometry3d* X_world_base) {
  SceneGeometry scene;
  *X_world_base = Eigen::Isometry3d::Identity();
  if (!in.moveit_scene_yaml.empty()) {
    auto loaded = LoadMoveItScene(in.moveit_scene_yaml);
    if (!loaded.ok()) {
      return Invalid(absl::StrCat("scene.moveit_scene_yaml: ", loaded.status().message()));
    }
    scene = std::move(*loaded);
    if (in.X_world_base) *X_world_base = *in.X_world_base;
    // A scene written for another setup of the robot may list ACM entries for links this
    // model does not have (sensors, other end effectors): they cannot collide, drop them.
    std::set<std::string> known{"*", "occupancy"};
    for (const model::Link& link : impl.robot->links()) known.insert(link.name);
    for (const Obstacle& o : scene.obstacles) known.insert(o.name);
    std::vector<std::pair<std::string, std::string>> kept;
    for (auto& pair : scene.allowed) {
      if (known.count(pair.first) && known.count(pair.second)) kept.push_back(std::move(pair));
    }
    scene.allowed = std::move(kept);
  } else {
    if (!in.X_world_base) return Invalid("scene.x_world_base is required");
    *X_world_base = *in.X_world_base;
    if (impl.cell) {
      double door = 0.0;
      for (const auto& [name, value] : in.articulations) {
        if (name != impl.cell->door.solid) {
          return Invalid(absl::StrCat(
              "scene.articulations: \"", name,
              "\" is not an articulated object of the cell (known: ", impl.cell->door.solid, ")"));
        }
        if (!std::isfinite(value) || value < -1e-9 || value > impl.cell->door.travel + 1e-9) {
          return Invalid(absl::StrFormat("scene.articulations[%s].position = %g outside [0, %g]",
                                         name, value, impl.cell->door.travel));
        }
        door = value;
      }
      scene.obstacles = CellObstacles(*impl.cell, *X_world_base, door);
      for (const model::Solid& solid : impl.cell->solids) {
        if (solid.category != "floor") continue;
        for (const std::string& link : impl.root_fixed_links) {
          scene.allowed.emplace_back(link, solid.name);
        }
      }
    } else if (!in.articulations.empty()) {
      return Invalid("scene.articulations given but the service has no cell description");
    }
  }
  const Eigen::Isometry3d X_base_world = X_world_base->inverse();
  std::set<std::string> ids;
  for (const auto& o : scene.obstacles) ids.insert(o.name);
  for (size_t i = 0; i < in.objects.size(); ++i) {
    const ObjectIn& o = in.objects[i];
    const std::string field = absl::StrFormat("scene.objects[%d]", i);
    if (o.id.empty()) return Invalid(field + ".id is empty");
    if (!ids.insert(o.id).second) {
      return Invalid(absl::StrCat(field, ".id = \"", o.id, "\" is not unique in the scene"));
    }
    Obstacle obstacle;
    obstacle.name = o.id;
    if (o.frame == "world") {
      obstacle.X_base_obstacle = X_base_world * o.X_frame_object;
    } else if (o.frame == "base" || o.frame.empty()) {
      obstacle.X_base_obstacle = o.X_frame_object;
    } else {
      return Invalid(absl::StrCat(field, ".frame = \"", o.frame,
                                  "\" is not a known frame (\"world\" or \"base\")"));
    }
    if (o.shapes.empty()) return Invalid(field + ".shapes is empty");
    obstacle.shapes = o.shapes;
    scene.obstacles.push_back(std::move(obstacle));
  }
  const OccupancyIn& occ = in.occupancy;
  if (!occ.points.empty()) {
    if (occ.frame != "base" && occ.frame != "world" && !occ.frame.empty()) {
      return Invalid(absl::StrCat("scene.occupancy.cloud.frame = \"", occ.frame,
                                  "\" is not a known frame (\"world\" or \"base\")"));
    }
    if (!occ.labels.empty() && occ.labels.size() != occ.points.size()) {
      return Invalid(absl::StrFormat("scene.occupancy.cloud.labels has %d values for %d points",
                                     occ.labels.size(), occ.points.size()));
    }
    const std::set<uint32_t> ignore(occ.ignore_labels.begin(), occ.ignore_labels.end());
    for (size_t i = 0; i < occ.points.size(); ++i) {
      if (!occ.labels.empty() && ignore.count(occ.labels[i])) continue;
      scene.occupancy_points.push_back(occ.frame == "world" ? X_base_world * occ.points[i]
                                                            : occ.points[i]);
    }
    scene.occupancy_resolution =
        occ.resolution > 0 ? occ.resolution : impl.config.occupancy_resolution;
  }
  for (size_t i = 0; i < in.attached.size(); ++i) {
    const std::string field = absl::StrFormat("scene.attached[%d]", i);
    if (!ids.insert(in.attached[i].id).second) {
      return Invalid(absl::StrCat(field, ".id = \"", in.attached[i].id, "\" is not unique"));
    }
    if (auto s = AttachObject(impl, in.attached[i], field, &scene); !s.ok()) return s;
  }
  for (const auto& pair : in.allowed_collisions) scene.allowed.push_back(pair);
  if (!std::isfinite(in.padding) || in.padding < 0) {
    return Invalid(absl::StrFormat("scene.padding = %g must be >= 0", in.padding));
  }
  scene.padding = in.padding > 0 ? in.padding : impl.config.default_padding;
  return scene;
}

absl::StatusOr<Problem> BuildProblem(const MotionPlanner::Impl& impl, const std::string& group,
                                     const JointStateIn& start, const SceneIn& scene_in,
                                     const PlanningOptions& options) {
  Problem p;
  p.t0 = Clock::now();
  const Kinematics& k = *impl.kinematics;
  auto g = k.Group(group);
  if (!g.ok()) return Invalid(absl::StrCat("group = \"", group, "\": ", g.status().message()));
  p.group = *g;
  for (int i : p.group) p.group_names.push_back(impl.robot->actuated_joints()[i]);
  CELL_RETURN_IF_ERROR(CheckScaling(options.velocity_scaling, "options.velocity_scaling"));
  CELL_RETURN_IF_ERROR(CheckScaling(options.acceleration_scaling, "options.acceleration_scaling"));
  CELL_RETURN_IF_ERROR(CheckScaling(options.jerk_scaling, "options.jerk_scaling"));
  if (!std::isfinite(options.validation_step) || options.validation_step < 0 ||
      options.validation_step > 0.005) {
    return Invalid(absl::StrFormat("options.validation_step = %g m outside (0, 0.005]",
                                   options.validation_step));
  }
  if (!std::isfinite(options.timeout_s) || options.timeout_s < 0) {
    return Invalid(absl::StrFormat("options.timeout_s = %g must be >= 0", options.timeout_s));
  }
  p.validation_step = options.validation_step > 0 ? options.validation_step : 0.005;
  p.timeout_s = options.timeout_s > 0 ? options.timeout_s : impl.config.default_timeout_s;
  p.seed = options.seed != 0 ? options.seed : impl.config.seed;
  p.planner =
      options.planner == PlannerKind::kDefault ? impl.config.default_planner : options.planner;
  p.skip_smoothing = options.skip_smoothing;
  p.stop = options.stop;

  // Start: every given joint checked; joints not given sit at their limit-clamped zero.
  const int n = k.num_positions();
  p.q_start = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) p.q_start[i] = std::clamp(0.0, k.lower()[i], k.upper()[i]);
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  {
    JointStateIn partial = start;
    if (partial.position.size() != partial.name.size()) {
      return Invalid(absl::StrFormat("start.positions has %d values for %d names",
                                     partial.position.size(), partial.name.size()));
    }
    // Check the given joints against the limits (all of them), then fill.
    for (size_t i = 0; i < start.name.size(); ++i) {
      JointStateIn one{{start.name[i]}, {start.position[i]}, {}};
      std::vector<int> idx;
      const auto& names = impl.robot->actuated_joints();
      for (int a = 0; a < n; ++a) {
        if (names[a] == start.name[i]) idx.push_back(a);
      }
      if (idx.empty()) {
        return Invalid(absl::StrFormat("start.names[%d] = \"%s\" is not an actuated joint of %s", i,
                                       start.name[i], impl.robot->name()));
      }
      auto v = GroupPositions(impl, idx, one, "start", impl.config.start_bounds_tolerance);
      if (!v.ok()) {
        return Invalid(absl::StrReplaceAll(
            std::string(v.status().message()),
            {{"start.positions[0]", absl::StrFormat("start.positions[%d]", i)}}));
      }
      p.q_start[idx[0]] = (*v)[0];
    }
    CELL_ASSIGN_OR_RETURN(Eigen::VectorXd qg, GroupPositions(impl, p.group, start, "start",
                                                             impl.config.start_bounds_tolerance));
    for (size_t i = 0; i < p.group.size(); ++i) p.q_start[p.group[i]] = qg[static_cast<int>(i)];
  }
  p.v_start = Eigen::VectorXd::Zero(static_cast<int>(p.group.size()));
  if (!start.velocity.empty()) {
    if (start.velocity.size() != start.name.size()) {
      return Invalid(absl::StrFormat("start.velocities has %d values for %d names",
                                     start.velocity.size(), start.name.size()));
    }
    for (size_t i = 0; i < start.name.size(); ++i) {
      if (!std::isfinite(start.velocity[i])) {
        return Invalid(absl::StrFormat("start.velocities[%d] (%s) = %g is not finite", i,
                                       start.name[i], start.velocity[i]));
      }
      for (size_t g2 = 0; g2 < p.group.size(); ++g2) {
        if (p.group_names[g2] != start.name[i]) continue;
        const double vmax = k.velocity()[p.group[g2]];
        if (std::abs(start.velocity[i]) > vmax + 1e-9) {
          return Invalid(absl::StrFormat("start.velocities[%d] (%s) = %g above the limit %g", i,
                                         start.name[i], start.velocity[i], vmax));
        }
        p.v_start[static_cast<int>(g2)] = start.velocity[i];
      }
    }
  }
  if (scene_in.gripper_width >= 0) {
    if (!std::isfinite(scene_in.gripper_width)) return Invalid("scene.gripper_width is not finite");
    SetGripperWidth(impl, scene_in.gripper_width, &p.q_start);
  }
  // The search keeps half a validation step from obstacles: between two states checked a step
  // apart no robot point comes closer to an obstacle than that, so paths found and shortcut
  // this way also hold under any denser check (the exact validation never pads).
  const double padding_floor = 0.5 * p.validation_step;
  const uint64_t key = SceneDigest(scene_in, padding_floor);
  if (std::shared_ptr<const BuiltScene> built = impl.scene_cache->Find(key)) {
    p.scene = built->scene;
    p.X_world_base = built->X_world_base;
    p.checker = built->checker;
  } else {
    CELL_ASSIGN_OR_RETURN(p.scene, BuildScene(impl, scene_in, &p.X_world_base));
    p.scene.padding = std::max(p.scene.padding, padding_floor);
    auto checker = CollisionChecker::Create(*impl.collision_model, p.scene);
    if (!checker.ok()) return Invalid(absl::StrCat("scene: ", checker.status().message()));
    p.checker = std::move(*checker);
    auto entry = std::make_shared<BuiltScene>();
    entry->scene = p.scene;
    entry->X_world_base = p.X_world_base;
    entry->checker = p.checker;
    impl.scene_cache->Put(key, std::move(entry));
  }

  const double vs = Scaling(options.velocity_scaling);
  const double as = Scaling(options.acceleration_scaling);
  const double js = Scaling(options.jerk_scaling);
  const int m = static_cast<int>(p.group.size());
  p.limits.velocity.resize(m);
  p.limits.acceleration.resize(m);
  p.limits.jerk.resize(m);
  for (int i = 0; i < m; ++i) {
    const int qi = p.group[i];
    p.limits.velocity[i] = k.velocity()[qi] * vs;
    // A robot without a limits file (e.g. a benchmark's URDF) gets acceleration and jerk limits
    // derived from its velocity limit: 5 /s and 50 /s^2 times it.
    const double a = k.acceleration()[qi] > 0 ? k.acceleration()[qi] : 5.0 * k.velocity()[qi];
    const double j = k.jerk()[qi] > 0 ? k.jerk()[qi] : 50.0 * k.velocity()[qi];
    p.limits.acceleration[i] = a * as;
    p.limits.jerk[i] = j * js;
  }
  return p;
}

StateChecker ExactChecker(const MotionPlanner::Impl& impl, const Problem& problem,
                          const Eigen::VectorXd& q_template) {
  const CollisionChecker* c = problem.checker.get();
  return StateChecker(
      *impl.kinematics,
      [c](const std::vector<Eigen::Isometry3d>& X, Contact* contact) {
        return c->IsFree(X, contact);
      },
      [c](const Eigen::VectorXd& dq) { return c->DisplacementBound(dq); }, q_template,
      problem.group);
}

StateChecker SearchChecker(const MotionPlanner::Impl& impl, const Problem& problem,
                           const Eigen::VectorXd& q_template) {
  const CollisionChecker* c = problem.checker.get();
  if (problem.scene.padding <= 0) return ExactChecker(impl, problem, q_template);
  return StateChecker(
      *impl.kinematics,
      [c](const std::vector<Eigen::Isometry3d>& X, Contact* contact) {
        if (c->IsFreePadded(X)) return true;
        if (contact != nullptr) c->IsFree(X, contact);
        return false;
      },
      [c](const Eigen::VectorXd& dq) { return c->DisplacementBound(dq); }, q_template,
      problem.group);
}

}  // namespace cell::motion::internal
