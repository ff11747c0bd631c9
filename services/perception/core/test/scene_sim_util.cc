#include "services/perception/core/test/scene_sim_util.h"

#include <cstdlib>
#include <map>
#include <random>

#include "absl/strings/str_format.h"
#include "services/common/model/shapes.h"

#include "gtest/gtest.h"

namespace cell::perception::testing {

std::string SourceDir() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return d != nullptr ? d : ".";
}

std::unique_ptr<sim::RobotSim> MakeSim(bool randomize, int parts) {
  sim::RobotSimOptions o;
  const std::string root = SourceDir();
  o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = root + "/sim/assets/robot/limits.yaml";
  o.cell_path = root + "/sim/assets/cell/cell.yaml";
  o.parts_dir = root + "/sim/assets/parts";
  o.randomization_path = root + "/sim/config/randomization.yaml";
  o.start_thread = false;
  o.randomize = randomize;
  o.default_parts = {{"bracket", parts}};
  auto sim = sim::RobotSim::Create(o);
  EXPECT_TRUE(sim.ok()) << sim.status() << " (CELL_SOURCE_DIR=" << root << ")";
  return sim.ok() ? std::move(*sim) : nullptr;
}

Intrinsics ToIntrinsics(const sim::CameraModel& c) {
  Intrinsics k;
  k.width = c.width;
  k.height = c.height;
  k.fx = c.fx;
  k.fy = c.fy;
  k.cx = c.cx;
  k.cy = c.cy;
  k.distortion = {c.k1, c.k2, c.p1, c.p2, c.k3};
  return k;
}

RgbdImage ToImage(const sim::RgbdImage& image) {
  RgbdImage out;
  out.width = image.width;
  out.height = image.height;
  out.depth = image.depth;
  out.rgb = image.rgb;
  return out;
}

absl::StatusOr<SimFrame> Capture(sim::RobotSim& sim, uint64_t seed, const std::string& pose,
                                 const std::string& joint, double delta,
                                 const sim::FaultCommand* fault) {
  sim::ResetCommand reset;
  reset.seed = seed;
  reset.randomize = sim.options().randomize;
  if (auto r = sim.Reset(reset); !r.ok()) return r.status();
  Eigen::VectorXd q = sim.robot().named_poses().at(pose);
  const auto& names = sim.robot().actuated_joints();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == joint) q[static_cast<int>(i)] += delta;
  }
  if (absl::Status s = sim.TeleportArm(q); !s.ok()) return s;
  sim.AdvanceForTest(0.3);
  if (fault != nullptr) {
    if (auto id = sim.InjectFault(*fault); !id.ok()) return id.status();
  }
  SimFrame f;
  auto capture = sim.CaptureRgbd();
  if (!capture.ok()) return capture.status();
  f.capture = std::move(*capture);
  if (fault != nullptr) {
    if (auto cleared = sim.ClearFaults(""); !cleared.ok()) return cleared.status();
  }
  f.truth = sim.Truth();
  f.image = ToImage(f.capture.image);
  f.true_intrinsics = ToIntrinsics(f.truth.true_camera);
  f.X_B_C_true = f.truth.X_base_C_true;
  f.min_depth = static_cast<float>(f.truth.true_camera.min_depth);
  f.max_depth = static_cast<float>(f.truth.true_camera.max_depth);
  const model::Bin& bin = sim.cell().bin;
  f.bin_true.X_B_bin = f.truth.X_W_base.inverse() * bin.X_W_bin;
  f.bin_true.inner_size = bin.inner_size;
  f.bin_true.wall_thickness = bin.wall_thickness;
  f.bin_prior = f.bin_true;
  f.bin_prior.X_B_bin = f.truth.X_W_base_odometry.inverse() * bin.X_W_bin;
  // Renderer ids: robot links with visuals, then workstation solids with shapes, then parts.
  int id = 0;
  for (const model::Link& link : sim.robot().links()) id += link.visual.empty() ? 0 : 1;
  for (const model::Solid& solid : sim.cell().solids) {
    if (solid.shapes.empty()) continue;
    if (solid.name == bin.solid) f.bin_object = id;
    ++id;
  }
  f.first_part_object = id;
  return f;
}

sim::RgbdImage RenderIdeal(sim::RobotSim& sim, const SimFrame& frame) {
  return sim.RenderView(frame.truth.true_camera, frame.truth.X_W_base * frame.X_B_C_true);
}

Eigen::Isometry3d Perturbed(const Eigen::Isometry3d& X_B_bin, double dx, double dy, double dyaw,
                            double dz) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.translation() = Eigen::Vector3d(dx, dy, dz);
  d.linear() = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()).matrix();
  return X_B_bin * d;
}

std::vector<double> VisibleFractions(sim::RobotSim& sim, const SimFrame& frame) {
  const sim::RgbdImage& ideal = frame.capture.image;
  std::vector<double> out(frame.truth.parts.size(), 0.0);
  std::map<std::string, model::TriangleMesh> meshes;
  const sim::CameraModel& cam = frame.truth.true_camera;
  const Eigen::Isometry3d X_W_C = frame.truth.X_W_base * frame.X_B_C_true;
  const Eigen::Isometry3d X_C_W = X_W_C.inverse();
  for (size_t k = 0; k < frame.truth.parts.size(); ++k) {
    const sim::PartTruthValue& part = frame.truth.parts[k];
    if (meshes.count(part.type) == 0) {
      auto mesh = model::LoadMesh(sim.parts().Find(part.type)->mesh_ply);
      if (!mesh.ok()) continue;
      meshes[part.type] = *mesh;
    }
    const model::TriangleMesh& mesh = meshes[part.type];
    std::vector<double> area(mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      area[t] = 0.5 * (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                          .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]])
                          .norm();
    }
    std::mt19937 rng(7 + static_cast<unsigned>(k));
    std::discrete_distribution<size_t> pick(area.begin(), area.end());
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const Eigen::Isometry3d X_C_P = X_C_W * part.X_W_part;
    const int id = frame.first_part_object + static_cast<int>(k);
    int facing = 0, seen = 0;
    for (int s = 0; s < 3000; ++s) {
      const Eigen::Vector3i& tri = mesh.triangles[pick(rng)];
      double a = uni(rng), b = uni(rng);
      if (a + b > 1) {
        a = 1 - a;
        b = 1 - b;
      }
      const Eigen::Vector3d v0 = mesh.vertices[tri[0]].cast<double>();
      const Eigen::Vector3d e1 = mesh.vertices[tri[1]].cast<double>() - v0;
      const Eigen::Vector3d e2 = mesh.vertices[tri[2]].cast<double>() - v0;
      const Eigen::Vector3d p_C = X_C_P * (v0 + a * e1 + b * e2);
      const Eigen::Vector3d n_C = X_C_P.linear() * e1.cross(e2).normalized();
      if (!(n_C.dot(-p_C) > 0.05 * p_C.norm())) continue;  // faces the camera
      ++facing;
      const Eigen::Vector2d px = cam.Project(p_C);
      const int u = static_cast<int>(std::lround(px.x())),
                v = static_cast<int>(std::lround(px.y()));
      if (u < 0 || v < 0 || u >= ideal.width || v >= ideal.height) continue;
      if (ideal.object_id[static_cast<size_t>(v) * ideal.width + u] == id) ++seen;
    }
    out[k] = facing > 0 ? static_cast<double>(seen) / facing : 0.0;
  }
  return out;
}

std::string SegmentationScore::Summary() const {
  return absl::StrFormat(
      "%d scored segments, %d with purity >= 0.8, mean purity %.3f; %d parts half visible: "
      "recall %.3f, %.2f pieces each; foreground %.4f parts",
      segments, pure_segments, mean_purity, parts, mean_recall, mean_pieces,
      foreground_part_fraction);
}

SegmentationScore Score(const SimFrame& frame, const std::vector<uint8_t>& foreground,
                        const std::vector<int32_t>& labels, const std::vector<double>& visible,
                        int min_part_pixels) {
  SegmentationScore score;
  const std::vector<int32_t>& ids = frame.capture.image.object_id;
  const int parts = static_cast<int>(frame.truth.parts.size());
  auto part_of = [&](int id) {
    const int k = id - frame.first_part_object;
    return k >= 0 && k < parts ? k : -1;
  };
  int fg = 0, fg_parts = 0;
  std::vector<int> part_fg(parts, 0);
  std::map<int, std::map<int, int>> seg_parts;  // label -> part (-1 other) -> pixels
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!foreground[i]) continue;
    ++fg;
    const int k = part_of(ids[i]);
    if (k >= 0) {
      ++fg_parts;
      ++part_fg[k];
    }
    if (labels[i] > 0) ++seg_parts[labels[i]][k];
  }
  score.foreground_part_fraction = fg > 0 ? static_cast<double>(fg_parts) / fg : 0.0;
  std::vector<int> best_in_one(parts, 0), pieces(parts, 0);
  double purity_sum = 0;
  int purity_pixels = 0;
  for (const auto& [label, counts] : seg_parts) {
    int total = 0, major = -1, major_n = 0;
    for (const auto& [k, c] : counts) {
      total += c;
      if (c > major_n) {
        major_n = c;
        major = k;
      }
      if (k >= 0) best_in_one[k] = std::max(best_in_one[k], c);
    }
    if (major >= 0) ++pieces[major];
    if (major < 0 || visible[major] < 0.5) continue;
    ++score.segments;
    const double purity = static_cast<double>(major_n) / total;
    if (purity >= 0.8) ++score.pure_segments;
    purity_sum += purity * total;
    purity_pixels += total;
  }
  score.mean_purity = purity_pixels > 0 ? purity_sum / purity_pixels : 0.0;
  double recall = 0, piece_sum = 0;
  for (int k = 0; k < parts; ++k) {
    if (visible[k] < 0.5 || part_fg[k] < min_part_pixels) continue;
    ++score.parts;
    recall += static_cast<double>(best_in_one[k]) / part_fg[k];
    piece_sum += pieces[k];
  }
  if (score.parts > 0) {
    score.mean_recall = recall / score.parts;
    score.mean_pieces = piece_sum / score.parts;
  }
  return score;
}

std::pair<double, double> PoseError(const Eigen::Isometry3d& X, const Eigen::Isometry3d& truth) {
  const Eigen::Isometry3d d = truth.inverse() * X;
  return {d.translation().norm(), Eigen::AngleAxisd(d.linear()).angle()};
}

}  // namespace cell::perception::testing
