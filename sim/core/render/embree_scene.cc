#include "sim/core/render/embree_scene.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::sim::internal {
namespace {

const char* ErrorName(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
    default:
      return "unknown";
  }
}

void SetTransform(RTCGeometry instance, const Eigen::Isometry3d& X) {
  float xfm[12];  // 3x4 column-major
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) xfm[c * 3 + r] = static_cast<float>(X.matrix()(r, c));
  }
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(instance);
}

absl::Status OutOfRange(const char* field, double value, const char* range) {
  return absl::InvalidArgumentError(
      absl::StrCat("surface ", field, " = ", value, " outside ", range));
}

void ApplySurface(SceneObject& o, const Surface& surface) {
  o.surface = surface;
  o.stain_noise = std::make_unique<StainNoise>(surface.stain_seed);
  o.stain_threshold = StainThreshold(surface.stain_coverage);
}

absl::Status ValidateFiducial(const FiducialTexture& f) {
  if (f.cells == 0) return absl::OkStatus();
  if (f.cells < 0 || f.cells > 64) {
    return OutOfRange("fiducial.cells", f.cells, "[0, 64]");
  }
  if (f.black.size() != static_cast<size_t>(f.cells) * f.cells) {
    return absl::InvalidArgumentError(absl::StrCat("surface fiducial.black has ", f.black.size(),
                                                   " cells for a ", f.cells, " x ", f.cells,
                                                   " grid"));
  }
  if (!(f.cell_size > 0.0) || !std::isfinite(f.cell_size)) {
    return OutOfRange("fiducial.cell_size", f.cell_size, "(0, inf)");
  }
  if (!(f.face_tolerance > 0.0) || !std::isfinite(f.face_tolerance)) {
    return OutOfRange("fiducial.face_tolerance", f.face_tolerance, "(0, inf)");
  }
  for (int i = 0; i < 3; ++i) {
    if (!(f.black_albedo[i] >= 0.0 && f.black_albedo[i] <= 1.0)) {
      return OutOfRange("fiducial.black_albedo", f.black_albedo[i], "[0, 1]");
    }
  }
  if (!f.X_object_T.matrix().allFinite()) {
    return absl::InvalidArgumentError("surface fiducial.X_object_T is not finite");
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateSurface(const Surface& s) {
  const model::Material& m = s.material;
  for (int i = 0; i < 3; ++i) {
    if (!(m.albedo[i] >= 0.0 && m.albedo[i] <= 1.0)) {
      return OutOfRange(i == 0   ? "material.albedo.r"
                        : i == 1 ? "material.albedo.g"
                                 : "material.albedo.b",
                        m.albedo[i], "[0, 1]");
    }
  }
  if (!(m.specular >= 0.0 && m.specular <= 1.0)) {
    return OutOfRange("material.specular", m.specular, "[0, 1]");
  }
  if (!(m.shininess >= 0.0 && m.shininess <= 1000.0)) {
    return OutOfRange("material.shininess", m.shininess, "[0, 1000]");
  }
  if (!(s.stain_coverage >= 0.0 && s.stain_coverage <= 1.0)) {
    return OutOfRange("stain_coverage", s.stain_coverage, "[0, 1]");
  }
  if (!(s.stain_scale > 0.0) || !std::isfinite(s.stain_scale)) {
    return OutOfRange("stain_scale", s.stain_scale, "(0, inf)");
  }
  if (!(s.stain_darkness >= 0.0 && s.stain_darkness <= 1.0)) {
    return OutOfRange("stain_darkness", s.stain_darkness, "[0, 1]");
  }
  if (!(s.stain_specular >= 0.0 && s.stain_specular <= 1.0)) {
    return OutOfRange("stain_specular", s.stain_specular, "[0, 1]");
  }
  return ValidateFiducial(s.fiducial);
}

Surface ClampSurface(const Surface& s) {
  const Surface d;
  auto clamp = [](double v, double lo, double hi, double fallback) {
    return std::isnan(v) ? fallback : std::clamp(v, lo, hi);
  };
  Surface out = s;
  for (int i = 0; i < 3; ++i) {
    out.material.albedo[i] = clamp(s.material.albedo[i], 0.0, 1.0, d.material.albedo[i]);
  }
  out.material.specular = clamp(s.material.specular, 0.0, 1.0, d.material.specular);
  out.material.shininess = clamp(s.material.shininess, 0.0, 1000.0, d.material.shininess);
  out.stain_coverage = clamp(s.stain_coverage, 0.0, 1.0, d.stain_coverage);
  out.stain_scale =
      std::isfinite(s.stain_scale) && s.stain_scale > 0.0 ? s.stain_scale : d.stain_scale;
  out.stain_darkness = clamp(s.stain_darkness, 0.0, 1.0, d.stain_darkness);
  out.stain_specular = clamp(s.stain_specular, 0.0, 1.0, d.stain_specular);
  // A fiducial that does not validate is dropped (there is no meaningful clamp of a bit grid).
  if (!ValidateFiducial(s.fiducial).ok()) out.fiducial = FiducialTexture();
  return out;
}

absl::StatusOr<std::unique_ptr<EmbreeScene>> EmbreeScene::Create(int threads) {
  std::unique_ptr<EmbreeScene> s(new EmbreeScene());
  const std::string config = absl::StrCat("threads=", threads);
  s->device_ = rtcNewDevice(config.c_str());
  if (s->device_ == nullptr) {
    return absl::InternalError(absl::StrCat("Embree rtcNewDevice(\"", config,
                                            "\") failed: ", ErrorName(rtcGetDeviceError(nullptr))));
  }
  s->top_ = rtcNewScene(s->device_);
  rtcSetSceneFlags(s->top_, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(s->top_, RTC_BUILD_QUALITY_LOW);
  CELL_RETURN_IF_ERROR(s->DeviceStatus("creating the top-level scene"));
  return s;
}

EmbreeScene::~EmbreeScene() {
  for (auto& o : objects_) {
    if (o->instance) rtcReleaseGeometry(o->instance);
    if (o->blas) rtcReleaseScene(o->blas);
  }
  if (top_) rtcReleaseScene(top_);
  if (device_) rtcReleaseDevice(device_);
}

absl::Status EmbreeScene::DeviceStatus(const char* what) const {
  const RTCError e = rtcGetDeviceError(device_);
  if (e == RTC_ERROR_NONE) return absl::OkStatus();
  return absl::InternalError(absl::StrCat("Embree error while ", what, ": ", ErrorName(e)));
}

absl::StatusOr<int> EmbreeScene::Add(const model::TriangleMesh& mesh, const Surface& surface) {
  const int id = static_cast<int>(objects_.size());
  const size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
  if (nv == 0 || nt == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("object ", id, ": mesh is empty (", nv, " vertices, ", nt, " triangles)"));
  }
  if (nv > static_cast<size_t>(INT32_MAX) || nt > static_cast<size_t>(INT32_MAX)) {
    return absl::InvalidArgumentError(absl::StrCat("object ", id, ": mesh too large"));
  }
  if (!mesh.normals.empty() && mesh.normals.size() != nv) {
    return absl::InvalidArgumentError(absl::StrCat("object ", id, ": mesh has ",
                                                   mesh.normals.size(), " normals for ", nv,
                                                   " vertices (need 0 or one per vertex)"));
  }
  for (size_t i = 0; i < nv; ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("object ", id, ": vertex ", i, " is not finite"));
    }
  }
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const int index = mesh.triangles[t][k];
      if (index < 0 || static_cast<size_t>(index) >= nv) {
        return absl::InvalidArgumentError(absl::StrCat("object ", id, ": triangle ", t, " index ",
                                                       index, " outside [0, ", nv, ")"));
      }
    }
  }
  CELL_RETURN_IF_ERROR(ValidateSurface(surface));

  auto o = std::make_unique<SceneObject>();
  o->vertices = mesh.vertices;
  o->triangles = mesh.triangles;
  o->face_normals.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                                  .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    const float len = n.norm();
    o->face_normals[t] = len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
  if (!mesh.normals.empty()) {
    o->vertex_normals.resize(nv);
    for (size_t i = 0; i < nv; ++i) {
      const float len = mesh.normals[i].norm();
      // A zero or broken normal marks the vertex as unknown; shading then uses the face normal.
      o->vertex_normals[i] = len > 0.0f && std::isfinite(len)
                                 ? Eigen::Vector3f(mesh.normals[i] / len)
                                 : Eigen::Vector3f::Zero();
    }
  }
  ApplySurface(*o, surface);

  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                         RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), nt));
  if (vb == nullptr || ib == nullptr) {
    rtcReleaseGeometry(geom);
    return DeviceStatus("allocating mesh buffers");
  }
  for (size_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = mesh.vertices[i][k];
  }
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) ib[3 * t + k] = static_cast<uint32_t>(mesh.triangles[t][k]);
  }
  rtcCommitGeometry(geom);
  o->blas = rtcNewScene(device_);
  rtcSetSceneBuildQuality(o->blas, RTC_BUILD_QUALITY_HIGH);
  rtcAttachGeometry(o->blas, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(o->blas);

  o->instance = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(o->instance, o->blas);
  rtcSetGeometryTimeStepCount(o->instance, 1);
  SetTransform(o->instance, o->X_W_object);
  rtcAttachGeometryByID(top_, o->instance, static_cast<unsigned>(id));
  objects_.push_back(std::move(o));
  dirty_ = true;
  CELL_RETURN_IF_ERROR(DeviceStatus("building the object's BVH"));
  return id;
}

void EmbreeScene::SetPose(int id, const Eigen::Isometry3d& X_W_object) {
  CELL_DEMAND(id >= 0 && id < static_cast<int>(objects_.size()));
  CELL_DEMAND(X_W_object.matrix().allFinite());
  SceneObject& o = *objects_[id];
  if (o.X_W_object.matrix() == X_W_object.matrix()) return;  // unchanged: no rebuild
  o.X_W_object = X_W_object;
  SetTransform(o.instance, X_W_object);
  dirty_ = true;
}

void EmbreeScene::SetVisible(int id, bool visible) {
  CELL_DEMAND(id >= 0 && id < static_cast<int>(objects_.size()));
  SceneObject& o = *objects_[id];
  if (o.visible == visible) return;
  o.visible = visible;
  if (visible) {
    rtcEnableGeometry(o.instance);
  } else {
    rtcDisableGeometry(o.instance);
  }
  dirty_ = true;
}

void EmbreeScene::SetSurface(int id, const Surface& surface) {
  CELL_DEMAND(id >= 0 && id < static_cast<int>(objects_.size()));
  ApplySurface(*objects_[id], ClampSurface(surface));
}

RTCScene EmbreeScene::Commit() {
  if (dirty_) {
    rtcCommitScene(top_);
    dirty_ = false;
  }
  return top_;
}

}  // namespace cell::sim::internal
