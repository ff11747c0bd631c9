#include "sim/core/render/shadows.h"

#include <cmath>
#include <limits>

namespace cell::sim::internal {
namespace {

// Centre lanes first, so a representative sits mid-patch and its answer spreads both ways.
constexpr int kLaneOrder[kLanes] = {5, 10, 6, 9, 0, 3, 12, 15, 1, 2, 4, 7, 8, 11, 13, 14};

// Whether lane k may take lane r's shadow answer: same object, same surface patch.
bool SharesShadow(const Lanes& s, int k, int r) {
  constexpr float kMaxDistance2 = 0.005f * 0.005f;  // m²
  constexpr float kMinNormalCos = 0.9f;
  if (s.object[k] != s.object[r]) return false;
  const float dx = s.px[k] - s.px[r], dy = s.py[k] - s.py[r], dz = s.pz[k] - s.pz[r];
  return dx * dx + dy * dy + dz * dz < kMaxDistance2 &&
         s.nx[k] * s.nx[r] + s.ny[k] * s.ny[r] + s.nz[k] * s.nz[r] > kMinNormalCos;
}

// Fills full packets of shadow rays from anywhere in a band and traces them together.
class ShadowPackets {
 public:
  ShadowPackets(RTCScene scene, F16* lit) : scene_(scene), lit_(lit) {}
  ~ShadowPackets() { Flush(); }

  void Add(int tile, int lane, const ToLight& t) {
    ray_.org_x[n_] = t.qx[lane];
    ray_.org_y[n_] = t.qy[lane];
    ray_.org_z[n_] = t.qz[lane];
    ray_.dir_x[n_] = t.ux[lane];
    ray_.dir_y[n_] = t.uy[lane];
    ray_.dir_z[n_] = t.uz[lane];
    ray_.tnear[n_] = 0.0f;
    ray_.tfar[n_] = std::sqrt(t.d2[lane]) - kShadowOffset;
    ray_.time[n_] = 0.0f;
    ray_.mask[n_] = 0xFFFFFFFFu;
    ray_.id[n_] = static_cast<unsigned>(n_);
    ray_.flags[n_] = 0;
    tile_[n_] = tile;
    lane_[n_] = lane;
    if (++n_ == kLanes) Flush();
  }

  void Flush() {
    if (n_ == 0) return;
    alignas(64) int valid[kLanes];
    for (int k = 0; k < kLanes; ++k) valid[k] = k < n_ ? -1 : 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    // Not RTC_INTERSECT_CONTEXT_FLAG_COHERENT: with it, rtcOccluded16 of Embree 3.13.5 never
    // returned on these rays.
    rtcOccluded16(valid, scene_, &ctx, &ray_);
    for (int k = 0; k < n_; ++k) {
      lit_[tile_[k]][lane_[k]] =
          ray_.tfar[k] == -std::numeric_limits<float>::infinity() ? 0.0f : 1.0f;
    }
    n_ = 0;
  }

 private:
  RTCScene scene_;
  F16* lit_;
  alignas(64) RTCRay16 ray_;
  int tile_[kLanes], lane_[kLanes];
  int n_ = 0;
};

}  // namespace

void ShadowBand(const FrameInput& in, const std::vector<Lanes>& tiles, int n_tiles, F16* lit,
                std::vector<std::array<int8_t, kLanes>>& source) {
  source.resize(n_tiles);
  for (size_t l = 0; l < in.lights.size(); ++l) {
    F16* lit_l = lit + l * n_tiles;
    if (!in.lights[l].cast_shadows) continue;  // ShadeTile needs no answer
    {
      ShadowPackets packets(in.scene, lit_l);
      for (int t = 0; t < n_tiles; ++t) {
        const Lanes& s = tiles[t];
        const ToLight to = TowardLight(s, in.lights[l]);
        lit_l[t].setZero();
        std::array<int8_t, kLanes>& src = source[t];
        // Lanes take the answer of an earlier lane on the same surface patch, else trace.
        int reps[kLanes];
        int n_reps = 0;
        for (int k : kLaneOrder) {
          src[k] = -1;
          if (s.object[k] < 0 || !(to.cos_geom[k] > 0.0f)) continue;
          for (int r = 0; r < n_reps && src[k] < 0; ++r) {
            if (SharesShadow(s, k, reps[r])) src[k] = static_cast<int8_t>(reps[r]);
          }
          if (src[k] >= 0) continue;
          src[k] = static_cast<int8_t>(k);
          reps[n_reps++] = k;
          packets.Add(t, k, to);
        }
      }
    }  // flushes the last packet
    for (int t = 0; t < n_tiles; ++t) {
      const std::array<int8_t, kLanes>& src = source[t];
      for (int k = 0; k < kLanes; ++k) {
        if (src[k] >= 0 && src[k] != k) lit_l[t][k] = lit_l[t][src[k]];
      }
    }
  }
}

}  // namespace cell::sim::internal
