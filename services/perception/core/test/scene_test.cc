// DepthToCloud against exact geometry (a plane seen through a strongly distorted lens) and the
// simulator's wrist camera (the bin floor lies on the true floor plane); bad input; the
// foreground masks (BinForeground keeps the parts and drops floor, walls and flying pixels).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/core/scene.h"
#include "services/perception/core/test/scene_sim_util.h"
#include "sim/core/render/camera_model.h"

namespace cell::perception {
namespace {

using testing::Capture;
using ::testing::HasSubstr;
using testing::MakeSim;

sim::CameraModel DistortedCamera() {
  sim::CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 610;
  c.fy = 605;
  c.cx = 322.5;
  c.cy = 236.0;
  c.k1 = -0.28;
  c.k2 = 0.09;
  c.p1 = 0.0012;
  c.p2 = -0.0008;
  c.k3 = -0.01;
  return c;
}

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(2.9, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()))
                   .matrix();
  X.translation() = Eigen::Vector3d(0.4, -0.1, 1.3);
  return X;
}

TEST(DepthToCloudTest, PlaneThroughDistortedLensIsThePlane) {
  const sim::CameraModel cam = DistortedCamera();
  // Plane n·p = d in the camera frame, tilted 25 deg, 0.6 m away on the axis.
  const Eigen::Vector3d n_C = Eigen::Vector3d(0.3, -0.25, -1.0).normalized();
  const double d = n_C.dot(Eigen::Vector3d(0, 0, 0.6));
  RgbdImage image;
  image.width = cam.width;
  image.height = cam.height;
  image.depth.resize(static_cast<size_t>(cam.width) * cam.height);
  std::vector<Eigen::Vector3d> truth_C(image.depth.size());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u01(0, 1);
  int holes = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const size_t i = static_cast<size_t>(v) * cam.width + u;
      const Eigen::Vector3d ray = cam.Ray(u, v);  // the simulator's own undistortion
      truth_C[i] = ray * (d / n_C.dot(ray));
      image.depth[i] = static_cast<float>(truth_C[i].z());
      const double r = u01(rng);
      if (r < 0.05) {
        image.depth[i] = std::nanf("");
        ++holes;
      } else if (r < 0.07) {
        image.depth[i] = 0.0f;
        ++holes;
      } else if (r < 0.08) {
        image.depth[i] = 9.0f;  // beyond depth_max
        ++holes;
      }
    }
  }
  Intrinsics k = testing::ToIntrinsics(cam);
  const Eigen::Isometry3d X_BC = SomePose();
  const auto t0 = std::chrono::steady_clock::now();
  auto cloud = DepthToCloud(image, k, X_BC, 0.1f, 3.0f);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  std::printf("DepthToCloud 640x480 with distortion: %.2f ms (loaded machine, not asserted)\n",
              std::chrono::duration<double, std::milli>(t1 - t0).count());
  EXPECT_EQ(cloud->valid_count, static_cast<int>(image.depth.size()) - holes);
  EXPECT_LT((cloud->camera_B - X_BC.translation().cast<float>()).norm(), 1e-6);
  const Eigen::Vector3d n_B = X_BC.linear() * n_C;
  double max_error = 0, max_angle = 0;
  int normals = 0;
  for (size_t i = 0; i < image.depth.size(); ++i) {
    if (!cloud->valid[i]) {
      EXPECT_FALSE(cloud->points[i].allFinite());
      continue;
    }
    const Eigen::Vector3d p = X_BC * truth_C[i];
    max_error = std::max(max_error, (cloud->points[i].cast<double>() - p).norm());
    if (!cloud->normals[i].allFinite()) continue;
    ++normals;
    const Eigen::Vector3d nrm = cloud->normals[i].cast<double>();
    // Toward the camera.
    EXPECT_GT(nrm.dot(X_BC.translation() - p), 0.0);
    max_angle = std::max(max_angle, std::acos(std::min(1.0, std::abs(nrm.dot(n_B)))));
  }
  EXPECT_LT(max_error, 5e-5) << "points off the plane through the distorted rays";
  EXPECT_LT(max_angle, 0.2 * M_PI / 180);
  EXPECT_GT(normals, cloud->valid_count * 0.95);
}

TEST(DepthToCloudTest, NoDistortionAndDepthJumps) {
  // A step: left half at 0.5 m, right half at 0.55 m; normals exist on both sides but none
  // are computed across the jump (they would tilt).
  Intrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 60;
  k.cx = 31.5;
  k.cy = 23.5;
  RgbdImage image;
  image.width = 64;
  image.height = 48;
  image.depth.resize(64 * 48);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) image.depth[v * 64 + u] = u < 32 ? 0.5f : 0.55f;
  }
  auto cloud = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f, 2, 0.01f);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ(cloud->valid_count, 64 * 48);
  EXPECT_FLOAT_EQ(cloud->focal_px, 60.0f);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      const Eigen::Vector3f& nrm = cloud->normals[v * 64 + u];
      ASSERT_TRUE(nrm.allFinite()) << u << "," << v;
      EXPECT_GT(-nrm.z(), 0.9999f) << u << "," << v;
    }
  }
  EXPECT_NEAR(cloud->points[10 * 64 + 0].x(), (0 - 31.5f) / 60 * 0.5f, 1e-6);
}

TEST(DepthToCloudTest, MismatchedSizesNameTheField) {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 600;
  k.cx = 320;
  k.cy = 240;
  RgbdImage image;
  image.width = 320;
  image.height = 240;
  image.depth.assign(320 * 240, 0.5f);
  auto a = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f);
  EXPECT_EQ(a.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(a.status().message(), HasSubstr("intrinsics"));
  image.width = 640;
  image.height = 480;
  auto b = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f);
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(b.status().message(), HasSubstr("depth"));
  image.depth.assign(640 * 480, 0.5f);
  k.distortion = {0.1, 0.2};
  auto c = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f);
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(c.status().message(), HasSubstr("intrinsics distortion"));
  k.distortion.clear();
  k.fx = std::nan("");
  auto d = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f);
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(d.status().message(), HasSubstr("intrinsics fx"));
  k.fx = 600;
  image.rgb.assign(5, 0);
  auto e = DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f);
  EXPECT_THAT(e.status().message(), HasSubstr("rgb"));
  image.rgb.clear();
  EXPECT_TRUE(DepthToCloud(image, k, Eigen::Isometry3d::Identity(), 0.1f, 2.0f).ok());
}

TEST(DepthToCloudTest, SimulatedBinFloorLiesOnTheTrueFloor) {
  auto sim = MakeSim(true);
  ASSERT_TRUE(sim);
  for (uint64_t seed : {1, 2}) {
    auto f = Capture(*sim, seed);
    ASSERT_TRUE(f.ok()) << f.status();
    auto cloud =
        DepthToCloud(f->image, f->true_intrinsics, f->X_B_C_true, f->min_depth, f->max_depth);
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    const Eigen::Isometry3d X_bin_B = f->bin_true.X_B_bin.inverse();
    double sum = 0, sum2 = 0;
    int count = 0;
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < cloud->points.size(); ++i) {
      if (!cloud->valid[i] || f->capture.image.object_id[i] != f->bin_object) continue;
      const Eigen::Vector3d p = X_bin_B * cloud->points[i].cast<double>();
      if (std::abs(p.z()) > 0.01 || std::abs(p.x()) > 0.19 || std::abs(p.y()) > 0.29) continue;
      sum += p.z();
      sum2 += p.z() * p.z();
      ++count;
      if (cloud->normals[i].allFinite()) {
        normal_sum += X_bin_B.linear() * cloud->normals[i].cast<double>();
      }
    }
    ASSERT_GT(count, 10000) << "seed " << seed;
    const double mean = sum / count, rms = std::sqrt(sum2 / count);
    std::printf("seed %d: %d floor points, mean %.3f mm, rms %.3f mm off the true floor\n",
                static_cast<int>(seed), count, mean * 1e3, rms * 1e3);
    // Depth noise at 0.5 m is 0.3 mm (sigma); the floor is where the truth says.
    EXPECT_LT(std::abs(mean), 0.0003) << "seed " << seed;
    EXPECT_LT(rms, 0.001) << "seed " << seed;
    EXPECT_GT(normal_sum.normalized().z(), std::cos(1.0 * M_PI / 180)) << "seed " << seed;
  }
}

TEST(ForegroundTest, BinForegroundKeepsPartsDropsFloorWallsAndFlyingPixels) {
  auto sim = MakeSim(true);
  ASSERT_TRUE(sim);
  struct View {
    std::string joint;
    double delta;
  };
  // The bin view (floor and parts) and a view of a corner (walls, rim and the table beyond).
  for (const View& view : {View{"", 0.0}, View{"waist_yaw", -0.25}, View{"arm_joint_3", -0.25}}) {
    for (uint64_t seed : {1, 2, 3}) {
      auto f = Capture(*sim, seed, "bin_view", view.joint, view.delta);
      ASSERT_TRUE(f.ok()) << f.status();
      auto cloud =
          DepthToCloud(f->image, f->true_intrinsics, f->X_B_C_true, f->min_depth, f->max_depth);
      ASSERT_TRUE(cloud.ok());
      const std::vector<uint8_t> fg = BinForeground(*cloud, f->bin_true);
      int total = 0, parts = 0, part_valid = 0;
      for (size_t i = 0; i < fg.size(); ++i) {
        const bool is_part = f->capture.image.object_id[i] >= f->first_part_object;
        part_valid += is_part && cloud->valid[i];
        if (!fg[i]) continue;
        ++total;
        parts += is_part;
      }
      const double purity = static_cast<double>(parts) / std::max(total, 1);
      const double kept = static_cast<double>(parts) / std::max(part_valid, 1);
      std::printf("%s %+.2f seed %d: foreground %d px, %.4f parts, %.3f of valid part pixels\n",
                  view.joint.empty() ? "bin_view" : view.joint.c_str(), view.delta,
                  static_cast<int>(seed), total, purity, kept);
      EXPECT_GT(total, 5000);
      EXPECT_GE(purity, 0.99) << view.joint << " seed " << seed;
      EXPECT_GE(kept, 0.9) << view.joint << " seed " << seed;
    }
  }
}

TEST(ForegroundTest, BoxForegroundIsTheBox) {
  OrganizedCloud cloud;
  cloud.width = 3;
  cloud.height = 1;
  cloud.points = {{0.1f, 0, 0}, {0.3f, 0, 0}, {0.1f, 0.05f, 0.01f}};
  cloud.normals.assign(3, Eigen::Vector3f::UnitZ());
  cloud.valid = {1, 1, 0};
  cloud.camera_B = Eigen::Vector3f(0, 0, 1);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.1, 0, 0);
  const auto mask = BoxForeground(cloud, X, Eigen::Vector3d(0.2, 0.2, 0.2));
  EXPECT_EQ(mask, (std::vector<uint8_t>{1, 0, 0}));
}

}  // namespace
}  // namespace cell::perception
