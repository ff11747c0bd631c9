// The cell description: the committed cell.yaml loads and holds what the cycle needs where the
// design says; malformed files are rejected with INVALID_ARGUMENT naming the key path.

#include "services/common/model/cell_description.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>

#include "yaml-cpp/yaml.h"

namespace cell::model {
namespace {

namespace fs = std::filesystem;

std::string CellYaml() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return std::string(r ? r : ".") + "/sim/assets/cell/cell.yaml";
}

TEST(CellDescriptionTest, LoadsTheCommittedCell) {
  absl::StatusOr<CellDescription> cell = LoadCellDescription(CellYaml());
  ASSERT_TRUE(cell.ok()) << cell.status();
  // Stations ~1.2 m apart, both standing on the floor facing +x.
  const Station* bin = cell->FindStation("bin");
  const Station* cnc = cell->FindStation("cnc");
  ASSERT_TRUE(bin && cnc);
  EXPECT_NEAR((bin->X_W_base.translation() - cnc->X_W_base.translation()).norm(), 1.2, 0.05);
  EXPECT_NEAR(bin->X_W_base.translation().z(), 0.0, 1e-12);
  // Table top at 1.10 m; the bin stands on it; inner 0.60 x 0.40 x 0.20, 4 mm walls.
  const Solid* table = cell->FindSolid("loading_table");
  ASSERT_NE(table, nullptr);
  EXPECT_NEAR(table->X_W_solid.translation().z(), 1.10, 1e-9);
  EXPECT_NEAR(cell->bin.X_W_bin.translation().z(), 1.10 + cell->bin.wall_thickness, 1e-9);
  EXPECT_NEAR(cell->bin.inner_size.x() * cell->bin.inner_size.y(), 0.24, 1e-9);
  EXPECT_NEAR(cell->bin.inner_size.z(), 0.20, 1e-9);
  EXPECT_NEAR(cell->bin.wall_thickness, 0.004, 1e-12);
  // The dented rim: one wall segment of the bin is lower than the rim and tilted.
  const Solid* bin_solid = cell->FindSolid(cell->bin.solid);
  ASSERT_NE(bin_solid, nullptr);
  int dented = 0;
  for (const PlacedShape& s : bin_solid->shapes) {
    const bool tilted = std::abs(Eigen::AngleAxisd(s.X_parent_shape.linear()).angle()) > 0.05;
    if (tilted && s.shape.size.z() < cell->bin.inner_size.z()) ++dented;
  }
  EXPECT_EQ(dented, 1);
  // Fixture ~1.0 m high inside the CNC housing, with two pins and a nozzle near it.
  EXPECT_NEAR(cell->fixture.X_W_fixture.translation().z(), 1.0, 0.1);
  int pins = 0, nozzles = 0, posts = 0;
  std::set<std::string> names;
  for (const Solid& s : cell->solids) {
    names.insert(s.name);
    if (s.category == "pin") {
      ++pins;
      const Eigen::Vector3d p_F = cell->fixture.X_W_fixture.inverse() * s.X_W_solid.translation();
      EXPECT_NEAR(std::abs(p_F.x()), 0.075, 1e-6) << s.name << ": on the pin line";
      EXPECT_NEAR(p_F.y(), 0.0, 1e-6) << s.name;
    }
    if (s.category == "nozzle") {
      ++nozzles;
      const Eigen::Vector3d p_F = cell->fixture.X_W_fixture.inverse() * s.X_W_solid.translation();
      EXPECT_LT(p_F.head<2>().norm(), 0.25) << "the coolant nozzle is next to the fixture";
    }
    if (s.category == "fence_post") {
      EXPECT_EQ(s.name, "fence_post_" + std::to_string(++posts)) << "each post is its own solid";
    }
  }
  EXPECT_EQ(names.size(), cell->solids.size());
  EXPECT_EQ(pins, 2);
  EXPECT_EQ(nozzles, 1);
  EXPECT_GE(posts, 8);
  // Door: a sliding panel whose travel uncovers the opening; the button is on the machine front.
  EXPECT_EQ(cell->FindSolid(cell->door.solid)->category, "door");
  EXPECT_GT(cell->door.travel, 0.5);
  EXPECT_NEAR(cell->door.open_direction_W.norm(), 1.0, 1e-9);
  EXPECT_EQ(cell->FindSolid(cell->button.solid)->category, "button");
  // Conveyor ~1.5 x 0.3, top ~0.85 m.
  EXPECT_NEAR(cell->conveyor.length, 1.5, 1e-9);
  EXPECT_NEAR(cell->conveyor.width, 0.3, 1e-9);
  EXPECT_NEAR(cell->conveyor.X_W_belt.translation().z(), 0.85, 0.02);
  // Light curtain between two posts at the fence opening.
  EXPECT_GT((cell->light_curtain.p_W_a - cell->light_curtain.p_W_b).norm(), 0.8);
  EXPECT_GT(cell->light_curtain.height, 1.5);
  // Fiducials: tag36h11, 3 near the fixture and 2 at the bin.
  int near_fixture = 0, near_bin = 0;
  for (const Fiducial& f : cell->fiducials) {
    EXPECT_EQ(f.family, "tag36h11");
    EXPECT_NEAR(f.size, 0.04, 1e-9);
    if ((f.X_W_tag.translation() - cell->fixture.X_W_fixture.translation()).norm() < 0.3) {
      ++near_fixture;
    }
    if ((f.X_W_tag.translation() - cell->bin.X_W_bin.translation()).norm() < 0.5) ++near_bin;
  }
  EXPECT_GE(near_fixture, 3);
  EXPECT_GE(near_bin, 2);
  // Materials: the steel bin is grey and somewhat specular, the belt dark.
  EXPECT_GT(bin_solid->material.specular, 0.2);
  EXPECT_NEAR(bin_solid->material.albedo.x(), bin_solid->material.albedo.z(), 0.1);
  EXPECT_LT(cell->FindSolid(cell->conveyor.solid)->material.albedo.maxCoeff(), 0.1);
}

// Loads cell.yaml, lets `edit` change it, writes it to a temp file and loads that.
absl::Status LoadEdited(const std::function<void(YAML::Node&)>& edit) {
  YAML::Node root = YAML::LoadFile(CellYaml());
  edit(root);
  const fs::path path =
      fs::temp_directory_path() / ("cell_description_test_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(path);
    out << root;
  }
  const absl::Status s = LoadCellDescription(path.string()).status();
  fs::remove(path);
  return s;
}

TEST(CellDescriptionTest, BadFilesNameTheKeyPath) {
  struct Case {
    std::string name;
    std::function<void(YAML::Node&)> edit;
    std::string fragment;
  };
  const std::vector<Case> cases = {
      {"box size with two numbers",
       [](YAML::Node& r) { r["solids"][3]["shapes"][0]["size"] = YAML::Load("[0.1, 0.2]"); },
       "solids[3].shapes[0].size: expected 3 numbers"},
      {"negative radius",
       [](YAML::Node& r) {
         for (YAML::Node s : r["solids"]) {
           if (s["name"].as<std::string>() == "fixture_pin_1") s["shapes"][0]["radius"] = -0.01;
         }
       },
       ".shapes[0].radius: must be > 0"},
      {"unknown shape type", [](YAML::Node& r) { r["solids"][0]["shapes"][0]["type"] = "cone"; },
       "solids[0].shapes[0].type: unknown shape type 'cone'"},
      {"property of another type",
       [](YAML::Node& r) { r["solids"][0]["shapes"][0]["radius"] = 0.1; },
       "solids[0].shapes[0].radius: not a property of a box"},
      {"duplicate solid", [](YAML::Node& r) { r["solids"][1]["name"] = "floor"; },
       "solids[1].name: duplicate solid name 'floor'"},
      {"unknown material", [](YAML::Node& r) { r["solids"][0]["material"] = "gold"; },
       "solids[0].material: no material named 'gold'"},
      {"albedo out of range",
       [](YAML::Node& r) { r["materials"]["bin_steel"]["albedo"] = YAML::Load("[1.5, 0, 0]"); },
       "materials.bin_steel.albedo: components must be in [0, 1]"},
      {"unknown key", [](YAML::Node& r) { r["solids"][2]["colour"] = "red"; },
       "solids[2].colour: unknown key"},
      {"pose typo", [](YAML::Node& r) { r["solids"][2]["pose"]["rpz"] = YAML::Load("[0, 0, 0]"); },
       "solids[2].pose.rpz: unknown key"},
      {"bin names a missing solid", [](YAML::Node& r) { r["bin"]["solid"] = "crate"; },
       "bin.solid: no solid named 'crate'"},
      {"door direction not unit",
       [](YAML::Node& r) { r["door"]["open_direction"] = YAML::Load("[0, 2, 0]"); },
       "door.open_direction: must be a unit vector"},
      {"missing fixture", [](YAML::Node& r) { r.remove("fixture"); }, "fixture: missing"},
      {"station without pose", [](YAML::Node& r) { r["stations"][1].remove("pose"); },
       "stations[1].pose: missing"},
      {"duplicate fiducial id", [](YAML::Node& r) { r["fiducials"][1]["id"] = 0; },
       "fiducials[1].id: id 0 negative or used twice"},
      {"unknown tag family", [](YAML::Node& r) { r["fiducials"][0]["family"] = "qr"; },
       "fiducials[0].family: unknown family 'qr'"},
      {"mesh file missing",
       [](YAML::Node& r) {
         r["solids"][0]["shapes"][0] = YAML::Load("{type: mesh, file: meshes/nope.stl}");
       },
       "solids[0].shapes[0].file: mesh file"},
  };
  for (const Case& c : cases) {
    const absl::Status s = LoadEdited(c.edit);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.name << ": " << s;
    EXPECT_NE(s.message().find(c.fragment), std::string::npos) << c.name << ": " << s;
  }
  // The unedited round trip through yaml-cpp's emitter still loads (the edits are the cause).
  EXPECT_TRUE(LoadEdited([](YAML::Node&) {}).ok());
  EXPECT_EQ(LoadCellDescription("/nonexistent/cell.yaml").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace cell::model
