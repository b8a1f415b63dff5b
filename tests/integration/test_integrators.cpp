// The ray integrators and the transfer function against high-precision
// numerical quadrature (long double) of the same integrals, taken from their
// definitions rather than from the closed forms:
//   paper:   O(z) = O_c + \int o,  C(z) = C_c + \int c (1 - O)   (c, o linear)
//   exact:   I = \int c tau T ds,  T(s) = exp(-\int_0^s tau),  alpha = 1 - T(l)
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <queue>
#include <vector>

#include "integration/integrator.hpp"
#include "test_util.hpp"
#include "tetcast/error.hpp"

namespace tetcast {
namespace {

using real = long double;

// ---------------------------------------------------------------------------
// Quadrature
// ---------------------------------------------------------------------------

// 20-point Gauss-Legendre rule on [-1, 1]: nodes by Newton's method on the
// Legendre recurrence, weights 2 / ((1 - x^2) P_n'(x)^2).
struct GaussLegendre {
  static constexpr int n = 20;
  std::array<real, n> x{}, w{};

  GaussLegendre() {
    const real pi = std::acos(real(-1));
    for (int i = 0; i < n; ++i) {
      real z = std::cos(pi * (i + 0.75L) / (n + 0.5L)), dp = 0;
      for (int iter = 0; iter < 100; ++iter) {
        real p0 = 1, p1 = z;
        for (int k = 2; k <= n; ++k) {
          real p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1);
        real step = p1 / dp;
        z -= step;
        if (std::abs(step) < 1e-19L) break;
      }
      x[i] = z;
      w[i] = 2 / ((1 - z * z) * dp * dp);
    }
  }
};

const GaussLegendre& gauss_legendre() {
  static const GaussLegendre rule;
  return rule;
}

using Fn = std::function<real(real)>;

real gauss(const Fn& f, real lo, real hi) {
  const auto& rule = gauss_legendre();
  const real mid = (lo + hi) / 2, half = (hi - lo) / 2;
  real sum = 0;
  for (int i = 0; i < GaussLegendre::n; ++i) sum += rule.w[i] * f(mid + half * rule.x[i]);
  return sum * half;
}

// Globally adaptive: keep bisecting the panel with the largest error estimate
// (the rule on the panel against the rule on its halves) until the summed
// estimate is below rtol of the integral, or the panel budget runs out.
real integrate(const Fn& f, real lo, real hi, real rtol = 2e-17L) {
  struct Panel {
    real lo, hi, left, right, error;  // the rule on each half
    real value() const { return left + right; }
    bool operator<(const Panel& other) const { return error < other.error; }
  };
  auto panel = [&](real a, real b, real whole) {
    const real mid = (a + b) / 2, left = gauss(f, a, mid), right = gauss(f, mid, b);
    return Panel{a, b, left, right, std::abs(left + right - whole)};
  };
  std::priority_queue<Panel> panels;
  panels.push(panel(lo, hi, gauss(f, lo, hi)));
  real value = panels.top().value(), error = panels.top().error;
  for (int budget = 4000; budget > 0 && error > rtol * std::abs(value); --budget) {
    const Panel worst = panels.top();
    panels.pop();
    const real mid = (worst.lo + worst.hi) / 2;
    const Panel left = panel(worst.lo, mid, worst.left), right = panel(mid, worst.hi, worst.right);
    value += left.value() + right.value() - worst.value();
    error += left.error + right.error - worst.error;
    panels.push(left);
    panels.push(right);
  }
  // Summed afresh so that the running updates leave no rounding behind.
  real sum = 0;
  for (; !panels.empty(); panels.pop()) sum += panels.top().value();
  return sum;
}

// For integrands concentrated within about `width` of lo: panels doubling in
// size from lo, so that the first ones resolve the peak.
real integrate_from_peak(const Fn& f, real lo, real hi, real width) {
  real sum = 0;
  for (real a = lo, w = width; a < hi; w *= 2) {
    const real b = std::min(hi, a + w);
    sum += integrate(f, a, b);
    a = b;
  }
  return sum;
}

real rel_error(double value, real reference) {
  return std::abs(value - reference) / std::abs(reference);
}

real lerp(real x, real y, real u) { return x + (y - x) * u; }

// ---------------------------------------------------------------------------
// Special functions
// ---------------------------------------------------------------------------

TEST(SpecialFunctions, ErfcxMatchesQuadrature) {
  // erfcx(x) = 2/sqrt(pi) \int_0^inf exp(-t^2 - 2 x t) dt; the tail past t = 10
  // is below e^-100.
  const real two_over_sqrt_pi = 2 / std::sqrt(std::acos(real(-1)));
  for (double x : {0.0, 1e-10, 0.01, 0.3, 0.92, 1.0, 2.5, 5.0, 7.3, 10.0, 11.99, 12.0, 12.01, 20.0,
                   100.0, 1e4, 1e6}) {
    real ref = two_over_sqrt_pi *
               integrate_from_peak([&](real t) { return std::exp(-t * t - 2 * x * t); }, 0, 10,
                                   1 / (1 + 2 * real(x)));
    EXPECT_LT(rel_error(detail::erfcx(x), ref), 1e-14) << "x = " << x;
  }
  EXPECT_NEAR(detail::erfcx(-1.0), 2 * std::exp(1.0) - detail::erfcx(1.0), 1e-14);
}

TEST(SpecialFunctions, DawsonMatchesQuadrature) {
  // D(x) = \int_0^x exp(t^2 - x^2) dt = \int_0^x exp(-w (2x - w)) dw, w = x - t.
  for (double x : {1e-10, 0.01, 0.3, 0.92, 1.0, 2.5, 5.0, 7.3, 10.0, 11.99, 12.0, 12.01, 20.0,
                   100.0, 1e4, 1e6}) {
    const real xl = x;
    real ref = integrate_from_peak([&](real w) { return std::exp(-w * (2 * xl - w)); }, 0, xl,
                                   std::min(xl, 1 / (2 * xl)));
    EXPECT_LT(rel_error(detail::dawson(x), ref), 1e-14) << "x = " << x;
    EXPECT_EQ(detail::dawson(-x), -detail::dawson(x));
  }
  EXPECT_EQ(detail::dawson(0.0), 0.0);
}

// ---------------------------------------------------------------------------
// Mean transmittance
// ---------------------------------------------------------------------------

real psi_reference(double a, double b) {
  return integrate_from_peak([&](real u) { return std::exp(-(a * u + b * u * u)); }, 0, 1,
                             1 / (1 + a + std::sqrt(std::abs(real(b)))));
}

TEST(MeanTransmittance, MatchesQuadratureOverGrid) {
  const double as[] = {0, 1e-8, 1e-3, 0.1, 1, 10, 100, 1e4};
  const double bs[] = {-1e-6, -1e-10, 0,   1e-10, 1e-6, 1e-3, 0.0025, 0.01, 0.1,
                       1,     10,     100, 1e3,   1e4,  1e6};
  real worst = 0;
  for (double a : as) {
    std::vector<double> b_values(std::begin(bs), std::end(bs));
    for (double f : {0.5, 0.3, 0.1, 0.01}) b_values.push_back(-f * a);
    for (double b : b_values) {
      if (a + 2 * b < 0) continue;
      real err = rel_error(mean_transmittance(a, b), psi_reference(a, b));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-13) << "a = " << a << ", b = " << b;
    }
  }
  RecordProperty("worst_relative_error", std::to_string(static_cast<double>(worst)));
}

// Either side of the switch between the series and the closed forms.
TEST(MeanTransmittance, AccurateAcrossSeriesBoundary) {
  for (double a : {0.0, 0.01, 0.0499, 0.05, 0.0501, 0.07, 0.2})
    for (double b : {-0.025, -0.0026, -0.0025, -0.0024, -1e-5, 1e-5, 0.0024, 0.0025, 0.0026, 0.03}) {
      if (a + 2 * b < 0) continue;
      EXPECT_LT(rel_error(mean_transmittance(a, b), psi_reference(a, b)), 1e-13)
          << "a = " << a << ", b = " << b;
    }
}

TEST(MeanTransmittance, LimitsAndHugeArguments) {
  EXPECT_EQ(mean_transmittance(0, 0), 1.0);
  // Dominated by the first 1/a (or 1/sqrt(b)) of the interval.
  EXPECT_NEAR(mean_transmittance(1e6, 0) * 1e6, 1.0, 1e-12);
  EXPECT_LT(rel_error(mean_transmittance(1e6, -5e5), psi_reference(1e6, -5e5)), 1e-13);
  EXPECT_NEAR(mean_transmittance(0, 1e12) * 1e6, std::sqrt(std::acos(-1.0)) / 2, 1e-12);
  EXPECT_LT(rel_error(mean_transmittance(1e6, 1e6), psi_reference(1e6, 1e6)), 1e-13);
}

// ---------------------------------------------------------------------------
// The paper's formulas
// ---------------------------------------------------------------------------

struct PaperReference {
  real C[3], O;
};

// C = C_c + \int c (1 - O) dz with O(z) = O_c + \int_0^z o, no clamping.
PaperReference paper_reference(const ColorAttenuation& f, const ColorAttenuation& k, double dz,
                               const RayColor& acc) {
  auto o = [&](real z) { return lerp(f.a, k.a, z / dz); };
  auto O = [&](real z) { return acc.a + gauss(o, 0, z); };  // exact: o is linear
  const real cf[3] = {f.r, f.g, f.b}, ck[3] = {k.r, k.g, k.b}, c0[3] = {acc.r, acc.g, acc.b};
  PaperReference ref;
  for (int i = 0; i < 3; ++i)
    ref.C[i] = c0[i] + integrate([&](real z) { return lerp(cf[i], ck[i], z / dz) * (1 - O(z)); }, 0,
                                 dz);
  ref.O = O(dz);
  return ref;
}

void expect_paper_matches(const ColorAttenuation& f, const ColorAttenuation& k, double dz,
                          RayColor acc) {
  PaperReference ref = paper_reference(f, k, dz, acc);
  integrate_paper(f, k, dz, acc);
  EXPECT_NEAR(acc.r, ref.C[0], 1e-14);
  EXPECT_NEAR(acc.g, ref.C[1], 1e-14);
  EXPECT_NEAR(acc.b, ref.C[2], 1e-14);
  EXPECT_NEAR(acc.a, std::min<real>(ref.O, 1), 1e-14);
}

TEST(PaperIntegrator, MatchesQuadrature) {
  {
    SCOPED_TRACE("constant");
    ColorAttenuation v{0.3, 0.6, 0.9, 0.7};
    expect_paper_matches(v, v, 0.8, {});
    expect_paper_matches(v, v, 0.4, {0.1, 0.05, 0.2, 0.3});
  }
  {
    SCOPED_TRACE("zero opacity");
    expect_paper_matches({0.2, 0.4, 0.6, 0}, {0.9, 0.1, 0.5, 0}, 1.3, {0.1, 0.2, 0.3, 0.4});
  }
  {
    SCOPED_TRACE("linear");
    expect_paper_matches({0.2, 0.4, 0.6, 0.1}, {0.9, 0.1, 0.5, 1.7}, 0.5, {0.1, 0.2, 0.3, 0.2});
    expect_paper_matches({1, 0, 0.5, 2.0}, {0, 1, 0.25, 0.0}, 0.3, {});
  }
  {
    SCOPED_TRACE("saturating");  // O passes 1 inside the segment
    expect_paper_matches({0.2, 0.4, 0.6, 3}, {0.9, 0.1, 0.5, 5}, 0.4, {0.1, 0.1, 0.1, 0.5});
  }
}

TEST(PaperIntegrator, OpacityClampsAtOne) {
  RayColor acc{0.1, 0.1, 0.1, 0.9};
  integrate_paper({1, 1, 1, 2}, {1, 1, 1, 2}, 1.0, acc);
  EXPECT_EQ(acc.a, 1.0);
  integrate_paper({1, 1, 1, 2}, {1, 1, 1, 2}, 1.0, acc);
  EXPECT_EQ(acc.a, 1.0);
  acc = {};
  integrate_paper({1, 1, 1, 0.25}, {1, 1, 1, 0.25}, 2.0, acc);
  EXPECT_NEAR(acc.a, 0.5, 1e-15);  // below 1: untouched
}

// ---------------------------------------------------------------------------
// One linear piece of the exact model
// ---------------------------------------------------------------------------

struct PieceReference {
  real rgb[3], alpha;
};

// I = \int c tau T ds with T(s) = exp(-\int_0^s tau), alpha = 1 - T(l).
PieceReference piece_reference(const ColorAttenuation& f, const ColorAttenuation& k, double len) {
  auto tau = [&](real s) { return lerp(f.a, k.a, s / len); };
  auto depth = [&](real s) { return gauss(tau, 0, s); };  // exact: tau is linear
  const real cf[3] = {f.r, f.g, f.b}, ck[3] = {k.r, k.g, k.b};
  PieceReference ref;
  for (int i = 0; i < 3; ++i)
    ref.rgb[i] = integrate(
        [&](real s) { return lerp(cf[i], ck[i], s / len) * tau(s) * std::exp(-depth(s)); }, 0, len);
  ref.alpha = -std::expm1(-depth(len));
  return ref;
}

// Relative where the reference is large enough, absolute (1e-15) below.
void expect_close(double value, real ref, real rtol) {
  EXPECT_LE(std::abs(value - ref), rtol * std::max<real>(std::abs(ref), 1e-15L / rtol))
      << "value " << value << " reference " << static_cast<double>(ref);
}

void expect_piece_matches(const ColorAttenuation& f, const ColorAttenuation& k, double len,
                          real rtol = 1e-13L) {
  PieceReference ref = piece_reference(f, k, len);
  RayColor acc;
  integrate_linear_piece(f, k, len, acc);
  expect_close(acc.r, ref.rgb[0], rtol);
  expect_close(acc.g, ref.rgb[1], rtol);
  expect_close(acc.b, ref.rgb[2], rtol);
  expect_close(acc.a, ref.alpha, rtol);
}

TEST(LinearPiece, MatchesQuadrature) {
  const ColorAttenuation cf{0.2, 0.5, 0.9, 0}, ck{0.8, 0.3, 0.1, 0};
  auto with = [](ColorAttenuation c, double tau) {
    c.a = tau;
    return c;
  };
  using Case = std::array<double, 3>;  // tau front, tau back, length
  {
    SCOPED_TRACE("constant");
    for (double tau : {1e-9, 1e-3, 0.04, 0.5, 2.0, 30.0})
      expect_piece_matches(with(cf, tau), with(cf, tau), 1.0);
  }
  {
    SCOPED_TRACE("increasing attenuation");
    const Case cases[] = {{0.0, 1.0, 1.0}, {0.01, 0.015, 1.0}, {0.2, 0.9, 0.6},
                          {1.0, 40.0, 0.5}, {0.0, 1e-9, 1.0},   {1e-4, 3e-4, 2.0}};
    for (auto [t0, t1, len] : cases) expect_piece_matches(with(cf, t0), with(ck, t1), len);
  }
  {
    SCOPED_TRACE("decreasing attenuation");
    const Case cases[] = {{1.0, 0.0, 1.0}, {0.015, 0.01, 1.0}, {0.9, 0.2, 0.6},
                          {40.0, 1.0, 0.5}, {3.0, 2.99, 0.01}, {1e-8, 0.0, 1.0}};
    for (auto [t0, t1, len] : cases) expect_piece_matches(with(cf, t0), with(ck, t1), len);
  }
}

TEST(LinearPiece, ZeroAttenuationAddsNothing) {
  RayColor acc{0.1, 0.2, 0.3, 0.4};
  integrate_linear_piece({1, 1, 1, 0}, {0.5, 0.5, 0.5, 0}, 10.0, acc);
  EXPECT_EQ(acc.r, 0.1);
  EXPECT_EQ(acc.g, 0.2);
  EXPECT_EQ(acc.b, 0.3);
  EXPECT_EQ(acc.a, 0.4);
}

TEST(LinearPiece, VeryOpaqueGivesFrontColour) {
  // l tau = 1e4: all light comes from the first 1e-4 of the piece.
  RayColor acc;
  integrate_linear_piece({0.25, 0.5, 0.75, 1e4}, {1, 0, 1, 1e4}, 1.0, acc);
  EXPECT_EQ(acc.a, 1.0);
  EXPECT_NEAR(acc.r, 0.25, 1e-4);
  EXPECT_NEAR(acc.g, 0.5, 1e-4);
  expect_piece_matches({0.25, 0.5, 0.75, 1e4}, {1, 0, 1, 1e4}, 1.0);
  expect_piece_matches({0.25, 0.5, 0.75, 1e4}, {1, 0, 1, 0}, 1.0);
  expect_piece_matches({0.25, 0.5, 0.75, 0}, {1, 0, 1, 1e4}, 1.0);
}

TEST(LinearPiece, CompositesBehindWhatIsInFront) {
  const ColorAttenuation f{0.2, 0.5, 0.9, 0.7}, k{0.8, 0.3, 0.1, 1.4};
  RayColor alone, behind{0.1, 0.2, 0.3, 0.6};
  integrate_linear_piece(f, k, 0.9, alone);
  RayColor expected{0.1 + 0.4 * alone.r, 0.2 + 0.4 * alone.g, 0.3 + 0.4 * alone.b,
                    0.6 + 0.4 * alone.a};
  integrate_linear_piece(f, k, 0.9, behind);
  EXPECT_NEAR(behind.r, expected.r, 1e-15);
  EXPECT_NEAR(behind.g, expected.g, 1e-15);
  EXPECT_NEAR(behind.b, expected.b, 1e-15);
  EXPECT_NEAR(behind.a, expected.a, 1e-15);
}

// ---------------------------------------------------------------------------
// integrate_exact against brute force along the segment
// ---------------------------------------------------------------------------

struct State {
  real T, r, g, b;
};
State operator+(State x, State y) { return {x.T + y.T, x.r + y.r, x.g + y.g, x.b + y.b}; }
State operator*(real h, State x) { return {h * x.T, h * x.r, h * x.g, h * x.b}; }
real max_abs(State x) {
  return std::max({std::abs(x.T), std::abs(x.r), std::abs(x.g), std::abs(x.b)});
}

// dT/dt = -tau T, dI/dt = c tau T with the transfer function evaluated at
// s(t) point by point: classical RK4 with step doubling, each step's error
// below 1e-15 (the steps shrink to nothing at kinks and jumps).
RayColor brute_force(const TransferFunction& tf, double s_front, double s_back, double length,
                     double inv_unit) {
  auto deriv = [&](real t, const State& y) {
    double s = s_front + (s_back - s_front) * static_cast<double>(t / length);
    ColorAttenuation v = tf.at(s);
    real tau = v.a * inv_unit, emit = tau * y.T;
    return State{-emit, v.r * emit, v.g * emit, v.b * emit};
  };
  auto rk4 = [&](real t, const State& y, real h) {
    State k1 = deriv(t, y), k2 = deriv(t + h / 2, y + (h / 2) * k1),
          k3 = deriv(t + h / 2, y + (h / 2) * k2), k4 = deriv(t + h, y + h * k3);
    return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
  };
  constexpr real kStepError = 1e-15L;
  State y{1, 0, 0, 0};
  real t = 0, h = length / 64;
  while (t < length) {
    h = std::min(h, length - t);
    State one = rk4(t, y, h), two = rk4(t + h / 2, rk4(t, y, h / 2), h / 2);
    State diff = two + (-1) * one;
    real err = max_abs(diff) / 15;
    if (err <= kStepError || h < length * 1e-17L) {
      y = two + (1.0L / 15) * diff;  // Richardson: fifth order
      t += h;
    }
    h *= err > 0 ? std::clamp(0.9L * std::pow(kStepError / err, 0.2L), 0.1L, 2.0L) : 2.0L;
  }
  return {static_cast<double>(y.r), static_cast<double>(y.g), static_cast<double>(y.b),
          static_cast<double>(1 - y.T)};
}

// Points from 20 to 230 with a step at 120 (colour and attenuation jump) and
// a narrow peak at 180.
TransferFunction test_function() {
  return TransferFunction({{20, 0.0, 0.0, 1.0, 0.0},
                           {60, 0.0, 1.0, 1.0, 0.8},
                           {120, 0.2, 1.0, 0.0, 0.3},
                           {120, 1.0, 0.5, 0.0, 2.5},
                           {170, 1.0, 1.0, 0.0, 0.1},
                           {180, 1.0, 0.0, 0.5, 6.0},
                           {190, 1.0, 0.0, 0.0, 0.1},
                           {230, 0.5, 0.0, 0.0, 1.2}},
                          "test");
}

void expect_same(const RayColor& x, const RayColor& y, double tol) {
  EXPECT_NEAR(x.r, y.r, tol);
  EXPECT_NEAR(x.g, y.g, tol);
  EXPECT_NEAR(x.b, y.b, tol);
  EXPECT_NEAR(x.a, y.a, tol);
}

void expect_exact_matches(const TransferFunction& tf, double s_front, double s_back, double length,
                          double inv_unit) {
  SCOPED_TRACE("s " + std::to_string(s_front) + " -> " + std::to_string(s_back) + ", length " +
               std::to_string(length));
  RayColor ref = brute_force(tf, s_front, s_back, length, inv_unit), got;
  integrate_exact(tf, s_front, s_back, length, inv_unit, got);
  EXPECT_NEAR(got.r, ref.r, 1e-10);
  EXPECT_NEAR(got.g, ref.g, 1e-10);
  EXPECT_NEAR(got.b, ref.b, 1e-10);
  EXPECT_NEAR(got.a, ref.a, 1e-10);
}

TEST(ExactIntegrator, MatchesBruteForce) {
  const TransferFunction tf = test_function();
  // Across everything, both ways, beyond both ends.
  expect_exact_matches(tf, 0, 255, 1.0, 1.0);
  expect_exact_matches(tf, 255, 0, 1.0, 1.0);
  expect_exact_matches(tf, 5, 250, 2.5, 0.7);
  // Across the step, both ways; starting and ending on it.
  expect_exact_matches(tf, 100, 140, 0.8, 1.0);
  expect_exact_matches(tf, 140, 100, 0.8, 1.0);
  expect_exact_matches(tf, 120, 150, 0.5, 1.0);
  expect_exact_matches(tf, 150, 120, 0.5, 1.0);
  expect_exact_matches(tf, 90, 120, 0.5, 1.0);
  expect_exact_matches(tf, 120, 90, 0.5, 1.0);
  // Across the narrow peak only, and from a control point to another.
  expect_exact_matches(tf, 172, 188, 0.3, 2.0);
  expect_exact_matches(tf, 190, 170, 0.3, 2.0);
  expect_exact_matches(tf, 60, 170, 0.4, 1.0);
  // Inside one piece, and entirely beyond an end.
  expect_exact_matches(tf, 30, 50, 1.0, 1.0);
  expect_exact_matches(tf, 240, 250, 1.0, 1.0);
  expect_exact_matches(tf, 10, 0, 1.0, 1.0);
  // Constant s: one piece.
  expect_exact_matches(tf, 100, 100, 1.5, 1.0);
  expect_exact_matches(tf, 120, 120, 0.5, 1.0);  // on the step: the upper side
}

// s barely changing: the pieces' lengths must stay finite and add up.
TEST(ExactIntegrator, TinyScalarChange) {
  const TransferFunction tf = test_function();
  RayColor tiny, flat;
  integrate_exact(tf, 1e-310, 3e-310, 1.0, 1.0, tiny);
  integrate_exact(tf, 0, 0, 1.0, 1.0, flat);
  expect_same(tiny, flat, 1e-15);

  RayColor across;  // across the step at 120: half of each side
  integrate_exact(tf, 120 - 1e-12, 120 + 1e-12, 1.0, 1.0, across);
  RayColor halves;
  integrate_exact(tf, 119.9999, 119.9999, 0.5, 1.0, halves);
  integrate_exact(tf, 120, 120, 0.5, 1.0, halves);
  expect_same(across, halves, 1e-5);
}

TEST(ExactIntegrator, SeesTheNarrowPeakThePaperMisses) {
  const TransferFunction tf = test_function();
  RayColor exact, paper;
  integrate_exact(tf, 165, 195, 0.3, 1.0, exact);
  integrate_paper(tf.at(165), tf.at(195), 0.3, paper);
  EXPECT_GT(exact.a, 4 * paper.a);
}

// ---------------------------------------------------------------------------
// Compositing: one segment equals the same segment split in two
// ---------------------------------------------------------------------------

ColorAttenuation mix(const ColorAttenuation& x, const ColorAttenuation& y, double u) {
  return {x.r + (y.r - x.r) * u, x.g + (y.g - x.g) * u, x.b + (y.b - x.b) * u,
          x.a + (y.a - x.a) * u};
}


TEST(Compositing, SplitSegmentEqualsWhole) {
  const ColorAttenuation f{0.2, 0.5, 0.9, 0.3}, k{0.8, 0.3, 0.1, 2.1};
  const RayColor start{0.05, 0.1, 0.02, 0.2};
  for (double len : {0.01, 0.3, 1.0, 4.0})
    for (double u : {0.1, 0.5, 0.77}) {
      SCOPED_TRACE("length " + std::to_string(len) + " split at " + std::to_string(u));
      RayColor whole = start, split = start;
      integrate_linear_piece(f, k, len, whole);
      integrate_linear_piece(f, mix(f, k, u), u * len, split);
      integrate_linear_piece(mix(f, k, u), k, (1 - u) * len, split);
      expect_same(whole, split, 1e-14);

      // The paper's model is the exact solution of its own linear ODE, so it
      // splits too (while O stays below 1).
      RayColor pw = start, ps = start;
      const ColorAttenuation pf{0.2, 0.5, 0.9, 0.1}, pk{0.8, 0.3, 0.1, 0.05};
      integrate_paper(pf, pk, len, pw);
      integrate_paper(pf, mix(pf, pk, u), u * len, ps);
      integrate_paper(mix(pf, pk, u), pk, (1 - u) * len, ps);
      expect_same(pw, ps, 1e-14);
    }
}

TEST(Compositing, ExactSplitAtAnyScalar) {
  const TransferFunction tf = test_function();
  const std::pair<double, double> ranges[] = {{5, 250}, {250, 5}, {100, 140}, {175, 185}};
  for (auto [s0, s1] : ranges)
    for (double sm : {s0 + 0.3 * (s1 - s0), 120.0, 180.0}) {
      if ((sm - s0) * (s1 - sm) <= 0) continue;
      SCOPED_TRACE(std::to_string(s0) + " -> " + std::to_string(sm) + " -> " + std::to_string(s1));
      const double len = 1.3, l1 = len * (sm - s0) / (s1 - s0);
      RayColor whole, split;
      integrate_exact(tf, s0, s1, len, 0.8, whole);
      integrate_exact(tf, s0, sm, l1, 0.8, split);
      integrate_exact(tf, sm, s1, len - l1, 0.8, split);
      expect_same(whole, split, 1e-14);
    }
}

// ---------------------------------------------------------------------------
// Transfer function
// ---------------------------------------------------------------------------

std::string write_file(const std::string& name, const std::string& text) {
  auto path = test::temp_dir("integrators") / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(TransferFunction, LoadsFileWithComments) {
  auto path = write_file("good.tf",
                         "# scalar  r g b  attenuation\n"
                         "\n"
                         "0    0 0 1  0      # transparent blue\n"
                         "  \t 100  0 1 0  0.5\r\n"
                         "100  1 0 0  2     \n"
                         "#200 9 9 9 9\n"
                         "255  1 1 1  1e-1\n");
  TransferFunction tf = TransferFunction::load(path);
  ASSERT_EQ(tf.points().size(), 4u);
  EXPECT_EQ(tf.points()[3].s, 255);
  EXPECT_EQ(tf.points()[3].a, 0.1);
  auto v = tf.at(50);
  EXPECT_DOUBLE_EQ(v.b, 0.5);
  EXPECT_DOUBLE_EQ(v.g, 0.5);
  EXPECT_DOUBLE_EQ(v.a, 0.25);
  EXPECT_EQ(tf.at(100).r, 1.0);  // a step: the upper side at the step itself
  EXPECT_EQ(tf.at(99.999).r, 0.0);
  EXPECT_EQ(tf.at(-5).b, 1.0);   // clamped beyond the ends
  EXPECT_EQ(tf.at(300).a, 0.1);
}

void expect_load_error(const std::string& name, const std::string& text, int line,
                       const std::string& what) {
  auto path = write_file(name, text);
  try {
    TransferFunction::load(path);
    ADD_FAILURE() << name << ": no error";
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("line " + std::to_string(line) + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(TransferFunction, BadFilesNameFileAndLine) {
  const std::string ok = "# header\n0 0 0 0 0\n";
  expect_load_error("fields.tf", ok + "10 0 0 0\n255 1 1 1 1\n", 3, "expected 5 numbers");
  expect_load_error("extra.tf", ok + "10 0 0 0 0 0\n", 3, "expected 5 numbers");
  expect_load_error("text.tf", ok + "\n10 red 0 0 0\n", 4, "expected 5 numbers");
  expect_load_error("trailing.tf", ok + "10 0 0 0 0x\n", 3, "expected 5 numbers");
  expect_load_error("s_range.tf", ok + "256 0 0 0 0\n", 3, "outside [0,255]");
  expect_load_error("s_negative.tf", "-1 0 0 0 0\n255 0 0 0 0\n", 1, "outside [0,255]");
  expect_load_error("colour.tf", ok + "10 0 1.5 0 0\n", 3, "outside [0,1]");
  expect_load_error("alpha.tf", ok + "10 0 0 0 -0.1\n", 3, "attenuation");
  expect_load_error("alpha_inf.tf", ok + "10 0 0 0 inf\n", 3, "attenuation");
  expect_load_error("alpha_nan.tf", ok + "10 0 0 0 nan\n", 3, "attenuation");
  expect_load_error("order.tf", ok + "50 0 0 0 0\n\n# x\n40 0 0 0 0\n", 6, "ascending");
  expect_load_error("one.tf", ok + "# only one point\n", 3, "at least 2");
  expect_load_error("empty.tf", "", 1, "at least 2");
}

TEST(TransferFunction, MissingFileCannotOpen) {
  const std::string path = "/nonexistent/dir/tf.txt";
  try {
    TransferFunction::load(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot open: "), std::string::npos) << e.what();
  }
  auto dir = test::temp_dir("integrators").string();
  EXPECT_THROW(TransferFunction::load(dir), Error);
}

TEST(TransferFunction, BadPointsFromMemoryNamePoint) {
  auto expect_error = [](std::vector<TransferPoint> points, const std::string& what) {
    try {
      TransferFunction tf(std::move(points), "mine");
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error({{0, 0, 0, 0, 0}}, "mine: needs at least 2");
  expect_error({}, "mine: needs at least 2");
  expect_error({{0, 0, 0, 0, 0}, {300, 0, 0, 0, 0}}, "mine: point 2: s = 300");
  expect_error({{0, 0, 0, 0, 0}, {10, 0, 0, -1, 0}}, "mine: point 2: colour");
  expect_error({{0, 0, 0, 0, NAN}, {10, 0, 0, 0, 0}}, "mine: point 1: attenuation");
  expect_error({{20, 0, 0, 0, 0}, {10, 0, 0, 0, 0}}, "mine: point 2: s = 10 is below");
  EXPECT_NO_THROW(TransferFunction({{0, 0, 0, 0, 0}, {0, 1, 1, 1, 1}}));  // a step alone
}

TEST(TransferFunction, DefaultRampIsBlueToRed) {
  TransferFunction tf = TransferFunction::default_function();
  auto lo = tf.at(0), mid = tf.at(127.5), hi = tf.at(255);
  EXPECT_EQ(lo.b, 1.0);
  EXPECT_EQ(lo.r, 0.0);
  EXPECT_EQ(hi.r, 1.0);
  EXPECT_EQ(hi.b, 0.0);
  EXPECT_EQ(mid.g, 1.0);
  EXPECT_LT(lo.a, 0.05);
  EXPECT_GT(mid.a, 0.0);
  EXPECT_NEAR(hi.a, 1.0, 0.05);
  for (double s = 0; s < 255; s += 5) EXPECT_LE(tf.at(s).a, tf.at(s + 5).a);
}

}  // namespace
}  // namespace tetcast
