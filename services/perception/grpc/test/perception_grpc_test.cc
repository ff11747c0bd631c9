// The perception service through a loopback channel: the part model library (preload, cache
// hit on the second load, sorted listing, a refused load changes nothing), FAILED_PRECONDITION
// while no model is loaded or the models are still loading, and the metrics.
#include <fstream>
#include <future>
#include <sstream>

#include "services/perception/grpc/test/perception_service_fixture.h"

namespace cell::perception::test {
namespace {

Served* world = nullptr;

class PerceptionServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (world != nullptr) return;
    if (!common::SetupLogging("test", "warn", "text").ok()) return;
    world = new Served;
    world->Start("grpc");
    if (!world->error.empty()) return;
    auto specs = internal::PreloadSpecs(*world->parts, {"bracket"}, EstimatorKind::kPpf);
    if (!specs.ok()) {
      world->error = specs.status().ToString();
      return;
    }
    world->service->StartPreload(std::move(*specs));
    for (const std::string& e : world->service->WaitPreloaded()) world->error += e;
  }

  void SetUp() override {
    ASSERT_NE(world, nullptr);
    ASSERT_TRUE(world->error.empty()) << world->error;
  }

  ppb::Perception::Stub& stub() { return *world->stub; }

  ppb::ListPartModelsResponse List() {
    auto listed =
        Call(stub(), &ppb::Perception::Stub::ListPartModels, ppb::ListPartModelsRequest(), Long());
    EXPECT_TRUE(listed.ok()) << listed.status();
    return listed.value_or(ppb::ListPartModelsResponse());
  }
};

TEST_F(PerceptionServiceTest, ThePreloadedBracketIsListedWithItsFigures) {
  const ppb::ListPartModelsResponse listed = List();
  const ppb::PartModelInfo* bracket = nullptr;
  for (const auto& m : listed.models()) {
    if (m.part_type() == "bracket") bracket = &m;
  }
  ASSERT_NE(bracket, nullptr) << listed.ShortDebugString();
  EXPECT_EQ(bracket->model_digest().size(), 64u);  // SHA-256 hex
  EXPECT_EQ(bracket->estimator(), ppb::POSE_ESTIMATOR_PPF);
  EXPECT_GT(bracket->model_points(), 50u);
  EXPECT_GT(bracket->diameter(), 0.02);
  EXPECT_LT(bracket->diameter(), 0.5);
  // The preload's build was counted (a fresh cache: a miss).
  EXPECT_GE(Sample(world->Scrape(), "cell_perception_model_loads_total{cache=\"miss\"}"), 1);
}

TEST_F(PerceptionServiceTest, LoadingTwiceIsACacheHitTheSecondTimeAndTheListIsSorted) {
  ppb::LoadPartModelRequest r;
  r.set_part_type("flange");
  r.set_mesh_path(Root() + "/sim/assets/parts/flange/mesh.ply");
  auto first = Call(stub(), &ppb::Perception::Stub::LoadPartModel, r, Long());
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->cache_hit());  // fresh cache folder
  EXPECT_EQ(first->model().part_type(), "flange");
  EXPECT_GT(first->build_time_s(), 0);
  auto second = Call(stub(), &ppb::Perception::Stub::LoadPartModel, r, Long());
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_TRUE(second->cache_hit());
  EXPECT_EQ(second->model().model_digest(), first->model().model_digest());
  EXPECT_EQ(second->model().model_points(), first->model().model_points());
  EXPECT_GE(Sample(world->Scrape(), "cell_perception_model_loads_total{cache=\"hit\"}"), 1);

  const ppb::ListPartModelsResponse listed = List();
  std::vector<std::string> names;
  for (const auto& m : listed.models()) names.push_back(m.part_type());
  EXPECT_THAT(names, ::testing::ElementsAre("bracket", "flange"));
}

TEST_F(PerceptionServiceTest, ARefusedLoadChangesNothing) {
  const ppb::ListPartModelsResponse before = List();
  ASSERT_GE(before.models_size(), 1);
  const auto refuse = [&](ppb::LoadPartModelRequest r, absl::StatusCode code,
                          const std::string& fragment) {
    SCOPED_TRACE(fragment);
    ExpectRefused(stub(), &ppb::Perception::Stub::LoadPartModel, r, code, {fragment});
  };
  const absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;
  ppb::LoadPartModelRequest good;
  good.set_part_type("bracket");  // a refused reload must keep the loaded bracket
  good.set_mesh_path(Root() + "/sim/assets/parts/bracket/mesh.ply");

  ppb::LoadPartModelRequest r = good;
  r.set_part_type("Bracket");
  refuse(r, kInvalid, "part_type = 'Bracket'");
  r = good;
  r.set_part_type("");
  refuse(r, kInvalid, "part_type = ''");
  r = good;
  r.set_mesh_path(Root() + "/sim/assets/parts/bracket/missing.ply");
  refuse(r, absl::StatusCode::kNotFound, "mesh_path = '");
  r = good;
  r.set_mesh_path(Root() + "/sim/assets/parts/bracket/part.yaml");
  refuse(r, kInvalid, "mesh_path");
  r = good;
  r.clear_mesh_path();
  refuse(r, kInvalid, "mesh is unset");
  r = good;
  r.set_mesh_data("");
  r.set_format(ppb::MESH_FORMAT_STL);
  refuse(r, kInvalid, "mesh_data is empty");
  r = good;
  r.set_mesh_data("solid nothing\nendsolid nothing\n");
  refuse(r, kInvalid, "format is unset");
  r.set_format(ppb::MESH_FORMAT_STL);  // an STL without a triangle: the core refuses it
  refuse(r, kInvalid, "mesh");
  r = good;
  r.set_mesh_data("this is not a mesh");
  r.set_format(ppb::MESH_FORMAT_OBJ);
  refuse(r, kInvalid, "mesh");
  r = good;
  r.set_scale(-1);
  refuse(r, kInvalid, "scale = -1");
  r = good;
  r.set_estimator(static_cast<ppb::PoseEstimator>(9));
  refuse(r, kInvalid, "estimator = 9");

  const ppb::ListPartModelsResponse after = List();
  EXPECT_EQ(after.SerializeAsString(), before.SerializeAsString())
      << "before: " << before.ShortDebugString() << "\nafter: " << after.ShortDebugString();
}

TEST_F(PerceptionServiceTest, LocalizationWithoutACellDescriptionIsFailedPrecondition) {
  const ppb::DetectPartsRequest d = FlatRequest();
  ppb::LocateStationRequest r;
  *r.mutable_input()->mutable_frame() = d.frame();
  *r.mutable_input()->mutable_x_base_camera() = d.x_base_camera();
  Identity(r.mutable_input()->mutable_x_world_base_prior());
  r.set_station_id("bin");
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateStation, r,
                absl::StatusCode::kFailedPrecondition, {"no cell description", "`cell`"});
  r.clear_station_id();
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateStation, r,
                absl::StatusCode::kInvalidArgument, {"station_id is empty"});
  ppb::LocateFixtureRequest f;
  *f.mutable_input() = r.input();
  f.mutable_input()->clear_x_world_base_prior();
  f.set_fixture_id("fixture");
  ExpectRefused(stub(), &ppb::Perception::Stub::LocateFixture, f,
                absl::StatusCode::kInvalidArgument, {"input.x_world_base_prior is unset"});
}

// --- Services of their own ------------------------------------------------------------------

TEST(PerceptionServiceEmpty, DetectPartsIsFailedPreconditionWithoutAnyModel) {
  Served s;
  s.Start("empty");
  ASSERT_TRUE(s.error.empty()) << s.error;
  ExpectRefused(*s.stub, &ppb::Perception::Stub::DetectParts, FlatRequest(),
                absl::StatusCode::kFailedPrecondition, {"no part model is loaded"});
  // Malformed input is still named first.
  ppb::DetectPartsRequest bad = FlatRequest();
  bad.mutable_frame()->mutable_intrinsics()->set_fx(kNaN);
  ExpectRefused(*s.stub, &ppb::Perception::Stub::DetectParts, bad,
                absl::StatusCode::kInvalidArgument, {"frame.intrinsics.fx = nan"});
  auto listed =
      Call(*s.stub, &ppb::Perception::Stub::ListPartModels, ppb::ListPartModelsRequest(), Long());
  ASSERT_TRUE(listed.ok()) << listed.status();
  EXPECT_EQ(listed->models_size(), 0);
}

TEST(PerceptionServiceLoading, DetectPartsIsFailedPreconditionWhileModelsLoad) {
  Served s;
  s.Start("loading");
  ASSERT_TRUE(s.error.empty()) << s.error;
  auto specs = internal::PreloadSpecs(*s.parts, {"bracket"}, EstimatorKind::kPpf);
  ASSERT_TRUE(specs.ok()) << specs.status();
  ASSERT_EQ(specs->size(), 1u);
  EXPECT_FALSE((*specs)[0].grasp_approaches_P.empty());  // from part.yaml's grasps
  std::promise<void> go;
  s.service->StartPreload(std::move(*specs), go.get_future().share());
  ExpectRefused(*s.stub, &ppb::Perception::Stub::DetectParts, FlatRequest(),
                absl::StatusCode::kFailedPrecondition, {"part models still loading (bracket)"});
  go.set_value();
  EXPECT_TRUE(s.service->WaitPreloaded().empty());

  ExpectRefused(*s.stub, &ppb::Perception::Stub::DetectParts, FlatRequest("gear"),
                absl::StatusCode::kInvalidArgument,
                {"part_types[0] = 'gear' is not a loaded part type (loaded: bracket)"});
  // A flat wall is a valid frame: an OK response, counted by the stage metrics.
  auto flat = Call(*s.stub, &ppb::Perception::Stub::DetectParts, FlatRequest(), Long());
  ASSERT_TRUE(flat.ok()) << flat.status();
  EXPECT_EQ(flat->frame_id(), 7u);
  EXPECT_TRUE(flat->used_nominal_intrinsics());
  EXPECT_NE(flat->outcome(), ppb::DETECTION_OUTCOME_UNSPECIFIED);
  const std::string text = s.Scrape();
  for (const char* stage : {"preprocess", "segmentation", "pose", "refine", "verify", "total"}) {
    EXPECT_EQ(
        Sample(text, absl::StrCat("cell_perception_stage_seconds_count{stage=\"", stage, "\"}")), 1)
        << stage << "\n"
        << text;
  }
}

TEST(GraspApproaches, AreTheTcpZAxesOfThePartsGrasps) {
  model::PartType part;
  model::GraspAnnotation g;
  g.X_P_tcp.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  part.grasps = {g};
  const std::vector<Eigen::Vector3d> a = internal::GraspApproaches(part);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(a[0].isApprox(Eigen::Vector3d(0, -1, 0), 1e-12)) << a[0].transpose();
}

TEST(PreloadSpecs, NamesAnUnknownPartType) {
  auto parts = model::PartLibrary::Load(Root() + "/sim/assets/parts");
  ASSERT_TRUE(parts.ok()) << parts.status();
  auto all = internal::PreloadSpecs(*parts, {}, EstimatorKind::kFpfhRansac);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), parts->parts().size());
  for (const PartModelSpec& s : *all) EXPECT_EQ(s.estimator, EstimatorKind::kFpfhRansac);
  auto missing = internal::PreloadSpecs(*parts, {"gear"}, EstimatorKind::kPpf);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(missing.status().message()), HasSubstr("'gear'"));
}

}  // namespace
}  // namespace cell::perception::test
