// FillBin: parts dropped one after another into the bin and left to settle under physics.
#include <algorithm>
#include <cmath>
#include <random>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world_impl.h"

namespace cell::sim {
namespace {

constexpr double kDropInterval = 0.08;      // s between two drops
constexpr double kDropGap = 0.08;           // m of free fall above the pile
constexpr double kDropClearance = 0.02;     // m between a new part's sphere and anything below it
constexpr double kInsideTolerance = 0.005;  // m, a settled part's centre may touch the wall
constexpr int kDropAttempts = 8;            // random places tried per step for a drop
constexpr double kLandedSpeed = 0.3;        // m/s: a part slower than this has come down

// Uniform in [0, 1) from the top 53 bits: the same on every platform and standard library.
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double Uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * Uniform(rng); }

// Uniformly distributed rotation (Shoemake, "Uniform random rotations", Graphics Gems III).
Eigen::Quaterniond RandomRotation(std::mt19937_64& rng) {
  const double u1 = Uniform(rng);
  const double u2 = 2.0 * M_PI * Uniform(rng);
  const double u3 = 2.0 * M_PI * Uniform(rng);
  const double a = std::sqrt(1.0 - u1);
  const double b = std::sqrt(u1);
  return Eigen::Quaterniond(a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3));
}

}  // namespace

absl::StatusOr<std::vector<int>> FillBin(PhysicsWorld& world, const model::CellDescription& cell,
                                         const std::vector<std::string>& types, int count,
                                         uint64_t seed, double max_seconds) {
  auto* impl = dynamic_cast<internal::PhysicsWorldImpl*>(&world);
  if (impl == nullptr) {
    return absl::InvalidArgumentError("FillBin needs a world made by PhysicsWorld::Create");
  }
  if (count < 0) {
    return absl::InvalidArgumentError(absl::StrCat("FillBin: count must be >= 0, got ", count));
  }
  if (count > 0 && types.empty()) {
    return absl::InvalidArgumentError("FillBin: no part types given");
  }
  if (!(max_seconds > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("FillBin: max_seconds must be positive, got ", max_seconds));
  }
  const model::Bin& bin = cell.bin;
  const Eigen::Vector3d size = bin.inner_size;
  if (!(size.minCoeff() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("FillBin: bin inner_size must be positive, got ",
                                                   size.x(), " x ", size.y(), " x ", size.z()));
  }
  std::vector<internal::PartGeometry> geometry;
  for (const std::string& type : types) {
    CELL_ASSIGN_OR_RETURN(internal::PartGeometry g, impl->GeometryOf(type));
    geometry.push_back(g);
  }

  std::mt19937_64 rng(seed);
  const Eigen::Isometry3d& X_W_bin = bin.X_W_bin;
  const Eigen::Isometry3d X_bin_W = X_W_bin.inverse();
  std::vector<int> ids;
  std::vector<Eigen::Vector3d> centre_of;  // per dropped part, bounding sphere centre in P
  const double t_end = world.time() + max_seconds;
  double next_drop = world.time();
  while (world.time() < t_end) {
    if (static_cast<int>(ids.size()) < count && world.time() >= next_drop) {
      const size_t k = ids.size() % types.size();
      const internal::PartGeometry& g = geometry[k];
      // The new part's bounding sphere goes kDropGap above the parts that have come down in
      // the bin (or its floor), inside the walls, at a random place where it overlaps no part.
      std::vector<std::pair<Eigen::Vector3d, double>> spheres;  // in the bin frame
      double landed_top = 0.0;
      for (const PartBody& p : world.Parts()) {
        CELL_ASSIGN_OR_RETURN(const internal::PartGeometry other, impl->GeometryOf(p.type));
        const Eigen::Vector3d c = X_bin_W * (p.X_W_part * other.p_P_centre);
        spheres.emplace_back(c, other.radius);
        const bool in_bin = std::abs(c.x()) < size.x() / 2 && std::abs(c.y()) < size.y() / 2;
        if (in_bin && p.v_W.norm() < kLandedSpeed) {
          landed_top = std::max(landed_top, c.z() + other.radius);
        }
      }
      const double half_x = std::max(0.0, size.x() / 2 - g.radius);
      const double half_y = std::max(0.0, size.y() / 2 - g.radius);
      for (int attempt = 0; attempt < kDropAttempts; ++attempt) {
        const Eigen::Vector3d p_bin_centre(Uniform(rng, -half_x, half_x),
                                           Uniform(rng, -half_y, half_y),
                                           landed_top + kDropGap + g.radius);
        const Eigen::Quaterniond R_bin_part = RandomRotation(rng);
        const bool clear = std::all_of(spheres.begin(), spheres.end(), [&](const auto& s) {
          return (s.first - p_bin_centre).norm() > s.second + g.radius + kDropClearance;
        });
        if (!clear) continue;
        Eigen::Isometry3d X_bin_part = Eigen::Isometry3d::Identity();
        X_bin_part.linear() = R_bin_part.toRotationMatrix();
        X_bin_part.translation() = p_bin_centre - X_bin_part.linear() * g.p_P_centre;
        CELL_ASSIGN_OR_RETURN(int id, world.AddPart(types[k], X_W_bin * X_bin_part));
        ids.push_back(id);
        centre_of.push_back(g.p_P_centre);
        next_drop = world.time() + kDropInterval;
        break;
      }
    }
    world.Step();
    if (static_cast<int>(ids.size()) == count) {
      bool all_asleep = true;
      for (const PartBody& p : world.Parts()) {
        if (std::find(ids.begin(), ids.end(), p.id) != ids.end() && !p.sleeping) {
          all_asleep = false;
          break;
        }
      }
      if (all_asleep) break;
    }
  }
  if (static_cast<int>(ids.size()) < count) {
    return absl::DeadlineExceededError(absl::StrCat("FillBin: only ", ids.size(), " of ", count,
                                                    " parts dropped in ", max_seconds, " s"));
  }
  for (const PartBody& p : world.Parts()) {
    auto it = std::find(ids.begin(), ids.end(), p.id);
    if (it == ids.end()) continue;
    const Eigen::Vector3d p_bin = X_bin_W * (p.X_W_part * centre_of[it - ids.begin()]);
    if (std::abs(p_bin.x()) > size.x() / 2 + kInsideTolerance ||
        std::abs(p_bin.y()) > size.y() / 2 + kInsideTolerance || p_bin.z() < -kInsideTolerance) {
      return absl::InternalError(absl::StrCat("FillBin: part ", p.id,
                                              " came to rest outside the bin at (", p_bin.x(), ", ",
                                              p_bin.y(), ", ", p_bin.z(), ") in the bin frame"));
    }
  }
  return ids;
}

}  // namespace cell::sim
