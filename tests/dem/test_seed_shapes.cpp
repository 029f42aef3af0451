// Tests of the seed models (dem/SeedShapes) and the random generator
// (dem/Random.hpp).
#include "dem/Random.hpp"
#include "dem/SeedShapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <numbers>
#include <set>
#include <vector>

namespace seeddem::dem {
namespace {

constexpr double kMm = 1e-3;
constexpr std::array<SeedShape, 3> kShapes{SeedShape::HorseTooth, SeedShape::Prism, SeedShape::Spheroid};

// ---------------------------------------------------------------- Rng

TEST(Rng, MatchesReferenceXoshiro256StarStar) {
  // Reference values from an independent (Python) implementation of
  // SplitMix64 seeding + xoshiro256** (Blackman & Vigna).
  Rng a(0);
  EXPECT_EQ(a.next(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(a.next(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(a.next(), 0x1a5f849d4933e6e0ULL);
  Rng b(42);
  EXPECT_EQ(b.next(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(b.next(), 0x6104d9866d113a7eULL);
  Rng c(42);
  EXPECT_DOUBLE_EQ(c.uniform(), 0.08386297105988216);
}

TEST(Rng, DeterministicAndSeedDependent) {
  Rng a(123), b(123), c(124);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    differs = differs || x != c.normal();
  }
  EXPECT_TRUE(differs);
  EXPECT_NE(Rng::mix(1, 0), Rng::mix(1, 1));
  EXPECT_NE(Rng::mix(1, 0), Rng::mix(2, 0));
  EXPECT_EQ(Rng::mix(5, 7), Rng::mix(5, 7));
  Rng copy = a;  // a copy continues the identical stream
  EXPECT_EQ(copy.next(), a.next());
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(2718);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0, sn4 = 0;
  int within1 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    su2 += u * u;
    const double z = rng.normal();
    sn += z;
    sn2 += z * z;
    sn4 += z * z * z * z;
    within1 += std::abs(z) < 1.0;
  }
  // Tolerances: ~5 standard errors.
  EXPECT_NEAR(su / n, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(su2 / n - (su / n) * (su / n), 1.0 / 12, 5 * 0.0745 / std::sqrt(n) / 1.0);
  EXPECT_NEAR(sn / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sn2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sn4 / n, 3.0, 5 * std::sqrt(96.0 / n));  // Var(z^4) = 105 - 9
  EXPECT_NEAR(within1 / double(n), 0.682689, 5 * std::sqrt(0.2166 / n));
  EXPECT_NEAR(Rng(1).normal(10.0, 0.0), 10.0, 0.0);
  // uniformInt: range and rough uniformity.
  std::array<int, 7> counts{};
  for (int i = 0; i < 70000; ++i) {
    const std::uint64_t k = rng.uniformInt(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 5 * std::sqrt(10000 * 6.0 / 7));
}

// ---------------------------------------------------------------- names, sizes

TEST(SeedShapes, NamesRoundTripAndAliases) {
  for (SeedShape s : kShapes) EXPECT_EQ(parseSeedShape(toString(s)), s);
  EXPECT_EQ(toString(SeedShape::HorseTooth), "horse-tooth");
  EXPECT_EQ(toString(SeedShape::Prism), "prism");
  EXPECT_EQ(toString(SeedShape::Spheroid), "spherical");
  for (const char* n : {"horse-tooth", "horse_tooth", "horsetooth"}) EXPECT_EQ(parseSeedShape(n), SeedShape::HorseTooth);
  for (const char* n : {"spherical", "spheroid", "sphere-like"}) EXPECT_EQ(parseSeedShape(n), SeedShape::Spheroid);
  EXPECT_EQ(parseSeedShape("prism"), SeedShape::Prism);
  EXPECT_FALSE(parseSeedShape("pyramid").has_value());
  EXPECT_FALSE(parseSeedShape("").has_value());
  EXPECT_NE(seedShapeNames().find("horse-tooth"), std::string::npos);
}

TEST(SeedShapes, TableOneSizesInMetres) {
  const SeedSizes h = tableOneSizes(SeedShape::HorseTooth);
  EXPECT_EQ(h.shape, SeedShape::HorseTooth);
  EXPECT_DOUBLE_EQ(h.w1, 6.9e-3);
  EXPECT_DOUBLE_EQ(h.w2, 9.5e-3);
  EXPECT_DOUBLE_EQ(h.t1, 5.2e-3);
  EXPECT_DOUBLE_EQ(h.t2, 5.2e-3);
  EXPECT_DOUBLE_EQ(h.h, 13.3e-3);
  const SeedSizes p = tableOneSizes(SeedShape::Prism);
  EXPECT_DOUBLE_EQ(p.w1, 4.8e-3);
  EXPECT_DOUBLE_EQ(p.w2, 8.2e-3);
  EXPECT_DOUBLE_EQ(p.t1, 4.6e-3);
  EXPECT_DOUBLE_EQ(p.t2, 5.6e-3);
  EXPECT_DOUBLE_EQ(p.h, 12.5e-3);
  const SeedSizes s = tableOneSizes(SeedShape::Spheroid);
  EXPECT_DOUBLE_EQ(s.d1, 8.8e-3);
  EXPECT_DOUBLE_EQ(s.d2, 8.6e-3);
  EXPECT_EQ(s.w1, 0.0);
  const auto fits = fittedDistributions(SeedShape::HorseTooth);
  ASSERT_EQ(fits.size(), 2u);
  EXPECT_EQ(fits[1].quantity, "T");
  EXPECT_DOUBLE_EQ(fits[1].mean, 6.34e-3);
  EXPECT_DOUBLE_EQ(fits[1].sd, 0.55e-3);
}

// ---------------------------------------------------------------- clumps

bool anySphereInsideAnother(const ClumpTemplate& t) {
  for (std::size_t i = 0; i < t.spheres.size(); ++i)
    for (std::size_t j = 0; j < t.spheres.size(); ++j)
      if (i != j && (t.spheres[i].center - t.spheres[j].center).norm() + t.spheres[i].radius <=
                        t.spheres[j].radius * (1 + 1e-12))
        return true;
  return false;
}

bool overlapGraphConnected(const ClumpTemplate& t) {
  const std::size_t n = t.spheres.size();
  std::vector<bool> seen(n, false);
  std::vector<std::size_t> stack{0};
  seen[0] = true;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::size_t j = 0; j < n; ++j)
      if (!seen[j] && (t.spheres[i].center - t.spheres[j].center).norm() < t.spheres[i].radius + t.spheres[j].radius) {
        seen[j] = true;
        stack.push_back(j);
      }
  }
  return std::all_of(seen.begin(), seen.end(), [](bool b) { return b; });
}

std::multiset<long> diametersUm(const ClumpTemplate& t) {  // sphere diameters in µm
  std::multiset<long> d;
  for (const SphereSpec& s : t.spheres) d.insert(std::lround(2e6 * s.radius));
  return d;
}

TEST(SeedShapes, TableOneSeedsMatchTargetsAndConstruction) {
  for (SeedShape shape : kShapes) {
    SCOPED_TRACE(std::string(toString(shape)));
    const SeedSizes sz = tableOneSizes(shape);
    const ClumpTemplate t = buildSeed(shape, sz);
    const ShapeReport r = shapeReport(shape, sz, t);
    std::cout << formatShapeReport(r);
    EXPECT_EQ(t.name, toString(shape));
    // The rows are laid out to touch the target box: exact to rounding and
    // the principal-axis accuracy.
    EXPECT_LE(r.max_abs_extent_rel_error, 1e-6);
    EXPECT_GE(r.sphere_count, 3);
    EXPECT_LE(r.sphere_count, 20);
    EXPECT_LE(r.volume_error, 1e-4 * r.volume);
    EXPECT_LT(r.volume, r.envelope_volume);
    EXPECT_GT(r.volume, 0.6 * r.envelope_volume);
    EXPECT_FALSE(anySphereInsideAnother(t));
    EXPECT_TRUE(overlapGraphConnected(t));
    // Body x is the long axis (smallest moment).
    EXPECT_LE(t.unit_inertia[0], t.unit_inertia[1]);
    EXPECT_LE(t.unit_inertia[1], t.unit_inertia[2]);
    EXPECT_NEAR(r.extents[0], shape == SeedShape::Spheroid ? sz.d1 : sz.h, 1e-9);
  }
  // Documented layouts (docs/seeds.md).
  const ClumpTemplate h = buildSeed(SeedShape::HorseTooth, tableOneSizes(SeedShape::HorseTooth));
  EXPECT_EQ(h.spheres.size(), 17u);  // rows of 3, 3, 2 (d = T), 3 (4 mm), 6 (2 mm)
  const auto dh = diametersUm(h);
  EXPECT_EQ(dh.count(5200), 8u);
  EXPECT_EQ(dh.count(4000), 3u);
  EXPECT_EQ(dh.count(2000), 6u);
  const ClumpTemplate p = buildSeed(SeedShape::Prism, tableOneSizes(SeedShape::Prism));
  EXPECT_EQ(p.spheres.size(), 8u);  // rows of 2, 2, 2, 1 and the apex sphere
  const auto dp = diametersUm(p);
  EXPECT_EQ(dp.count(5600), 2u);
  EXPECT_EQ(dp.count(4600), 1u);
  EXPECT_EQ(dp.count(2300), 1u);
  const ClumpTemplate s = buildSeed(SeedShape::Spheroid, tableOneSizes(SeedShape::Spheroid));
  EXPECT_EQ(s.spheres.size(), 3u);
  const auto ds = diametersUm(s);
  EXPECT_EQ(ds.count(8600), 1u);
  EXPECT_EQ(ds.count(std::lround(1e3 * 8.6 * 8.6 / 8.8)), 2u);  // polar curvature D2^2/D1
}

// Peak-to-valley height [m] of the horse-tooth's broad face over the part
// where the ideal seed is flat: the rectangle spanned by the centres of the
// full-thickness spheres (d = T), sampled on a grid. The face height at
// (u, v) is the highest sphere surface above that point along the thickness
// axis (the body axis of smallest extent).
double flatFaceRoughness(const ClumpTemplate& t, double T) {
  std::array<double, 3> ext{};
  for (int k = 0; k < 3; ++k) {
    double lo = 1e300, hi = -1e300;
    for (const auto& sp : t.spheres) {
      lo = std::min(lo, sp.center[k] - sp.radius);
      hi = std::max(hi, sp.center[k] + sp.radius);
    }
    ext[static_cast<std::size_t>(k)] = hi - lo;
  }
  const int ax_t = static_cast<int>(std::min_element(ext.begin(), ext.end()) - ext.begin());
  const int ax_u = (ax_t + 1) % 3, ax_v = (ax_t + 2) % 3;
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (const auto& sp : t.spheres)
    if (std::abs(2.0 * sp.radius - T) < 1e-9) {
      u0 = std::min(u0, sp.center[ax_u]);
      u1 = std::max(u1, sp.center[ax_u]);
      v0 = std::min(v0, sp.center[ax_v]);
      v1 = std::max(v1, sp.center[ax_v]);
    }
  const int n = 200;
  double hmin = 1e300, hmax = -1e300;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double u = u0 + (u1 - u0) * i / n, v = v0 + (v1 - v0) * j / n;
      double h = -1e300;
      for (const auto& sp : t.spheres) {
        const double q = sp.radius * sp.radius - std::pow(u - sp.center[ax_u], 2) - std::pow(v - sp.center[ax_v], 2);
        if (q >= 0.0) h = std::max(h, sp.center[ax_t] + std::sqrt(q));
      }
      hmin = std::min(hmin, h);
      hmax = std::max(hmax, h);
    }
  return hmax - hmin;
}

// The row layout as it was written before ClumpResolution existed (commit
// bf43f6b), kept here as the reference: the default resolution must build
// exactly these spheres, in this order, so that every earlier run record is
// a default-resolution run.
std::vector<SphereSpec> referenceRows(SeedShape shape, const SeedSizes& s) {
  std::vector<SphereSpec> out;
  auto row = [&](double z, double w, double d) {
    const double span = w - d;
    if (span < 0.05 * w) {
      out.push_back({Vec3(0.0, 0.0, z), 0.5 * d});
      return;
    }
    const int n = static_cast<int>(std::ceil(span / (0.6 * d) - 1e-12)) + 1;
    for (int i = 0; i < n; ++i) out.push_back({Vec3(-0.5 * span + span * i / (n - 1), 0.0, z), 0.5 * d});
  };
  if (shape == SeedShape::HorseTooth) {
    const double T = s.t2;
    const std::array<double, 5> d{T, T, T, 4.0 / 5.2 * T, 2.0 / 5.2 * T};
    const double z0 = 0.5 * d[0], z4 = s.h - 0.5 * d[4];
    for (int k = 0; k < 5; ++k) {
      const double f = k / 4.0;
      row(z0 + f * (z4 - z0), s.w2 + (s.w1 - s.w2) * f, d[static_cast<std::size_t>(k)]);
    }
  } else {
    const double d_apex = 0.5 * s.t1;
    const double z0 = 0.5 * s.t2, z_apex = s.h - 0.5 * d_apex;
    for (int k = 0; k < 4; ++k) {
      const double f = k / 3.0;
      row(z0 + (z_apex - z0) * k / 4.0, s.w2 + (s.w1 - s.w2) * f, s.t2 + (s.t1 - s.t2) * f);
    }
    out.push_back({Vec3(0.0, 0.0, z_apex), 0.5 * d_apex});
  }
  return out;
}

TEST(SeedShapes, DefaultResolutionIsTheEarlierLayoutExactly) {
  Rng rng(7);
  for (SeedShape shape : {SeedShape::HorseTooth, SeedShape::Prism}) {
    for (int k = 0; k < 50; ++k) {
      const SeedSizes sz = k == 0 ? tableOneSizes(shape) : sampleSizes(shape, rng);
      const ClumpTemplate ref = ClumpTemplate::fromSpheres("ref", referenceRows(shape, sz));
      const ClumpTemplate got = buildSeed(shape, sz, "ref");
      ASSERT_EQ(got.spheres.size(), ref.spheres.size());
      for (std::size_t i = 0; i < ref.spheres.size(); ++i) {
        EXPECT_EQ(got.spheres[i].center, ref.spheres[i].center) << toString(shape) << " draw " << k << " sphere " << i;
        EXPECT_EQ(got.spheres[i].radius, ref.spheres[i].radius);
      }
      EXPECT_EQ(got.input_centroid, ref.input_centroid);
      EXPECT_EQ(got.unit_inertia, ref.unit_inertia);
    }
  }
}

TEST(SeedShapes, FinerClumpResolutionKeepsTheBoxAndFlattensTheFace) {
  const std::array<ClumpResolution, 3> levels{{{}, {0.4, 1}, {0.3, 2}}};
  for (SeedShape shape : {SeedShape::HorseTooth, SeedShape::Prism}) {
    SCOPED_TRACE(std::string(toString(shape)));
    const SeedSizes sz = tableOneSizes(shape);
    double last_volume = 0.0, last_roughness = 1e300;
    std::size_t last_count = 0;
    for (const ClumpResolution& res : levels) {
      SCOPED_TRACE("row_spacing " + std::to_string(res.row_spacing) + ", extra rows " + std::to_string(res.extra_rows));
      const ClumpTemplate t = buildSeed(shape, sz, {}, res);
      const ShapeReport r = shapeReport(shape, sz, t);
      EXPECT_LE(r.max_abs_extent_rel_error, 1e-6);  // same bounding box
      EXPECT_FALSE(anySphereInsideAnother(t));
      EXPECT_TRUE(overlapGraphConnected(t));
      EXPECT_GT(t.spheres.size(), last_count);      // finer = more spheres
      EXPECT_GT(r.volume, last_volume);             // valleys filled
      EXPECT_LT(r.volume, r.envelope_volume);
      last_count = t.spheres.size();
      last_volume = r.volume;
      if (shape == SeedShape::HorseTooth) {
        const double rough = flatFaceRoughness(t, sz.t2);
        std::cout << toString(shape) << " row_spacing " << res.row_spacing << " extra_rows " << res.extra_rows << ": "
                  << t.spheres.size() << " spheres, flat-face peak-to-valley " << rough * 1e3 << " mm, volume "
                  << r.volume * 1e9 << " mm^3\n";
        EXPECT_LT(rough, 0.6 * last_roughness);  // each level at least 40 % smoother
        // Never deeper than the centre of a cell of four spheres spaced
        // (row_spacing d) across and (row pitch) along.
        const double r0 = 0.5 * sz.t2, a = res.row_spacing * sz.t2;
        const double pitch = (sz.h - 0.5 * sz.t2 - 0.5 * 2.0 / 5.2 * sz.t2) / (4.0 * (res.extra_rows + 1));
        EXPECT_LE(rough, r0 - std::sqrt(r0 * r0 - 0.25 * a * a - 0.25 * pitch * pitch) + 1e-9);
        last_roughness = rough;
      }
    }
  }
  EXPECT_DOUBLE_EQ(rowValleyDepth(0.6), 0.2);
  EXPECT_THROW(buildSeed(SeedShape::Prism, tableOneSizes(SeedShape::Prism), {}, {0.05, 0}), InputError);
  EXPECT_THROW(buildSeed(SeedShape::Prism, tableOneSizes(SeedShape::Prism), {}, {1.5, 0}), InputError);
  EXPECT_THROW(buildSeed(SeedShape::Prism, tableOneSizes(SeedShape::Prism), {}, {0.6, -1}), InputError);
  EXPECT_THROW(buildSeed(SeedShape::Prism, tableOneSizes(SeedShape::Prism), {}, {0.6, 9}), InputError);
}

TEST(SeedShapes, SpheroidVariants) {
  SeedSizes sz = tableOneSizes(SeedShape::Spheroid);
  sz.d1 = 8.0 * kMm;  // oblate: centre + ring of four
  sz.d2 = 9.6 * kMm;
  const ClumpTemplate ob = buildSeed(SeedShape::Spheroid, sz);
  EXPECT_EQ(ob.spheres.size(), 5u);
  EXPECT_LE(shapeReport(SeedShape::Spheroid, sz, ob).max_abs_extent_rel_error, 1e-6);
  sz.d1 = 8.70 * kMm;  // |D1 - D2| <= 1 %: one sphere of the mean diameter
  sz.d2 = 8.65 * kMm;
  const ClumpTemplate one = buildSeed(SeedShape::Spheroid, sz);
  ASSERT_EQ(one.spheres.size(), 1u);
  EXPECT_DOUBLE_EQ(2 * one.spheres[0].radius, 0.5 * (8.70 + 8.65) * kMm);
  EXPECT_LE(shapeReport(SeedShape::Spheroid, sz, one).max_abs_extent_rel_error, 0.005);
}

TEST(SeedShapes, VolumeMatchesIndependentColumnIntegration) {
  // Midpoint rule over x-y columns with the exact union of z-chords per
  // column (independent of the slice/Green's-theorem integration).
  for (SeedShape shape : kShapes) {
    SCOPED_TRACE(std::string(toString(shape)));
    const ClumpTemplate t = buildSeed(shape, tableOneSizes(shape));
    const int n = 400;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& p : t.spheres) {
      x0 = std::min(x0, p.center.x() - p.radius);
      x1 = std::max(x1, p.center.x() + p.radius);
      y0 = std::min(y0, p.center.y() - p.radius);
      y1 = std::max(y1, p.center.y() + p.radius);
    }
    const double hx = (x1 - x0) / n, hy = (y1 - y0) / n;
    double V = 0;
    std::vector<std::pair<double, double>> iv;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double x = x0 + (i + 0.5) * hx, y = y0 + (j + 0.5) * hy;
        iv.clear();
        for (const auto& p : t.spheres) {
          const double r2 = p.radius * p.radius - (x - p.center.x()) * (x - p.center.x()) -
                            (y - p.center.y()) * (y - p.center.y());
          if (r2 > 0) iv.push_back({p.center.z() - std::sqrt(r2), p.center.z() + std::sqrt(r2)});
        }
        if (iv.empty()) continue;
        std::sort(iv.begin(), iv.end());
        double a = iv[0].first, b = iv[0].second;
        for (std::size_t k = 1; k < iv.size(); ++k) {
          if (iv[k].first > b) {
            V += hx * hy * (b - a);
            a = iv[k].first;
            b = iv[k].second;
          } else {
            b = std::max(b, iv[k].second);
          }
        }
        V += hx * hy * (b - a);
      }
    EXPECT_NEAR(t.volume, V, 2e-4 * V);
  }
}

TEST(SeedShapes, InvalidSizesThrow) {
  SeedSizes h = tableOneSizes(SeedShape::HorseTooth);
  EXPECT_THROW(buildSeed(SeedShape::Prism, h), InputError);  // shape mismatch
  SeedSizes bad = h;
  bad.t1 = 5.0 * kMm;  // horse-tooth has one thickness
  EXPECT_THROW(buildSeed(SeedShape::HorseTooth, bad), InputError);
  bad = h;
  bad.w1 = -1.0;
  EXPECT_THROW(buildSeed(SeedShape::HorseTooth, bad), InputError);
  bad = h;
  bad.h = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(buildSeed(SeedShape::HorseTooth, bad), InputError);
  bad = h;
  bad.h = 4.0 * kMm;  // shorter than thick
  EXPECT_THROW(buildSeed(SeedShape::HorseTooth, bad), InputError);
  SeedSizes p = tableOneSizes(SeedShape::Prism);
  p.t2 = 0.0;
  EXPECT_THROW(buildSeed(SeedShape::Prism, p), InputError);
  SeedSizes s = tableOneSizes(SeedShape::Spheroid);
  s.d2 = std::numeric_limits<double>::infinity();
  EXPECT_THROW(buildSeed(SeedShape::Spheroid, s), InputError);
  try {
    bad = h;
    bad.w2 = 0.0;
    buildSeed(SeedShape::HorseTooth, bad);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("W2"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- sampling

TEST(SeedShapes, SamplingIsDeterministicPerSeed) {
  for (SeedShape shape : kShapes) {
    Rng a(11), b(11), c(12);
    bool differs = false;
    for (int i = 0; i < 20; ++i) {
      const SeedSizes x = sampleSizes(shape, a), y = sampleSizes(shape, b), z = sampleSizes(shape, c);
      EXPECT_EQ(x.w1, y.w1);
      EXPECT_EQ(x.w2, y.w2);
      EXPECT_EQ(x.t1, y.t1);
      EXPECT_EQ(x.t2, y.t2);
      EXPECT_EQ(x.h, y.h);
      EXPECT_EQ(x.d1, y.d1);
      EXPECT_EQ(x.d2, y.d2);
      differs = differs || x.w2 != z.w2 || x.d1 != z.d1;
    }
    EXPECT_TRUE(differs) << toString(shape);
  }
}

TEST(SeedShapes, SampledFactorsFollowTheFittedNormals) {
  const int n = 2000;
  for (SeedShape shape : kShapes) {
    SCOPED_TRACE(std::string(toString(shape)));
    const SeedSizes t1 = tableOneSizes(shape);
    const auto fits = fittedDistributions(shape);
    Rng rng(31415);
    std::array<double, 2> sum{}, sum2{};
    for (int i = 0; i < n; ++i) {
      const SeedSizes s = sampleSizes(shape, rng);
      EXPECT_EQ(s.shape, shape);
      std::array<double, 2> f{};
      if (shape == SeedShape::Spheroid) {
        f = {s.d1 / t1.d1, s.d2 / t1.d2};
      } else {
        f = {s.w2 / t1.w2, s.t2 / t1.t2};
        // Unfitted sizes follow the fitted factor of the same end/direction.
        EXPECT_NEAR(s.w1 / t1.w1, f[0], 1e-12);
        EXPECT_NEAR(s.t1 / t1.t1, f[1], 1e-12);
        EXPECT_EQ(s.h, t1.h);
      }
      for (int k = 0; k < 2; ++k) {
        const double x = f[k] * fits[k].mean;  // the fitted quantity X = s mu
        EXPECT_GE(x, fits[k].mean - 3 * fits[k].sd * (1 + 1e-12));
        EXPECT_LE(x, fits[k].mean + 3 * fits[k].sd * (1 + 1e-12));
        sum[k] += x;
        sum2[k] += x * x;
      }
    }
    for (int k = 0; k < 2; ++k) {
      const double mean = sum[k] / n, sd = std::sqrt(sum2[k] / n - mean * mean);
      const double mu = fits[k].mean, sigma = fits[k].sd;
      // ~4 standard errors; the +-3 sigma clamp lowers sd by only 0.3 %.
      EXPECT_NEAR(mean, mu, 4 * sigma / std::sqrt(n)) << fits[k].quantity;
      EXPECT_NEAR(sd, sigma, 4 * sigma / std::sqrt(2.0 * n) + 0.005 * sigma) << fits[k].quantity;
    }
  }
}

TEST(SeedShapes, ThousandSampledSeedsAreOnTarget) {
  // The 43:12:10 mix of the paper's mixed tests; this is also the timing
  // quoted in docs/seeds.md.
  Rng rng(958);
  std::vector<std::pair<SeedShape, SeedSizes>> sizes;
  for (int i = 0; i < 1000; ++i) {
    const int k = i % 65;
    const SeedShape shape = k < 43 ? SeedShape::HorseTooth : k < 55 ? SeedShape::Prism : SeedShape::Spheroid;
    sizes.emplace_back(shape, sampleSizes(shape, rng));
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ClumpTemplate> clumps;
  clumps.reserve(sizes.size());
  for (const auto& [shape, s] : sizes) clumps.push_back(buildSeed(shape, s));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::size_t spheres = 0, max_spheres = 0;
  double worst_extent = 0, worst_volume = 0;
  for (std::size_t i = 0; i < clumps.size(); ++i) {
    const ShapeReport r = shapeReport(sizes[i].first, sizes[i].second, clumps[i]);
    spheres += clumps[i].spheres.size();
    max_spheres = std::max(max_spheres, clumps[i].spheres.size());
    worst_extent = std::max(worst_extent, r.max_abs_extent_rel_error);
    worst_volume = std::max(worst_volume, r.volume_error / r.volume);
    EXPECT_FALSE(anySphereInsideAnother(clumps[i])) << i;
  }
  std::cout << "1000 sampled seeds (43:12:10): " << seconds << " s, " << spheres / 1000.0
            << " spheres per seed on average (max " << max_spheres << "), worst bounding-box deviation "
            << 100 * worst_extent << " %, worst volume error estimate " << worst_volume << "\n";
  // A row collapses to one sphere only when that costs < 5 % of its width.
  EXPECT_LE(worst_extent, 0.05);
  EXPECT_LE(worst_volume, 1e-4);
  // 8-20 spheres for almost all seeds; thin, wide horse-tooth samples (T at
  // -3 sd, W2 at +3 sd) need up to 24 (docs/seeds.md).
  EXPECT_LE(max_spheres, 24u);
  EXPECT_LE(spheres, 15u * 1000u);
  // The requirement is "well under 1 s" optimised on one core: the time is
  // printed above, not asserted (no test depends on a wall-clock threshold).
}

}  // namespace
}  // namespace seeddem::dem
