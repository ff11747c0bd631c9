#include "services/common/model/shapes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "services/common/model/mesh_properties.h"

namespace cell::model {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("cell_model_shapes_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

Shape Box(double x, double y, double z) {
  Shape s;
  s.type = ShapeType::kBox;
  s.size << x, y, z;
  return s;
}
Shape Cylinder(double r, double l) {
  Shape s;
  s.type = ShapeType::kCylinder;
  s.radius = r;
  s.length = l;
  return s;
}
Shape Sphere(double r) {
  Shape s;
  s.type = ShapeType::kSphere;
  s.radius = r;
  return s;
}

// Every vertex normal is unit, points away from the centre, and agrees with the faces using it.
void ExpectOutwardNormals(const TriangleMesh& m) {
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_NEAR(m.normals[i].norm(), 1.0, 1e-5);
    EXPECT_GT(m.normals[i].dot(m.vertices[i]), 0.0) << "vertex " << i;
  }
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3f n =
        (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) EXPECT_GT(n.dot(m.normals[t[k]]), 0.0);
  }
}

TEST(TessellateTest, BoxVolumeNormalsAndClosedSurface) {
  absl::StatusOr<TriangleMesh> m = Tessellate(Box(0.4, 0.2, 0.1));
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->triangles.size(), 12u);
  EXPECT_NEAR(ComputeMassProperties(*m, 1.0).volume, 0.4 * 0.2 * 0.1, 1e-9);
  ExpectOutwardNormals(*m);
  const TopologyReport topo = CheckTopology(WeldVertices(*m));
  EXPECT_TRUE(topo.oriented);
  EXPECT_EQ(topo.euler_characteristic, 2);
}

TEST(TessellateTest, CylinderVolumeIsThePolygonPrism) {
  const int n = 32;
  absl::StatusOr<TriangleMesh> m = Tessellate(Cylinder(0.05, 0.3), n);
  ASSERT_TRUE(m.ok()) << m.status();
  const double polygon_area = 0.5 * n * 0.05 * 0.05 * std::sin(2 * M_PI / n);
  const MassProperties p = ComputeMassProperties(*m, 1.0);
  EXPECT_NEAR(p.volume, polygon_area * 0.3, 1e-8);
  EXPECT_NEAR(p.volume, M_PI * 0.05 * 0.05 * 0.3, 0.01 * p.volume);  // within 1 % of the circle
  EXPECT_LT(p.com.norm(), 1e-7);
  ExpectOutwardNormals(*m);
  EXPECT_TRUE(CheckTopology(WeldVertices(*m)).oriented);
}

TEST(TessellateTest, SphereVolumeConvergesAndNormalsAreRadial) {
  absl::StatusOr<TriangleMesh> coarse = Tessellate(Sphere(0.1), 16);
  absl::StatusOr<TriangleMesh> fine = Tessellate(Sphere(0.1), 64);
  ASSERT_TRUE(coarse.ok() && fine.ok());
  const double exact = 4.0 / 3.0 * M_PI * 1e-3;
  const double e_coarse = std::abs(ComputeMassProperties(*coarse, 1).volume - exact);
  const double e_fine = std::abs(ComputeMassProperties(*fine, 1).volume - exact);
  EXPECT_LT(e_fine, e_coarse / 8);  // second-order convergence
  EXPECT_LT(e_fine, 0.005 * exact);
  for (size_t i = 0; i < fine->vertices.size(); ++i) {
    EXPECT_NEAR((fine->normals[i] - fine->vertices[i] / 0.1f).norm(), 0.0, 1e-5);
  }
  const TopologyReport topo = CheckTopology(WeldVertices(*fine));
  EXPECT_TRUE(topo.oriented);
  EXPECT_EQ(topo.euler_characteristic, 2);
}

TEST(TessellateTest, RejectsBadSizes) {
  EXPECT_EQ(Tessellate(Box(0.1, 0, 0.1)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Tessellate(Cylinder(-1, 1)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Tessellate(Sphere(0)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Tessellate(Box(1, 1, 1), 2).status().code(), absl::StatusCode::kInvalidArgument);
  Shape missing;
  missing.type = ShapeType::kMesh;
  missing.mesh_path = "/nonexistent/part.stl";
  const absl::Status s = Tessellate(missing).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(s.message().find("/nonexistent/part.stl"), std::string::npos);
}

TEST(MeshIoTest, StlRoundTripKeepsGeometry) {
  absl::StatusOr<TriangleMesh> m = Tessellate(Cylinder(0.03, 0.1), 20);
  ASSERT_TRUE(m.ok());
  const std::string path = TempPath("cyl.stl");
  ASSERT_TRUE(WriteStl(*m, path).ok());
  EXPECT_EQ(std::filesystem::file_size(path), 84 + 50 * m->triangles.size());
  absl::StatusOr<TriangleMesh> back = LoadMesh(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->triangles.size(), m->triangles.size());
  EXPECT_NEAR(ComputeMassProperties(*back, 1).volume, ComputeMassProperties(*m, 1).volume, 1e-10);
  const BoundingBox a = ComputeBoundingBox(*m), b = ComputeBoundingBox(*back);
  EXPECT_LT((a.min - b.min).norm() + (a.max - b.max).norm(), 1e-7);
  EXPECT_TRUE(CheckTopology(WeldVertices(*back)).oriented);
  std::filesystem::remove(path);
}

// Assimp's PLY reader skips whitespace bytes after end_header even in binary files: a box whose
// first x is -0.08f (bytes 0A D7 A3 BD) used to abort inside assimp. WritePly puts a safe vertex
// first; LoadMesh refuses such a file written elsewhere instead of crashing.
TEST(MeshIoTest, BinaryPlyStartingWithAWhitespaceByte) {
  Shape box;
  box.type = ShapeType::kBox;
  box.size = {0.16, 0.05, 0.04};
  absl::StatusOr<TriangleMesh> m = Tessellate(box);
  ASSERT_TRUE(m.ok());
  const std::string path = TempPath("box.ply");
  ASSERT_TRUE(WritePly(*m, path).ok());
  absl::StatusOr<TriangleMesh> back = LoadMesh(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->triangles.size(), m->triangles.size());
  const BoundingBox a = ComputeBoundingBox(*m), b = ComputeBoundingBox(*back);
  EXPECT_LT((a.min - b.min).norm() + (a.max - b.max).norm(), 1e-7);

  // A binary file whose first vertex x is -0.08f, as another tool could write it.
  absl::StatusOr<TriangleMesh> sphere = Tessellate(Sphere(0.05), 12);
  ASSERT_TRUE(sphere.ok());
  ASSERT_TRUE(WritePly(*sphere, path).ok());
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t data = bytes.find("end_header\n") + 11;
  const float x = -0.08f;
  std::memcpy(&bytes[data], &x, 4);
  ASSERT_NE(bytes.find("format binary"), std::string::npos);
  ASSERT_EQ(bytes[data], '\n');
  const std::string bad = TempPath("box_ws.ply");
  std::ofstream(bad, std::ios::binary) << bytes;
  absl::StatusOr<TriangleMesh> refused = LoadMesh(bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << refused.status();
  EXPECT_NE(refused.status().message().find("whitespace"), std::string::npos);
  std::filesystem::remove(path);
  std::filesystem::remove(bad);
}

TEST(MeshIoTest, PlyRoundTripKeepsVerticesNormalsAndTriangles) {
  absl::StatusOr<TriangleMesh> m = Tessellate(Sphere(0.05), 24);
  ASSERT_TRUE(m.ok());
  const std::string path = TempPath("sphere.ply");
  ASSERT_TRUE(WritePly(*m, path).ok());
  absl::StatusOr<TriangleMesh> back = LoadMesh(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->vertices.size(), m->vertices.size());
  ASSERT_EQ(back->triangles.size(), m->triangles.size());
  for (size_t i = 0; i < m->vertices.size(); ++i) {
    EXPECT_LT((back->vertices[i] - m->vertices[i]).norm(), 1e-7);
    EXPECT_LT((back->normals[i] - m->normals[i]).norm(), 1e-6);
  }
  for (size_t i = 0; i < m->triangles.size(); ++i) EXPECT_EQ(back->triangles[i], m->triangles[i]);
  std::filesystem::remove(path);
}

TEST(MeshIoTest, WritersRejectBadIndicesAndUnwritablePaths) {
  TriangleMesh bad;
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad.triangles = {{0, 1, 3}};
  EXPECT_EQ(WriteStl(bad, TempPath("bad.stl")).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WritePly(bad, TempPath("bad.ply")).code(), absl::StatusCode::kInvalidArgument);
  bad.triangles = {{0, 1, 2}};
  EXPECT_FALSE(WriteStl(bad, "/nonexistent/dir/x.stl").ok());
}

TEST(MeshIoTest, LoadMeshRejectsGarbage) {
  const std::string path = TempPath("garbage.ply");
  std::ofstream(path) << "this is not a mesh\n";
  const absl::Status s = LoadMesh(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(path), std::string::npos);
  std::filesystem::remove(path);
}

TEST(MeshTest, ComputeVertexNormalsAndTransformed) {
  absl::StatusOr<TriangleMesh> m = Tessellate(Sphere(0.2), 32);
  ASSERT_TRUE(m.ok());
  TriangleMesh recomputed = *m;
  recomputed.normals.clear();
  ComputeVertexNormals(recomputed);
  for (size_t i = 0; i < m->normals.size(); ++i) {
    EXPECT_GT(recomputed.normals[i].dot(m->normals[i]), 0.99f);
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() << 1, -2, 0.5;
  const TriangleMesh moved = Transformed(*m, X);
  const MassProperties p = ComputeMassProperties(moved, 1.0);
  EXPECT_LT((p.com - X.translation()).norm(), 1e-6);
  for (size_t i = 0; i < moved.vertices.size(); ++i) {
    EXPECT_NEAR(moved.normals[i].dot((moved.vertices[i] - X.translation().cast<float>()) / 0.2f),
                1.0f, 1e-4f);
  }
}

}  // namespace
}  // namespace cell::model
