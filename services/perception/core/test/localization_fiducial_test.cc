// The fiducial method on images the test draws itself: the fixture's tag36h11 tags (bits from
// the AprilTag library) warped with cv::warpPerspective into a camera at a known pose (4x
// supersampled, area-averaged, blurred, noisy), LocateFixture against the truth; which tags
// belong to which target; bad input.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "gtest/gtest.h"
#include "services/perception/core/localization.h"

namespace cell::perception {
namespace {

std::string CellPath() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return std::string(d != nullptr ? d : ".") + "/sim/assets/cell/cell.yaml";
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

Intrinsics Camera() {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 615.0;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

// The white 56 mm plate of tag `id` as a texture: 10 px per mm, the plate's (x, y) in T at
// texture (col, row) centre x = (col + 0.5) / k - 0.028, y = 0.028 - (row + 0.5) / k.
constexpr double kTexPerM = 10000.0, kPlate = 0.056;
cv::Mat PlateTexture(int id, double size) {
  const int n = static_cast<int>(kPlate * kTexPerM);
  cv::Mat tex(n, n, CV_8UC1, cv::Scalar(230));
  apriltag_family_t* fam = tag36h11_create();
  const double cell = size / fam->width_at_border;
  std::vector<uint8_t> black(100, 0);
  for (int r = 1; r < 9; ++r) {
    for (int c = 1; c < 9; ++c) black[r * 10 + c] = 1;
  }
  for (uint32_t i = 0; i < fam->nbits; ++i) {
    if (fam->codes[id] & (uint64_t{1} << (fam->nbits - i - 1))) {
      black[(fam->bit_y[i] + 1) * 10 + fam->bit_x[i] + 1] = 0;
    }
  }
  tag36h11_destroy(fam);
  for (int row = 0; row < n; ++row) {
    for (int col = 0; col < n; ++col) {
      const double x = (col + 0.5) / kTexPerM - kPlate / 2, y = kPlate / 2 - (row + 0.5) / kTexPerM;
      const int c = static_cast<int>(std::floor(x / cell + 5)),
                r = static_cast<int>(std::floor(-y / cell + 5));
      if (c >= 0 && r >= 0 && c < 10 && r < 10 && black[r * 10 + c]) tex.at<uint8_t>(row, col) = 20;
    }
  }
  return tex;
}

// The tags `ids` of the cell seen by `k` at X_W_C, as an RGB image.
RgbdImage DrawTags(const model::CellDescription& cell, const Intrinsics& k,
                   const Eigen::Isometry3d& X_W_C, const std::vector<int>& ids, uint64_t seed) {
  constexpr int kSuper = 4;
  const int W = k.width * kSuper, H = k.height * kSuper;
  cv::Mat canvas(H, W, CV_8UC1, cv::Scalar(90));
  Eigen::Matrix3d K;
  K << kSuper * k.fx, 0, kSuper * (k.cx + 0.5) - 0.5, 0, kSuper * k.fy, kSuper * (k.cy + 0.5) - 0.5,
      0, 0, 1;
  for (const model::Fiducial& f : cell.fiducials) {
    if (std::find(ids.begin(), ids.end(), f.id) == ids.end()) continue;
    const Eigen::Isometry3d X_C_T = X_W_C.inverse() * f.X_W_tag;
    Eigen::Matrix3d Rt;
    Rt.col(0) = X_C_T.linear().col(0);
    Rt.col(1) = X_C_T.linear().col(1);
    Rt.col(2) = X_C_T.translation();
    Eigen::Matrix3d A;
    A << 1 / kTexPerM, 0, 0.5 / kTexPerM - kPlate / 2, 0, -1 / kTexPerM,
        kPlate / 2 - 0.5 / kTexPerM, 0, 0, 1;
    const Eigen::Matrix3d Hm = K * Rt * A;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = Hm(r, c);
    }
    const cv::Mat tex = PlateTexture(f.id, f.size);
    cv::Mat warped, mask;
    cv::warpPerspective(tex, warped, Hcv, canvas.size(), cv::INTER_LINEAR);
    cv::warpPerspective(cv::Mat(tex.size(), CV_8UC1, cv::Scalar(255)), mask, Hcv, canvas.size(),
                        cv::INTER_LINEAR);
    for (int r = 0; r < H; ++r) {
      for (int c = 0; c < W; ++c) {
        const int m = mask.at<uint8_t>(r, c);
        uint8_t& v = canvas.at<uint8_t>(r, c);
        v = static_cast<uint8_t>((v * (255 - m) + warped.at<uint8_t>(r, c) * m + 127) / 255);
      }
    }
  }
  cv::Mat small, blurred, noisy;
  cv::resize(canvas, small, cv::Size(k.width, k.height), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, blurred, cv::Size(0, 0), 0.8);
  cv::Mat noise(blurred.size(), CV_16SC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  blurred.convertTo(noisy, CV_16SC1);
  noisy += noise;
  noisy.convertTo(small, CV_8UC1);  // saturating
  RgbdImage image;
  image.width = k.width;
  image.height = k.height;
  image.rgb.resize(3 * static_cast<size_t>(k.width) * k.height);
  for (int i = 0; i < k.width * k.height; ++i) {
    for (int c = 0; c < 3; ++c) image.rgb[3 * i + c] = small.data[i];
  }
  return image;
}

struct Scene {
  model::CellDescription cell;
  Eigen::Isometry3d X_W_base_true, X_W_base_prior, X_W_C;
};

Scene MakeScene(double dx, double dy, double yaw) {
  Scene s;
  auto cell = model::LoadCellDescription(CellPath());
  EXPECT_TRUE(cell.ok()) << cell.status();
  s.cell = *cell;
  s.X_W_base_prior = s.cell.FindStation("cnc")->X_W_base;
  s.X_W_base_true = s.X_W_base_prior;
  s.X_W_base_true.translation() += Eigen::Vector3d(dx, dy, 0.004);
  s.X_W_base_true.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  // Through the open door, 0.55 m from the fixture, looking down at it.
  s.X_W_C = LookAt({1.76, 2.31, 1.43}, {2.1, 2.3, 1.0});
  return s;
}

LocalizationRequest Request(const Scene& s, const std::vector<int>& ids, uint64_t seed) {
  LocalizationRequest r;
  r.intrinsics = Camera();
  r.image = DrawTags(s.cell, r.intrinsics, s.X_W_C, ids, seed);
  r.X_BC = s.X_W_base_true.inverse() * s.X_W_C;  // from the arm's kinematics
  r.X_W_base_prior = s.X_W_base_prior;
  r.method = LocalizationMethod::kFiducials;
  return r;
}

double Angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

TEST(LocalizationTargetsTest, FixtureTagsAreOverThePlateAndBinTagsBesideTheBin) {
  auto cell = model::LoadCellDescription(CellPath());
  ASSERT_TRUE(cell.ok()) << cell.status();
  const Localizer localizer(*cell);
  EXPECT_EQ(*localizer.TargetFiducials("fixture"), (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(*localizer.TargetFiducials("cnc"), (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(*localizer.TargetFiducials("bin"), (std::vector<int>{0, 1}));
  EXPECT_EQ(localizer.TargetFiducials("door").status().code(), absl::StatusCode::kNotFound);
}

TEST(LocalizationFiducialTest, ThreeTagsGiveTheBaseWithinHalfAMillimetre) {
  for (const auto& [dx, dy, yaw, seed] : std::vector<std::tuple<double, double, double, int>>{
           {0.022, -0.027, 0.008, 1}, {-0.025, 0.02, -0.01, 2}, {0.0, 0.03, 0.004, 3}}) {
    const Scene s = MakeScene(dx, dy, yaw);
    const Localizer localizer(s.cell);
    auto r = localizer.LocateFixture(Request(s, {2, 3, 4}, seed), "fixture_plate");
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->outcome, LocalizationOutcome::kOk) << r->message;
    EXPECT_EQ(r->quality.method, LocalizationMethod::kFiducials);
    EXPECT_EQ(r->quality.fiducial_ids, (std::vector<int>{2, 3, 4}));
    const double pos = (r->X_W_base.translation() - s.X_W_base_true.translation()).norm();
    const double rot = Angle(r->X_W_base.linear().transpose() * s.X_W_base_true.linear());
    EXPECT_LT(pos, 0.0005) << r->message;
    EXPECT_LT(rot, 0.1 * M_PI / 180) << r->message;
    const Eigen::Isometry3d X_B_F_true = s.X_W_base_true.inverse() * s.cell.fixture.X_W_fixture;
    EXPECT_LT((r->X_B_target.translation() - X_B_F_true.translation()).norm(), 0.0005);
    const Eigen::Isometry3d correction_true = s.X_W_base_prior.inverse() * s.X_W_base_true;
    EXPECT_LT((r->correction.translation() - correction_true.translation()).norm(), 0.0005);
    EXPECT_LT(r->quality.residual, 0.0005);
    EXPECT_GT(r->quality.position_stddev, 0.0);
    EXPECT_LT(r->quality.position_stddev, 0.001);
    // The stddev is an honest scale of the error (within a factor of a few).
    EXPECT_LT(pos, 4 * r->quality.position_stddev + 1e-4);
    std::printf(
        "fiducials 3 tags: position error %.3f mm, rotation %.4f deg, stddev %.3f mm "
        "%.4f deg, residual %.3f mm\n",
        pos * 1e3, rot * 180 / M_PI, r->quality.position_stddev * 1e3,
        r->quality.rotation_stddev * 180 / M_PI, r->quality.residual * 1e3);
  }
}

// Without the bit-grid junctions, and with all six degrees of freedom of the base free: a tilt
// error of the fixture moves the base by the tilt times its distance (about 1.1 m).
TEST(LocalizationFiducialTest, VariantsWithoutJunctionsAndWithATiltingBase) {
  const Scene s = MakeScene(0.022, -0.027, 0.008);
  const LocalizationRequest request = Request(s, {2, 3, 4}, 8);
  for (const bool upright : {true, false}) {
    for (const bool junctions : {true, false}) {
      LocalizerConfig config;
      config.upright_base = upright;
      config.refine_corners = junctions;
      auto r = Localizer(s.cell, config).LocateFixture(request, "fixture");
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_NE(r->outcome, LocalizationOutcome::kNotVisible) << r->message;
      const double pos = (r->X_W_base.translation() - s.X_W_base_true.translation()).norm();
      EXPECT_LT(pos, upright ? 0.0005 : 0.003) << r->message;
      EXPECT_LT(pos, 3 * r->quality.position_stddev + 1e-4) << r->message;
      std::printf("fiducials upright %d junctions %d: position error %.3f mm, stddev %.3f mm\n",
                  upright, junctions, pos * 1e3, r->quality.position_stddev * 1e3);
    }
  }
}

TEST(LocalizationFiducialTest, OneTagStillLocatesAndAutoPicksFiducials) {
  const Scene s = MakeScene(0.02, 0.025, -0.006);
  const Localizer localizer(s.cell);
  LocalizationRequest request = Request(s, {3}, 4);
  request.method = LocalizationMethod::kAuto;
  auto r = localizer.LocateFixture(request, "fixture");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_NE(r->outcome, LocalizationOutcome::kNotVisible) << r->message;
  EXPECT_EQ(r->quality.method, LocalizationMethod::kFiducials);
  EXPECT_EQ(r->quality.fiducial_ids, std::vector<int>{3});
  const double pos = (r->X_W_base.translation() - s.X_W_base_true.translation()).norm();
  EXPECT_LT(pos, 0.002) << r->message;
  std::printf("fiducials 1 tag: position error %.3f mm, stddev %.3f mm\n", pos * 1e3,
              r->quality.position_stddev * 1e3);
}

TEST(LocalizationFiducialTest, NoTargetTagInViewIsNotVisible) {
  const Scene s = MakeScene(0.02, 0.02, 0.0);
  const Localizer localizer(s.cell);
  auto r = localizer.LocateFixture(Request(s, {}, 5), "fixture");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->outcome, LocalizationOutcome::kNotVisible);
  EXPECT_NE(r->message.find("0 of the target's tags"), std::string::npos) << r->message;
  // The bin station's tags are 0 and 1: the fixture's tags do not locate it.
  auto bin = localizer.LocateStation(Request(s, {2, 3, 4}, 6), "bin");
  ASSERT_TRUE(bin.ok()) << bin.status();
  EXPECT_EQ(bin->outcome, LocalizationOutcome::kNotVisible);
}

TEST(LocalizationFiducialTest, BadInputIsRejectedNamingTheField) {
  const Scene s = MakeScene(0.02, 0.02, 0.0);
  const Localizer localizer(s.cell);
  const LocalizationRequest good = Request(s, {2, 3, 4}, 7);
  auto expect = [&](const LocalizationRequest& r, absl::StatusCode code, const std::string& what,
                    const std::string& target = "fixture") {
    auto result = localizer.LocateFixture(r, target);
    ASSERT_EQ(result.status().code(), code) << what << ": " << result.status();
    EXPECT_NE(result.status().message().find(what), std::string::npos) << result.status();
  };
  expect(good, absl::StatusCode::kNotFound, "fixture_id 'spindle'", "spindle");
  auto station = localizer.LocateStation(good, "garage");
  EXPECT_EQ(station.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(station.status().message().find("station_id 'garage'"), std::string::npos);
  LocalizationRequest r = good;
  r.intrinsics.width = 320;
  expect(r, absl::StatusCode::kInvalidArgument, "image.width");
  r = good;
  r.image.rgb.clear();
  r.image.depth.assign(640 * 480, 1.0f);
  expect(r, absl::StatusCode::kInvalidArgument, "image.rgb");
  r = good;
  r.image.rgb.resize(100);
  expect(r, absl::StatusCode::kInvalidArgument, "image.rgb");
  r = good;
  r.method = LocalizationMethod::kGeometry;
  expect(r, absl::StatusCode::kInvalidArgument, "image.depth");
  r = good;
  r.X_BC.translation().x() = std::nan("");
  expect(r, absl::StatusCode::kInvalidArgument, "X_BC");
  r = good;
  r.X_W_base_prior.linear()(0, 0) = std::numeric_limits<double>::infinity();
  expect(r, absl::StatusCode::kInvalidArgument, "X_W_base_prior");
  r = good;
  r.intrinsics.fx = std::nan("");
  expect(r, absl::StatusCode::kInvalidArgument, "intrinsics");
  r = good;
  r.intrinsics.distortion = {0.1, 0.0};
  expect(r, absl::StatusCode::kInvalidArgument, "distortion");
}

}  // namespace
}  // namespace cell::perception
