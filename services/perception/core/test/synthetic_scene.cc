#include "services/perception/core/test/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cell::perception::testing {

Cloud SampleMesh(const model::TriangleMesh& mesh, int count, uint32_t seed) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cloud out;
  for (int k = 0; k < count; ++k) {
    const size_t f = std::min<size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * total) - cumulative.begin(),
        cumulative.size() - 1);
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const Eigen::Vector3f p = static_cast<float>(1 - r1) * a +
                              static_cast<float>(r1 * (1 - r2)) * b +
                              static_cast<float>(r1 * r2) * c;
    const Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() < 1e-12f) {
      --k;
      continue;
    }
    out.points.push_back(p);
    out.normals.push_back(n.normalized());
  }
  return out;
}

double MeshDiameter(const model::TriangleMesh& mesh) {
  double best = 0.0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (size_t j = i + 1; j < mesh.vertices.size(); ++j) {
      best = std::max(best, static_cast<double>((mesh.vertices[i] - mesh.vertices[j]).norm()));
    }
  }
  return best;
}

Cloud RenderVisible(const std::vector<SceneObject>& objects, const Camera& camera, int splat,
                    double noise, std::mt19937* rng) {
  const int w = camera.width, h = camera.height;
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> occluder(static_cast<size_t>(w) * h, inf);  // splatted nearest depth
  std::vector<float> depth(occluder.size(), inf);                // own samples only
  std::vector<Eigen::Vector3f> hit(depth.size());
  std::vector<Eigen::Vector3f> hit_normal(depth.size());
  const int lo = -(splat - 1) / 2, hi = splat / 2;
  std::vector<Cloud> clouds;
  for (const SceneObject& o : objects) clouds.push_back(Transformed(*o.dense_P, o.X_CP));
  auto pixel = [&](const Eigen::Vector3f& p, int* u, int* v) {
    *u = static_cast<int>(std::lround(camera.fx * p.x() / p.z() + camera.cx));
    *v = static_cast<int>(std::lround(camera.fy * p.y() / p.z() + camera.cy));
  };
  // Pass 1: every sample occludes splat x splat pixels.
  for (const Cloud& c : clouds) {
    for (size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f& p = c.points[i];
      if (p.z() <= 0.05f || c.normals[i].dot(-p) <= 0.0f) continue;  // behind or back face
      int u, v;
      pixel(p, &u, &v);
      for (int dv = lo; dv <= hi; ++dv) {
        for (int du = lo; du <= hi; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          float& z = occluder[static_cast<size_t>(y) * w + x];
          z = std::min(z, p.z());
        }
      }
    }
  }
  // Pass 2: a pixel shows the nearest sample projecting into it that is not occluded (within
  // 2 mm of the splatted depth), so surfaces neither leak through nor grow past silhouettes.
  for (const Cloud& c : clouds) {
    for (size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f& p = c.points[i];
      if (p.z() <= 0.05f || c.normals[i].dot(-p) <= 0.0f) continue;
      int u, v;
      pixel(p, &u, &v);
      if (u < 0 || v < 0 || u >= w || v >= h) continue;
      const size_t k = static_cast<size_t>(v) * w + u;
      if (p.z() > occluder[k] + 0.002f || p.z() >= depth[k]) continue;
      depth[k] = p.z();
      hit[k] = p;
      hit_normal[k] = c.normals[i];
    }
  }
  std::normal_distribution<double> gauss(0.0, 1.0);
  Cloud out;
  for (size_t k = 0; k < depth.size(); ++k) {
    if (!std::isfinite(depth[k])) continue;
    // The pixel's ray through the sample's tangent plane.
    const int x = static_cast<int>(k % w), y = static_cast<int>(k / w);
    const Eigen::Vector3f ray((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0f);
    const Eigen::Vector3f& n = hit_normal[k];
    const float denom = n.dot(ray);
    if (std::fabs(denom) < 1e-3f) continue;
    float z = n.dot(hit[k]) / denom;
    if (!(z > 0.0f) || std::fabs(z - depth[k]) > 0.01f) z = depth[k];
    z += static_cast<float>(noise * gauss(*rng));
    out.points.push_back(ray * z);
  }
  return out;
}

Cloud SamplePlane(double size, int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5 * size, 0.5 * size);
  Cloud out;
  for (int k = 0; k < count; ++k) {
    out.points.emplace_back(u(rng), u(rng), 0.0f);
    out.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  return out;
}

double CloudDiameter(const std::vector<Eigen::Vector3f>& points) {
  float best2 = 0.0f;
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t j = i + 1; j < points.size(); ++j) {
      best2 = std::max(best2, (points[i] - points[j]).squaredNorm());
    }
  }
  return std::sqrt(static_cast<double>(best2));
}

bool RefineBest(const Cloud& model_P, const PreparedScene& scene,
                const std::vector<PoseHypothesis>& hypotheses, int screen, int screen_iterations,
                IcpResult* best) {
  IcpParams quick;
  quick.max_iterations = screen_iterations;
  int best_index = -1;
  for (int i = 0; i < std::min<int>(screen, static_cast<int>(hypotheses.size())); ++i) {
    const IcpResult r = RefineIcp(model_P, scene, hypotheses[i].X_SP, quick);
    if (best_index < 0 || r.inliers > best->inliers) {
      *best = r;
      best_index = i;
    }
  }
  if (best_index < 0) return false;
  *best = RefineIcp(model_P, scene, best->X_SP, IcpParams());
  return true;
}

double AddS(const Cloud& model_P, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) {
  const Cloud a = Transformed(model_P, X_a), b = Transformed(model_P, X_b);
  const NeighbourGrid grid(b.points, 0.01f);
  double sum = 0.0;
  for (const Eigen::Vector3f& p : a.points) {
    float d2 = 0.0f;
    // Beyond 5 cm the exact distance does not matter for a 5 mm threshold.
    sum += grid.Nearest(p, 0.05f, &d2) >= 0 ? std::sqrt(d2) : 0.05;
  }
  return a.empty() ? 0.0 : sum / a.size();
}

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(*rng), u2 = u(*rng), u3 = u(*rng);
  const Eigen::Quaterniond q(
      std::sqrt(u1) * std::cos(2 * M_PI * u3), std::sqrt(1 - u1) * std::sin(2 * M_PI * u2),
      std::sqrt(1 - u1) * std::cos(2 * M_PI * u2), std::sqrt(u1) * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

}  // namespace cell::perception::testing
