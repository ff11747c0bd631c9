#include "sim/core/render/perlin.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace cell::sim::internal {
namespace {

inline float Fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
inline float Lerp(float t, float a, float b) { return a + t * (b - a); }

// The gradients of the improved noise: the 12 cube edges, 4 of them repeated to make 16, laid
// out as Perlin's reference grad(hash, x, y, z) picks them; a table instead of branches
// because the hash bits are random and mispredicted branches dominate the cost.
struct Gradients {
  float g[16][3];
};
constexpr Gradients kGrad = {{{1, 1, 0},
                              {-1, 1, 0},
                              {1, -1, 0},
                              {-1, -1, 0},
                              {1, 0, 1},
                              {-1, 0, 1},
                              {1, 0, -1},
                              {-1, 0, -1},
                              {0, 1, 1},
                              {0, -1, 1},
                              {0, 1, -1},
                              {0, -1, -1},
                              {1, 1, 0},
                              {0, -1, 1},
                              {-1, 1, 0},
                              {0, -1, -1}}};

inline float Grad(int hash, float x, float y, float z) {
  const float* g = kGrad.g[hash & 15];
  return g[0] * x + g[1] * y + g[2] * z;
}

// Amplitude sum of the octaves, so Fbm stays in about [-1, 1].
constexpr float kFbmNorm = 1.0f / (1.0f + 0.5f);
static_assert(StainNoise::kOctaves == 2, "update kFbmNorm");

}  // namespace

StainNoise::StainNoise(uint32_t seed) {
  std::array<uint8_t, 256> p;
  std::iota(p.begin(), p.end(), 0);
  uint64_t state = 0x5EED0000ull ^ seed;
  for (int i = 255; i > 0; --i) {
    const int j = static_cast<int>(SplitMix64(state) % static_cast<uint64_t>(i + 1));
    std::swap(p[i], p[j]);
  }
  for (int i = 0; i < 512; ++i) perm_[i] = p[i & 255];
}

float StainNoise::Noise(float x, float y, float z) const {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int X = static_cast<int>(fx) & 255, Y = static_cast<int>(fy) & 255,
            Z = static_cast<int>(fz) & 255;
  x -= fx;
  y -= fy;
  z -= fz;
  const float u = Fade(x), v = Fade(y), w = Fade(z);
  const uint8_t* p = perm_.data();
  const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
  const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
  return Lerp(
      w,
      Lerp(v, Lerp(u, Grad(p[AA], x, y, z), Grad(p[BA], x - 1, y, z)),
           Lerp(u, Grad(p[AB], x, y - 1, z), Grad(p[BB], x - 1, y - 1, z))),
      Lerp(v, Lerp(u, Grad(p[AA + 1], x, y, z - 1), Grad(p[BA + 1], x - 1, y, z - 1)),
           Lerp(u, Grad(p[AB + 1], x, y - 1, z - 1), Grad(p[BB + 1], x - 1, y - 1, z - 1))));
}

float StainNoise::Fbm(const Eigen::Vector3f& p) const {
  float sum = 0.0f, amplitude = 1.0f;
  Eigen::Vector3f q = p;
  for (int o = 0; o < kOctaves; ++o) {
    sum += amplitude * Noise(q.x(), q.y(), q.z());
    amplitude *= 0.5f;
    // Rotate-free decorrelation between octaves: scale and shift off the lattice.
    q = 2.0f * q + Eigen::Vector3f(17.13f, 31.71f, 47.37f);
  }
  return sum * kFbmNorm;
}

namespace {

constexpr int L = kNoiseLanes;

// Perlin's grad(hash, x, y, z) without branches or tables, so the lane loop vectorizes:
// u = h < 8 ? x : y; v = h < 4 ? y : (h == 12 || h == 14 ? x : z); bits 0 and 1 flip the
// signs. Selection by bit masks is exact, so the lanes equal StainNoise::Noise.
inline void GradLanes(const int32_t* __restrict h, const float* __restrict x,
                      const float* __restrict y, const float* __restrict z, float ox, float oy,
                      float oz, float* __restrict out) {
  for (int k = 0; k < L; ++k) {
    const uint32_t hk = static_cast<uint32_t>(h[k]);
    const uint32_t X = std::bit_cast<uint32_t>(x[k] - ox);
    const uint32_t Y = std::bit_cast<uint32_t>(y[k] - oy);
    const uint32_t Z = std::bit_cast<uint32_t>(z[k] - oz);
    const uint32_t m8 = 0u - static_cast<uint32_t>((hk & 15) < 8);
    const uint32_t m4 = 0u - static_cast<uint32_t>((hk & 15) < 4);
    const uint32_t m1214 = 0u - static_cast<uint32_t>((hk & 13) == 12);
    const uint32_t u = (m8 & X) | (~m8 & Y);
    const uint32_t vz = (m1214 & X) | (~m1214 & Z);
    const uint32_t v = (m4 & Y) | (~m4 & vz);
    out[k] =
        std::bit_cast<float>(u ^ ((hk & 1) << 31)) + std::bit_cast<float>(v ^ ((hk & 2) << 30));
  }
}

void NoiseLanes(const uint8_t* const perm[L], const float* x, const float* y, const float* z,
                float* out) {
  alignas(64) int32_t ix[L], iy[L], iz[L];
  alignas(64) float rx[L], ry[L], rz[L], u[L], v[L], w[L];
  for (int k = 0; k < L; ++k) {
    // floor without libm calls: truncate, then step down for negative non-integers.
    int32_t a = static_cast<int32_t>(x[k]), b = static_cast<int32_t>(y[k]),
            c = static_cast<int32_t>(z[k]);
    a -= static_cast<int32_t>(x[k] < static_cast<float>(a));
    b -= static_cast<int32_t>(y[k] < static_cast<float>(b));
    c -= static_cast<int32_t>(z[k] < static_cast<float>(c));
    ix[k] = a & 255;
    iy[k] = b & 255;
    iz[k] = c & 255;
    rx[k] = x[k] - static_cast<float>(a);
    ry[k] = y[k] - static_cast<float>(b);
    rz[k] = z[k] - static_cast<float>(c);
    u[k] = Fade(rx[k]);
    v[k] = Fade(ry[k]);
    w[k] = Fade(rz[k]);
  }
  alignas(64) int32_t h[8][L];
  for (int k = 0; k < L; ++k) {
    const uint8_t* p = perm[k];
    const int A = p[ix[k]] + iy[k], AA = p[A] + iz[k], AB = p[A + 1] + iz[k];
    const int B = p[ix[k] + 1] + iy[k], BA = p[B] + iz[k], BB = p[B + 1] + iz[k];
    h[0][k] = p[AA];
    h[1][k] = p[BA];
    h[2][k] = p[AB];
    h[3][k] = p[BB];
    h[4][k] = p[AA + 1];
    h[5][k] = p[BA + 1];
    h[6][k] = p[AB + 1];
    h[7][k] = p[BB + 1];
  }
  alignas(64) float g[8][L];
  GradLanes(h[0], rx, ry, rz, 0, 0, 0, g[0]);
  GradLanes(h[1], rx, ry, rz, 1, 0, 0, g[1]);
  GradLanes(h[2], rx, ry, rz, 0, 1, 0, g[2]);
  GradLanes(h[3], rx, ry, rz, 1, 1, 0, g[3]);
  GradLanes(h[4], rx, ry, rz, 0, 0, 1, g[4]);
  GradLanes(h[5], rx, ry, rz, 1, 0, 1, g[5]);
  GradLanes(h[6], rx, ry, rz, 0, 1, 1, g[6]);
  GradLanes(h[7], rx, ry, rz, 1, 1, 1, g[7]);
  for (int k = 0; k < L; ++k) {
    const float a = Lerp(v[k], Lerp(u[k], g[0][k], g[1][k]), Lerp(u[k], g[2][k], g[3][k]));
    const float b = Lerp(v[k], Lerp(u[k], g[4][k], g[5][k]), Lerp(u[k], g[6][k], g[7][k]));
    out[k] = Lerp(w[k], a, b);
  }
}

}  // namespace

void FbmLanes(const StainNoise* const noise[L], const float* x, const float* y, const float* z,
              float* out) {
  const uint8_t* perm[L];
  const uint8_t* any = nullptr;
  for (int k = 0; k < L; ++k) {
    if (noise[k] != nullptr) any = noise[k]->perm();
  }
  if (any == nullptr) {
    for (int k = 0; k < L; ++k) out[k] = 0.0f;
    return;
  }
  for (int k = 0; k < L; ++k) perm[k] = noise[k] != nullptr ? noise[k]->perm() : any;
  alignas(64) float qx[L], qy[L], qz[L], n[L], sum[L];
  for (int k = 0; k < L; ++k) {
    qx[k] = x[k];
    qy[k] = y[k];
    qz[k] = z[k];
    sum[k] = 0.0f;
  }
  float amplitude = 1.0f;
  for (int o = 0; o < StainNoise::kOctaves; ++o) {
    NoiseLanes(perm, qx, qy, qz, n);
    for (int k = 0; k < L; ++k) {
      sum[k] += amplitude * n[k];
      qx[k] = 2.0f * qx[k] + 17.13f;
      qy[k] = 2.0f * qy[k] + 31.71f;
      qz[k] = 2.0f * qz[k] + 47.37f;
    }
    amplitude *= 0.5f;
  }
  for (int k = 0; k < L; ++k) out[k] = noise[k] != nullptr ? sum[k] * kFbmNorm : 0.0f;
}

float StainThreshold(double coverage) {
  if (!(coverage > 0.0)) return std::numeric_limits<float>::infinity();
  if (coverage >= 1.0) return -std::numeric_limits<float>::infinity();
  // Quantiles of Fbm over random points of a few noise seeds, computed once.
  static const std::vector<float> kSorted = [] {
    constexpr int kSeeds = 4, kPerSeed = 16384;
    std::vector<float> values;
    values.reserve(kSeeds * kPerSeed);
    uint64_t state = 0xC0FFEEull;
    auto uniform = [&state] { return static_cast<float>(SplitMix64(state) >> 40) * 0x1p-24f; };
    for (int s = 0; s < kSeeds; ++s) {
      const StainNoise noise(static_cast<uint32_t>(s));
      for (int i = 0; i < kPerSeed; ++i) {
        values.push_back(noise.Fbm(Eigen::Vector3f(uniform(), uniform(), uniform()) * 64.0f));
      }
    }
    std::sort(values.begin(), values.end());
    return values;
  }();
  const double q = (1.0 - coverage) * static_cast<double>(kSorted.size() - 1);
  const size_t i = static_cast<size_t>(q);
  const float f = static_cast<float>(q - static_cast<double>(i));
  if (i + 1 >= kSorted.size()) return kSorted.back();
  return Lerp(f, kSorted[i], kSorted[i + 1]);
}

}  // namespace cell::sim::internal
