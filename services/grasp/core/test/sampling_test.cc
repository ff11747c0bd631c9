// Antipodal sampling: on the CAD (a box, the bracket), its cache file, and model-free on a
// synthetic scene cloud of a box lying on a plane.
#include "services/grasp/core/sampling.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "absl/strings/str_split.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/core/test/geometry_test_util.h"

namespace cell::grasp {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

const Eigen::Vector3d kBox(0.05, 0.08, 0.04);

ModelSamplingOptions BoxOptions() {
  ModelSamplingOptions o;
  o.surface_samples = 150;
  o.max_grasps = 40;
  return o;
}

// The clearance test at the opening the jaws are given: over a bar standing on a wider base
// (50 mm bar on an 80 mm base), fingers reaching 8 mm below the bar's foot clear the base fully
// open (90 mm) but come down on it opened only to the grasp width plus the margin (62 mm), as
// the approach opens them.
TEST(ModelSamplingTest, TheFingersAreCheckedAtTheOpeningTheyAreGiven) {
  const Gripper g = testing::RobotGripper();
  // How far the fingertips reach along T z (the approach) from the tcp.
  double tip = -1e9;
  for (const model::PlacedShape& s : PlaceGripper(g, Eigen::Isometry3d::Identity(), 0.06).left) {
    tip = std::max(tip, s.X_parent_shape.translation().z() + 0.5 * s.shape.size.z());
  }
  ASSERT_GT(tip, 0.0);
  const double bar_top = 0.02 + tip + 0.004;  // the palm stays above the bar
  model::TriangleMesh step = testing::BoxMesh(Eigen::Vector3d(0.16, 0.08, 0.02));
  for (Eigen::Vector3f& v : step.vertices) v.z() += 0.01f;  // base z in [0, 0.02]
  const model::TriangleMesh bar = testing::BoxMesh(Eigen::Vector3d(0.16, 0.05, bar_top - 0.02));
  const int offset = static_cast<int>(step.vertices.size());
  for (Eigen::Vector3f v : bar.vertices) {
    v.z() += static_cast<float>(0.5 * (bar_top + 0.02));
    step.vertices.push_back(v);
  }
  for (const Eigen::Vector3i& t : bar.triangles) {
    step.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
  step.normals.clear();
  const MeshRaycaster part(step);
  // Straight down, closing across the bar's 50 mm, fingertips at z = 12 mm.
  const Eigen::Isometry3d X_P_T = testing::TcpPose(
      Eigen::Vector3d(0, 0, 0.012 + tip), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY());
  EXPECT_TRUE(GripperClearOfPart(part, g, X_P_T)) << "fully open the fingers pass the base";
  EXPECT_FALSE(GripperClearOfPart(part, g, X_P_T, 0.062)) << "opened to 62 mm they land on it";
  // 10 mm higher the fingertips end above the base: clear at 62 mm too.
  const Eigen::Isometry3d higher = Eigen::Translation3d(0, 0, 0.01) * X_P_T;
  EXPECT_TRUE(GripperClearOfPart(part, g, higher, 0.062));
}

// The palm may not touch the part (the motion planner lets only the fingers touch a held
// part): a palm 0.1 mm into a box's top passes the touching-tolerant GripperClearOfPart but
// not PalmClearOfPart with a 0.5 mm margin; 1 mm above the top it passes both.
TEST(ModelSamplingTest, APalmTouchingThePartIsNotClearOfIt) {
  const Gripper g = testing::RobotGripper();
  // The palm shape reaching furthest along T z (the approach) and how far its face is from the
  // tcp: the box is put under that shape's centre.
  double front = -1e9;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const model::PlacedShape& s : PlaceGripper(g, Eigen::Isometry3d::Identity(), 0.09).palm) {
    ASSERT_EQ(s.shape.type, model::ShapeType::kBox);
    const Eigen::Matrix3d& R = s.X_parent_shape.linear();
    const double half = 0.5 * R.row(2).cwiseAbs().dot(s.shape.size);
    if (s.X_parent_shape.translation().z() + half > front) {
      front = s.X_parent_shape.translation().z() + half;
      centre = s.X_parent_shape.translation();
    }
  }
  ASSERT_GT(front, -1e8);
  const MeshRaycaster box(testing::BoxMesh(kBox));  // centred on the origin
  auto pose = [&](double face_z) {  // the palm's face at this height over the box's centre
    Eigen::Isometry3d X = testing::TcpPose(Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ(),
                                           Eigen::Vector3d::UnitX());
    const Eigen::Vector3d c = X * centre;
    X.pretranslate(Eigen::Vector3d(-c.x(), -c.y(), face_z - (c.z() - (front - centre.z()))));
    return X;
  };
  const Eigen::Isometry3d touching = pose(0.5 * kBox.z() - 1e-4);
  EXPECT_TRUE(GripperClearOfPart(box, g, touching)) << "touching is not colliding there";
  EXPECT_FALSE(PalmClearOfPart(box, g, touching, 5e-4));
  const Eigen::Isometry3d above = pose(0.5 * kBox.z() + 1e-3);
  EXPECT_TRUE(GripperClearOfPart(box, g, above));
  EXPECT_TRUE(PalmClearOfPart(box, g, above, 5e-4));
}

TEST(ModelSamplingTest, BoxGraspsAreAntipodalWithinTheStrokeAndDistinct) {
  const MeshRaycaster box(testing::BoxMesh(kBox));
  const Gripper g = testing::RobotGripper();
  const ModelSamplingOptions o = BoxOptions();
  const std::vector<ModelGrasp> grasps = SampleModelGrasps(box, g, o);
  ASSERT_GE(grasps.size(), 10u);
  EXPECT_LE(grasps.size(), static_cast<size_t>(o.max_grasps));
  int across[3] = {0, 0, 0};
  for (size_t i = 0; i < grasps.size(); ++i) {
    const ModelGrasp& s = grasps[i];
    EXPECT_EQ(s.name, "s" + std::to_string(i));
    EXPECT_EQ(s.source, Source::kModelSampled);
    ASSERT_TRUE(s.contact.found) << s.name;
    EXPECT_EQ(s.contact.rejection, Rejection::kNone) << s.name << ": " << s.contact.detail;
    EXPECT_GE(s.contact.antipodality, o.min_antipodality);
    EXPECT_LE(s.contact.width, g.width_max);
    // A box is grasped across one of its sides, its closing axis along that side.
    int k = 0;
    s.X_P_T.linear().col(1).cwiseAbs().maxCoeff(&k);
    EXPECT_NEAR(s.contact.width, kBox[k], 1e-6) << s.name;
    EXPECT_NEAR(std::abs(s.X_P_T.linear().col(1)[k]), 1.0, 1e-6) << s.name;
    ++across[k];
    // The pose passes the contact analysis again, and the palm is clear of the part.
    const ContactResult again = AnalyzeContacts(box, g, s.X_P_T, o.contact);
    EXPECT_EQ(again.rejection, Rejection::kNone);
    EXPECT_NEAR(again.width, s.contact.width, 1e-12);
    for (const model::PlacedShape& palm : PlaceGripper(g, s.X_P_T, g.width_max).palm) {
      EXPECT_FALSE(box.Intersects(palm.X_parent_shape, palm.shape.size * 0.999)) << s.name;
    }
    // Sorted best first.
    if (i > 0) {
      EXPECT_LE(s.contact.antipodality, grasps[i - 1].contact.antipodality + 1e-3);
    }
    // No two grasps the same (the finger swap included).
    for (size_t j = 0; j < i; ++j) {
      const ModelGrasp& t = grasps[j];
      const double d = (s.X_P_T.translation() - t.X_P_T.translation()).norm();
      const double a = Eigen::AngleAxisd(t.X_P_T.linear().transpose() * s.X_P_T.linear()).angle();
      const Eigen::Matrix3d flip = Eigen::Vector3d(-1, -1, 1).asDiagonal();
      const double b =
          Eigen::AngleAxisd(t.X_P_T.linear().transpose() * s.X_P_T.linear() * flip).angle();
      EXPECT_FALSE(d < 0.003 && std::min(std::abs(a), std::abs(b)) < 0.2) << s.name << t.name;
    }
  }
  // Across the 0.05 and the 0.04 sides (0.08 too, it is within the 0.09 stroke).
  EXPECT_GT(across[0], 0);
  EXPECT_GT(across[2], 0);
  // A stroke below every side: nothing.
  Gripper narrow = g;
  narrow.width_max = 0.035;
  EXPECT_TRUE(SampleModelGrasps(box, narrow, o).empty());
}

// On the bracket: every kept grasp is centred on what its pads touch, and grasps whose closing
// axis passes nearer the centre of mass come first. With the centre of mass put in the boss,
// the boss grasps (44 mm across, TCP on its axis) come first: their ray pairs lie across the
// boss wall (outside to bore, 14 mm), and only re-centring on the pads' contacts keeps them.
TEST(ModelSamplingTest, BracketGraspsAreCentredAndNearTheCentreOfMassFirst) {
  const MeshRaycaster part(testing::BracketMesh());
  const Gripper g = testing::RobotGripper();
  ModelSamplingOptions o;
  o.surface_samples = 400;
  o.max_grasps = 60;
  o.p_P_com = testing::Bracket().p_P_com;
  o.contact.friction_coefficient = testing::Bracket().material.friction;
  const std::vector<ModelGrasp> grasps = SampleModelGrasps(part, g, o);
  ASSERT_GE(grasps.size(), 20u);
  double previous = 0.0;
  for (const ModelGrasp& m : grasps) {
    const double offset = CentreOffset(m.contact, m.X_P_T);
    EXPECT_LE(std::abs(offset), o.contact.max_centre_offset) << m.name;
    const Eigen::Vector3d y = m.X_P_T.linear().col(1);
    const Eigen::Vector3d r = o.p_P_com - 0.5 * (m.contact.left.p + m.contact.right.p);
    const double lever = (r - r.dot(y) * y).norm();
    if (std::llround(m.contact.antipodality * 1000) == 1000) {
      EXPECT_GE(std::llround(lever / 0.005), std::llround(previous / 0.005)) << m.name;
      previous = lever;
    }
  }
  o.p_P_com = Eigen::Vector3d(0, 0, 0.04);
  int boss = 0;
  for (const ModelGrasp& m : SampleModelGrasps(part, g, o)) {
    if (std::abs(m.contact.width - 0.044) < 1e-3 &&
        m.X_P_T.translation().head<2>().norm() < 0.002) {
      ++boss;
    }
  }
  EXPECT_GE(boss, 5) << "no boss grasp centred on its axis";
}

TEST(ModelSamplingTest, DeterministicForASeed) {
  const MeshRaycaster box(testing::BoxMesh(kBox));
  const Gripper g = testing::RobotGripper();
  ModelSamplingOptions o = BoxOptions();
  const std::string a = SerializeModelGrasps(SampleModelGrasps(box, g, o));
  const std::string b = SerializeModelGrasps(SampleModelGrasps(box, g, o));
  EXPECT_EQ(a, b);
  o.seed = 2;
  EXPECT_NE(SerializeModelGrasps(SampleModelGrasps(box, g, o)), a);
}

TEST(ModelGraspCacheTest, RoundTripIsExactAndTheKeyFollowsTheInputs) {
  const model::TriangleMesh mesh = testing::BoxMesh(kBox);
  const MeshRaycaster box(mesh);
  const Gripper g = testing::RobotGripper();
  const ModelSamplingOptions o = BoxOptions();
  std::vector<ModelGrasp> grasps = SampleModelGrasps(box, g, o);
  ASSERT_FALSE(grasps.empty());
  grasps[0].contact.detail = "a detail with spaces";
  grasps[0].X_P_T.translation().x() += 1.0 / 3.0;  // not a short decimal
  const std::string text = SerializeModelGrasps(grasps);
  EXPECT_EQ(text.substr(0, 9), "CELLGRS1\n");
  const absl::StatusOr<std::vector<ModelGrasp>> parsed = ParseModelGrasps(text);
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  ASSERT_EQ(parsed->size(), grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    const ModelGrasp& a = grasps[i];
    const ModelGrasp& b = (*parsed)[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.source, b.source);
    EXPECT_LE((a.X_P_T.matrix() - b.X_P_T.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(a.X_P_T.matrix(), b.X_P_T.matrix());  // %.17g is exact
    EXPECT_EQ(a.contact.width, b.contact.width);
    EXPECT_EQ(a.contact.antipodality, b.contact.antipodality);
    EXPECT_EQ(a.contact.friction_margin, b.contact.friction_margin);
    EXPECT_EQ(a.contact.patch_radius, b.contact.patch_radius);
    EXPECT_EQ(a.contact.left.p, b.contact.left.p);
    EXPECT_EQ(a.contact.right.n, b.contact.right.n);
    EXPECT_EQ(a.contact.rejection, b.contact.rejection);
    EXPECT_EQ(a.contact.detail, b.contact.detail);
  }
  EXPECT_EQ(SerializeModelGrasps(*parsed), text);
  EXPECT_TRUE(ParseModelGrasps(SerializeModelGrasps({}))->empty());

  const std::string key = ModelGraspsKey(mesh, g, o);
  EXPECT_THAT(key, MatchesRegex("[0-9a-f]{16}"));
  EXPECT_EQ(ModelGraspsKey(mesh, g, o), key);
  model::TriangleMesh moved = mesh;
  moved.vertices[0].x() += 1e-6f;
  EXPECT_NE(ModelGraspsKey(moved, g, o), key);
  Gripper wider = g;
  wider.width_max = 0.1;
  EXPECT_NE(ModelGraspsKey(mesh, wider, o), key);
  ModelSamplingOptions other = o;
  other.contact.rays_z = 7;
  EXPECT_NE(ModelGraspsKey(mesh, g, other), key);
}

TEST(ModelGraspCacheTest, CorruptFileIsInvalidArgumentNamingTheLine) {
  const MeshRaycaster box(testing::BoxMesh(kBox));
  const std::string text =
      SerializeModelGrasps(SampleModelGrasps(box, testing::RobotGripper(), BoxOptions()));
  std::vector<std::string> lines = absl::StrSplit(text, '\n');
  ASSERT_GT(lines.size(), 12u);
  auto join = [](const std::vector<std::string>& l) {
    std::string out;
    for (size_t i = 0; i < l.size(); ++i) out += (i ? "\n" : "") + l[i];
    return out;
  };
  auto expect_bad = [](const std::string& bad, const std::string& fragment) {
    const absl::StatusOr<std::vector<ModelGrasp>> r = ParseModelGrasps(bad);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << fragment;
    EXPECT_THAT(r.status().message(), HasSubstr(fragment));
  };
  expect_bad("CELLGRS0\ncount 0\n", "line 1");
  expect_bad("", "line 1");
  std::vector<std::string> l = lines;
  l[4] = "X_P_T 1 0 0 0 0 1 0 zero 0 0 1 0";  // line 5: a word among the numbers
  expect_bad(join(l), "line 5");
  l = lines;
  l[4] = "X_P_T 1 0 0";
  expect_bad(join(l), "line 5: 'X_P_T' needs 12 numbers");
  l = lines;
  l[3] = "source 7";
  expect_bad(join(l), "line 4");
  l = lines;
  l[5] = "contact 1 0.05 1 1 0.01 99";  // no such rejection
  expect_bad(join(l), "line 6");
  l = lines;
  l[1] = "count 1000";  // promises more grasps than there are
  expect_bad(join(l), "truncated");
  expect_bad(text.substr(0, text.size() / 2), "model grasp cache line");
  expect_bad(text + "grasp extra\n", "trailing content");
}

TEST(ModelSamplingTest, BracketGetsManyGraspsQuickly) {
  const model::TriangleMesh& mesh = testing::BracketMesh();
  ASSERT_FALSE(mesh.triangles.empty());
  const auto t0 = std::chrono::steady_clock::now();
  const MeshRaycaster part(mesh);
  const auto t1 = std::chrono::steady_clock::now();
  const Gripper g = testing::RobotGripper();
  ModelSamplingOptions o;
  o.contact.friction_coefficient = testing::Bracket().material.friction;
  const std::vector<ModelGrasp> grasps = SampleModelGrasps(part, g, o);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf("bracket: %zu sampled grasps; hierarchy %.1f ms, sampling %.1f ms (%d samples)\n",
              grasps.size(), std::chrono::duration<double, std::milli>(t1 - t0).count(),
              std::chrono::duration<double, std::milli>(t2 - t1).count(), o.surface_samples);
  ASSERT_GE(grasps.size(), 10u);
  int top_down = 0;
  for (const ModelGrasp& s : grasps) {
    EXPECT_EQ(s.contact.rejection, Rejection::kNone) << s.name;
    EXPECT_GE(s.contact.antipodality, o.min_antipodality) << s.name;
    EXPECT_GT(s.contact.width, 0.0);
    EXPECT_LE(s.contact.width, g.width_max);
    if (s.X_P_T.linear().col(2).z() < -0.95) ++top_down;
  }
  std::printf("  %d approach from above; best %s width %.4f antipodality %.4f\n", top_down,
              grasps[0].name.c_str(), grasps[0].contact.width, grasps[0].contact.antipodality);
  EXPECT_GT(top_down, 0);
}

// A box 0.05 × 0.08 × 0.04 lying on the plane z = 0, turned 30° about z: points every 2 mm
// on its top and its four sides (label 2) and on the plane around it (label 1), 0.2 mm noise.
SceneCloud BoxOnPlane(const Eigen::Isometry3d& X_B_box) {
  SceneCloud cloud;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.0002f);
  auto add = [&](const Eigen::Vector3d& p, uint32_t label) {
    cloud.points.push_back(p.cast<float>() + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
    cloud.labels.push_back(label);
  };
  const double step = 0.002;
  const Eigen::Vector3d h = 0.5 * kBox;
  for (double x = -0.15; x <= 0.15; x += step) {
    for (double y = -0.15; y <= 0.15; y += step) {
      const Eigen::Vector3d in_box = X_B_box.inverse() * Eigen::Vector3d(x, y, 0);
      if (std::abs(in_box.x()) < h.x() && std::abs(in_box.y()) < h.y()) continue;
      add({x, y, 0}, 1);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (double s : {-1.0, 1.0}) {
      if (axis == 2 && s < 0) continue;  // the bottom face lies on the plane
      for (double a = -h[u]; a <= h[u] + 1e-9; a += step) {
        for (double b = -h[v]; b <= h[v] + 1e-9; b += step) {
          Eigen::Vector3d p;
          p[axis] = s * h[axis];
          p[u] = a;
          p[v] = b;
          add(X_B_box * p, 2);
        }
      }
    }
  }
  return cloud;
}

TEST(SceneSamplingTest, TopDownGraspsAcrossABoxAndNoneOnThePlane) {
  Eigen::Isometry3d X_B_box = Eigen::Isometry3d::Identity();
  X_B_box.linear() = testing::Rz(M_PI / 6);
  X_B_box.translation() = Eigen::Vector3d(0.02, -0.01, 0.5 * kBox.z());
  const SceneCloud cloud = BoxOnPlane(X_B_box);
  const Gripper g = testing::RobotGripper();
  const SceneSamplingOptions o;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Candidate> grasps = SampleSceneGrasps(cloud, 2, g, o);
  std::printf(
      "scene: %zu points, %zu candidates in %.1f ms\n", cloud.points.size(), grasps.size(),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  ASSERT_GE(grasps.size(), 3u);
  EXPECT_LE(grasps.size(), static_cast<size_t>(o.max_candidates));
  int straight_down = 0;
  for (size_t i = 0; i < grasps.size(); ++i) {
    const Candidate& c = grasps[i];
    EXPECT_EQ(c.name, "f" + std::to_string(i));
    EXPECT_EQ(c.source, Source::kModelFree);
    EXPECT_EQ(c.cloud_label, 2u);
    EXPECT_TRUE(c.contact.found);
    const Eigen::Matrix3d R_box_T = X_B_box.linear().transpose() * c.X_B_T_grasp.linear();
    // Approached from above within the tilt, closing across the 0.05 or the 0.08 side.
    const double tilt = std::acos(std::clamp(-c.X_B_T_grasp.linear()(2, 2), -1.0, 1.0));
    EXPECT_LE(tilt, o.max_approach_tilt + 1e-9) << c.name;
    if (tilt < 0.01) ++straight_down;
    int k = 0;
    R_box_T.col(1).cwiseAbs().maxCoeff(&k);
    ASSERT_LT(k, 2) << c.name << ": closing along the box's z";
    EXPECT_GT(std::abs(R_box_T.col(1)[k]), 0.97) << c.name;
    EXPECT_NEAR(c.grasp_width, kBox[k], 0.002) << c.name;
    EXPECT_GE(c.contact.antipodality, o.min_antipodality);
    // The contacts lie on the two side faces the axis crosses.
    const Eigen::Vector3d left = X_B_box.inverse() * c.contact.left.p;
    const Eigen::Vector3d right = X_B_box.inverse() * c.contact.right.p;
    EXPECT_NEAR(std::abs(left[k]), 0.5 * kBox[k], 0.002) << c.name;
    EXPECT_NEAR(std::abs(right[k]), 0.5 * kBox[k], 0.002) << c.name;
    EXPECT_LT(left[k] * right[k], 0.0) << c.name;
    // The fingertips stay above the plane.
    const double tip_z =
        (c.X_B_T_grasp * Eigen::Vector3d(0, 0, g.pad_center_z + 0.5 * g.pad_length)).z();
    EXPECT_GT(tip_z, 0.0) << c.name;
  }
  EXPECT_GT(straight_down, 0);
  // Deterministic.
  const std::vector<Candidate> again = SampleSceneGrasps(cloud, 2, g, o);
  ASSERT_EQ(again.size(), grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_EQ(again[i].X_B_T_grasp.matrix(), grasps[i].X_B_T_grasp.matrix());
  }
  // The plane has no antipodal pair; an unknown label and mismatched labels give nothing.
  EXPECT_TRUE(SampleSceneGrasps(cloud, 1, g, o).empty());
  EXPECT_TRUE(SampleSceneGrasps(cloud, 7, g, o).empty());
  SceneCloud broken = cloud;
  broken.labels.pop_back();
  EXPECT_TRUE(SampleSceneGrasps(broken, 2, g, o).empty());
}

}  // namespace
}  // namespace cell::grasp
