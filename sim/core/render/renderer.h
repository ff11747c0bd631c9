#pragma once
// RGB-D rendering of the cell by Embree ray casting, with a sensor model that reproduces what
// broke the field deployment: depth noise growing with range², holes on dark or specular
// surfaces and at grazing angles, flying pixels at depth edges, oil stains and dark spots on
// parts (Perlin noise), several lights of randomized colour temperature and intensity.
//
// Frames: objects are placed with X_W_object; the camera with X_W_C, C being the optical frame
// (z forward, x right, y down).
// Thread safety: not thread-safe; one Renderer per thread. Render() uses up to `threads` worker
// threads internally.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "sim/core/render/camera_model.h"

namespace cell::sim {

/// A printed fiducial (a square grid of black and white cells) on one planar face of an
/// object. Frame T (X_object_T) has its origin at the grid centre, z out of the printed face; the
/// printed image's x (columns) runs along +x_T and its y (rows, downward in the image) along
/// -y_T, so the print reads unmirrored to a viewer in front of the face. Hits on the object
/// within `face_tolerance` of T's z = 0 plane, on faces whose outward normal is +z_T, inside the
/// grid, take `black_albedo` where the cell is black (the material's albedo elsewhere),
/// averaged over the pixel's footprint (4 x 4 samples), as a camera integrates its pixel.
struct FiducialTexture {
  int cells = 0;               ///< grid edge in cells; 0: no fiducial
  std::vector<uint8_t> black;  ///< cells · cells, row-major from the image's top-left, 1 = black
  double cell_size = 0.0;      ///< m, edge of one cell
  Eigen::Isometry3d X_object_T = Eigen::Isometry3d::Identity();
  Eigen::Vector3d black_albedo = Eigen::Vector3d::Constant(0.04);  ///< printed black, linear
  double face_tolerance = 2e-4;                                    ///< m
};

/// Appearance of one object. `stain_*` paint oil stains / dark spots as 3D Perlin noise in the
/// object's own frame, so they move with it.
struct Surface {
  model::Material material;
  double stain_coverage = 0.0;  ///< fraction of the surface stained, [0, 1]
  double stain_scale = 0.02;    ///< m, feature size of the noise
  uint32_t stain_seed = 0;
  double stain_darkness = 0.6;  ///< albedo multiplier reduction in stains, [0, 1]
  double stain_specular = 0.6;  ///< specular fraction inside stains (oil is shiny)
  FiducialTexture fiducial;     ///< printed marker on one face (none by default)
};

/// A point light. Irradiance falls off with the squared distance: intensity 1 lights a surface
/// facing it 2 m away with irradiance 1 (a white Lambertian surface there renders white).
struct Light {
  Eigen::Vector3d p_W = Eigen::Vector3d(0, 0, 3);  ///< point light position
  double kelvin = 5000.0;                          ///< colour temperature
  double intensity = 1.0;                          ///< relative
  /// Shadows cost about one occlusion ray per 4x4 pixels of a surface patch (edges to ~4 px);
  /// turn off for fill lights when the frame budget is tight.
  bool cast_shadows = true;
};

struct SensorModel {
  double noise_at_1m = 0.0012;            ///< depth σ at 1 m, m; σ(z) = noise_at_1m · z²
  double dark_albedo_hole = 0.06;         ///< luminance under which depth drops out (probability)
  double specular_hole = 0.5;             ///< specular highlight above which depth drops out
  double grazing_cos = 0.17;              ///< |cos(incidence)| below which depth drops out
  double hole_probability = 0.85;         ///< chance a pixel meeting a hole condition is a hole
  double flying_pixel_probability = 0.5;  ///< at depth edges (> 2 cm jump), mix fg/bg depth
  double rgb_noise = 2.0;                 ///< σ of colour noise, 0-255 units
  double ambient = 0.15;                  ///< ambient light fraction
};

struct RgbdImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;        ///< row-major, 3 bytes per pixel (R, G, B)
  std::vector<float> depth;        ///< row-major, metres along the optical z; NaN = no depth
  std::vector<int32_t> object_id;  ///< row-major, object hit by the pixel's ray, -1 for none
};

class Renderer {
 public:
  static absl::StatusOr<std::unique_ptr<Renderer>> Create(int threads = 2);
  virtual ~Renderer() = default;

  /// Adds an object from a triangle mesh in its own frame; returns its id (>= 0, consecutive),
  /// at the identity pose until SetPose. INVALID_ARGUMENT for an empty mesh, indices out of
  /// range, non-finite vertices, normals neither empty nor one per vertex, or a surface field
  /// outside its range (the message names it).
  virtual absl::StatusOr<int> AddObject(const model::TriangleMesh& mesh,
                                        const Surface& surface) = 0;
  /// `id` must come from AddObject (and the pose be finite): otherwise the process aborts.
  virtual void SetPose(int id, const Eigen::Isometry3d& X_W_object) = 0;
  virtual void SetVisible(int id, bool visible) = 0;
  /// Fields outside their ranges are clamped into them (NaN takes the default).
  virtual void SetSurface(int id, const Surface& surface) = 0;

  /// Renders colour, depth and object ids through `camera` at X_W_C. `rng` drives the sensor
  /// noise (one draw per frame); the same rng state and scene give the same image, whatever
  /// the thread count. `camera` must pass CameraModel::Validate() (else the process aborts);
  /// its ray table is computed on first use and cached (the first frame is slower).
  virtual RgbdImage Render(const CameraModel& camera, const Eigen::Isometry3d& X_W_C,
                           const std::vector<Light>& lights, const SensorModel& sensor,
                           std::mt19937_64& rng) = 0;
  /// Ideal render: no noise, no holes, no flying pixels, and the true depth of every hit even
  /// outside [min_depth, max_depth] (for tests and views for people); ambient
  /// SensorModel().ambient.
  virtual RgbdImage RenderIdeal(const CameraModel& camera, const Eigen::Isometry3d& X_W_C,
                                const std::vector<Light>& lights) = 0;
};

/// Colour of a black body at `kelvin` (clamped to 1000-40000 K), linear sRGB normalized to max
/// 1: Planck's law integrated against the CIE 1931 observer (Wyman, Sloan & Shirley 2013 fit).
Eigen::Vector3d KelvinToRgb(double kelvin);

/// Writes the colour image as PNG; the depth as a false-colour PNG (turbo map over the frame's
/// depth range, holes black). INVALID_ARGUMENT when the buffers do not match width x height,
/// INTERNAL naming the path when the file cannot be written.
absl::Status WriteColorPng(const RgbdImage& image, const std::string& path);
absl::Status WriteDepthPng(const RgbdImage& image, const std::string& path);

}  // namespace cell::sim
