// Suite `pose` (bench.md): a model found in a point-cloud scene, both from files, by the cell's
// estimator (PPF or FPFH + RANSAC, then ICP), with the library baselines (pose_baselines.h) on
// the same trials in the same run.
//
// A trial draws a rigid T (rotation uniform on SO(3), translation uniform in ±0.3 m), moves the
// model by it (model' = T · model), optionally re-samples model' on a voxel grid and adds
// Gaussian noise; each method then looks for model' in the (unchanged) scene. The expected
// answer is reference · T⁻¹; success when ADD-S over the original model points is within
// --tolerance-mm. Model building (ours: normals + estimator; baselines: their training) is
// not timed; everything done on the scene is: ours = PrepareScene (voxel 0.05 · diameter,
// grid cell = diameter, viewpoint = the scene file's sensor origin) + Recognize (recognize.h:
// PPF votes of every 20th scene point paired with every 2nd, 12 hypotheses screened in one
// pass, ICP of the best two, the refined pose with most inliers), on 2 threads.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "absl/strings/str_split.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"
#include "services/perception/core/recognize.h"
#include "services/perception/core/refine.h"
#include "tools/cell-bench/pose_baselines.h"
#include "tools/cell-bench/pose_io.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

using perception::Cloud;
using Clock = std::chrono::steady_clock;

constexpr double kSamplingRel = 0.04;    // model sampling / model diameter
constexpr double kSceneVoxelRel = 0.05;  // scene voxel / model diameter

struct PoseOptions {
  std::string model, scene, reference;
  int trials = 50;
  double noise_mm = 0, resample_mm = 0, tolerance_mm = 5;
  std::string baselines = "pcl_ppf,opencv_ppf";
  std::string estimator = "ppf";
};

struct Outcome {
  bool found = false;
  double add_s = std::numeric_limits<double>::infinity();  // m
  double ms = 0;
  double prepare_ms = 0, estimate_ms = 0, icp_ms = 0;  // ours only
  int hypotheses = 0;
  std::string error;
};

struct Method {
  std::string name;
  std::vector<Outcome> outcomes;
};

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Eigen::Isometry3d RandomTransform(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));  // uniform on SO(3) once normalized
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return T;
}

// Normals of `cloud` (PCA within `radius`) oriented like the nearest point's normal of
// `reference` when it has normals, else toward `viewpoint`.
Cloud WithNormals(const Cloud& cloud, const Cloud& reference, float radius,
                  const Eigen::Vector3f& viewpoint) {
  Cloud out;
  out.points = cloud.points;
  perception::EstimateNormals(out, radius, viewpoint);
  if (!reference.has_normals()) return out;
  const perception::NeighbourGrid grid(reference.points, radius);
  for (size_t i = 0; i < out.size(); ++i) {
    const int j = grid.Nearest(out.points[i], radius);
    if (j >= 0 && out.normals[i].dot(reference.normals[j]) < 0) out.normals[i] = -out.normals[i];
  }
  return out;
}

// The cell's method on one trial: model' (with normals, in M) in the scene.
Outcome RunOurs(const Cloud& model_M, const Cloud& scene_S, const Eigen::Vector3f& viewpoint_S,
                double diameter, perception::EstimatorKind kind, uint32_t seed,
                Eigen::Isometry3d* X_SM) {
  Outcome o;
  perception::EstimatorParams params;
  params.kind = kind;
  params.sampling_rel = kSamplingRel;
  params.seed = seed;
  auto estimator = perception::BuildPoseEstimator(model_M, diameter, params);
  if (!estimator.ok()) {
    o.error = std::string(estimator.status().message());
    return o;
  }
  const float voxel = static_cast<float>(kSceneVoxelRel * diameter);
  const Cloud model_icp =
      perception::VoxelDownsample(model_M, static_cast<float>(0.5 * kSamplingRel * diameter));
  const auto t0 = Clock::now();
  const perception::PreparedScene scene =
      perception::PrepareScene(scene_S, voxel, static_cast<float>(diameter), viewpoint_S);
  o.prepare_ms = Ms(t0);
  const auto t2 = Clock::now();
  perception::RecognizeParams params_r;
  params_r.threads = 2;
  const std::optional<perception::Recognition> best =
      perception::Recognize(**estimator, model_icp, scene, params_r);
  o.estimate_ms = 0.0;  // inside Recognize (hypotheses, screen and ICP are one call)
  o.hypotheses = best.has_value() ? best->hypotheses : 0;
  const bool have = best.has_value();
  o.icp_ms = Ms(t2);
  o.ms = Ms(t0);
  o.found = have;
  if (have) *X_SM = best->X_SP;
  if (!have) o.error = "no hypothesis";
  return o;
}

nlohmann::json Summary(const Method& m, const std::string& method, double tolerance) {
  std::vector<double> ms, add_s;
  int ok = 0;
  for (const Outcome& o : m.outcomes) {
    ms.push_back(o.ms);
    add_s.push_back(o.add_s * 1e3);
    ok += o.found && o.add_s <= tolerance;
  }
  nlohmann::json j;
  j["trials"] = m.outcomes.size();
  j["success_rate"] = m.outcomes.empty() ? 0.0 : static_cast<double>(ok) / m.outcomes.size();
  const double p50 = Percentile(add_s, 0.5);
  j["add_s_mm_p50"] = std::isfinite(p50) ? nlohmann::json(p50) : nlohmann::json(nullptr);
  j["time_ms_p50"] = Percentile(ms, 0.5);
  j["time_ms_p95"] = Percentile(ms, 0.95);
  j["method"] = method;
  nlohmann::json failures = nlohmann::json::array();
  for (size_t i = 0; i < m.outcomes.size() && failures.size() < 20; ++i) {
    const Outcome& o = m.outcomes[i];
    if (o.found && o.add_s <= tolerance) continue;
    failures.push_back({{"trial", i},
                        {"reason", o.found ? "add_s " + std::to_string(o.add_s * 1e3) + " mm"
                                           : (o.error.empty() ? "not found" : o.error)}});
  }
  j["failures"] = failures;
  return j;
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "cell-bench pose: %s\n", message.c_str());
  return 2;
}

int RunPose(const PoseOptions& o, const CommonOptions& c, Report& report) {
  if (o.trials < 1) return Fail("--trials must be >= 1 (got " + std::to_string(o.trials) + ")");
  if (!(o.noise_mm >= 0)) return Fail("--noise-mm must be >= 0");
  if (!(o.resample_mm >= 0)) return Fail("--resample-mm must be >= 0");
  if (!(o.tolerance_mm > 0)) return Fail("--tolerance-mm must be > 0");
  perception::EstimatorKind kind;
  if (o.estimator == "ppf") {
    kind = perception::EstimatorKind::kPpf;
  } else if (o.estimator == "fpfh_ransac") {
    kind = perception::EstimatorKind::kFpfhRansac;
  } else {
    return Fail("--estimator '" + o.estimator + "' unknown (ppf or fpfh_ransac)");
  }
  std::vector<std::string> baseline_names;
  if (o.baselines != "none") {
    const std::vector<std::string> names = absl::StrSplit(o.baselines, ',', absl::SkipEmpty());
    for (const std::string& name : names) {
      if (!pose::MakeBaseline(name)) {
        return Fail("--baselines '" + name + "' unknown (pcl_ppf, opencv_ppf or none)");
      }
      if (std::find(baseline_names.begin(), baseline_names.end(), name) == baseline_names.end()) {
        baseline_names.push_back(name);
      }
    }
  }
  auto model = pose::LoadCloudFile(o.model, "--model", true);
  if (!model.ok()) return Fail(std::string(model.status().message()));
  auto scene = pose::LoadCloudFile(o.scene, "--scene", false);
  if (!scene.ok()) return Fail(std::string(scene.status().message()));
  Eigen::Isometry3d reference = Eigen::Isometry3d::Identity();
  if (!o.reference.empty()) {
    auto r = pose::LoadReference(o.reference);
    if (!r.ok()) return Fail(std::string(r.status().message()));
    reference = *r;
  }
  const double diameter = pose::Diameter(model->cloud.points);
  if (!(diameter > 0)) return Fail("--model " + o.model + ": all points coincide");
  const float voxel = static_cast<float>(kSamplingRel * diameter);
  const float normal_radius = 2.5f * voxel;
  // Model normals once (in M) when the file has none, toward its sensor origin.
  Cloud model_M = model->cloud;
  if (!model_M.has_normals())
    model_M = WithNormals(model_M, Cloud{}, normal_radius, model->viewpoint);
  const pose::AddSMetric add_s(model->cloud.points);
  const double tolerance = o.tolerance_mm * 1e-3;

  Method ours{o.estimator, {}};
  std::vector<Method> baselines;
  std::vector<std::unique_ptr<pose::Baseline>> impl;
  for (const std::string& n : baseline_names) {
    baselines.push_back({n, {}});
    impl.push_back(pose::MakeBaseline(n));
  }
  // Baselines whose training is slow (OpenCV's takes minutes) train once when the model is the
  // same in every trial (no resampling, no noise) and search the scene moved by T⁻¹ instead of
  // the model moved by T: the same problem (every method is rigid-motion equivariant up to its
  // own sampling), answered as T · Y · T⁻¹. With resampling or noise they train per trial.
  const bool train_once = o.resample_mm <= 0 && o.noise_mm <= 0;
  std::vector<std::string> train_error(impl.size());
  if (train_once) {
    for (size_t b = 0; b < impl.size(); ++b) {
      std::fprintf(stderr, "pose: training %s once\n", baselines[b].name.c_str());
      train_error[b] = impl[b]->Train(model_M.points, model->viewpoint);
    }
  }
  std::mt19937_64 rng(c.seed);
  for (int trial = 0; trial < o.trials; ++trial) {
    const Eigen::Isometry3d T = RandomTransform(rng);
    std::mt19937_64 noise_rng(c.seed * 1000003ull + static_cast<uint64_t>(trial));
    Cloud moved = perception::Transformed(model_M, T);
    if (o.resample_mm > 0) moved = perception::VoxelDownsample(moved, o.resample_mm * 1e-3f);
    const Eigen::Vector3f vp = (T * model->viewpoint.cast<double>()).cast<float>();
    if (o.noise_mm > 0) {
      std::normal_distribution<float> g(0.0f, static_cast<float>(o.noise_mm * 1e-3));
      Cloud noisy;
      noisy.points = moved.points;
      for (Eigen::Vector3f& p : noisy.points)
        p += Eigen::Vector3f(g(noise_rng), g(noise_rng), g(noise_rng));
      moved = WithNormals(noisy, moved, normal_radius, vp);
    }
    // The expected answer is reference · T⁻¹: ADD-S compares X · T with the reference.
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    Outcome out = RunOurs(moved, scene->cloud, scene->viewpoint, diameter, kind,
                          static_cast<uint32_t>(c.seed + trial), &X);
    if (out.found) out.add_s = add_s(X * T, reference);
    ours.outcomes.push_back(out);
    std::ostringstream line;
    line << "pose trial " << trial + 1 << "/" << o.trials << ": " << ours.name << " "
         << static_cast<int>(out.ms) << " ms (prepare " << static_cast<int>(out.prepare_ms)
         << ", estimate " << static_cast<int>(out.estimate_ms) << ", icp "
         << static_cast<int>(out.icp_ms) << ", " << out.hypotheses << " hypotheses) "
         << (out.found && out.add_s <= tolerance ? "ok" : "FAIL");
    for (size_t b = 0; b < impl.size(); ++b) {
      Outcome bo;
      const std::string err = train_once ? train_error[b] : impl[b]->Train(moved.points, vp);
      if (!err.empty()) {
        bo.error = err;
      } else if (train_once) {
        const Eigen::Isometry3d T_inv = T.inverse();
        std::vector<Eigen::Vector3f> scene_moved(scene->cloud.points.size());
        for (size_t i = 0; i < scene_moved.size(); ++i) {
          scene_moved[i] = (T_inv * scene->cloud.points[i].cast<double>()).cast<float>();
        }
        const Eigen::Vector3f vp_moved = (T_inv * scene->viewpoint.cast<double>()).cast<float>();
        const pose::BaselineResult r = impl[b]->Run(scene_moved, vp_moved);
        bo.ms = r.ms;
        bo.found = r.found;
        bo.error = r.error;
        if (r.found) bo.add_s = add_s(T * r.X_SM, reference);  // X · T with X = T · Y · T⁻¹
      } else {
        const pose::BaselineResult r = impl[b]->Run(scene->cloud.points, scene->viewpoint);
        bo.ms = r.ms;
        bo.found = r.found;
        bo.error = r.error;
        if (r.found) bo.add_s = add_s(r.X_SM * T, reference);
      }
      baselines[b].outcomes.push_back(bo);
      line << ", " << baselines[b].name << " " << static_cast<int>(bo.ms) << " ms "
           << (bo.found && bo.add_s <= tolerance ? "ok" : "FAIL");
    }
    std::fprintf(stderr, "%s\n", line.str().c_str());
  }

  const nlohmann::json s = Summary(ours, o.estimator, tolerance);
  for (const char* key :
       {"trials", "success_rate", "add_s_mm_p50", "time_ms_p50", "time_ms_p95", "method"}) {
    report.Set(key, s[key]);
  }
  nlohmann::json b = nlohmann::json::object();
  for (const Method& m : baselines) b[m.name] = Summary(m, m.name, tolerance);
  report.Set("baselines", b);
  // Speed-up against the fastest baseline at equal or better success (or the fastest at all).
  std::string against;
  double against_ms = 0;
  for (bool need_success : {true, false}) {
    for (const Method& m : baselines) {
      const nlohmann::json& j = b[m.name];
      if (need_success && j["success_rate"].get<double>() < s["success_rate"].get<double>())
        continue;
      if (against.empty() || j["time_ms_p50"].get<double>() < against_ms) {
        against = m.name;
        against_ms = j["time_ms_p50"].get<double>();
      }
    }
    if (!against.empty()) break;
  }
  const double our_ms = s["time_ms_p50"].get<double>();
  if (!against.empty()) {
    report.Set("speedup_vs_fastest_baseline", our_ms > 0 ? against_ms / our_ms : 0.0);
    report.Set("speedup_baseline", against);
  }
  std::vector<double> prepare, estimate, icp;
  for (const Outcome& out : ours.outcomes) {
    prepare.push_back(out.prepare_ms);
    estimate.push_back(out.estimate_ms);
    icp.push_back(out.icp_ms);
  }
  report.Set("prepare_ms_p50", Percentile(prepare, 0.5));
  report.Set("estimate_ms_p50", Percentile(estimate, 0.5));
  report.Set("icp_ms_p50", Percentile(icp, 0.5));
  report.Set("tolerance_mm", o.tolerance_mm);
  report.Set("noise_mm", o.noise_mm);
  report.Set("resample_mm", o.resample_mm);
  report.Set("model_points", model->cloud.size());
  report.Set("scene_points", scene->cloud.size());
  report.Set("model_diameter_m", diameter);
  report.Set("voxel_m", voxel);
  report.Set("failures", s["failures"]);

  FILE* table = c.json_path == "-" ? stderr : stdout;
  std::fprintf(table, "%-14s %7s %9s %14s %13s %13s\n", "method", "trials", "success",
               "add_s_mm_p50", "time_ms_p50", "time_ms_p95");
  auto row = [&](const nlohmann::json& j) {
    const std::string add = j["add_s_mm_p50"].is_null()
                                ? std::string("-")
                                : std::to_string(j["add_s_mm_p50"].get<double>()).substr(0, 8);
    std::fprintf(table, "%-14s %7d %9.3f %14s %13.1f %13.1f\n",
                 j["method"].get<std::string>().c_str(), j["trials"].get<int>(),
                 j["success_rate"].get<double>(), add.c_str(), j["time_ms_p50"].get<double>(),
                 j["time_ms_p95"].get<double>());
  };
  row(s);
  for (const Method& m : baselines) row(b[m.name]);
  return 0;
}

}  // namespace

SuiteRun AddPoseSuite(CLI::App& suite) {
  auto o = std::make_shared<PoseOptions>();
  suite.add_option("--model", o->model, "model: .pcd, .ply (points or mesh), .stl, .obj")
      ->required();
  suite.add_option("--scene", o->scene, "scene: .pcd or .ply")->required();
  suite.add_option("--reference", o->reference,
                   "4x4 pose of the model in the scene (16 numbers, rows); default identity");
  suite.add_option("--trials", o->trials, "random model poses")->capture_default_str();
  suite.add_option("--noise-mm", o->noise_mm, "Gaussian noise on the moved model, mm (sigma)")
      ->capture_default_str();
  suite.add_option("--resample-mm", o->resample_mm, "voxel re-sampling of the moved model, mm")
      ->capture_default_str();
  suite.add_option("--tolerance-mm", o->tolerance_mm, "ADD-S success threshold, mm")
      ->capture_default_str();
  suite.add_option("--baselines", o->baselines, "pcl_ppf,opencv_ppf (comma list) or none")
      ->capture_default_str();
  suite.add_option("--estimator", o->estimator, "ppf or fpfh_ransac")->capture_default_str();
  return [o](const CommonOptions& c, Report& r) { return RunPose(*o, c, r); };
}

}  // namespace cell::bench
