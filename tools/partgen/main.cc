// cell-partgen: generates the cell's part library (sim/assets/parts/<name>/{mesh.stl, mesh.ply,
// part.yaml}) procedurally. Deterministic: the committed files are what this program writes
// (a ctest regenerates them and compares bytes).

#include <cstdio>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_join.h"
#include "tools/partgen/part_design.h"
#include "tools/partgen/part_writer.h"

int main(int argc, char** argv) {
  CLI::App app{"cell-partgen: writes the procedural part types of the cell's part library (" +
               absl::StrJoin(cell::partgen::PartNames(), ", ") +
               ") as <out>/<name>/{mesh.stl, mesh.ply, part.yaml}"};
  std::string out;
  std::vector<std::string> parts;
  app.add_option("--out", out, "output folder, e.g. sim/assets/parts")->required();
  app.add_option("--part", parts, "part type to write (repeatable; default: all)");
  CLI11_PARSE(app, argc, argv);
  if (parts.empty()) parts = cell::partgen::PartNames();
  for (const std::string& name : parts) {
    absl::StatusOr<cell::partgen::PartSummary> s = cell::partgen::GeneratePart(name, out);
    if (!s.ok()) {
      std::fprintf(stderr, "cell-partgen: %s\n", std::string(s.status().message()).c_str());
      return s.status().code() == absl::StatusCode::kNotFound ? 2 : 1;
    }
    std::printf("%s: %.3f kg, %d triangles, %d grasps -> %s\n", s->name.c_str(), s->mass,
                s->triangles, s->grasps, absl::StrJoin(s->files, ", ").c_str());
  }
  return 0;
}
