#include "sim/core/render/frame.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sim/core/render/lanes.h"
#include "sim/core/render/sensor_model.h"
#include "sim/core/render/shadows.h"

namespace cell::sim::internal {
namespace {

// Vertex normals bend shading only across creases gentler than acos(0.9) ≈ 26°; sharper ones
// (a box given 8 shared vertices) shade with the face normal.
constexpr float kSmoothCos = 0.9f;

// The fraction of the pixel's footprint on a fiducial's printed face that is black: the face
// point p_O and the footprint's axes (the hit point's change per pixel in u and v, object
// frame) sampled 4 x 4 over the pixel, as a camera integrates light over its pixel. 0 for hits
// off the printed face.
float BlackFraction(const FrameObject& fo, const Eigen::Vector3f& p_O, const Eigen::Vector3f& n_O,
                    const Eigen::Vector3f& du_O, const Eigen::Vector3f& dv_O) {
  const FiducialTexture& f = *fo.fiducial;
  if ((fo.R_TO.row(2) * n_O).value() < 0.9f) return 0.0f;  // not the printed face
  const Eigen::Vector3f p_T = fo.R_TO * p_O + fo.p_TO;
  if (std::abs(p_T.z()) > static_cast<float>(f.face_tolerance)) return 0.0f;
  const Eigen::Vector3f du = fo.R_TO * du_O, dv = fo.R_TO * dv_O;
  const float inv = 1.0f / static_cast<float>(f.cell_size), half = 0.5f * f.cells;
  int black = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector3f q = p_T + (0.25f * i - 0.375f) * du + (0.25f * j - 0.375f) * dv;
      const float col = q.x() * inv + half, row = -q.y() * inv + half;
      if (!(col >= 0.0f && row >= 0.0f && col < f.cells && row < f.cells)) continue;
      black += f.black[static_cast<size_t>(row) * f.cells + static_cast<size_t>(col)] != 0;
    }
  }
  return black / 16.0f;
}

void TraceTile(const FrameInput& in, int tx, int ty, Lanes& s) {
  const int w = in.camera->width, h = in.camera->height;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kLanes];
  const float* c = in.rays->xyz.data() + static_cast<size_t>(ty * in.rays->tiles_x + tx) * 48;
  const Eigen::Map<const F16> cx(c), cy(c + kLanes), cz(c + 2 * kLanes);
  const Eigen::Matrix3f& R = in.R_WC;
  s.dx = R(0, 0) * cx + R(0, 1) * cy + R(0, 2) * cz;
  s.dy = R(1, 0) * cx + R(1, 1) * cy + R(1, 2) * cz;
  s.dz = R(2, 0) * cx + R(2, 1) * cy + R(2, 2) * cz;
  s.zc = cz;
  Map16(rh.ray.org_x).setConstant(in.p_WC.x());
  Map16(rh.ray.org_y).setConstant(in.p_WC.y());
  Map16(rh.ray.org_z).setConstant(in.p_WC.z());
  Map16(rh.ray.dir_x) = s.dx;
  Map16(rh.ray.dir_y) = s.dy;
  Map16(rh.ray.dir_z) = s.dz;
  Map16(rh.ray.tnear).setZero();
  Map16(rh.ray.tfar).setConstant(std::numeric_limits<float>::infinity());
  Map16(rh.ray.time).setZero();
  const int x0 = tx * kTile, y0 = ty * kTile;
  for (int k = 0; k < kLanes; ++k) {
    const int x = x0 + k % kTile, y = y0 + k / kTile;
    const bool inside = x < w && y < h;
    s.index[k] = inside ? y * w + x : -1;
    valid[k] = inside ? -1 : 0;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.id[k] = static_cast<unsigned>(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, in.scene, &ctx, &rh);

  // Gather per lane: the hit triangle's normals, the object-frame point, the surface.
  for (int k = 0; k < kLanes; ++k) {
    const bool hit = valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    s.object[k] = hit ? static_cast<int>(rh.hit.instID[0][k]) : -1;
    s.noise[k] = nullptr;
    if (!hit) {
      s.hit[k] = 0.0f;
      s.t[k] = 0.0f;
      s.abs_cos[k] = 0.0f;
      s.nx[k] = s.sx[k] = 0.0f;
      s.ny[k] = s.sy[k] = 0.0f;
      s.nz[k] = s.sz[k] = 1.0f;
      s.ar[k] = s.ag[k] = s.ab[k] = s.ks[k] = 0.0f;
      s.shininess[k] = 1000.0f;  // no lobe: keeps the tile bound in ShadeTile tight
      s.ox[k] = s.oy[k] = s.oz[k] = 0.0f;
      continue;
    }
    const FrameObject& fo = in.objects[s.object[k]];
    const SceneObject& o = *fo.object;
    const unsigned prim = rh.hit.primID[k];
    const float u = rh.hit.u[k], v = rh.hit.v[k], b = 1.0f - u - v;
    const Eigen::Vector3i& tri = o.triangles[prim];
    const Eigen::Vector3f& n_geom_O = o.face_normals[prim];
    Eigen::Vector3f n_shade_O = n_geom_O;
    if (!o.vertex_normals.empty()) {
      const Eigen::Vector3f n = b * o.vertex_normals[tri[0]] + u * o.vertex_normals[tri[1]] +
                                v * o.vertex_normals[tri[2]];
      const float len = n.norm();
      if (len > 0.0f && n.dot(n_geom_O) > kSmoothCos * len) n_shade_O = n / len;
    }
    Eigen::Vector3f n_geom = fo.R_WO * n_geom_O;
    Eigen::Vector3f n_shade = fo.R_WO * n_shade_O;
    const Eigen::Vector3f d(s.dx[k], s.dy[k], s.dz[k]);
    float cos_view = -n_geom.dot(d);
    if (cos_view < 0.0f) {  // back face: shade the side the camera sees
      n_geom = -n_geom;
      n_shade = -n_shade;
      cos_view = -cos_view;
    }
    if (n_shade.dot(d) >= 0.0f) n_shade = n_geom;
    s.hit[k] = 1.0f;
    s.t[k] = rh.ray.tfar[k];
    s.nx[k] = n_geom.x();
    s.ny[k] = n_geom.y();
    s.nz[k] = n_geom.z();
    s.sx[k] = n_shade.x();
    s.sy[k] = n_shade.y();
    s.sz[k] = n_shade.z();
    s.abs_cos[k] = cos_view;
    s.ar[k] = fo.albedo.x();
    s.ag[k] = fo.albedo.y();
    s.ab[k] = fo.albedo.z();
    s.ks[k] = fo.specular;
    s.shininess[k] = fo.shininess;
    if (fo.fiducial != nullptr) {
      // The pixel's footprint on the face's plane: p = o + (t zc) r with r the ray scaled to
      // optical z = 1, so dp/du = t zc (r_u - (n · r_u) / (n · r) r), r_u = R_WC x / fx.
      const Eigen::Vector3f r = d / s.zc[k];
      const float scale = rh.ray.tfar[k] * s.zc[k], nr = n_geom.dot(r);
      const Eigen::Vector3f ru = in.R_WC.col(0) / static_cast<float>(in.camera->fx);
      const Eigen::Vector3f rv = in.R_WC.col(1) / static_cast<float>(in.camera->fy);
      const Eigen::Vector3f du = scale * (ru - (n_geom.dot(ru) / nr) * r);
      const Eigen::Vector3f dv = scale * (rv - (n_geom.dot(rv) / nr) * r);
      const Eigen::Matrix3f R_OW = fo.R_WO.transpose();
      const float black = BlackFraction(
          fo, b * o.vertices[tri[0]] + u * o.vertices[tri[1]] + v * o.vertices[tri[2]], n_geom_O,
          R_OW * du, R_OW * dv);
      if (black > 0.0f) {
        s.ar[k] += black * (fo.black_albedo.x() - s.ar[k]);
        s.ag[k] += black * (fo.black_albedo.y() - s.ag[k]);
        s.ab[k] += black * (fo.black_albedo.z() - s.ab[k]);
      }
    }
    if (std::isfinite(fo.stain_threshold)) {
      const Eigen::Vector3f p_O =
          (b * o.vertices[tri[0]] + u * o.vertices[tri[1]] + v * o.vertices[tri[2]]) *
          fo.inv_stain_scale;
      s.ox[k] = p_O.x();
      s.oy[k] = p_O.y();
      s.oz[k] = p_O.z();
      s.noise[k] = o.stain_noise.get();
    } else {
      s.ox[k] = s.oy[k] = s.oz[k] = 0.0f;
    }
  }
  s.px = in.p_WC.x() + s.t * s.dx;
  s.py = in.p_WC.y() + s.t * s.dy;
  s.pz = in.p_WC.z() + s.t * s.dz;
}

void ApplyStains(const FrameInput& in, Lanes& s) {
  bool any = false;
  for (int k = 0; k < kLanes; ++k) any |= s.noise[k] != nullptr;
  alignas(64) float fbm[kLanes];
  if (any) FbmLanes(s.noise, s.ox, s.oy, s.oz, fbm);
  for (int k = 0; k < kLanes; ++k) {
    if (s.object[k] < 0) continue;
    const FrameObject& fo = in.objects[s.object[k]];
    // +inf threshold: no stains (noise is null); -inf: stained everywhere.
    const bool stained =
        s.noise[k] != nullptr ? fbm[k] > fo.stain_threshold : fo.stain_threshold < 0.0f;
    if (!stained) continue;
    s.ar[k] = fo.stain_albedo.x();
    s.ag[k] = fo.stain_albedo.y();
    s.ab[k] = fo.stain_albedo.z();
    s.ks[k] = fo.stain_specular;
  }
}

struct Shading {
  F16 r, g, b;       // linear colour reaching the camera
  F16 diffuse_lum;   // luminance of albedo · (ambient + Σ lights)
  F16 specular_lum;  // luminance of the specular term toward the camera
};

// Lambert + Blinn-Phong over the lights; lit[l * stride][k]: shadowed light l reaches lane k.
Shading ShadeTile(const FrameInput& in, const Lanes& s, const F16* lit, int stride) {
  F16 ir = F16::Constant(in.ambient.x()), ig = F16::Constant(in.ambient.y()),
      ib = F16::Constant(in.ambient.z());
  F16 spr = F16::Zero(), spg = F16::Zero(), spb = F16::Zero();
  const F16 ex = -s.dx, ey = -s.dy, ez = -s.dz;  // toward the eye
  for (size_t l = 0; l < in.lights.size(); ++l) {
    const PreparedLight& light = in.lights[l];
    // Shadowed lights: the shadow rays' answer; others reach every hit lane facing them.
    F16 reach;
    if (light.cast_shadows) {
      reach = lit[l * stride];
      if (!(reach.maxCoeff() > 0.0f)) continue;
    }
    const ToLight to = TowardLight(s, light);
    if (!light.cast_shadows) reach = (to.cos_geom > 0.0f).cast<float>() * s.hit;
    const F16 e = reach * to.d2.inverse();  // irradiance scale at the hit
    const F16 cos_shade = (s.sx * to.ux + s.sy * to.uy + s.sz * to.uz).max(0.0f);
    const F16 diffuse = cos_shade * e;
    ir += light.radiance.x() * diffuse;
    ig += light.radiance.y() * diffuse;
    ib += light.radiance.z() * diffuse;
    // Blinn-Phong: (n · h)^shininess, h the half vector of light and eye directions.
    const F16 hx = to.ux + ex, hy = to.uy + ey, hz = to.uz + ez;
    const F16 cos_h = (s.sx * hx + s.sy * hy + s.sz * hz) *
                      (hx.square() + hy.square() + hz.square()).max(1e-12f).rsqrt();
    // Skip the lobe's exp and log when it cannot reach 1e-5 of white anywhere in the tile.
    const float bound = (s.ks * e).maxCoeff() * light.radiance.maxCoeff() *
                        std::pow(std::clamp(cos_h.maxCoeff(), 0.0f, 1.0f), s.shininess.minCoeff());
    if (!(bound > 1e-5f)) continue;
    const F16 lobe = PowLanes(cos_h, s.shininess);
    const F16 specular = s.ks * lobe * e;
    spr += light.radiance.x() * specular;
    spg += light.radiance.y() * specular;
    spb += light.radiance.z() * specular;
  }
  Shading out;
  const F16 dr = s.ar * ir, dg = s.ag * ig, db = s.ab * ib;
  out.r = dr + spr;
  out.g = dg + spg;
  out.b = db + spb;
  out.diffuse_lum = 0.2126f * dr + 0.7152f * dg + 0.0722f * db;
  out.specular_lum = 0.2126f * spr + 0.7152f * spg + 0.0722f * spb;
  return out;
}

void WriteTile(const FrameInput& in, const Lanes& s, const Shading& sh) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const SensorModel* sensor = in.sensor;
  const float sigma = sensor != nullptr ? static_cast<float>(sensor->rgb_noise) : 0.0f;
  for (int k = 0; k < kLanes; ++k) {
    const int i = s.index[k];
    if (i < 0) continue;
    const uint64_t pixel = static_cast<uint64_t>(i);
    in.image->object_id[i] = s.object[k];
    if (s.object[k] < 0) {
      in.ideal_z[i] = nan;
      if (sensor != nullptr) in.hole[i] = 0;
    } else {
      in.ideal_z[i] = s.t[k] * s.zc[k];
      if (sensor != nullptr) {
        bool hole = false;
        if (HoleCondition(*sensor, sh.diffuse_lum[k], sh.specular_lum[k], s.abs_cos[k])) {
          uint64_t state = PixelState(in.seed, Stream::kHoles, pixel);
          hole = Uniform01(SplitMix64(state)) < sensor->hole_probability;
        }
        in.hole[i] = hole ? 1 : 0;
      }
    }
    const float colour[3] = {sh.r[k], sh.g[k], sh.b[k]};
    uint8_t* rgb = &in.image->rgb[3 * pixel];
    if (sigma > 0.0f) {
      const uint64_t bits = PixelState(in.seed, Stream::kColour, pixel);
      for (int c = 0; c < 3; ++c) {
        const float value = LinearToSrgb255(colour[c]) + sigma * ApproxNormal20(bits >> (20 * c));
        rgb[c] = static_cast<uint8_t>(std::clamp(value, 0.0f, 255.0f) + 0.5f);
      }
    } else {
      for (int c = 0; c < 3; ++c) {
        rgb[c] = static_cast<uint8_t>(LinearToSrgb255(colour[c]) + 0.5f);
      }
    }
  }
}

}  // namespace

RayTiles ComputeRayTiles(const CameraModel& camera, WorkerPool& pool) {
  RayTiles r;
  r.tiles_x = (camera.width + kTile - 1) / kTile;
  r.tiles_y = (camera.height + kTile - 1) / kTile;
  r.xyz.resize(static_cast<size_t>(r.tiles_x) * r.tiles_y * 3 * kLanes);
  pool.ParallelFor(r.tiles_y, [&](int ty) {
    for (int tx = 0; tx < r.tiles_x; ++tx) {
      float* c = r.xyz.data() + static_cast<size_t>(ty * r.tiles_x + tx) * 3 * kLanes;
      for (int k = 0; k < kLanes; ++k) {
        const int u = tx * kTile + k % kTile, v = ty * kTile + k / kTile;
        Eigen::Vector3f d = Eigen::Vector3f::UnitZ();
        if (u < camera.width && v < camera.height) d = camera.Ray(u, v).cast<float>().normalized();
        c[k] = d.x();
        c[kLanes + k] = d.y();
        c[2 * kLanes + k] = d.z();
      }
    }
  });
  return r;
}

std::vector<FrameObject> SnapshotObjects(const std::vector<std::unique_ptr<SceneObject>>& objects) {
  std::vector<FrameObject> out(objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& o = *objects[i];
    FrameObject& f = out[i];
    f.object = &o;
    f.R_WO = o.X_W_object.linear().cast<float>();
    const model::Material& m = o.surface.material;
    f.albedo = m.albedo.cast<float>();
    f.stain_albedo = f.albedo * static_cast<float>(1.0 - o.surface.stain_darkness);
    f.specular = static_cast<float>(m.specular);
    f.stain_specular = static_cast<float>(o.surface.stain_specular);
    f.shininess = static_cast<float>(m.shininess);
    f.stain_threshold = o.stain_threshold;
    f.inv_stain_scale = static_cast<float>(1.0 / o.surface.stain_scale);
    if (o.surface.fiducial.cells > 0) {
      const Eigen::Isometry3d X_TO = o.surface.fiducial.X_object_T.inverse();
      f.fiducial = &o.surface.fiducial;
      f.R_TO = X_TO.linear().cast<float>();
      f.p_TO = X_TO.translation().cast<float>();
      f.black_albedo = o.surface.fiducial.black_albedo.cast<float>();
    }
  }
  return out;
}

void RenderBand(const FrameInput& in, int band) {
  // Per-thread scratch, reused across bands and frames.
  thread_local std::vector<Lanes> tiles;
  thread_local std::vector<F16> lit;
  thread_local std::vector<std::array<int8_t, kLanes>> source;
  const int n_tiles = (in.camera->width + kTile - 1) / kTile;
  tiles.resize(n_tiles);
  lit.resize(in.lights.size() * n_tiles);
  for (int t = 0; t < n_tiles; ++t) {
    TraceTile(in, t, band, tiles[t]);
    ApplyStains(in, tiles[t]);
  }
  ShadowBand(in, tiles, n_tiles, lit.data(), source);
  for (int t = 0; t < n_tiles; ++t) {
    const Shading shading = ShadeTile(in, tiles[t], lit.data() + t, n_tiles);
    WriteTile(in, tiles[t], shading);
  }
}

}  // namespace cell::sim::internal
