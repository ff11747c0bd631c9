// Files and geometry of the `pose` suite (pose_io.h).
#include "tools/cell-bench/pose_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "services/common/model/shapes.h"

namespace cell::bench::pose {
namespace {

std::string Extension(const std::string& path) {
  return absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
}

// Area-uniform samples with the faces' normals, about `target` points.
perception::Cloud SampleMesh(const model::TriangleMesh& mesh, int target) {
  double area = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    area += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
  }
  perception::Cloud out;
  if (area <= 0) return out;
  const double density = target / area;  // points per m²
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const Eigen::Vector3f cross = (b - a).cross(c - a);
    const double expected = 0.5 * cross.norm() * density;
    int n = static_cast<int>(expected);
    if (u(rng) < expected - n) ++n;
    for (int i = 0; i < n; ++i) {
      float r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      out.points.push_back(a + r1 * (b - a) + r2 * (c - a));
      out.normals.push_back(cross.normalized());
    }
  }
  return out;
}

// Face count from a PLY header (0 for a point cloud), -1 when the header is unreadable.
long PlyFaces(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || absl::StripAsciiWhitespace(line) != "ply") return -1;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string word, name;
    long count = 0;
    ls >> word;
    if (word == "end_header") return 0;
    if (word == "element" && (ls >> name >> count) && name == "face") return count;
  }
  return -1;
}

absl::StatusOr<LoadedCloud> FromPcl(const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
                                    const std::string& path, const std::string& option) {
  bool has_normals = false;
  for (const auto& f : blob.fields) has_normals = has_normals || f.name == "normal_x";
  LoadedCloud out;
  out.viewpoint = origin.head<3>();
  if (has_normals) {
    pcl::PointCloud<pcl::PointNormal> c;
    pcl::fromPCLPointCloud2(blob, c);
    for (const auto& p : c) {
      const Eigen::Vector3f n = p.getNormalVector3fMap();
      if (!p.getVector3fMap().allFinite() || !n.allFinite() || n.norm() < 0.5f) continue;
      out.cloud.points.push_back(p.getVector3fMap());
      out.cloud.normals.push_back(n.normalized());
    }
  } else {
    pcl::PointCloud<pcl::PointXYZ> c;
    pcl::fromPCLPointCloud2(blob, c);
    for (const auto& p : c) {
      if (p.getVector3fMap().allFinite()) out.cloud.points.push_back(p.getVector3fMap());
    }
  }
  if (out.cloud.size() < 10) {
    return absl::InvalidArgumentError(
        absl::StrCat(option, " ", path, ": ", out.cloud.size(), " finite points, at least 10"));
  }
  return out;
}

}  // namespace

absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, const std::string& option,
                                          bool allow_mesh_only_formats) {
  std::error_code ec;
  if (path.empty()) return absl::InvalidArgumentError(absl::StrCat(option, " is required"));
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": no such file"));
  }
  const std::string ext = Extension(path);
  const bool mesh_format = ext == ".stl" || ext == ".obj";
  const long ply_faces = ext == ".ply" ? PlyFaces(path) : 0;
  if (ext == ".ply" && ply_faces < 0) {
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": not a PLY file"));
  }
  if ((mesh_format && allow_mesh_only_formats) || ply_faces > 0) {
    auto mesh = model::LoadMesh(path);
    if (!mesh.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(option, ": ", mesh.status().message()));
    }
    LoadedCloud out;
    out.cloud = SampleMesh(*mesh, 20000);
    out.from_mesh = true;
    if (out.cloud.size() < 10) {
      return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": mesh without area"));
    }
    return out;
  }
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int rc = -1;
  try {
    if (ext == ".pcd") {
      rc = pcl::io::loadPCDFile(path, blob, origin, orientation);
    } else if (ext == ".ply") {
      rc = pcl::io::loadPLYFile(path, blob, origin, orientation);
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat(option, " ", path, ": unsupported extension '", ext, "' (",
                       allow_mesh_only_formats ? ".pcd, .ply, .stl, .obj" : ".pcd, .ply", ")"));
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": ", e.what()));
  }
  if (rc < 0) {
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": unreadable (PCL)"));
  }
  return FromPcl(blob, origin, path, option);
}

absl::StatusOr<Eigen::Isometry3d> LoadReference(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::InvalidArgumentError(absl::StrCat("--reference ", path, ": no such file"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream values(text);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    if (!(values >> m(i / 4, i % 4))) {
      return absl::InvalidArgumentError(
          absl::StrCat("--reference ", path, ": expected 16 numbers (a 4x4 matrix), got ", i));
    }
  }
  std::string extra;
  if (values >> extra) {
    return absl::InvalidArgumentError(absl::StrCat("--reference ", path, ": more than 16 values"));
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 ||
      R.determinant() < 0 || m.row(3).transpose().isApprox(Eigen::Vector4d(0, 0, 0, 1)) == false) {
    return absl::InvalidArgumentError(
        absl::StrCat("--reference ", path, ": not a rigid transform (rotation, then 0 0 0 1)"));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  X.translation() = m.block<3, 1>(0, 3);
  return X;
}

double Diameter(const std::vector<Eigen::Vector3f>& points) {
  const size_t step = std::max<size_t>(1, points.size() / 4000);
  double best = 0;
  for (size_t i = 0; i < points.size(); i += step) {
    for (size_t j = i + step; j < points.size(); j += step) {
      best = std::max(best, static_cast<double>((points[i] - points[j]).squaredNorm()));
    }
  }
  return std::sqrt(best);
}

struct AddSMetric::Impl {
  std::vector<Eigen::Vector3f> points;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

AddSMetric::AddSMetric(const std::vector<Eigen::Vector3f>& model_P)
    : impl_(std::make_unique<Impl>()) {
  impl_->points = model_P;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : model_P) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  impl_->tree.setInputCloud(cloud);
}

AddSMetric::~AddSMetric() = default;

double AddSMetric::operator()(const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) const {
  // min_q |X_a p - X_b q| = min_q |X_b⁻¹ X_a p - q|.
  const Eigen::Isometry3f X = (X_b.inverse() * X_a).cast<float>();
  pcl::Indices nn(1);
  std::vector<float> d2(1);
  double sum = 0;
  for (const Eigen::Vector3f& p : impl_->points) {
    const Eigen::Vector3f q = X * p;
    if (impl_->tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, nn, d2) > 0) {
      sum += std::sqrt(d2[0]);
    }
  }
  return impl_->points.empty() ? 0.0 : sum / static_cast<double>(impl_->points.size());
}

}  // namespace cell::bench::pose
