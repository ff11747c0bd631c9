#include "sim/core/render/shading.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace cell::sim {

Eigen::Vector3d KelvinToRgb(double kelvin) {
  // Planck's law integrated against the CIE 1931 2° observer (the multi-lobe Gaussian fit of
  // Wyman, Sloan & Shirley, JCGT 2013), 380-780 nm every 5 nm, XYZ -> linear sRGB (D65).
  if (!std::isfinite(kelvin)) kelvin = 6500.0;
  kelvin = std::clamp(kelvin, 1000.0, 40000.0);
  auto lobe = [](double lambda, double mu, double s1, double s2) {
    const double t = (lambda - mu) / (lambda < mu ? s1 : s2);
    return std::exp(-0.5 * t * t);
  };
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  for (double nm = 380.0; nm <= 780.0; nm += 5.0) {
    const double lambda = nm * 1e-9;
    const double planck =
        1.0 / (std::pow(lambda, 5.0) * std::expm1(1.4387769e-2 / (lambda * kelvin)));
    const double x = 1.056 * lobe(nm, 599.8, 37.9, 31.0) + 0.362 * lobe(nm, 442.0, 16.0, 26.7) -
                     0.065 * lobe(nm, 501.1, 20.4, 26.2);
    const double y = 0.821 * lobe(nm, 568.8, 46.9, 40.5) + 0.286 * lobe(nm, 530.9, 16.3, 31.1);
    const double z = 1.217 * lobe(nm, 437.0, 11.8, 36.0) + 0.681 * lobe(nm, 459.0, 26.0, 13.8);
    xyz += planck * Eigen::Vector3d(x, y, z);
  }
  Eigen::Matrix3d xyz_to_rgb;
  xyz_to_rgb << 3.2406, -1.5372, -0.4986, -0.9689, 1.8758, 0.0415, 0.0557, -0.2040, 1.0570;
  const Eigen::Vector3d rgb = (xyz_to_rgb * xyz).cwiseMax(0.0);
  return rgb / rgb.maxCoeff();
}

namespace internal {

std::vector<PreparedLight> PrepareLights(const std::vector<Light>& lights) {
  std::vector<PreparedLight> out;
  for (const Light& light : lights) {
    if (static_cast<int>(out.size()) == kMaxLights) break;
    if (!light.p_W.allFinite() || !std::isfinite(light.intensity) || !(light.intensity > 0.0)) {
      continue;
    }
    const float scale =
        static_cast<float>(light.intensity) * kLightReferenceDistance * kLightReferenceDistance;
    out.push_back({light.p_W.cast<float>(), KelvinToRgb(light.kelvin).cast<float>() * scale,
                   light.cast_shadows});
  }
  return out;
}

Eigen::Vector3f AmbientColour(const std::vector<Light>& lights, double ambient) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (const Light& light : lights) {
    if (!std::isfinite(light.intensity) || !(light.intensity > 0.0)) continue;
    sum += light.intensity * KelvinToRgb(light.kelvin);
    weight += light.intensity;
  }
  const Eigen::Vector3d colour =
      weight > 0.0 ? Eigen::Vector3d(sum / weight) : Eigen::Vector3d::Ones();
  return (std::max(0.0, ambient) * colour).cast<float>();
}

const std::array<float, kSrgbTableSize + 1> kSrgbTable = [] {
  std::array<float, kSrgbTableSize + 1> t;
  for (int i = 0; i <= kSrgbTableSize; ++i) {
    const double c = static_cast<double>(i) / kSrgbTableSize;
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    t[i] = static_cast<float>(255.0 * s);
  }
  return t;
}();

}  // namespace internal
}  // namespace cell::sim
