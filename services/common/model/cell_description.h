#pragma once
// The cell description (cell.yaml): every solid of the workstation and the named things the
// cycle needs (bin, fixture, door, button, conveyor, stations, light curtain, fiducials). One
// file, loaded by the simulator, motion planning and grasp planning, so that the planner's world
// holds every solid the simulator has.
//
// Frames: the world frame W is on the floor of the cell, z up. Every pose is X_W_<thing> unless
// its name says otherwise. Units SI.
// Thread safety: immutable after loading.

#include <map>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"

namespace cell::model {

/// A rigid body of the workstation. `shapes` are in the solid's frame. A solid is static unless
/// a component below moves it (the door).
struct Solid {
  std::string name;      ///< unique, e.g. "fence_post_3"
  std::string category;  ///< table, bin, cnc, door, fixture, pin, nozzle, button, conveyor,
                         ///< fence, fence_post, floor, marker
  Eigen::Isometry3d X_W_solid = Eigen::Isometry3d::Identity();
  std::vector<PlacedShape> shapes;
  Material material;
};

/// Where the walking base should stop: X_W_base nominal.
struct Station {
  std::string name;  ///< "bin", "cnc"
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
};

struct Bin {
  std::string solid;                                          ///< name of the bin's Solid
  Eigen::Isometry3d X_W_bin = Eigen::Isometry3d::Identity();  ///< inner floor centre, z up
  Eigen::Vector3d inner_size = Eigen::Vector3d::Zero();       ///< inner length, width, wall height
  double wall_thickness = 0.0;
};

struct Fixture {
  std::string solid;
  Eigen::Isometry3d X_W_fixture = Eigen::Isometry3d::Identity();
  double seat_tolerance_m = 0.0005;  ///< position error for "seated"
  double seat_tolerance_rad = 0.01;  ///< rotation error for "seated"
};

struct Door {
  std::string solid;                                            ///< the moving door panel
  Eigen::Vector3d open_direction_W = Eigen::Vector3d::UnitX();  ///< unit, sliding direction
  double travel = 0.0;                                          ///< m from closed to open
  double speed = 0.0;                                           ///< m/s
};

struct Conveyor {
  std::string solid;
  Eigen::Isometry3d X_W_belt = Eigen::Isometry3d::Identity();  ///< belt surface centre, x along
  double length = 0.0;
  double width = 0.0;
  double speed = 0.0;  ///< m/s along +x of the belt frame when running
};

struct Button {
  std::string solid;
  Eigen::Isometry3d X_W_button = Eigen::Isometry3d::Identity();  ///< press surface, z out
};

/// A vertical sensing plane between two posts: a breach stops the robot.
struct LightCurtain {
  Eigen::Vector3d p_W_a = Eigen::Vector3d::Zero();  ///< foot of the first post
  Eigen::Vector3d p_W_b = Eigen::Vector3d::Zero();  ///< foot of the second post
  double height = 0.0;
};

struct Fiducial {
  int id = 0;
  std::string family = "tag36h11";
  double size = 0.0;                                          ///< black square edge, m
  Eigen::Isometry3d X_W_tag = Eigen::Isometry3d::Identity();  ///< tag centre, z out of the face
};

struct CellDescription {
  std::string name;
  std::vector<Solid> solids;
  std::vector<Station> stations;
  Bin bin;
  Fixture fixture;
  Door door;
  Conveyor conveyor;
  Button button;
  LightCurtain light_curtain;
  std::vector<Fiducial> fiducials;

  const Solid* FindSolid(const std::string& name) const;
  const Station* FindStation(const std::string& name) const;
};

/// Loads cell.yaml. Relative mesh paths resolve against the file's folder. INVALID_ARGUMENT
/// naming the key path (e.g. "solids[3].shapes[0].size") for anything malformed; a component
/// that names a solid which does not exist is an error too.
absl::StatusOr<CellDescription> LoadCellDescription(const std::string& path);

}  // namespace cell::model
