// Student's t against its closed forms (1 and 2 degrees of freedom), the
// normal limit and printed table values, and the one-sample test.
#include "metering/stats/Statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

using namespace seeddem::metering;

TEST(Statistics, TwoSidedPMatchesClosedFormsForOneAndTwoDegreesOfFreedom) {
  for (double t : {0.0, 0.1, 0.5, 1.0, 2.2, 4.3, 12.7, 100.0}) {
    // 1 dof (Cauchy): P(|T| >= t) = 1 - 2 atan(t) / pi.
    EXPECT_NEAR(studentTTwoSidedP(t, 1.0), 1.0 - 2.0 * std::atan(t) / std::numbers::pi, 1e-12) << t;
    // 2 dof: P(|T| >= t) = 1 - t / sqrt(2 + t^2).
    EXPECT_NEAR(studentTTwoSidedP(t, 2.0), 1.0 - t / std::sqrt(2.0 + t * t), 1e-12) << t;
    EXPECT_DOUBLE_EQ(studentTTwoSidedP(-t, 3.0), studentTTwoSidedP(t, 3.0));  // symmetric
  }
}

TEST(Statistics, ManyDegreesOfFreedomApproachTheNormal) {
  for (double t : {0.5, 1.0, 1.96, 3.0})
    EXPECT_NEAR(studentTTwoSidedP(t, 1e6), std::erfc(t / std::sqrt(2.0)), 1e-5) << t;
}

TEST(Statistics, TailProbabilitiesMatchPrintedTables) {
  // Two-sided 5 % and 1 % points of printed t tables (given to 3 decimals,
  // so p within 1e-4 of the nominal level).
  EXPECT_NEAR(studentTTwoSidedP(3.182, 3.0), 0.05, 1e-4);
  EXPECT_NEAR(studentTTwoSidedP(2.776, 4.0), 0.05, 1e-4);
  EXPECT_NEAR(studentTTwoSidedP(2.228, 10.0), 0.05, 1e-4);
  EXPECT_NEAR(studentTTwoSidedP(2.042, 30.0), 0.05, 1e-4);
  EXPECT_NEAR(studentTTwoSidedP(5.841, 3.0), 0.01, 1e-4);
  EXPECT_THROW(studentTTwoSidedP(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(studentTTwoSidedP(1.0, std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(Statistics, FourPairsThatPassTwoStandardErrorsAreNotResolvedOnThreeDegreesOfFreedom) {
  // The four 0.99-lift-step pairs of docs/validation.md: mean +0.775, sd 0.71,
  // se 0.355; |mean| > 2 se (the normal rule), but t = 2.18 on 3 dof has
  // p ~ 0.12 (table: 2.353 is the 10 % point, 3.182 the 5 % point).
  const MeanTest m = meanAgainstZero({1.00, -0.27, 1.04, 1.33});
  EXPECT_EQ(m.n, 4);
  EXPECT_NEAR(m.mean, 0.775, 1e-12);
  ASSERT_TRUE(m.sd && m.se && m.t && m.p && m.resolved);
  EXPECT_GT(std::abs(m.mean), 2.0 * *m.se);
  EXPECT_EQ(m.dof, 3);
  EXPECT_GT(*m.p, 0.10);
  EXPECT_LT(*m.p, 0.20);
  EXPECT_FALSE(*m.resolved);
  // The same mean with a third of the sd: t = 6.0, resolved.
  const MeanTest tight = meanAgainstZero({0.775 + 0.3, 0.775 - 0.3, 0.775 + 0.1, 0.775 - 0.1});
  ASSERT_TRUE(tight.resolved);
  EXPECT_TRUE(*tight.resolved);
  EXPECT_LT(*tight.p, 0.05);
  // Equal values: no scatter, so nothing to test against (not "resolved at p 0").
  const MeanTest equal = meanAgainstZero({0.5, 0.5, 0.5});
  ASSERT_TRUE(equal.sd);
  EXPECT_EQ(*equal.sd, 0.0);
  EXPECT_FALSE(equal.t || equal.p || equal.resolved);
  EXPECT_FALSE(changePValue(1.0, 0.0, 3.0));
  // One value: a mean and nothing else.
  const MeanTest one = meanAgainstZero({1.0});
  EXPECT_FALSE(one.sd || one.p || one.resolved);
}

TEST(Statistics, TQuantileMatchesClosedFormsTablesAndTheNormal) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double p : {0.6, 0.75, 0.9, 0.95, 0.975, 0.995}) {
    // 1 dof (Cauchy): t = tan(pi (p - 1/2)); 2 dof: t = (2p - 1) / sqrt(2 p (1 - p)).
    EXPECT_NEAR(studentTQuantile(p, 1.0), std::tan(std::numbers::pi * (p - 0.5)), 1e-9 * (1 + std::tan(std::numbers::pi * (p - 0.5)))) << p;
    EXPECT_NEAR(studentTQuantile(p, 2.0), (2 * p - 1) / std::sqrt(2 * p * (1 - p)), 1e-9) << p;
    EXPECT_DOUBLE_EQ(studentTQuantile(1.0 - p, 3.0), -studentTQuantile(p, 3.0));  // symmetric
  }
  // Printed two-sided 95 % points (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.2).
  EXPECT_NEAR(studentTQuantile(0.975, 2.0), 4.303, 5e-4);
  EXPECT_NEAR(studentTQuantile(0.975, 4.0), 2.776, 5e-4);
  EXPECT_NEAR(studentTQuantile(0.975, 10.0), 2.228, 5e-4);
  EXPECT_NEAR(studentTQuantile(0.975, 18.0), 2.101, 5e-4);
  EXPECT_NEAR(studentTQuantile(0.975, inf), 1.959963984540054, 1e-9);  // normal
  EXPECT_NEAR(studentTQuantile(0.975, 1e7), 1.959963984540054, 1e-5);  // the limit is continuous
  EXPECT_EQ(studentTQuantile(0.5, 5.0), 0.0);
  EXPECT_THROW(studentTQuantile(1.0, 5.0), std::invalid_argument);
  EXPECT_THROW(studentTQuantile(0.9, 0.0), std::invalid_argument);
}

TEST(Statistics, WelchSatterthwaiteDegreesOfFreedom) {
  const double inf = std::numeric_limits<double>::infinity();
  // u1 = 0.3 on 4 dof, u2 = 0.4 on 2 dof: (0.09 + 0.16)^2 / (0.0081 / 4 + 0.0256 / 2).
  EXPECT_NEAR(welchSatterthwaite(0.3, 4, 0.4, 2), 0.0625 / (0.0081 / 4 + 0.0256 / 2), 1e-12);
  EXPECT_NEAR(welchSatterthwaite(0.0, 4, 0.4, 2), 2.0, 1e-12);   // one term: its own dof
  EXPECT_NEAR(welchSatterthwaite(0.3, inf, 0.3, 3), 12.0, 1e-12);  // a known sd adds no dof penalty: 4 x 3
  EXPECT_TRUE(std::isinf(welchSatterthwaite(0.3, inf, 0.0, 3)));
  EXPECT_TRUE(std::isinf(welchSatterthwaite(0.0, 4, 0.0, 3)));
}

TEST(Statistics, ChiSquareUpperTailMatchesClosedFormsAndTables) {
  using seeddem::metering::chiSquareUpperTail;
  for (double x : {0.01, 0.5, 1.0, 2.0, 3.84, 7.5, 20.0, 60.0}) {
    EXPECT_NEAR(chiSquareUpperTail(x, 2.0), std::exp(-x / 2.0), 1e-13) << x;          // dof 2
    EXPECT_NEAR(chiSquareUpperTail(x, 1.0), std::erfc(std::sqrt(x / 2.0)), 1e-12) << x;  // dof 1
    // dof 4: e^{-x/2} (1 + x/2)
    EXPECT_NEAR(chiSquareUpperTail(x, 4.0), std::exp(-x / 2.0) * (1.0 + x / 2.0), 1e-12) << x;
  }
  // Table values (95 % points): 3.841 (1), 5.991 (2), 11.070 (5), 18.307 (10).
  EXPECT_NEAR(chiSquareUpperTail(3.841459, 1.0), 0.05, 1e-6);
  EXPECT_NEAR(chiSquareUpperTail(11.070498, 5.0), 0.05, 1e-6);
  EXPECT_NEAR(chiSquareUpperTail(18.307038, 10.0), 0.05, 1e-6);
  EXPECT_EQ(chiSquareUpperTail(0.0, 3.0), 1.0);
  EXPECT_THROW((void)chiSquareUpperTail(1.0, 0.0), std::invalid_argument);
}
