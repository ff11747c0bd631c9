// FillBin: a settled bin is bit-identical for the same seed, and every part is inside the bin.
#include <cstring>

#include "gtest/gtest.h"
#include "sim/core/physics/test/test_util.h"
#include "sim/core/physics/world.h"

namespace cell::sim {
namespace {

using testing::LoadModels;
using testing::Models;

struct Bin {
  std::vector<int> ids;
  std::vector<PartBody> parts;
  double seconds = 0.0;
};

Bin Fill(const Models& m, uint64_t seed, int count = 20,
         const std::vector<std::string>& types = {"bracket"}) {
  auto world = PhysicsWorld::Create(m.robot, m.cell, m.parts, PhysicsOptions{});
  EXPECT_TRUE(world.ok()) << world.status();
  if (!world.ok()) return {};
  (*world)->SetBasePose(m.cell.FindStation("bin")->X_W_base);
  auto ids = FillBin(**world, m.cell, types, count, seed);
  EXPECT_TRUE(ids.ok()) << ids.status();
  if (!ids.ok()) return {};
  return Bin{*ids, (*world)->Parts(), (*world)->time()};
}

class FillBinTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto models = LoadModels();
    ASSERT_TRUE(models.ok()) << models.status();
    m_ = *models;
  }
  const Models* m_ = nullptr;
};

TEST_F(FillBinTest, SameSeedGivesABitIdenticalBin) {
  const Bin a = Fill(*m_, 42);
  const Bin b = Fill(*m_, 42);
  ASSERT_EQ(a.ids.size(), 20u);
  ASSERT_EQ(a.ids, b.ids);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  EXPECT_EQ(a.seconds, b.seconds);
  for (size_t i = 0; i < a.parts.size(); ++i) {
    const Eigen::Matrix4d& Xa = a.parts[i].X_W_part.matrix();
    const Eigen::Matrix4d& Xb = b.parts[i].X_W_part.matrix();
    EXPECT_EQ(std::memcmp(Xa.data(), Xb.data(), sizeof(double) * 16), 0) << "part " << i;
  }
  // A different seed is a different bin.
  const Bin c = Fill(*m_, 43);
  ASSERT_EQ(c.parts.size(), a.parts.size());
  EXPECT_GT((c.parts[0].X_W_part.translation() - a.parts[0].X_W_part.translation()).norm(), 1e-3);
}

TEST_F(FillBinTest, EveryPartSettlesInsideTheBinAndSleeps) {
  const Bin bin = Fill(*m_, 7);
  ASSERT_EQ(bin.parts.size(), 20u);
  const model::Bin& b = m_->cell.bin;
  const Eigen::Isometry3d X_bin_W = b.X_W_bin.inverse();
  for (const PartBody& p : bin.parts) {
    EXPECT_TRUE(p.sleeping) << "part " << p.id;
    const model::PartType* type = m_->parts.Find(p.type);
    ASSERT_NE(type, nullptr);
    // The part's mesh bounding box centre is inside the bin's inner volume (above the floor,
    // within the walls); the rim is 0.2 m up, the pile may stand a little above it.
    const Eigen::Vector3d c = X_bin_W * (p.X_W_part * (0.5 * (type->bbox_min + type->bbox_max)));
    EXPECT_LT(std::abs(c.x()), b.inner_size.x() / 2) << "part " << p.id;
    EXPECT_LT(std::abs(c.y()), b.inner_size.y() / 2) << "part " << p.id;
    EXPECT_GT(c.z(), 0.0) << "part " << p.id;
    EXPECT_LT(c.z(), b.inner_size.z() + 0.1) << "part " << p.id;
  }
}

TEST_F(FillBinTest, MixedPartTypesAlternate) {
  const Bin bin = Fill(*m_, 3, 10, {"bracket", "flange"});
  ASSERT_EQ(bin.parts.size(), 10u);
  for (size_t i = 0; i < bin.parts.size(); ++i) {
    EXPECT_EQ(bin.parts[i].type, i % 2 == 0 ? "bracket" : "flange");
    EXPECT_TRUE(bin.parts[i].sleeping);
  }
}

TEST_F(FillBinTest, RejectsBadArguments) {
  auto world = PhysicsWorld::Create(m_->robot, m_->cell, m_->parts, PhysicsOptions{});
  ASSERT_TRUE(world.ok());
  EXPECT_EQ(FillBin(**world, m_->cell, {}, 3, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FillBin(**world, m_->cell, {"bracket"}, -1, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto unknown = FillBin(**world, m_->cell, {"no_such_part"}, 3, 1);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE((*world)->Parts().empty());
}

}  // namespace
}  // namespace cell::sim
