// The `exact` integrator on packets: emission-absorption with colour and attenuation
// linear within a piece, each segment split where s crosses a transfer
// function control point, in closed form. The scalar reference is
// integration/integrator.cpp; this is its float transcription:
//  - mean transmittance Psi by a double series near a = b = 0 (where the
//    closed form cancels), else by erfcx (b > 0) or Dawson's D (b < 0),
//    read from cubic tables on [0, 12] (WalkInputs::special) and an
//    asymptotic series beyond;
//  - exp by range reduction and a polynomial.
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/packet_kernels.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// exp(x) for x <= 0; 0 below -87 (and for NaN).
template <int W>
inline typename Pack<W>::F exp_nonpositive(typename Pack<W>::F x) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const I in_range = x >= -87.0f;
  x = in_range ? vmin(x, F{}) : splat<F>(-87.0f);
  const I k = __builtin_convertvector(x * 1.44269504f, I);  // toward zero: r in (-ln 2, 0]
  const F kf = __builtin_convertvector(k, F);
  const F r = (x - kf * 0.693145752f) - kf * 1.42860677e-6f;  // ln 2 in two parts
  F p = splat<F>(1.0f / 40320);
  const float inv_fact[8] = {1.0f / 5040, 1.0f / 720, 1.0f / 120, 1.0f / 24, 1.0f / 6, 0.5f, 1, 1};
  for (float c : inv_fact) p = vfma<W>(p, r, splat<F>(c));
  return in_range ? p * F((k + 127) << 23) : F{};  // times 2^k, built in the exponent bits
}

// zeta = exp(-d) and 1 - zeta for d >= 0, the latter without the
// cancellation of 1 - exp for thin pieces: its series below d = 1/4
// (relative error under 1e-9). When every lane in `mask` is that thin
// (most pieces of a fine mesh), zeta is 1 minus the series and exp is not
// evaluated.
template <int W>
inline void transmittance(typename Pack<W>::I mask, typename Pack<W>::F d, typename Pack<W>::F& zeta,
                          typename Pack<W>::F& one_minus_zeta) {
  using F = typename Pack<W>::F;
  // d (1 - d/2! + d^2/3! - ... - d^7/8!), by Estrin's scheme: the colour
  // of a piece waits on this, and Horner's chain of 7 FMAs was the
  // longest wait of the exact step.
  const F d2 = d * d, d4 = d2 * d2;
  const F q0 = vfma<W>(d, splat<F>(-1.0f / 2), splat<F>(1.0f)), q1 = vfma<W>(d, splat<F>(-1.0f / 24), splat<F>(1.0f / 6));
  const F q2 = vfma<W>(d, splat<F>(-1.0f / 720), splat<F>(1.0f / 120));
  const F q3 = vfma<W>(d, splat<F>(-1.0f / 40320), splat<F>(1.0f / 5040));
  const F p = vfma<W>(vfma<W>(q3, d2, q2), d4, vfma<W>(q1, d2, q0));
  const F series = d * p;  // d - d^2/2 + d^3/6 - ...
  const typename Pack<W>::I thin = d < 0.25f;
  if (mask_bits<W>(mask & ~thin) == 0) {
    zeta = 1.0f - series;
    one_minus_zeta = series;
    return;
  }
  zeta = exp_nonpositive<W>(-d);
  one_minus_zeta = thin ? series : 1.0f - zeta;
}

// Psi = \int_0^1 exp(-(a u + b u^2)) du near a = b = 0:
// sum over j, k of (-a)^j (-b)^k / (j! k! (j + 2k + 1)), kept to the terms
// that can exceed 3e-10 for a <= max_a, |b| <= max_b (float rounding is
// 6e-8; the terms left out add up to at most about 1e-9, 3e-8 of Psi -
// zeta at the small region's corner a = 0.1, b = -0.05). Two regions: the
// small one covers most pieces of fine meshes with 23 terms of the large
// one's 51; the large one keeps the closed form
// away from its cancellation near a = b = 0. (A packet with a lane beyond
// the small region takes the large one, a branch that mispredicts: a small
// region of 0.05 by 0.025 with 19 terms had Combustion's exact walk 2%
// slower, 12% of its packets reaching beyond it; a third region of 0.02 by
// 0.01 with 14 terms, 4-6% slower.)
inline constexpr int kSeriesJ = 13, kSeriesK = 9;

struct SeriesCoefficients {
  float max_a, max_b;
  float c[kSeriesK][kSeriesJ];
  int degree[kSeriesK];  // highest power of a kept with b^k, -1: none
  int rows;              // powers of b kept: b^0 .. b^{rows-1}
};
// Without the constant term: the series gives Psi - 1, so 1 - Psi and
// Psi - zeta keep their relative precision for thin pieces.
constexpr SeriesCoefficients series_coefficients(double max_a, double max_b) {
  SeriesCoefficients s{};
  s.max_a = float(max_a);
  s.max_b = float(max_b);
  double k_fact = 1, b_pow = 1;
  for (int k = 0; k < kSeriesK; ++k, b_pow *= max_b) {
    if (k > 0) k_fact *= k;
    double j_fact = 1, a_pow = 1;
    s.degree[k] = -1;
    for (int j = 0; j < kSeriesJ; ++j, a_pow *= max_a) {
      if (j > 0) j_fact *= j;
      const double coef = 1 / (j_fact * k_fact * (j + 2 * k + 1));
      s.c[k][j] = j + k == 0 ? 0.0f : float(coef);
      if (coef * a_pow * b_pow > 3e-10) s.degree[k] = j;
    }
    if (s.degree[k] >= 0) s.rows = k + 1;
  }
  return s;
}
inline constexpr SeriesCoefficients kSmallSeries = series_coefficients(0.1, 0.05);
inline constexpr SeriesCoefficients kLargeSeries = series_coefficients(0.5, 0.25);
static_assert(kLargeSeries.degree[0] < kSeriesJ - 1 && kLargeSeries.rows < kSeriesK,
              "the series tables are too small for their region");

// Row k of the series by Horner's rule in -a, c[k][j] + (-a) (c[k][j+1] + ...),
// unrolled at compile time: every coefficient is a constant operand.
template <int W, const SeriesCoefficients& S, int K, int J = 0>
inline typename Pack<W>::F series_row(typename Pack<W>::F na) {
  using F = typename Pack<W>::F;
  static_assert(S.degree[K] >= 0, "a row of the series with no term below its last");
  if constexpr (J == S.degree[K]) return splat<F>(S.c[K][J]);
  else return vfma<W>(series_row<W, S, K, J + 1>(na), na, splat<F>(S.c[K][J]));
}
// Rows k >= K by Horner's rule in -b.
template <int W, const SeriesCoefficients& S, int K = 0>
inline typename Pack<W>::F series_rows(typename Pack<W>::F na, typename Pack<W>::F nb) {
  if constexpr (K == S.rows - 1) return series_row<W, S, K>(na);
  else return vfma<W>(series_rows<W, S, K + 1>(na, nb), nb, series_row<W, S, K>(na));
}
template <int W, const SeriesCoefficients& S>
inline typename Pack<W>::F psi_minus_one_series(typename Pack<W>::F a, typename Pack<W>::F b) {
  return series_rows<W, S>(-a, -b);
}

// erfcx(x) (which = 0) or D(x) (which = 1) for x >= 0.
template <int W>
inline typename Pack<W>::F special_function(const WalkInputs& in, typename Pack<W>::I which,
                                            typename Pack<W>::F x) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  x = vmax(x, F{});  // also NaN -> 0: keeps the table index in bounds
  const float end = float(in.special_intervals) / in.special_per_unit;  // 12
  const F u = vmin(x, splat<F>(end)) * float(in.special_per_unit);
  const I cell = vmin(__builtin_convertvector(u, I), splat<I>(in.special_intervals - 1));
  const F t = u - __builtin_convertvector(cell, F);
  const I at = cell + which * in.special_intervals;
  F p = gather<W>(in.special[3], at);
  p = vfma<W>(p, t, gather<W>(in.special[2], at));
  p = vfma<W>(p, t, gather<W>(in.special[1], at));
  p = vfma<W>(p, t, gather<W>(in.special[0], at));
  // Beyond the table: erfcx ~ (1 - w + 3w^2 - 15w^3) / (x sqrt(pi)),
  // D ~ (1 + w + 3w^2 + 15w^3) / (2x), w = 1 / (2x^2).
  const I far = x >= end;
  if (mask_bits<W>(far)) {
    const F safe = vmax(x, splat<F>(end));
    const F w = 0.5f / (safe * safe);
    const F sw = which == 1 ? w : -w;
    const F series = 1.0f + sw * (1.0f + sw * (3.0f + sw * 15.0f));
    const F asym = (which == 1 ? 0.5f / safe : 0.564189584f / safe) * series;
    p = far ? asym : p;
  }
  return p;
}

// One linear piece behind what is in front: colour c_f -> c_b,
// attenuation tau_f -> tau_b (front[3], back[3]) over `length`. Always
// inlined: GCC otherwise makes it a call from its two callers, and the
// call's arguments through memory cost 3-5% of the exact walk.
template <int W>
[[gnu::always_inline]] inline void integrate_piece(const WalkInputs& in, typename Pack<W>::I mask,
                            const typename Pack<W>::F front[4], const typename Pack<W>::F back[4],
                            typename Pack<W>::F length, typename Pack<W>::F color[4]) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const F a = length * front[3], b = 0.5f * length * (back[3] - front[3]);
  const F depth = a + b;
  F zeta, one_minus_zeta;
  transmittance<W>(mask, depth, zeta, one_minus_zeta);
  // Psi by the series, by (1 - zeta) / a for b = 0, or in closed form.
  auto inside = [&](const SeriesCoefficients& c) { return (a <= c.max_a) & (b <= c.max_b) & (b >= -c.max_b); };
  const I series = inside(kLargeSeries);
  const I linear = ~series & (b * b <= 1e-15f * (a * a) * (a * a));
  const F psi_m1 = mask_bits<W>(mask & series & ~inside(kSmallSeries)) == 0
                       ? psi_minus_one_series<W, kSmallSeries>(a, b)
                       : psi_minus_one_series<W, kLargeSeries>(a, b);
  F psi = 1.0f + psi_m1;
  const I closed = mask & ~series & ~linear;
  if (mask_bits<W>(closed)) {
    const F r = vsqrt<W>(b > 0 ? b : -b);
    const F safe_r = closed ? r : splat<F>(1.0f);
    const I use_dawson = b < 0;
    const F x1 = a * (0.5f / safe_r), x2 = vmax(x1 + (use_dawson ? -safe_r : safe_r), F{});
    const I which = use_dawson & 1;
    const F k = use_dawson ? splat<F>(1.0f) : splat<F>(0.886226925f);  // sqrt(pi) / 2
    const F closed_psi =
        k / safe_r * (special_function<W>(in, which, x1) - zeta * special_function<W>(in, which, x2));
    psi = closed ? closed_psi : psi;
  }
  if (mask_bits<W>(mask & linear)) psi = linear ? one_minus_zeta / (a == 0 ? splat<F>(1.0f) : a) : psi;
  const F one_minus_psi = series ? -psi_m1 : 1.0f - psi;
  const F psi_minus_zeta = series ? one_minus_zeta + psi_m1 : psi - zeta;
  // Only the lanes in `mask` change (the others may hold inf or NaN).
  const F visible = 1.0f - color[3];
  const F wf = visible * one_minus_psi, wb = visible * psi_minus_zeta;
  for (int c = 0; c < 3; ++c) color[c] = mask ? color[c] + vfma<W>(wf, front[c], wb * back[c]) : color[c];
  color[3] = mask ? color[3] + visible * one_minus_zeta : color[3];
}

// integrate_piece, then the lanes in `mask` carry the piece's back as the
// next piece's front.
template <int W>
[[gnu::always_inline]] inline void integrate_piece_onward(const WalkInputs& in, typename Pack<W>::I mask,
                                                          typename Pack<W>::F front[4],
                                                          const typename Pack<W>::F back[4],
                                                          typename Pack<W>::F length, typename Pack<W>::F color[4]) {
  integrate_piece<W>(in, mask, front, back, length, color);
  for (int c = 0; c < 4; ++c) front[c] = mask ? back[c] : front[c];
}

}  // namespace
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
