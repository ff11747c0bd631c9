#include "services/common/model/shapes.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::model {
namespace {

// Adds a flat quad (a, b, c, d counter-clockwise seen from outside) with normal n.
void AddQuad(TriangleMesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
             const Eigen::Vector3f& c, const Eigen::Vector3f& d, const Eigen::Vector3f& n) {
  const int i = static_cast<int>(m.vertices.size());
  for (const Eigen::Vector3f* p : {&a, &b, &c, &d}) {
    m.vertices.push_back(*p);
    m.normals.push_back(n);
  }
  m.triangles.emplace_back(i, i + 1, i + 2);
  m.triangles.emplace_back(i, i + 2, i + 3);
}

TriangleMesh TessellateBox(const Eigen::Vector3d& size) {
  TriangleMesh m;
  const Eigen::Vector3f h = (0.5 * size).cast<float>();
  // For each axis and sign, the face's corners counter-clockwise seen from outside.
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (float sign : {1.0f, -1.0f}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = sign;
      auto corner = [&](float su, float sv) {
        Eigen::Vector3f p;
        p[axis] = sign * h[axis];
        p[u] = su * h[u];
        p[v] = sv * h[v];
        return p;
      };
      if (sign > 0) {
        AddQuad(m, corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1), n);
      } else {
        AddQuad(m, corner(-1, -1), corner(-1, 1), corner(1, 1), corner(1, -1), n);
      }
    }
  }
  return m;
}

TriangleMesh TessellateCylinder(double radius, double length, int segments) {
  TriangleMesh m;
  const float r = static_cast<float>(radius), h = static_cast<float>(0.5 * length);
  // Side: smooth radial normals, vertices duplicated at the seam-free ring.
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    const Eigen::Vector3f n(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
    m.vertices.emplace_back(r * n.x(), r * n.y(), -h);
    m.normals.push_back(n);
    m.vertices.emplace_back(r * n.x(), r * n.y(), h);
    m.normals.push_back(n);
  }
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(2 * i, 2 * j, 2 * j + 1);
    m.triangles.emplace_back(2 * i, 2 * j + 1, 2 * i + 1);
  }
  // Caps: flat normals, a centre vertex each.
  for (float sign : {1.0f, -1.0f}) {
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0, 0, sign * h);
    m.normals.emplace_back(0, 0, sign);
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * M_PI * i / segments;
      m.vertices.emplace_back(r * static_cast<float>(std::cos(a)),
                              r * static_cast<float>(std::sin(a)), sign * h);
      m.normals.emplace_back(0, 0, sign);
    }
    for (int i = 0; i < segments; ++i) {
      const int a = centre + 1 + i, b = centre + 1 + (i + 1) % segments;
      if (sign > 0) {
        m.triangles.emplace_back(centre, a, b);
      } else {
        m.triangles.emplace_back(centre, b, a);
      }
    }
  }
  return m;
}

TriangleMesh TessellateSphere(double radius, int segments) {
  TriangleMesh m;
  const int rings = std::max(2, segments / 2);
  const float r = static_cast<float>(radius);
  m.vertices.emplace_back(0, 0, r);
  m.normals.emplace_back(0, 0, 1);
  for (int k = 1; k < rings; ++k) {
    const double theta = M_PI * k / rings;
    for (int i = 0; i < segments; ++i) {
      const double phi = 2.0 * M_PI * i / segments;
      const Eigen::Vector3f n(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      m.vertices.push_back(r * n);
      m.normals.push_back(n);
    }
  }
  const int south = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -r);
  m.normals.emplace_back(0, 0, -1);
  auto ring = [&](int k, int i) { return 1 + (k - 1) * segments + (i % segments); };
  for (int i = 0; i < segments; ++i) m.triangles.emplace_back(0, ring(1, i), ring(1, i + 1));
  for (int k = 1; k + 1 < rings; ++k) {
    for (int i = 0; i < segments; ++i) {
      m.triangles.emplace_back(ring(k, i), ring(k + 1, i), ring(k + 1, i + 1));
      m.triangles.emplace_back(ring(k, i), ring(k + 1, i + 1), ring(k, i + 1));
    }
  }
  for (int i = 0; i < segments; ++i) {
    m.triangles.emplace_back(south, ring(rings - 1, i + 1), ring(rings - 1, i));
  }
  return m;
}

void AppendNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
                TriangleMesh& out) {
  const aiMatrix4x4 X = parent * node->mTransformation;
  aiMatrix3x3 R(X);
  R.Inverse().Transpose();  // normal matrix
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D p = X * mesh->mVertices[i];
      out.vertices.emplace_back(p.x, p.y, p.z);
      if (mesh->HasNormals()) {
        aiVector3D n = R * mesh->mNormals[i];
        n.Normalize();
        out.normals.emplace_back(n.x, n.y, n.z);
      } else {
        out.normals.emplace_back(0, 0, 0);
      }
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                 base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) AppendNode(scene, node->mChildren[c], X, out);
}

void PutU32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutF32(std::string& s, float f) {
  uint32_t v;
  std::memcpy(&v, &f, sizeof v);
  PutU32(s, v);
}
void PutI32(std::string& s, int32_t v) { PutU32(s, static_cast<uint32_t>(v)); }

absl::Status ValidateIndices(const TriangleMesh& mesh, const std::string& path) {
  const int n = static_cast<int>(mesh.vertices.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: triangle %d has index out of range [0, %d): (%d, %d, %d)", path, i,
                          n, t[0], t[1], t[2]));
    }
  }
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: %d normals for %d vertices", path, mesh.normals.size(), n));
  }
  return absl::OkStatus();
}

absl::Status WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return absl::PermissionDeniedError(absl::StrCat("cannot open '", path, "' for writing"));
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) return absl::DataLossError(absl::StrCat("writing '", path, "' failed"));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TriangleMesh> Tessellate(const Shape& shape, int segments) {
  if (segments < 3) {
    return absl::InvalidArgumentError(absl::StrCat("segments must be >= 3, got ", segments));
  }
  switch (shape.type) {
    case ShapeType::kBox:
      if (!(shape.size.minCoeff() > 0.0) || !shape.size.allFinite()) {
        return absl::InvalidArgumentError(absl::StrFormat("box size must be > 0, got (%g, %g, %g)",
                                                          shape.size.x(), shape.size.y(),
                                                          shape.size.z()));
      }
      return TessellateBox(shape.size);
    case ShapeType::kCylinder:
      if (!(shape.radius > 0.0) || !(shape.length > 0.0)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "cylinder radius and length must be > 0, got %g, %g", shape.radius, shape.length));
      }
      return TessellateCylinder(shape.radius, shape.length, segments);
    case ShapeType::kSphere:
      if (!(shape.radius > 0.0)) {
        return absl::InvalidArgumentError(
            absl::StrFormat("sphere radius must be > 0, got %g", shape.radius));
      }
      return TessellateSphere(shape.radius, segments);
    case ShapeType::kMesh: {
      if (!(shape.mesh_scale.minCoeff() > 0.0)) {
        return absl::InvalidArgumentError(
            absl::StrFormat("mesh '%s': scale must be > 0, got (%g, %g, %g)", shape.mesh_path,
                            shape.mesh_scale.x(), shape.mesh_scale.y(), shape.mesh_scale.z()));
      }
      absl::StatusOr<TriangleMesh> mesh = LoadMesh(shape.mesh_path);
      if (!mesh.ok()) return mesh.status();
      const Eigen::Vector3f s = shape.mesh_scale.cast<float>();
      for (Eigen::Vector3f& v : mesh->vertices) v = v.cwiseProduct(s);
      for (Eigen::Vector3f& n : mesh->normals) {
        n = n.cwiseQuotient(s);
        if (n.norm() > 0) n.normalize();
      }
      return mesh;
    }
  }
  return absl::InvalidArgumentError("unknown shape type");
}

namespace {

bool IsPlyWhitespace(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
}

// Assimp 5.2's PLY reader skips whitespace after end_header even in binary files, so binary
// data whose first byte happens to be one (a first x of -0.08f starts with 0x0A) is read
// shifted and aborts inside assimp. Such a file is refused with a message instead.
absl::Status CheckBinaryPlyStart(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  if (head.rfind("ply", 0) != 0 || head.find("format binary") == std::string::npos) {
    return absl::OkStatus();
  }
  const size_t end = head.find("end_header");
  if (end == std::string::npos) return absl::OkStatus();
  const size_t newline = head.find('\n', end);
  if (newline == std::string::npos || newline + 1 >= head.size()) return absl::OkStatus();
  if (IsPlyWhitespace(static_cast<unsigned char>(head[newline + 1]))) {
    return absl::InvalidArgumentError(absl::StrCat(
        "mesh file '", path,
        "': binary PLY whose data starts with a whitespace byte, which the PLY reader (assimp "
        "5.2) misreads; re-export it as ASCII PLY or STL, or reorder its vertices"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("mesh file '", path, "' not found"));
  }
  if (absl::Status s = CheckBinaryPlyStart(path); !s.ok()) return s;
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("mesh file '", path, "' unreadable: ", importer.GetErrorString()));
  }
  TriangleMesh out;
  AppendNode(scene, scene->mRootNode, aiMatrix4x4(), out);
  if (out.triangles.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("mesh file '", path, "' has no triangles"));
  }
  bool have_normals = true;
  for (const Eigen::Vector3f& n : out.normals) have_normals = have_normals && n.squaredNorm() > 0;
  if (!have_normals) ComputeVertexNormals(out);
  return out;
}

absl::Status WriteStl(const TriangleMesh& mesh, const std::string& path) {
  if (absl::Status s = ValidateIndices(mesh, path); !s.ok()) return s;
  std::string bytes;
  bytes.reserve(84 + 50 * mesh.triangles.size());
  std::string header = "binary STL written by cell::model::WriteStl, metres";
  header.resize(80, ' ');
  bytes += header;
  PutU32(bytes, static_cast<uint32_t>(mesh.triangles.size()));
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    for (const Eigen::Vector3f* v : std::initializer_list<const Eigen::Vector3f*>{&n, &a, &b, &c}) {
      for (int k = 0; k < 3; ++k) PutF32(bytes, (*v)[k]);
    }
    bytes.push_back(0);
    bytes.push_back(0);
  }
  return WriteFile(path, bytes);
}

absl::Status WritePly(const TriangleMesh& mesh, const std::string& path) {
  if (absl::Status s = ValidateIndices(mesh, path); !s.ok()) return s;
  TriangleMesh with_normals = mesh;
  if (with_normals.normals.empty()) ComputeVertexNormals(with_normals);
  const TriangleMesh* m = &with_normals;
  // Binary data must not start with a whitespace byte (see CheckBinaryPlyStart): such a mesh
  // (a box of ±0.08 m: -0.08f starts with 0x0A) is written as ASCII PLY, whose floats read back
  // exactly.
  bool ascii = false;
  if (!m->vertices.empty()) {
    std::string x;
    PutF32(x, m->vertices[0].x());
    ascii = IsPlyWhitespace(static_cast<unsigned char>(x[0]));
  }
  std::string bytes = absl::StrFormat(
      "ply\nformat %s 1.0\ncomment written by cell::model::WritePly, metres\n"
      "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "element face %d\nproperty list uchar int vertex_indices\nend_header\n",
      ascii ? "ascii" : "binary_little_endian", m->vertices.size(), m->triangles.size());
  for (size_t i = 0; i < m->vertices.size(); ++i) {
    if (ascii) {
      const Eigen::Vector3f& v = m->vertices[i];
      const Eigen::Vector3f& n = m->normals[i];
      absl::StrAppendFormat(&bytes, "%.9g %.9g %.9g %.9g %.9g %.9g\n", v.x(), v.y(), v.z(), n.x(),
                            n.y(), n.z());
      continue;
    }
    for (int k = 0; k < 3; ++k) PutF32(bytes, m->vertices[i][k]);
    for (int k = 0; k < 3; ++k) PutF32(bytes, m->normals[i][k]);
  }
  for (const Eigen::Vector3i& t : m->triangles) {
    if (ascii) {
      absl::StrAppendFormat(&bytes, "3 %d %d %d\n", t[0], t[1], t[2]);
      continue;
    }
    bytes.push_back(3);
    for (int k = 0; k < 3; ++k) PutI32(bytes, t[k]);
  }
  return WriteFile(path, bytes);
}

void ComputeVertexNormals(TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> acc(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d n =
        (mesh.vertices[t[1]].cast<double>() - a).cross(mesh.vertices[t[2]].cast<double>() - a);
    for (int k = 0; k < 3; ++k) acc[t[k]] += n;  // |n| = 2·area: area weighting
  }
  mesh.normals.resize(mesh.vertices.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = acc[i].norm();
    // An isolated vertex (no triangle) gets +z.
    mesh.normals[i] =
        len > 0 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
}

TriangleMesh Transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& X_AB) {
  TriangleMesh out = mesh;
  const Eigen::Matrix3f R = X_AB.linear().cast<float>();
  const Eigen::Vector3f p = X_AB.translation().cast<float>();
  for (Eigen::Vector3f& v : out.vertices) v = R * v + p;
  for (Eigen::Vector3f& n : out.normals) n = R * n;
  return out;
}

}  // namespace cell::model
