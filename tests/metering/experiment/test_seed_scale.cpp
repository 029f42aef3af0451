// Seed size scaling (metering/experiment/SeedScale.hpp): the diagnosis's
// size_scale and thickness_scale candidates, shared by the repose and
// seed-box tests.
#include "dem/SeedShapes.hpp"
#include "dem/Types.hpp"
#include "metering/repose/ReposeTest.hpp"
#include "metering/experiment/SeedScale.hpp"

#include <gtest/gtest.h>

using namespace seeddem;
using metering::experiment::SeedScale;

TEST(SeedScale, ScalesEverySizeThenTheShapesThickness) {
  SeedScale s;
  EXPECT_TRUE(s.isDefault());
  s.size = 1.1;
  s.thickness = {1.2, 0.9, 1.3};
  const auto h = s.apply(dem::tableOneSizes(dem::SeedShape::HorseTooth));
  const auto h0 = dem::tableOneSizes(dem::SeedShape::HorseTooth);
  EXPECT_DOUBLE_EQ(h.w1, 1.1 * h0.w1);
  EXPECT_DOUBLE_EQ(h.w2, 1.1 * h0.w2);
  EXPECT_DOUBLE_EQ(h.h, 1.1 * h0.h);
  EXPECT_DOUBLE_EQ(h.t1, 1.1 * 1.2 * h0.t1);
  EXPECT_DOUBLE_EQ(h.t2, 1.1 * 1.2 * h0.t2);
  const auto p = s.apply(dem::tableOneSizes(dem::SeedShape::Prism));
  const auto p0 = dem::tableOneSizes(dem::SeedShape::Prism);
  EXPECT_DOUBLE_EQ(p.t1, 1.1 * 0.9 * p0.t1);
  EXPECT_DOUBLE_EQ(p.t2, 1.1 * 0.9 * p0.t2);
  EXPECT_DOUBLE_EQ(p.w2, 1.1 * p0.w2);
  const auto q = s.apply(dem::tableOneSizes(dem::SeedShape::Spheroid));
  const auto q0 = dem::tableOneSizes(dem::SeedShape::Spheroid);
  EXPECT_DOUBLE_EQ(q.d1, 1.1 * 1.3 * q0.d1);  // the axis: the aspect
  EXPECT_DOUBLE_EQ(q.d2, 1.1 * q0.d2);
  s.size = 0.3;
  EXPECT_THROW(s.validate(), dem::InputError);
}

TEST(SeedScale, EntersTheRunKeyOnlyWhenSetAndScalesTheSphereDiameter) {
  metering::ReposeConfig c;
  c.shape = metering::kSphereShape;
  c.sphere_diameter = 8e-3;
  c.seeds = 12;
  c.stiffness_scale = 0.01;
  c.fill_bottom = 0.06;
  c.fill_top = 0.12;
  c.time_limit = 0.05;  // a few steps: only the seeds' size matters here
  c.threads = 1;
  c.quiet = true;
  const std::string plain = metering::reposeRunKey(c);
  EXPECT_EQ(plain.find("seed_scale"), std::string::npos) << "earlier keys stay valid";
  c.seed_scale.size = 1.25;
  const std::string scaled = metering::reposeRunKey(c);
  EXPECT_NE(scaled.find("seed_scale"), std::string::npos);
  EXPECT_NE(metering::reposeScenarioDigest(c), [&] {
    auto d = c;
    d.seed_scale = {};
    return metering::reposeScenarioDigest(d);
  }());
  const auto r = metering::runRepose(c);
  EXPECT_EQ(r.sphere_radius_min, 0.5 * 8e-3 * 1.25);
  EXPECT_EQ(r.sphere_radius_max, 0.5 * 8e-3 * 1.25);
}
