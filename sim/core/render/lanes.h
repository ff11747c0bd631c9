#pragma once
// The structure-of-arrays lanes of one 4x4 packet of pixels, shared by the tile passes of a
// frame (frame.cc) and the shadow rays (shadows.cc). Eigen vectorizes arithmetic on them.
// Internal to sim/core/render.
//
// Thread safety: plain values.

#include "Eigen/Core"
#include "sim/core/render/frame.h"
#include "sim/core/render/perlin.h"
#include "sim/core/render/shading.h"

namespace cell::sim::internal {

constexpr int kLanes = kTile * kTile;
static_assert(kLanes == 16 && kNoiseLanes == kLanes, "packets are RTCRayHit16");
// Shadow rays start this far off the surface (m), well above float precision in a cell.
constexpr float kShadowOffset = 1e-4f;

using F16 = Eigen::Array<float, kLanes, 1>;
using Map16 = Eigen::Map<F16>;

struct Lanes {
  int index[kLanes];   // pixel index, -1 outside the image
  int object[kLanes];  // object id, -1 for a miss
  F16 hit;             // 1 for a hit, 0 otherwise
  F16 t, dx, dy, dz;   // ray parameter and world direction
  F16 zc;              // optical-frame z of the unit ray (depth = t * zc)
  F16 px, py, pz;      // world hit point
  F16 nx, ny, nz;      // geometric normal, facing the camera
  F16 sx, sy, sz;      // shading normal, facing the camera
  F16 abs_cos;         // |cos| between ray and geometric normal
  F16 ar, ag, ab, ks, shininess;
  alignas(64) float ox[kLanes], oy[kLanes], oz[kLanes];  // stain-noise coordinates
  const StainNoise* noise[kLanes];                       // null: no stains on this lane
};

// Direction and distance from just off the surface toward a light, per lane.
struct ToLight {
  F16 qx, qy, qz;  // shadow-ray origin
  F16 ux, uy, uz;  // unit direction
  F16 d2;          // squared distance
  F16 cos_geom;    // geometric normal · direction
};

inline ToLight TowardLight(const Lanes& s, const PreparedLight& light) {
  ToLight t;
  t.qx = s.px + kShadowOffset * s.nx;
  t.qy = s.py + kShadowOffset * s.ny;
  t.qz = s.pz + kShadowOffset * s.nz;
  const F16 lx = light.p_W.x() - t.qx, ly = light.p_W.y() - t.qy, lz = light.p_W.z() - t.qz;
  t.d2 = (lx.square() + ly.square() + lz.square()).max(1e-8f);
  const F16 inv_d = t.d2.rsqrt();
  t.ux = lx * inv_d;
  t.uy = ly * inv_d;
  t.uz = lz * inv_d;
  t.cos_geom = s.nx * t.ux + s.ny * t.uy + s.nz * t.uz;
  return t;
}

}  // namespace cell::sim::internal
