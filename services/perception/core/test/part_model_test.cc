// ModelLibrary: loading the simulator's parts from STL, PLY and OBJ, diameter, outward normals,
// symmetries against part.yaml, the content-keyed cache (hit, rebuild, corruption, a cache
// directory that cannot be written), every bad input with its code, Find and List.
#include "services/perception/core/part_model.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/common/model/part_library.h"
#include "services/common/model/shapes.h"

namespace cell::perception {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : "";
}
std::string PartMesh(const std::string& part, const std::string& ext) {
  return absl::StrCat(SourceDir(), "/sim/assets/parts/", part, "/mesh.", ext);
}

class PartModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(SourceDir().empty()) << "CELL_SOURCE_DIR is not set (ctest sets it)";
    dir_ = fs::path(::testing::TempDir()) /
           absl::StrCat("part_model_test_",
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  PartModelSpec Spec(const std::string& type, const std::string& part, const std::string& ext) {
    PartModelSpec spec;
    spec.part_type = type;
    spec.mesh_path = PartMesh(part, ext);
    return spec;
  }
  ModelLibraryOptions Cached() {
    ModelLibraryOptions o;
    o.cache_dir = (dir_ / "cache").string();
    return o;
  }

  fs::path dir_;
};

// The largest vertex distance by brute force, to check the library's pruned search.
double BruteDiameter(const model::TriangleMesh& mesh) {
  double best = 0.0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (size_t j = i + 1; j < mesh.vertices.size(); ++j) {
      best = std::max(best, (mesh.vertices[i] - mesh.vertices[j]).cast<double>().squaredNorm());
    }
  }
  return std::sqrt(best);
}

std::string WriteObj(const model::TriangleMesh& mesh, const fs::path& path) {
  std::ofstream f(path);
  f.precision(9);
  for (const Eigen::Vector3f& v : mesh.vertices)
    f << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Eigen::Vector3i& t : mesh.triangles) {
    f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  }
  return path.string();
}

// Rotation axis and angle of a symmetry, and its translation checked to keep the centroid.
void ExpectRotationAboutZ(const PartModel& m, const Eigen::Isometry3d& X, double* angle) {
  const Eigen::AngleAxisd aa(X.linear());
  *angle = aa.angle();
  EXPECT_GT(std::abs(aa.axis().z()), 0.999) << aa.axis().transpose();
  EXPECT_LT((X * m.centroid_P - m.centroid_P).norm(), 1e-6);
}

TEST_F(PartModelTest, LoadsStlPlyObjWithTheSameGeometry) {
  ModelLibrary lib({});
  absl::StatusOr<LoadedModel> stl = lib.Load(Spec("bracket_stl", "bracket", "stl"));
  ASSERT_TRUE(stl.ok()) << stl.status();
  absl::StatusOr<LoadedModel> ply = lib.Load(Spec("bracket_ply", "bracket", "ply"));
  ASSERT_TRUE(ply.ok()) << ply.status();
  PartModelSpec obj_spec = Spec("bracket_obj", "bracket", "obj");
  obj_spec.mesh_path = WriteObj(stl->model->mesh, dir_ / "bracket.obj");
  absl::StatusOr<LoadedModel> obj = lib.Load(obj_spec);
  ASSERT_TRUE(obj.ok()) << obj.status();

  // part.yaml: bbox [-0.097, -0.0375, 0] .. [0.097, 0.0375, 0.058].
  const double length = 0.194, diagonal = std::sqrt(0.194 * 0.194 + 0.075 * 0.075 + 0.058 * 0.058);
  const double d = stl->model->diameter;
  EXPECT_GE(d, length - 1e-4);
  EXPECT_LE(d, diagonal + 1e-4);
  EXPECT_NEAR(d, BruteDiameter(stl->model->mesh), 1e-6);
  EXPECT_NEAR(ply->model->diameter, d, 1e-3);
  EXPECT_NEAR(obj->model->diameter, d, 1e-3);

  for (const LoadedModel* m : {&*stl, &*ply, &*obj}) {
    const PartModel& model = *m->model;
    EXPECT_FALSE(m->cache_hit);
    EXPECT_TRUE(m->cache_path.empty());
    EXPECT_EQ(model.digest.size(), 64u);
    ASSERT_TRUE(model.estimator != nullptr);
    EXPECT_EQ(model.estimator->kind(), EstimatorKind::kPpf);
    EXPECT_TRUE(model.points.has_normals());
    EXPECT_GT(model.points.size(), 300u);
    EXPECT_LT(model.points.size(), 20000u);
    EXPECT_NEAR(model.centroid_P.x(), 0.0, 1e-4);
    EXPECT_NEAR(model.centroid_P.y(), 0.0, 1e-4);
    int bottom = 0;
    for (size_t i = 0; i < model.points.size(); ++i) {
      EXPECT_NEAR(model.points.normals[i].norm(), 1.0f, 1e-4f);
      // Outward: the flat bottom face (z = 0) looks down.
      if (model.points.points[i].z() < 1e-5f) {
        ++bottom;
        EXPECT_LT(model.points.normals[i].z(), -0.99f) << model.points.points[i].transpose();
      }
    }
    EXPECT_GT(bottom, 20);
  }
  // Different files (STL vs PLY bytes) are different content.
  EXPECT_NE(stl->model->digest, ply->model->digest);
}

TEST_F(PartModelTest, SymmetriesMatchPartYaml) {
  absl::StatusOr<model::PartLibrary> parts =
      model::PartLibrary::Load(absl::StrCat(SourceDir(), "/sim/assets/parts"));
  ASSERT_TRUE(parts.ok()) << parts.status();
  ASSERT_EQ(parts->Find("bracket")->symmetry_orders, Eigen::Vector3i(1, 1, 2));
  ASSERT_EQ(parts->Find("flange")->symmetry_orders, Eigen::Vector3i(1, 1, 4));

  ModelLibrary lib({});
  absl::StatusOr<LoadedModel> bracket = lib.Load(Spec("bracket", "bracket", "stl"));
  ASSERT_TRUE(bracket.ok()) << bracket.status();
  ASSERT_EQ(bracket->model->symmetries.size(), 1u);
  double angle = 0.0;
  ExpectRotationAboutZ(*bracket->model, bracket->model->symmetries[0], &angle);
  EXPECT_NEAR(angle, M_PI, 1e-6);
  EXPECT_LT(bracket->model->symmetries[0].translation().norm(), 1e-6);  // the z axis of P

  absl::StatusOr<LoadedModel> flange = lib.Load(Spec("flange", "flange", "stl"));
  ASSERT_TRUE(flange.ok()) << flange.status();
  ASSERT_EQ(flange->model->symmetries.size(), 3u);  // order 4 about z: 90°, 180°, 270°
  std::vector<double> angles;
  for (const Eigen::Isometry3d& X : flange->model->symmetries) {
    ExpectRotationAboutZ(*flange->model, X, &angle);
    angles.push_back(angle);
  }
  std::sort(angles.begin(), angles.end());
  EXPECT_NEAR(angles[0], M_PI / 2, 1e-6);
  EXPECT_NEAR(angles[1], M_PI / 2, 1e-6);  // +90° and -90° (= 270°)
  EXPECT_NEAR(angles[2], M_PI, 1e-6);
  EXPECT_NEAR(flange->model->diameter, 0.184, 0.002);
}

TEST_F(PartModelTest, DigestIsStableAndFollowsScaleAndContent) {
  ModelLibrary a({}), b({});
  absl::StatusOr<LoadedModel> first = a.Load(Spec("bracket", "bracket", "stl"));
  absl::StatusOr<LoadedModel> second = b.Load(Spec("bracket", "bracket", "stl"));
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(first->model->digest, second->model->digest);
  EXPECT_EQ(first->model->points.points, second->model->points.points);  // fixed seed

  PartModelSpec scaled = Spec("bracket", "bracket", "stl");
  scaled.scale = 2.0;
  absl::StatusOr<LoadedModel> big = a.Load(scaled);
  ASSERT_TRUE(big.ok()) << big.status();
  EXPECT_NE(big->model->digest, first->model->digest);
  EXPECT_NEAR(big->model->diameter, 2.0 * first->model->diameter, 1e-5);

  // The same bytes given as mesh_data: the same content, the same digest and model.
  std::ifstream f(PartMesh("bracket", "stl"), std::ios::binary);
  std::stringstream bytes;
  bytes << f.rdbuf();
  PartModelSpec data;
  data.part_type = "bracket";
  data.mesh_data = bytes.str();
  data.format = MeshFormat::kStl;
  absl::StatusOr<LoadedModel> from_data = a.Load(data);
  ASSERT_TRUE(from_data.ok()) << from_data.status();
  EXPECT_EQ(from_data->model->digest, first->model->digest);
  EXPECT_EQ(from_data->model->points.points, first->model->points.points);

  PartModelSpec fpfh = Spec("bracket", "bracket", "stl");
  fpfh.estimator = EstimatorKind::kFpfhRansac;
  absl::StatusOr<LoadedModel> other = a.Load(fpfh);
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_NE(other->model->digest, first->model->digest);
  EXPECT_EQ(other->model->estimator->kind(), EstimatorKind::kFpfhRansac);
}

TEST_F(PartModelTest, SecondLoadIsACacheHitWithIdenticalModel) {
  ModelLibrary lib(Cached());
  PartModelSpec spec = Spec("bracket", "bracket", "stl");
  spec.grasp_approaches_P = {Eigen::Vector3d(0, 0, -1)};
  absl::StatusOr<LoadedModel> built = lib.Load(spec);
  ASSERT_TRUE(built.ok()) << built.status();
  EXPECT_FALSE(built->cache_hit);
  EXPECT_TRUE(built->cache_warning.empty()) << built->cache_warning;
  EXPECT_EQ(built->cache_path,
            (dir_ / "cache" / absl::StrCat("bracket-", built->model->digest, ".model")).string());
  ASSERT_TRUE(fs::is_regular_file(built->cache_path));
  EXPECT_GT(built->build_time_s, 0.0);

  ModelLibrary again(Cached());  // a fresh library (a restarted service) reads the file
  absl::StatusOr<LoadedModel> hit = again.Load(spec);
  ASSERT_TRUE(hit.ok()) << hit.status();
  EXPECT_TRUE(hit->cache_hit);
  const PartModel& a = *built->model;
  const PartModel& b = *hit->model;
  EXPECT_EQ(a.digest, b.digest);
  EXPECT_EQ(a.points.points, b.points.points);
  EXPECT_EQ(a.points.normals, b.points.normals);
  EXPECT_EQ(a.diameter, b.diameter);
  EXPECT_EQ(a.centroid_P, b.centroid_P);
  ASSERT_EQ(a.symmetries.size(), b.symmetries.size());
  for (size_t i = 0; i < a.symmetries.size(); ++i) {
    EXPECT_TRUE(a.symmetries[i].isApprox(b.symmetries[i], 1e-12));
  }
  EXPECT_EQ(a.estimator->Serialize(), b.estimator->Serialize());
  EXPECT_EQ(a.mesh.triangles.size(), b.mesh.triangles.size());
  ASSERT_EQ(b.grasp_approaches_P.size(), 1u);
  EXPECT_EQ(b.grasp_approaches_P[0], Eigen::Vector3d(0, 0, -1));

  spec.rebuild = true;
  absl::StatusOr<LoadedModel> rebuilt = again.Load(spec);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status();
  EXPECT_FALSE(rebuilt->cache_hit);
  EXPECT_EQ(rebuilt->model->points.points, a.points.points);
}

TEST_F(PartModelTest, CorruptCacheIsRebuilt) {
  ModelLibrary lib(Cached());
  const PartModelSpec spec = Spec("bracket", "bracket", "stl");
  absl::StatusOr<LoadedModel> built = lib.Load(spec);
  ASSERT_TRUE(built.ok()) << built.status();
  const std::string path = built->cache_path;
  const auto size = fs::file_size(path);

  for (int mode = 0; mode < 3; ++mode) {
    if (mode == 0) {
      fs::resize_file(path, size / 2);  // truncated
    } else {
      // A flipped byte in the points, or in the header.
      const std::streamoff at = mode == 1 ? static_cast<std::streamoff>(size / 3) : 0;
      std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
      f.seekg(at);
      const char c = static_cast<char>(f.get());
      f.seekp(at);
      f.put(static_cast<char>(~c));
    }
    absl::StatusOr<LoadedModel> again = lib.Load(spec);
    ASSERT_TRUE(again.ok()) << again.status();
    EXPECT_FALSE(again->cache_hit) << "mode " << mode;
    EXPECT_EQ(again->model->points.points, built->model->points.points);
    EXPECT_EQ(fs::file_size(path), size);  // rewritten
    absl::StatusOr<LoadedModel> hit = lib.Load(spec);
    ASSERT_TRUE(hit.ok());
    EXPECT_TRUE(hit->cache_hit) << "mode " << mode;
  }
}

TEST_F(PartModelTest, UnwritableCacheDirIsAWarning) {
  std::ofstream(dir_ / "a_file") << "x";
  ModelLibraryOptions o;
  o.cache_dir = (dir_ / "a_file" / "cache").string();  // below a regular file: never writable
  ModelLibrary lib(o);
  absl::StatusOr<LoadedModel> m = lib.Load(Spec("bracket", "bracket", "stl"));
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_FALSE(m->cache_hit);
  EXPECT_THAT(m->cache_warning, HasSubstr("model cache not written"));
  EXPECT_NE(lib.Find("bracket"), nullptr);
}

void ExpectError(ModelLibrary& lib, const PartModelSpec& spec, absl::StatusCode code,
                 const std::string& fragment) {
  absl::StatusOr<LoadedModel> m = lib.Load(spec);
  ASSERT_FALSE(m.ok()) << "expected " << fragment;
  EXPECT_EQ(m.status().code(), code) << m.status();
  EXPECT_THAT(std::string(m.status().message()), HasSubstr(fragment));
}

TEST_F(PartModelTest, BadInputsAreRejectedWithTheirField) {
  ModelLibrary lib(Cached());
  const absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;
  PartModelSpec s = Spec("Bracket", "bracket", "stl");
  ExpectError(lib, s, kInvalid, "part_type: 'Bracket'");
  s.part_type = "";
  ExpectError(lib, s, kInvalid, "part_type: ''");
  s.part_type = std::string(65, 'a');
  ExpectError(lib, s, kInvalid, "part_type");
  s.part_type = "bra-cket";
  ExpectError(lib, s, kInvalid, "part_type: 'bra-cket'");

  s = Spec("bracket", "bracket", "stl");
  s.mesh_data = "solid x\nendsolid x\n";
  ExpectError(lib, s, kInvalid, "mesh_path / mesh_data");
  s.mesh_path.clear();
  s.mesh_data.clear();
  ExpectError(lib, s, kInvalid, "mesh_path / mesh_data");

  s = Spec("bracket", "bracket", "stl");
  s.mesh_path = (dir_ / "missing.stl").string();
  ExpectError(lib, s, absl::StatusCode::kNotFound, s.mesh_path);

  s = Spec("bracket", "bracket", "stl");
  for (double scale : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    s.scale = scale;
    ExpectError(lib, s, kInvalid, "scale");
  }

  s = Spec("bracket", "bracket", "stl");
  s.mesh_path.clear();
  s.mesh_data = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  ExpectError(lib, s, kInvalid, "format");  // kFromPath with mesh_data
  s.format = MeshFormat::kStl;
  s.mesh_data = "this is not a mesh";
  ExpectError(lib, s, kInvalid, "mesh");

  s = Spec("bracket", "bracket", "stl");
  s.format = MeshFormat::kPly;
  ExpectError(lib, s, kInvalid, "format");  // the path says STL
  s.format = MeshFormat::kFromPath;
  s.mesh_path = (dir_ / "mesh.txt").string();
  std::ofstream(s.mesh_path) << "solid x\nendsolid x\n";
  ExpectError(lib, s, kInvalid, "format");
  s.mesh_path = (dir_ / "empty.stl").string();
  std::ofstream(s.mesh_path).flush();
  ExpectError(lib, s, kInvalid, "mesh");
  s.mesh_path = (dir_ / "garbage.ply").string();
  std::ofstream(s.mesh_path) << "ply\nformat nonsense\n";
  ExpectError(lib, s, kInvalid, "mesh");

  EXPECT_TRUE(lib.List().empty());  // nothing half-loaded
}

TEST_F(PartModelTest, FindListAndReplace) {
  ModelLibrary lib({});
  EXPECT_EQ(lib.Find("bracket"), nullptr);
  ASSERT_TRUE(lib.Load(Spec("flange", "flange", "stl")).ok());
  ASSERT_TRUE(lib.Load(Spec("bracket", "bracket", "stl")).ok());
  const std::shared_ptr<const PartModel> old = lib.Find("bracket");
  ASSERT_NE(old, nullptr);
  EXPECT_EQ(old->part_type, "bracket");
  EXPECT_EQ(lib.Find("nope"), nullptr);
  std::vector<std::shared_ptr<const PartModel>> all = lib.List();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0]->part_type, "bracket");
  EXPECT_EQ(all[1]->part_type, "flange");

  PartModelSpec ply = Spec("bracket", "bracket", "ply");
  ASSERT_TRUE(lib.Load(ply).ok());
  const std::shared_ptr<const PartModel> now = lib.Find("bracket");
  EXPECT_NE(now, old);
  EXPECT_NE(now->digest, old->digest);
  EXPECT_EQ(old->part_type, "bracket");  // the replaced model is still alive for its users
  EXPECT_EQ(lib.List().size(), 2u);
}

TEST_F(PartModelTest, ConcurrentLoadsIntoOneLibrary) {
  ModelLibrary lib(Cached());
  absl::StatusOr<LoadedModel> a, b;
  std::thread t1([&] { a = lib.Load(Spec("bracket", "bracket", "stl")); });
  std::thread t2([&] { b = lib.Load(Spec("flange", "flange", "ply")); });
  // Readers meanwhile see either nothing or a complete model.
  for (int i = 0; i < 1000; ++i) {
    for (const auto& m : lib.List()) EXPECT_TRUE(m->estimator != nullptr && !m->points.empty());
    std::this_thread::yield();
  }
  t1.join();
  t2.join();
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(lib.List().size(), 2u);
  EXPECT_EQ(lib.Find("flange")->symmetries.size(), 3u);
}

}  // namespace
}  // namespace cell::perception
