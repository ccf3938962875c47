// SPDX-License-Identifier: Apache-2.0
#include "engine/geometry/predicates.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "engine/util/parallel.h"

namespace xmpvo {
namespace {

__extension__ typedef __int128 Int;

int Sign(Int v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

// Independent references on integer coordinates (exact in __int128 while the differences
// stay below 2^31 in 3D, 2^58 in 2D).
int ReferenceOrient3d(const int64_t* a, const int64_t* b, const int64_t* c, const int64_t* d) {
  Int u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = Int(b[k]) - a[k];
    v[k] = Int(c[k]) - a[k];
    w[k] = Int(d[k]) - a[k];
  }
  return Sign(u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) +
              u[2] * (v[0] * w[1] - v[1] * w[0]));
}

int ReferenceOrient2d(const int64_t* a, const int64_t* b, const int64_t* c) {
  return Sign((Int(b[0]) - a[0]) * (Int(c[1]) - a[1]) - (Int(b[1]) - a[1]) * (Int(c[0]) - a[0]));
}

// A minimal signed big integer (sign and 32-bit limbs), enough to evaluate a 3x3
// determinant of arbitrary doubles exactly once they are scaled to integers.
struct BigInt {
  int sign = 0;                 // -1, 0, +1
  std::vector<uint32_t> limbs;  // magnitude, least significant first

  static BigInt FromDouble(double v, int shift) {  // v * 2^shift, which must be an integer
    BigInt r;
    if (v == 0) return r;
    int exp = 0;
    const double m = std::frexp(std::fabs(v), &exp);  // |v| = m * 2^exp, m in [0.5, 1)
    uint64_t mant = uint64_t(std::ldexp(m, 53));
    int bits = exp - 53 + shift;
    EXPECT_GE(bits, 0) << "shift too small for " << v;
    r.sign = v < 0 ? -1 : 1;
    r.limbs.assign(size_t(bits / 32) + 3, 0);
    const int word = bits / 32, off = bits % 32;
    r.limbs[size_t(word)] = uint32_t(mant << off);
    for (int k = 1; k < 3; ++k) {
      if (32 * k - off < 64) r.limbs[size_t(word + k)] = uint32_t(mant >> (32 * k - off));
    }
    r.Trim();
    return r;
  }
  void Trim() {
    while (!limbs.empty() && limbs.back() == 0) limbs.pop_back();
    if (limbs.empty()) sign = 0;
  }
  static int CompareMagnitude(const BigInt& a, const BigInt& b) {
    if (a.limbs.size() != b.limbs.size()) return a.limbs.size() < b.limbs.size() ? -1 : 1;
    for (size_t i = a.limbs.size(); i-- > 0;)
      if (a.limbs[i] != b.limbs[i]) return a.limbs[i] < b.limbs[i] ? -1 : 1;
    return 0;
  }
  friend BigInt operator+(const BigInt& a, const BigInt& b) {
    if (a.sign == 0) return b;
    if (b.sign == 0) return a;
    BigInt r;
    if (a.sign == b.sign) {
      r.sign = a.sign;
      r.limbs.resize(std::max(a.limbs.size(), b.limbs.size()) + 1, 0);
      uint64_t carry = 0;
      for (size_t i = 0; i < r.limbs.size(); ++i) {
        uint64_t t = carry;
        if (i < a.limbs.size()) t += a.limbs[i];
        if (i < b.limbs.size()) t += b.limbs[i];
        r.limbs[i] = uint32_t(t);
        carry = t >> 32;
      }
    } else {
      const int c = CompareMagnitude(a, b);
      if (c == 0) return r;
      const BigInt& hi = c > 0 ? a : b;
      const BigInt& lo = c > 0 ? b : a;
      r.sign = hi.sign;
      r.limbs.resize(hi.limbs.size(), 0);
      int64_t borrow = 0;
      for (size_t i = 0; i < hi.limbs.size(); ++i) {
        int64_t t =
            int64_t(hi.limbs[i]) - borrow - (i < lo.limbs.size() ? int64_t(lo.limbs[i]) : 0);
        borrow = t < 0;
        r.limbs[i] = uint32_t(t + (borrow << 32));
      }
    }
    r.Trim();
    return r;
  }
  friend BigInt operator-(const BigInt& a, const BigInt& b) {
    BigInt nb = b;
    nb.sign = -nb.sign;
    return a + nb;
  }
  friend BigInt operator*(const BigInt& a, const BigInt& b) {
    BigInt r;
    if (a.sign == 0 || b.sign == 0) return r;
    r.sign = a.sign * b.sign;
    r.limbs.assign(a.limbs.size() + b.limbs.size(), 0);
    for (size_t i = 0; i < a.limbs.size(); ++i) {
      uint64_t carry = 0;
      for (size_t j = 0; j < b.limbs.size(); ++j) {
        const uint64_t t = uint64_t(a.limbs[i]) * b.limbs[j] + r.limbs[i + j] + carry;
        r.limbs[i + j] = uint32_t(t);
        carry = t >> 32;
      }
      r.limbs[i + b.limbs.size()] = uint32_t(carry);
    }
    r.Trim();
    return r;
  }
};

int BigOrient3d(const double* a, const double* b, const double* c, const double* d) {
  constexpr int kShift = 1100;  // makes every double >= 2^-1074 an integer
  BigInt u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    const BigInt ak = BigInt::FromDouble(a[k], kShift);
    u[k] = BigInt::FromDouble(b[k], kShift) - ak;
    v[k] = BigInt::FromDouble(c[k], kShift) - ak;
    w[k] = BigInt::FromDouble(d[k], kShift) - ak;
  }
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) +
          u[2] * (v[0] * w[1] - v[1] * w[0]))
      .sign;
}

// Orient3d must be invariant under even permutations and flip under odd ones.
void ExpectPermutationConsistent(const double* a, const double* b, const double* c, const double* d,
                                 int expected) {
  EXPECT_EQ(Orient3d(a, b, c, d), expected);
  EXPECT_EQ(Orient3d(b, a, c, d), -expected);
  EXPECT_EQ(Orient3d(a, b, d, c), -expected);
  EXPECT_EQ(Orient3d(b, c, a, d), expected);
  EXPECT_EQ(Orient3d(d, a, c, b), expected);  // (a b)(b d) ... two swaps
  EXPECT_EQ(Orient3d(d, b, c, a), -expected);
}

TEST(PredicatesTest, Orient3dBasicOrientation) {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  EXPECT_EQ(Orient3d(o, x, y, z), 1);
  EXPECT_EQ(Orient3d(o, y, x, z), -1);
  const double below[3] = {0.3, 0.3, -1e-300};
  EXPECT_EQ(Orient3d(o, x, y, below), -1);
  const double in_plane[3] = {5, -7, 0};
  EXPECT_EQ(Orient3d(o, x, y, in_plane), 0);
  EXPECT_EQ(Orient3d(o, o, y, z), 0);  // repeated point
}

TEST(PredicatesTest, Orient2dBasicOrientation) {
  const double a[2] = {0, 0}, b[2] = {1, 0}, c[2] = {0, 1}, d[2] = {2, 0};
  EXPECT_EQ(Orient2d(a, b, c), 1);
  EXPECT_EQ(Orient2d(a, c, b), -1);
  EXPECT_EQ(Orient2d(a, b, d), 0);
}

// Random integer points, many of them exactly coplanar or one unit off a plane, with
// coordinates up to 2^29 (the float determinant is far from exact there).
TEST(PredicatesTest, Orient3dMatchesIntegerReferenceNearDegenerate) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<int64_t> big(-(int64_t(1) << 29), int64_t(1) << 29);
  std::uniform_int_distribution<int64_t> small(-40, 40);
  std::uniform_int_distribution<int> kind(0, 3);
  ResetPredicateStats();
  int zeros = 0, counted = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    int64_t p[4][3];
    for (int k = 0; k < 3; ++k) p[0][k] = big(rng);
    const int mode = kind(rng);
    for (int i = 1; i < 3; ++i)
      for (int k = 0; k < 3; ++k) p[i][k] = mode == 0 ? big(rng) : p[0][k] + small(rng) * 1000;
    if (mode == 0) {
      for (int k = 0; k < 3; ++k) p[3][k] = big(rng);
    } else {
      // d = a + s (b - a) + t (c - a) lies on the plane exactly; then maybe nudge it.
      const int64_t s = small(rng), t = small(rng);
      for (int k = 0; k < 3; ++k)
        p[3][k] = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
      if (mode == 2) p[3][iter % 3] += (iter & 4) ? 1 : -1;
    }
    bool in_range = true;
    for (auto& q : p)
      for (int64_t x : q) in_range = in_range && std::llabs(x) < (int64_t(1) << 30);
    if (!in_range) continue;
    double d[4][3];
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k) d[i][k] = double(p[i][k]);
    const int expected = ReferenceOrient3d(p[0], p[1], p[2], p[3]);
    zeros += expected == 0;
    ++counted;
    ASSERT_EQ(Orient3d(d[0], d[1], d[2], d[3]), expected) << "iteration " << iter;
    if (iter % 16 == 0) {  // checks the big-integer reference used below
      ASSERT_EQ(BigOrient3d(d[0], d[1], d[2], d[3]), expected) << "iteration " << iter;
    }
    ExpectPermutationConsistent(d[0], d[1], d[2], d[3], expected);
  }
  EXPECT_GT(zeros, 1000);
  EXPECT_GT(counted, 15000);
  EXPECT_GT(GetPredicateStats().orient3d_exact, 5000u);
}

// Small integer coordinates (the builtin scenes' grids, near the 2^15 limit of the fast
// exact path and just past it): coplanar, nearly coplanar and general sets.
TEST(PredicatesTest, Orient3dSmallIntegerGridsMatchReference) {
  std::mt19937_64 rng(777);
  for (int64_t limit : {int64_t(50), int64_t(32767), int64_t(40000)}) {
    std::uniform_int_distribution<int64_t> coord(-limit, limit);
    std::uniform_int_distribution<int64_t> step(-3, 3);
    int zeros = 0;
    for (int iter = 0; iter < 20000; ++iter) {
      int64_t p[4][3];
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) p[i][k] = coord(rng);
      const int64_t s = step(rng), t = step(rng);
      for (int k = 0; k < 3; ++k)
        p[3][k] = iter % 3 == 0 ? coord(rng)
                                : p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
      if (iter % 3 == 2) p[3][iter % 2] += 1;
      double d[4][3];
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) d[i][k] = double(p[i][k]);
      const int expected = BigOrient3d(d[0], d[1], d[2], d[3]);
      zeros += expected == 0;
      ASSERT_EQ(Orient3d(d[0], d[1], d[2], d[3]), expected)
          << "limit " << limit << " iter " << iter;
    }
    EXPECT_GT(zeros, 3000) << limit;
  }
}

// Small-integer faces seen from points off the grid (the shortcut for a, b, c integers below
// 2^15): points exactly in the face's plane (dyadic combinations of its edges), one ulp off
// it, far off, and tiny or huge; every sign against the big-integer reference.
TEST(PredicatesTest, Orient3dSmallIntegerFaceFromOffGridPointsMatchesReference) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int zeros = 0, nonzeros = 0;
  for (int64_t limit : {int64_t(3), int64_t(100), int64_t(32767)}) {
    std::uniform_int_distribution<int64_t> coord(-limit, limit);
    std::uniform_int_distribution<int> frac(-4096, 4096);
    for (int iter = 0; iter < 20000; ++iter) {
      double p[4][3];
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) p[i][k] = double(coord(rng));
      const double s = frac(rng) / 1024.0, t = frac(rng) / 1024.0;
      for (int k = 0; k < 3; ++k)  // exact: below 2^30 with 10 fraction bits
        p[3][k] = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
      switch (iter % 5) {
        case 0: break;  // in the plane
        case 1:  // (from 0 to 2^-200, not to a subnormal: outside the exact domain)
        case 2: {
          double& x = p[3][iter % 3];
          x = x == 0 ? std::ldexp(iter % 5 == 1 ? 1.0 : -1.0, -200)
                     : std::nextafter(x, iter % 5 == 1 ? INFINITY : -INFINITY);
          break;
        }
        case 3:
          for (double& x : p[3]) x = unit(rng) * std::ldexp(1.0, int(iter % 200) - 100);
          break;
        default:
          for (double& x : p[3]) x = unit(rng) * double(limit);
      }
      const int expected = BigOrient3d(p[0], p[1], p[2], p[3]);
      zeros += expected == 0;
      nonzeros += expected != 0;
      ASSERT_EQ(Orient3d(p[0], p[1], p[2], p[3]), expected) << "limit " << limit << " iter " << iter;
      ASSERT_EQ(Orient3d(p[1], p[0], p[2], p[3]), -expected) << "limit " << limit << " iter " << iter;
      // The point first (the boundary phase's cone tests): an odd permutation.
      ASSERT_EQ(Orient3d(p[3], p[0], p[1], p[2]), -expected) << "limit " << limit << " iter " << iter;
      ASSERT_EQ(Orient3d(p[3], p[1], p[0], p[2]), expected) << "limit " << limit << " iter " << iter;
    }
  }
  EXPECT_GT(zeros, 10000);
  EXPECT_GT(nonzeros, 30000);
}

// Points near 1e6 in steps of 2^-32 (the spacing of doubles there): exactly coplanar sets
// and sets one ulp off the plane.
TEST(PredicatesTest, Orient3dLargeOffsetUlpSteps) {
  const double offset = 1048576.0;  // 2^20, ulp 2^-32
  const double step = std::ldexp(1.0, -32);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int64_t> grid(-(int64_t(1) << 20), int64_t(1) << 20);
  std::uniform_int_distribution<int64_t> coef(-3, 3);
  for (int iter = 0; iter < 5000; ++iter) {
    int64_t p[4][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) p[i][k] = grid(rng);
    const int64_t s = coef(rng), t = coef(rng);
    for (int k = 0; k < 3; ++k)
      p[3][k] = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
    if (iter % 3 != 0) p[3][iter % 3] += (iter & 8) ? 1 : -1;
    bool in_range = true;
    for (int k = 0; k < 3; ++k) in_range = in_range && std::llabs(p[3][k]) < (int64_t(1) << 22);
    if (!in_range) continue;
    double d[4][3];
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k) d[i][k] = offset + double(p[i][k]) * step;  // exact
    ASSERT_EQ(Orient3d(d[0], d[1], d[2], d[3]), ReferenceOrient3d(p[0], p[1], p[2], p[3]))
        << "iteration " << iter;
  }
}

// A point on a plane through large coordinates, moved by one ulp in z: the sign is the sign
// of the step times the plane normal's z component.
TEST(PredicatesTest, Orient3dCoplanarLargeCoordinatesAndNextafter) {
  // Plane z = x + 2y + 1e6 through integer points.
  const double a[3] = {1e6 + 3, 1e6 + 7, 1e6 + 3 + 2 * (1e6 + 7) + 1e6};
  const double b[3] = {1e6 + 11, 1e6 - 5, 1e6 + 11 + 2 * (1e6 - 5) + 1e6};
  const double c[3] = {1e6 - 2, 1e6 + 1, 1e6 - 2 + 2 * (1e6 + 1) + 1e6};
  double d[3] = {1e6 + 1, 1e6 + 2, 1e6 + 1 + 2 * (1e6 + 2) + 1e6};
  ResetPredicateStats();
  EXPECT_EQ(Orient3d(a, b, c, d), 0);
  EXPECT_EQ(Orient3d(d, c, b, a), 0);
  const PredicateStats stats = GetPredicateStats();
  EXPECT_EQ(stats.orient3d_calls, 2u);
  EXPECT_EQ(stats.orient3d_exact, 2u);
  // n_z of (b-a) x (c-a) = (8)(-6) - (-12)(-5) = -108 < 0.
  const double z = d[2];
  d[2] = std::nextafter(z, INFINITY);
  EXPECT_EQ(Orient3d(a, b, c, d), -1);
  d[2] = std::nextafter(z, -INFINITY);
  EXPECT_EQ(Orient3d(a, b, c, d), 1);
}

// Scaling by a power of two changes no sign; exercises the small-determinant path too.
TEST(PredicatesTest, Orient3dScaleInvariance) {
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int64_t> coord(-1000, 1000);
  for (int iter = 0; iter < 2000; ++iter) {
    int64_t p[4][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) p[i][k] = coord(rng);
    for (int k = 0; k < 3; ++k) p[3][k] = p[0][k] + (p[1][k] - p[0][k]) - 2 * (p[2][k] - p[0][k]);
    p[3][iter % 3] += iter % 5 - 2;
    const int expected = ReferenceOrient3d(p[0], p[1], p[2], p[3]);
    for (int e : {-100, -30, 0, 40, 100}) {
      double d[4][3];
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) d[i][k] = std::ldexp(double(p[i][k]), e);
      ASSERT_EQ(Orient3d(d[0], d[1], d[2], d[3]), expected) << iter << " scale 2^" << e;
    }
  }
}

// Random doubles with full mantissas: no integer reference, but the sign must be consistent
// under permutation and match a plain evaluation when that is clearly far from zero.
TEST(PredicatesTest, Orient3dRandomDoublesConsistent) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int iter = 0; iter < 5000; ++iter) {
    double p[4][3];
    for (auto& q : p)
      for (double& x : q) x = u(rng);
    if (iter % 2) {  // nearly coplanar: d close to a + (b-a)/3 + (c-a)/7
      for (int k = 0; k < 3; ++k)
        p[3][k] = p[0][k] + (p[1][k] - p[0][k]) / 3 + (p[2][k] - p[0][k]) / 7;
    }
    const int s = Orient3d(p[0], p[1], p[2], p[3]);
    ExpectPermutationConsistent(p[0], p[1], p[2], p[3], s);
    if (iter % 2 == 0) {
      long double m[3][3];
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) m[r][k] = (long double)p[r + 1][k] - p[0][k];
      const long double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) +
                              m[0][1] * (m[1][2] * m[2][0] - m[1][0] * m[2][2]) +
                              m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
      if (std::fabs((double)det) > 1e-9) {
        EXPECT_EQ(s, det > 0 ? 1 : -1);
      }
    }
  }
}

// Arbitrary doubles of mixed magnitude, so the coordinate differences are not exact:
// points on planes such as x = y or x = -2z (exactly coplanar), nudged by an ulp or not,
// against a big-integer reference.
TEST(PredicatesTest, Orient3dMatchesBigIntegerReferenceMixedMagnitudes) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-60, 60);
  auto value = [&]() { return std::ldexp(unit(rng), exponent(rng)); };
  ResetPredicateStats();
  int zeros = 0, nonzeros = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    double p[4][3];
    const int i0 = iter % 3, i1 = (iter + 1) % 3;
    const double factor = (iter / 3) % 2 ? 1.0 : -2.0;
    for (auto& q : p) {
      for (double& x : q) x = value();
      if (iter % 4 != 3) q[i0] = factor * q[i1];  // every point on the plane x_i0 = f x_i1
    }
    if (iter % 4 == 1) p[iter % 4][iter % 3] = std::nextafter(p[iter % 4][iter % 3], INFINITY);
    if (iter % 4 == 2) p[3][i1] = std::nextafter(p[3][i1], -INFINITY);
    const int expected = BigOrient3d(p[0], p[1], p[2], p[3]);
    zeros += expected == 0;
    nonzeros += expected != 0;
    ASSERT_EQ(Orient3d(p[0], p[1], p[2], p[3]), expected) << "iteration " << iter;
    ASSERT_EQ(Orient3d(p[1], p[0], p[2], p[3]), -expected) << "iteration " << iter;
    ASSERT_EQ(Orient3d(p[3], p[1], p[2], p[0]), -expected) << "iteration " << iter;
  }
  EXPECT_GT(zeros, 500);
  EXPECT_GT(nonzeros, 1000);
  EXPECT_GT(GetPredicateStats().orient3d_exact, 3000u);
}

// d = a + s (b - a) + t (c - a) evaluated in doubles: off the plane only by rounding, so
// the filter fails and the later stages decide.
TEST(PredicatesTest, Orient3dRoundedCoplanarMatchesBigIntegerReference) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  ResetPredicateStats();
  int positive = 0, negative = 0;
  for (int iter = 0; iter < 2000; ++iter) {
    double p[4][3];
    const double scale = std::ldexp(1.0, iter % 7 * 10 - 30);
    for (int i = 0; i < 3; ++i)
      for (double& x : p[i]) x = unit(rng) * scale + (iter % 3 == 0 ? 1e3 * scale : 0);
    const double s = unit(rng), t = unit(rng);
    for (int k = 0; k < 3; ++k)
      p[3][k] = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
    const int expected = BigOrient3d(p[0], p[1], p[2], p[3]);
    positive += expected > 0;
    negative += expected < 0;
    ASSERT_EQ(Orient3d(p[0], p[1], p[2], p[3]), expected) << "iteration " << iter;
    ASSERT_EQ(Orient3d(p[2], p[3], p[0], p[1]), expected) << "iteration " << iter;
  }
  EXPECT_GT(positive, 100);
  EXPECT_GT(negative, 100);
  EXPECT_GT(GetPredicateStats().orient3d_exact, 2000u);
}

// The classic test: a point walking across the line y = x in ulp steps near (0.5, 0.5).
TEST(PredicatesTest, Orient2dNextafterGridNearLine) {
  const double b[2] = {12, 12}, c[2] = {24, 24};
  const int64_t scale_bits = 53;  // coordinates are multiples of 2^-53
  const int64_t bi[2] = {int64_t(12) << scale_bits, int64_t(12) << scale_bits};
  const int64_t ci[2] = {int64_t(24) << scale_bits, int64_t(24) << scale_bits};
  ResetPredicateStats();
  int positive = 0, negative = 0, zero = 0;
  double x = 0.5;
  for (int i = 0; i < 64; ++i, x = std::nextafter(x, 1.0)) {
    double y = 0.5;
    for (int j = 0; j < 64; ++j, y = std::nextafter(y, 1.0)) {
      const double a[2] = {x, y};
      const int64_t ai[2] = {int64_t(std::ldexp(x, 53)), int64_t(std::ldexp(y, 53))};
      const int expected = ReferenceOrient2d(ai, bi, ci);
      ASSERT_EQ(Orient2d(a, b, c), expected) << i << "," << j;
      ASSERT_EQ(Orient2d(b, a, c), -expected);
      ASSERT_EQ(Orient2d(c, a, b), expected);
      positive += expected > 0;
      negative += expected < 0;
      zero += expected == 0;
    }
  }
  EXPECT_GT(positive, 0);
  EXPECT_GT(negative, 0);
  EXPECT_GT(zero, 0);
  EXPECT_GT(GetPredicateStats().orient2d_exact, 0u);
}

TEST(PredicatesTest, Orient2dMatchesIntegerReference) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> big(-(int64_t(1) << 52), int64_t(1) << 52);
  std::uniform_int_distribution<int64_t> small(-9, 9);
  for (int iter = 0; iter < 20000; ++iter) {
    int64_t p[3][2];
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 2; ++k) p[i][k] = big(rng) / (iter % 2 ? 1 : (int64_t(1) << 30));
    const int64_t s = small(rng);
    for (int k = 0; k < 2; ++k) {
      const int64_t dir = (p[1][k] - p[0][k]) / 16;
      p[1][k] = p[0][k] + 16 * dir;
      p[2][k] = p[0][k] + s * dir;
    }
    if (iter % 3 == 0) p[2][iter % 2] += 1;
    bool ok = true;
    for (auto& q : p)
      for (int64_t v : q) ok = ok && std::llabs(v) < (int64_t(1) << 53);
    if (!ok) continue;
    double d[3][2];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 2; ++k) d[i][k] = double(p[i][k]);
    ASSERT_EQ(Orient2d(d[0], d[1], d[2]), ReferenceOrient2d(p[0], p[1], p[2])) << iter;
  }
}

TEST(PredicatesTest, StatsCountFilteredAndExactCalls) {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  const double w[3] = {2, 3, 0};
  ResetPredicateStats();
  Orient3d(o, x, y, z);
  EXPECT_EQ(GetPredicateStats().orient3d_calls, 1u);
  EXPECT_EQ(GetPredicateStats().orient3d_exact, 0u);
  Orient3d(o, x, y, w);
  EXPECT_EQ(GetPredicateStats().orient3d_calls, 2u);
  EXPECT_EQ(GetPredicateStats().orient3d_exact, 1u);
  Orient2d(o, x, w);  // (0,0), (1,0), (2,3): filtered
  Orient2d(o, x, x);  // degenerate: exact
  EXPECT_EQ(GetPredicateStats().orient2d_calls, 2u);
  EXPECT_EQ(GetPredicateStats().orient2d_exact, 1u);
  ResetPredicateStats();
  EXPECT_EQ(GetPredicateStats().orient3d_calls, 0u);
}

TEST(PredicatesTest, StatsAggregateAcrossThreads) {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, w[3] = {2, 3, 0};
  ResetPredicateStats();
  int sum = 0;
  std::atomic<int> zeros{0};
  ParallelFor<int>(0, 100000, 256, [&](int i) {
    if (Orient3d(o, x, y, w) == 0 && (i & 1) == 0) zeros.fetch_add(1, std::memory_order_relaxed);
  });
  sum = zeros.load();
  EXPECT_EQ(sum, 50000);
  const PredicateStats stats = GetPredicateStats();
  EXPECT_EQ(stats.orient3d_calls, 100000u);
  EXPECT_EQ(stats.orient3d_exact, 100000u);
}

// A lower bound never above the true distance (long double reference), close to it for
// well-shaped triangles, 0 for coplanar points; moving d by less keeps Orient3d's sign.
TEST(PredicatesTest, PlaneDistanceLowerBoundIsSafeAndTight) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int i = 0; i < 20000; ++i) {
    double p[4][3];
    for (auto& q : p)
      for (double& x : q) x = u(rng) + 1000;  // offset: the differences round
    if (i % 4 == 0) p[3][2] = p[0][2], p[3][0] = p[0][0], p[3][1] = p[0][1] + 1e-13 * u(rng);
    const double lb = PlaneDistanceLowerBound(p[0], p[1], p[2], p[3]);
    long double uv[3], w[3], n[3];
    for (int k = 0; k < 3; ++k) {
      uv[k] = (long double)p[1][k] - p[0][k];
      w[k] = (long double)p[2][k] - p[0][k];
    }
    n[0] = uv[1] * w[2] - uv[2] * w[1];
    n[1] = uv[2] * w[0] - uv[0] * w[2];
    n[2] = uv[0] * w[1] - uv[1] * w[0];
    long double dot = 0, nn = 0;
    for (int k = 0; k < 3; ++k) {
      dot += n[k] * ((long double)p[3][k] - p[0][k]);
      nn += n[k] * n[k];
    }
    const long double dist = std::fabs(dot) / std::sqrt(nn);
    ASSERT_LE((long double)lb, dist * (1 + 1e-15L)) << i;
    if (dist > 1e-6) {
      EXPECT_GE(lb, 0.999 * double(dist)) << i;
    }
    if (lb > 1e-9) {
      // A point 0.99 lb towards the plane (the gap far above the coordinates' rounding) is
      // still on the same side.
      const int side = Orient3d(p[0], p[1], p[2], p[3]);
      double moved[3];
      for (int k = 0; k < 3; ++k)
        moved[k] = p[3][k] - double(side * n[k] / std::sqrt(nn)) * lb * 0.99;
      EXPECT_EQ(Orient3d(p[0], p[1], p[2], moved), side) << i;
    }
  }
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, in_plane[3] = {5, -7, 0};
  EXPECT_EQ(PlaneDistanceLowerBound(o, x, y, in_plane), 0);
  const double above[3] = {0.2, 0.3, 2};
  EXPECT_NEAR(PlaneDistanceLowerBound(o, x, y, above), 2, 1e-9);
}

}  // namespace
}  // namespace xmpvo

namespace xmpvo {
namespace {

// The exact sign of FilterFaceSides' det_k, from Orient3d with the origin as first point:
// det0 = [q1 q2 q3], det1 = -[q0 q2 q3], det2 = [q0 q1 q3], det3 = -[q0 q1 q2].
int FaceDetSign(const double (*q)[3], int k) {
  static constexpr int kRows[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  const double origin[3] = {0, 0, 0};
  const int s = Orient3d(origin, q[kRows[k][0]], q[kRows[k][1]], q[kRows[k][2]]);
  return k % 2 ? -s : s;
}

// Every sign the batch filter decides is the exact one, on random, nearly coplanar and
// tiny (underflowing) inputs; undecided lanes are what Orient3d then settles.
TEST(FilterFaceSides, DecidedSignsAreExactAndTinyDeterminantsAreLeftUndecided) {
  std::mt19937 rng(1919);
  std::uniform_real_distribution<double> u(-1, 1);
  uint64_t decided = 0, undecided = 0;
  for (int round = 0; round < 300; ++round) {
    FaceSideBatch b;
    double v[kFaceSideLanes][4][3], eye[kFaceSideLanes][3];
    // 0 random, 1 eye near a face plane, 2 tiny: determinants near 2^-990, where the
    // relative bound alone would be wrong (underflow); the guard must leave them undecided.
    const int kind = round % 3;
    const double scale = kind == 2 ? std::ldexp(1.0, -330) : 1.0;
    for (int l = 0; l < kFaceSideLanes; ++l) {
      for (auto& p : v[l])
        for (double& x : p) x = u(rng) * scale;
      for (double& x : eye[l]) x = u(rng) * scale;
      if (kind == 1) {
        const double s = u(rng), t = u(rng);
        for (int k = 0; k < 3; ++k)
          eye[l][k] = v[l][1][k] + s * (v[l][2][k] - v[l][1][k]) + t * (v[l][3][k] - v[l][1][k]);
      }
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) b.q[i][k][l] = v[l][i][k] - eye[l][k];
    }
    FilterFaceSides(b);
    for (int l = 0; l < kFaceSideLanes; ++l)
      for (int k = 0; k < 4; ++k) {
        const int64_t bits = b.bits[l];
        const bool pos = bits >> k & 1, neg = bits >> (4 + k) & 1, unsure = bits >> (8 + k) & 1;
        ASSERT_EQ(int(pos) + int(neg) + int(unsure), 1) << round << " " << l << " " << k;
        if (unsure) {
          ++undecided;
          continue;
        }
        ++decided;
        ASSERT_NE(kind, 2) << "decided a determinant of magnitude ~2^-990, lane " << l;
        // The filter decides the determinant of the rounded q's: compare with theirs.
        double q[4][3];
        for (int i = 0; i < 4; ++i)
          for (int c = 0; c < 3; ++c) q[i][c] = b.q[i][c][l];
        ASSERT_EQ(pos ? 1 : -1, FaceDetSign(q, k)) << round << " " << l << " " << k;
      }
  }
  EXPECT_GT(decided, 5000u);
  EXPECT_GT(undecided, 1000u);
}

// FilterFaceSlack: FilterFaceSides' bits, and per face a slack below the exact
// determinant's magnitude, such that the eye moved 0.99 slack / PlaneNormalUpperBound
// straight towards the face's plane (the fastest way to flip it) keeps the side.
TEST(FilterFaceSlack, SlackIsBelowTheExactDeterminantAndKeepsTheSide) {
  static constexpr int kRows[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  std::mt19937 rng(2017);
  std::uniform_real_distribution<double> u(-1, 1);
  uint64_t moved = 0;
  for (int round = 0; round < 300; ++round) {
    FaceSlackBatch b;
    double v[kFaceSideLanes][4][3], eye[kFaceSideLanes][3];
    const int kind = round % 3;  // as above: random, eye near a face plane, tiny
    const double scale = kind == 2 ? std::ldexp(1.0, -330) : 1.0;
    for (int l = 0; l < kFaceSideLanes; ++l) {
      for (auto& p : v[l])
        for (double& x : p) x = (u(rng) + (kind == 0 ? 3 : 0)) * scale;  // kind 0: offset
      for (double& x : eye[l]) x = u(rng) * scale;
      if (kind == 1) {
        const double s = u(rng), t = u(rng);
        for (int k = 0; k < 3; ++k)
          eye[l][k] = v[l][1][k] + s * (v[l][2][k] - v[l][1][k]) + t * (v[l][3][k] - v[l][1][k]);
      }
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) b.q[i][k][l] = v[l][i][k] - eye[l][k];
    }
    FaceSideBatch plain;
    std::copy(&b.q[0][0][0], &b.q[0][0][0] + 4 * 3 * kFaceSideLanes, &plain.q[0][0][0]);
    FilterFaceSides(plain);
    FilterFaceSlack(b);
    for (int l = 0; l < kFaceSideLanes; ++l) {
      ASSERT_EQ(b.bits[l], plain.bits[l]) << round << " " << l;
      for (int k = 0; k < 4; ++k) {
        const double slack = b.slack[k][l];
        const double* pa = v[l][kRows[k][0]];
        const double* pb = v[l][kRows[k][1]];
        const double* pc = v[l][kRows[k][2]];
        long double n[3], w[3], e[3];
        for (int c = 0; c < 3; ++c) {
          e[c] = (long double)pb[c] - pa[c];
          w[c] = (long double)pc[c] - pa[c];
        }
        n[0] = e[1] * w[2] - e[2] * w[1];
        n[1] = e[2] * w[0] - e[0] * w[2];
        n[2] = e[0] * w[1] - e[1] * w[0];
        long double det = 0, nn = 0;
        for (int c = 0; c < 3; ++c) {
          det += n[c] * ((long double)eye[l][c] - pa[c]);
          nn += n[c] * n[c];
        }
        ASSERT_LE((long double)slack, std::fabs(det) * (1 + 1e-12L)) << round << " " << l;
        const double normal = PlaneNormalUpperBound(pa, pb, pc);
        ASSERT_GE((long double)normal, std::sqrt(nn)) << round << " " << l;
        ASSERT_LE((long double)normal, std::sqrt(nn) * (1 + 1e-6L) + 1e-290L);
        const double r = 0.99 * slack / normal;
        if (!(r > 1e-9)) continue;  // a move far above the coordinates' rounding
        const int side = Orient3d(pa, pb, pc, eye[l]);
        ASSERT_NE(side, 0);
        double to[3];
        for (int c = 0; c < 3; ++c) to[c] = eye[l][c] - double(side * n[c] / std::sqrt(nn)) * r;
        ASSERT_EQ(Orient3d(pa, pb, pc, to), side) << round << " " << l << " " << k;
        ++moved;
      }
    }
  }
  EXPECT_GT(moved, 5000u);
}

// OrientDirection is the sign of det[b - a, c - a, d]: with a at the origin the differences
// are exact, so it must equal Orient3d(0, b, c, d), also for d in the plane (zero) and one
// ulp off it, over mixed magnitudes.
TEST(PredicatesTest, OrientDirectionMatchesBigIntegerReference) {
  std::mt19937_64 rng(314);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-40, 40);
  auto value = [&]() { return std::ldexp(unit(rng), exponent(rng)); };
  const double zero[3] = {0, 0, 0};
  int zeros = 0, nonzeros = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    double b[3], c[3], d[3];
    for (int k = 0; k < 3; ++k) b[k] = value(), c[k] = value(), d[k] = value();
    if (iter % 3 != 2) {
      // d in the plane of 0, b, c (exactly, for power-of-two multiples), maybe one ulp off.
      const int i0 = iter % 3;
      for (double* q : {b, c, d}) q[i0] = 2 * q[(i0 + 1) % 3];
      if (iter % 3 == 1) d[i0] = std::nextafter(d[i0], INFINITY);
    }
    const int expected = BigOrient3d(zero, b, c, d);
    zeros += expected == 0;
    nonzeros += expected != 0;
    ASSERT_EQ(OrientDirection(zero, b, c, d), expected) << "iteration " << iter;
    ASSERT_EQ(OrientDirection(zero, c, b, d), -expected) << "iteration " << iter;
  }
  EXPECT_GT(zeros, 500);
  EXPECT_GT(nonzeros, 1000);
  // Away from the origin: a translated triangle with small integers, where a + d is exact.
  for (int iter = 0; iter < 2000; ++iter) {
    std::uniform_int_distribution<int> small(-8, 8);
    double a[3], b[3], c[3], d[3], ad[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = small(rng) + 1e3, b[k] = small(rng) + 1e3, c[k] = small(rng) + 1e3;
      d[k] = small(rng), ad[k] = a[k] + d[k];
    }
    ASSERT_EQ(OrientDirection(a, b, c, d), Orient3d(a, b, c, ad)) << "iteration " << iter;
  }
}

// The tie rule's side: that of a point displaced by (e, e^2, e^3) for a small e, and
// opposite for the opposite orientation; 0 only for collinear points.
TEST(PredicatesTest, PlanePerturbedSideIsTheSideOfASmallDisplacement) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> small(-6, 6);
  const double e = 1.0 / 1024;
  int axis_planes = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) a[k] = small(rng), b[k] = small(rng), c[k] = small(rng);
    if (iter % 3 == 0) b[iter % 2] = c[iter % 2] = a[iter % 2];          // a plane x = k or y = k
    const double moved[3] = {a[0] + e, a[1] + e * e, a[2] + e * e * e};  // exact
    const int side = PlanePerturbedSide(a, b, c);
    const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    // Small integers: the cross product is exact.
    const bool collinear = ab[1] * ac[2] - ab[2] * ac[1] == 0 &&
                           ab[2] * ac[0] - ab[0] * ac[2] == 0 && ab[0] * ac[1] - ab[1] * ac[0] == 0;
    if (collinear) {
      EXPECT_EQ(side, 0);
      continue;
    }
    axis_planes += ab[1] * ac[2] - ab[2] * ac[1] == 0;
    ASSERT_EQ(side, Orient3d(a, b, c, moved)) << "iteration " << iter;
    ASSERT_EQ(PlanePerturbedSide(a, c, b), -side) << "iteration " << iter;
    ASSERT_NE(side, 0);
  }
  EXPECT_GT(axis_planes, 500);  // the x component is 0: the later components decide
}

}  // namespace
}  // namespace xmpvo
