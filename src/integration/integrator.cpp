#include "integration/integrator.hpp"

#include "tetcast/integrator.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace tetcast {
namespace {

// ---------------------------------------------------------------------------
// Dawson's function D and the scaled complementary error function erfcx.
//
// Both solve a linear ODE y' = p + q x y:
//   D(x)     = e^{-x^2} \int_0^x e^{t^2} dt   D' = 1 - 2xD             (p = 1, q = -2)
//   erfcx(x) = e^{x^2} erfc(x)                y' = 2xy - 2/sqrt(pi)    (p = -2/sqrt(pi), q = 2)
// Matching powers of t in y(x0 + t) = sum c_n t^n gives all Taylor
// coefficients about x0 from the value there:
//   c_1 = p + q x0 c_0,   (n+1) c_{n+1} = q (x0 c_n + c_{n-1}).
// On [0, kTableEnd] a table built at compile time holds kTerms coefficients
// about nodes kStep apart; |x - node| <= kStep/2 keeps the truncation below
// 1e-17 relative (both functions are entire with coefficients ~ (2e/n)^{n/2}).
// Beyond the table the asymptotic series, whose first omitted term there is
// below 1e-17 relative.
// ---------------------------------------------------------------------------

constexpr long double kSqrtPi = 1.772453850905516027298167483341145182798L;
constexpr double kStep = 0.125;
constexpr int kNodes = 97;                          // nodes 0, 1/8, ..., 12
constexpr double kTableEnd = (kNodes - 1) * kStep;  // 12
constexpr int kTerms = 12;
constexpr int kAsymptoticTerms = 12;  // (2n-1)!! / (2x^2)^n < 1e-17 for n = 12, x >= 12

using Coefficients = std::array<double, kTerms>;
using NodeTable = std::array<Coefficients, kNodes>;

struct LinearOde {
  long double p, q;
};
constexpr LinearOde kDawsonOde{1.0L, -2.0L};
constexpr LinearOde kErfcxOde{-2.0L / kSqrtPi, 2.0L};

template <int N>
constexpr std::array<long double, N> taylor(LinearOde ode, long double x0, long double y0) {
  std::array<long double, N> c{};
  c[0] = y0;
  c[1] = ode.p + ode.q * x0 * y0;
  for (int n = 1; n + 1 < N; ++n) c[n + 1] = ode.q * (x0 * c[n] + c[n - 1]) / (n + 1);
  return c;
}

// y(x0 + h) from y(x0) by a 40-term Taylor step in long double, split in two
// half steps so that rounding in the recurrence stays at the long double level.
constexpr long double ode_step(LinearOde ode, long double x0, long double y0, long double h) {
  for (int half = 0; half < 2; ++half) {
    auto c = taylor<40>(ode, x0, y0);
    long double y = 0;
    for (int n = 39; n >= 0; --n) y = y * (h / 2) + c[n];
    x0 += h / 2;
    y0 = y;
  }
  return y0;
}

// The table stores the coefficients of the polynomial in (x - node) / kStep,
// which is in [-1/2, 1/2], saving a multiplication at run time.
constexpr Coefficients node_coefficients(LinearOde ode, long double x0, long double y0) {
  auto c = taylor<kTerms>(ode, x0, y0);
  Coefficients out{};
  long double scale = 1;
  for (int n = 0; n < kTerms; ++n, scale *= kStep) out[n] = static_cast<double>(c[n] * scale);
  return out;
}

// Stepped forward from D(0) = 0: the ODE damps errors going forward.
constexpr NodeTable make_dawson_table() {
  NodeTable table{};
  long double y = 0;
  for (int i = 0; i < kNodes; ++i) {
    long double x = i * static_cast<long double>(kStep);
    table[i] = node_coefficients(kDawsonOde, x, y);
    y = ode_step(kDawsonOde, x, y, kStep);
  }
  return table;
}

// erfcx grows errors going forward, so it is stepped backward from the end
// of the table, started there from the asymptotic series (25 terms: the
// omitted term at x = 12 is ~1e-30).
constexpr NodeTable make_erfcx_table() {
  NodeTable table{};
  const long double x_end = kTableEnd;
  long double w = 1 / (2 * x_end * x_end), term = 1, sum = 1;
  for (int n = 1; n <= 25; ++n) {
    term *= -(2 * n - 1) * w;
    sum += term;
  }
  long double y = sum / (x_end * kSqrtPi);
  for (int i = kNodes - 1; i >= 0; --i) {
    long double x = i * static_cast<long double>(kStep);
    table[i] = node_coefficients(kErfcxOde, x, y);
    y = ode_step(kErfcxOde, x, y, -kStep);
  }
  return table;
}

constexpr NodeTable kDawsonTable = make_dawson_table();
constexpr NodeTable kErfcxTable = make_erfcx_table();

// c[0] + c[1] t + ... + c[11] t^11 by Estrin's scheme: the same work as
// Horner's rule with a third of its dependency chain.
inline double poly12(const Coefficients& c, double t) {
  const double t2 = t * t, t4 = t2 * t2, t8 = t4 * t4;
  const double q0 = (c[0] + c[1] * t) + (c[2] + c[3] * t) * t2;
  const double q1 = (c[4] + c[5] * t) + (c[6] + c[7] * t) * t2;
  const double q2 = (c[8] + c[9] * t) + (c[10] + c[11] * t) * t2;
  return (q0 + q1 * t4) + q2 * t8;
}
static_assert(kTerms == 12 && kAsymptoticTerms == 12, "poly12 evaluates 12 coefficients");

// Taylor polynomial about the nearest node; 0 <= x < kTableEnd + kStep/2.
// Adding 1.5 * 2^52 rounds x / kStep to the nearest integer, which then sits
// in the low bits of the sum: shorter latency than int conversions.
inline double from_table(const NodeTable& table, double x) {
  constexpr double kRound = 0x1.8p52;
  const double scaled = x * (1 / kStep), shifted = scaled + kRound;
  const double node = shifted - kRound;
  const auto i = static_cast<uint32_t>(std::bit_cast<uint64_t>(shifted));
  return poly12(table[i], scaled - node);
}

// Coefficients (+-1)^n (2n-1)!! of the asymptotic series in w = 1/(2x^2):
//   D(x) ~ 1/(2x) sum (2n-1)!! w^n,   erfcx(x) ~ 1/(x sqrt(pi)) sum (-1)^n (2n-1)!! w^n.
constexpr Coefficients asymptotic_coefficients(double sign) {
  Coefficients c{};
  c[0] = 1;
  for (int n = 1; n < kAsymptoticTerms; ++n) c[n] = sign * (2 * n - 1) * c[n - 1];
  return c;
}
constexpr Coefficients kDawsonAsymptotic = asymptotic_coefficients(1);
constexpr Coefficients kErfcxAsymptotic = asymptotic_coefficients(-1);

inline double dawson_asymptotic(double x) {
  return poly12(kDawsonAsymptotic, 1 / (2 * x * x)) / (2 * x);
}

inline double erfcx_asymptotic(double x) {
  return poly12(kErfcxAsymptotic, 1 / (2 * x * x)) / (x * static_cast<double>(kSqrtPi));
}

inline double dawson_impl(double x) {
  const double ax = std::abs(x);
  const double d = ax < kTableEnd ? from_table(kDawsonTable, ax) : dawson_asymptotic(ax);
  return std::copysign(d, x);  // D is odd
}

inline double erfcx_impl(double x) {
  if (x < 0) return 2 * std::exp(x * x) - erfcx_impl(-x);  // erfc(-x) = 2 - erfc(x)
  return x < kTableEnd ? from_table(kErfcxTable, x) : erfcx_asymptotic(x);
}

// ---------------------------------------------------------------------------
// Mean transmittance Psi(a, b) = \int_0^1 exp(-(a u + b u^2)) du.
// ---------------------------------------------------------------------------

// Near (0, 0) the closed forms below cancel (by a factor ~ min(1/a, 1/sqrt|b|)),
// so there Psi comes from its double series instead. Expanding both
// exponentials and integrating u^{j+2k}:
//   Psi = sum_{j,k} (-a)^j (-b)^k / (j! k! (j + 2k + 1)).
// The bounds keep the closed forms' cancellation below ~20 outside; measured
// against 34-digit quadrature, Psi is within 6e-15 relative everywhere.
constexpr double kSeriesMaxA = 0.05;
constexpr double kSeriesMaxB = 0.0025;
// Coefficients 1 / (j! k! (j + 2k + 1)) for j < kSeriesJ, k < kSeriesK; a
// term is kept while its size at the corner (kSeriesMaxA, kSeriesMaxB) of the
// region exceeds 1e-18 (Psi ~ 1 there). The table is one larger each way than
// needed, which the static_asserts check.
constexpr int kSeriesJ = 10;
constexpr int kSeriesK = 7;
struct SeriesTable {
  std::array<std::array<double, kSeriesJ>, kSeriesK> c{};
  std::array<int, kSeriesK> degree{};  // highest power of a kept with b^k, -1: none
  int rows = 0;                        // powers of b kept: b^0 .. b^{rows-1}
};
constexpr SeriesTable make_series_table() {
  SeriesTable t;
  long double k_fact = 1, b_pow = 1;
  for (int k = 0; k < kSeriesK; ++k, b_pow *= kSeriesMaxB) {
    if (k > 0) k_fact *= k;
    long double j_fact = 1, a_pow = 1;
    t.degree[k] = -1;
    for (int j = 0; j < kSeriesJ; ++j, a_pow *= kSeriesMaxA) {
      if (j > 0) j_fact *= j;
      const long double coef = 1 / (j_fact * k_fact * (j + 2 * k + 1));
      t.c[k][j] = static_cast<double>(coef);
      if (coef * a_pow * b_pow > 1e-18L) t.degree[k] = j;
    }
    if (t.degree[k] >= 0) t.rows = k + 1;
  }
  return t;
}
constexpr SeriesTable kSeries = make_series_table();
static_assert(kSeries.degree[0] < kSeriesJ - 1, "kSeriesJ too small");
static_assert(kSeries.rows < kSeriesK, "kSeriesK too small");

// Psi - 1 from the series (the constant term left out, so that 1 - Psi keeps
// full relative precision for thin pieces). Horner in -a within each power
// of b, then in -b.
inline double psi_minus_one_series(double a, double b) {
  const double na = -a, nb = -b;
  // Unrolled, the rows' chains run side by side.
  double sum = 0;
#pragma GCC unroll 16
  for (int k = kSeries.rows - 1; k >= 1; --k) {
    const auto& c = kSeries.c[k];
    double p = c[kSeries.degree[k]];
#pragma GCC unroll 16
    for (int j = kSeries.degree[k] - 1; j >= 0; --j) p = p * na + c[j];
    sum = (sum + p) * nb;
  }
  const auto& c0 = kSeries.c[0];
  double p0 = c0[kSeries.degree[0]];
#pragma GCC unroll 16
  for (int j = kSeries.degree[0] - 1; j >= 1; --j) p0 = p0 * na + c0[j];
  return sum + p0 * na;
}

// Psi away from (0, 0), given zeta = e^{-(a+b)}. Completing the square:
//  b > 0: with x = a/(2 sqrt b), y = x + sqrt b,
//         Psi = e^{x^2}/sqrt(b) \int_x^y e^{-t^2} dt
//             = sqrt(pi)/(2 sqrt b) (erfcx(x) - e^{x^2 - y^2} erfcx(y)),  x^2 - y^2 = -(a+b);
//  b < 0: with k = -b, z1 = a/(2 sqrt k), z2 = z1 - sqrt k,
//         Psi = e^{-z1^2}/sqrt(k) \int_{z2}^{z1} e^{t^2} dt
//             = (D(z1) - e^{z2^2 - z1^2} D(z2)) / sqrt k,               z2^2 - z1^2 = -(a+b).
inline double psi_closed_form(double a, double b, double zeta, double one_minus_zeta) {
  // b too small to change Psi in double precision (relative effect ~ 2b/a^2):
  // Psi = (1 - e^{-a})/a, and zeta = e^{-a} to that precision.
  if (std::abs(b) <= 1e-17 * a * a) return one_minus_zeta / a;
  if (b > 0) {
    const double rb = std::sqrt(b), half_inv = 0.5 / rb, x = a * half_inv;
    return static_cast<double>(kSqrtPi) * half_inv * (erfcx_impl(x) - zeta * erfcx_impl(x + rb));
  }
  const double rk = std::sqrt(-b), half_inv = 0.5 / rk;
  // z2 from a + 2b = l tau_back, not z1 - rk, so that it is accurate near 0.
  const double z1 = a * half_inv, z2 = (a + 2 * b) * half_inv;
  return 2 * half_inv * (dawson_impl(z1) - zeta * dawson_impl(z2));
}

// What one linear piece needs, each to full relative precision:
// Psi, 1 - Psi, Psi - zeta and zeta, 1 - zeta with zeta = e^{-(a+b)} the
// transmittance of the piece.
struct Transmittance {
  double psi, one_minus_psi, psi_minus_zeta, zeta, one_minus_zeta;
};

inline Transmittance transmittance(double a, double b) {
  const double depth = a + b;  // optical depth: l (tau_f + tau_b) / 2
  Transmittance t;
  // 1 - zeta to full relative precision for thin pieces; zeta itself then
  // has absolute precision only, which is all its uses need (it enters Psi
  // as zeta * erfcx(y) <= Psi, and the colour as Psi - zeta).
  t.one_minus_zeta = -std::expm1(-depth);
  t.zeta = 1 - t.one_minus_zeta;
  if (a <= kSeriesMaxA && std::abs(b) <= kSeriesMaxB) {
    const double psi_m1 = psi_minus_one_series(a, b);
    t.psi = 1 + psi_m1;
    t.one_minus_psi = -psi_m1;
    t.psi_minus_zeta = t.one_minus_zeta + psi_m1;
  } else {
    t.psi = psi_closed_form(a, b, t.zeta, t.one_minus_zeta);
    t.one_minus_psi = 1 - t.psi;
    t.psi_minus_zeta = t.psi - t.zeta;
  }
  return t;
}

// ---------------------------------------------------------------------------
// Walking the transfer function's pieces for integrate_exact.
// Interval k (0..n) lies between points k-1 and k; intervals 0 and n are the
// constant extensions beyond the ends.
// ---------------------------------------------------------------------------

// The linear function of s on interval k.
struct Interval {
  const TransferPoint &lo, &hi;
  double inv_width;  // 0 beyond the ends, where lo == hi

  ColorAttenuation at(double s, double inv_unit) const {
    const double t = (s - lo.s) * inv_width, u = 1 - t;
    return {u * lo.r + t * hi.r, u * lo.g + t * hi.g, u * lo.b + t * hi.b,
            (u * lo.a + t * hi.a) * inv_unit};
  }
};

// A piece always lies inside its interval, and the walks below never pick an
// interval of zero width (the middle of a step).
Interval interval(const std::vector<TransferPoint>& p, size_t k) {
  const TransferPoint& lo = p[k == 0 ? 0 : k - 1];
  const TransferPoint& hi = p[k == p.size() ? k - 1 : k];
  return {lo, hi, hi.s > lo.s ? 1 / (hi.s - lo.s) : 0.0};
}

// First point with s above v: the interval just above v.
size_t interval_above(const std::vector<TransferPoint>& p, size_t from, double v) {
  while (from < p.size() && p[from].s <= v) ++from;
  return from;
}

// Segment of `length` with s rising from s0 to s1 (s0 < s1). s is linear
// along the ray, so a piece's length is its share of s1 - s0 (a ratio, which
// stays finite however close s0 and s1 are).
// `piece(front, back, length)` gets each linear piece in order.
template <class Piece>
void walk_up(const std::vector<TransferPoint>& p, double s0, double s1, double length,
             double inv_unit, Piece&& piece) {
  auto first = std::upper_bound(p.begin(), p.end(), s0,
                                [](double v, const TransferPoint& q) { return v < q.s; });
  size_t k = first - p.begin();
  double s = s0;
  for (;;) {
    const bool last = k == p.size() || p[k].s >= s1;
    const double e = last ? s1 : p[k].s;
    const Interval in = interval(p, k);
    piece(in.at(s, inv_unit), in.at(e, inv_unit), length * ((e - s) / (s1 - s0)));
    if (last) return;
    s = e;
    k = interval_above(p, k, s);  // skips the second point of a step
  }
}

// Segment with s falling from s0 to s1 (s0 > s1).
template <class Piece>
void walk_down(const std::vector<TransferPoint>& p, double s0, double s1, double length,
               double inv_unit, Piece&& piece) {
  // Interval k holds (s - eps, s]: the first point with s >= s0 closes it.
  auto first = std::lower_bound(p.begin(), p.end(), s0,
                                [](const TransferPoint& q, double v) { return q.s < v; });
  size_t k = first - p.begin();
  double s = s0;
  for (;;) {
    const bool last = k == 0 || p[k - 1].s <= s1;
    const double e = last ? s1 : p[k - 1].s;
    const Interval in = interval(p, k);
    piece(in.at(s, inv_unit), in.at(e, inv_unit), length * ((s - e) / (s0 - s1)));
    if (last) return;
    s = e;
    while (k > 0 && p[k - 1].s >= s) --k;  // skips the first point of a step
  }
}

// The linear pieces of a segment with s_front != s_back, front to back.
template <class Piece>
void for_each_piece(const TransferFunction& tf, double s_front, double s_back, double length,
                    double inv_unit, Piece&& piece) {
  if (s_front < s_back)
    walk_up(tf.points(), s_front, s_back, length, inv_unit, piece);
  else
    walk_down(tf.points(), s_front, s_back, length, inv_unit, piece);
}

// Attenuations per unit length beyond double's range (a transfer function's
// 1e300 over a unit distance of 1e-10) or near it: such a piece is opaque
// where it starts, and the formulas must not meet inf - inf or 0 * inf.
// An optical depth of 1e30 leaves a mean transmittance Psi below 1e-15: a
// piece deeper than that is integrated as one of that depth, with the
// same shape (attenuations in the same ratio), which changes the colour by
// less than 1e-15 (4e-8 where the attenuation rises from 0).
constexpr double kOpaqueDepth = 1e30;
constexpr double kLargestAttenuation = 1e300;  // (per unit length: the paper's formulas)

}  // namespace

namespace detail {
double erfcx(double x) { return erfcx_impl(x); }
double dawson(double x) { return dawson_impl(x); }
}  // namespace detail

double mean_transmittance(double a, double b) { return transmittance(a, b).psi; }

void integrate_paper(const ColorAttenuation& front, const ColorAttenuation& back, double length,
                     RayColor& acc) {
  // bunyk97.md: O' = o, C' = c (1 - O) with c, o linear over the segment.
  const double dz = length, o_prev = acc.a;
  const double oc = std::min(front.a, kLargestAttenuation), on = std::min(back.a, kLargestAttenuation);
  const double k1 = 0.5 * (1 - o_prev) * dz, k2 = dz * dz / 24;
  auto channel = [&](double cc, double cn) {
    return k1 * (cc + cn) - k2 * (3 * cc * oc + 5 * cn * oc + cc * on + 3 * cn * on);
  };
  acc.r += channel(front.r, back.r);
  acc.g += channel(front.g, back.g);
  acc.b += channel(front.b, back.b);
  acc.a = std::min(1.0, o_prev + 0.5 * (oc + on) * dz);
}

void integrate_linear_piece(const ColorAttenuation& front, const ColorAttenuation& back,
                            double length, RayColor& acc) {
  // T(u) = exp(-(a u + b u^2)) along the piece (u in [0,1]); the emitted light
  // I = \int c tau T ds = \int_0^1 c (-dT/du) du = c_f - c_b zeta + (c_b - c_f) Psi
  //   = c_f (1 - Psi) + c_b (Psi - zeta), composited behind what is in front.
  double a = length * front.a, b = 0.5 * length * (back.a - front.a);
  const double most = std::max(front.a, back.a);
  if (length * most > kOpaqueDepth) [[unlikely]] {  // (also where a product overflowed)
    const double tf = std::min(front.a, kLargestAttenuation), tb = std::min(back.a, kLargestAttenuation);
    const double scaled = kOpaqueDepth / std::max(tf, tb);
    a = scaled * tf;
    b = 0.5 * scaled * (tb - tf);
  }
  const Transmittance t = transmittance(a, b);
  const double visible = 1 - acc.a;
  const double wf = visible * t.one_minus_psi, wb = visible * t.psi_minus_zeta;
  acc.r += wf * front.r + wb * back.r;
  acc.g += wf * front.g + wb * back.g;
  acc.b += wf * front.b + wb * back.b;
  acc.a += visible * t.one_minus_zeta;
}

void integrate_exact(const TransferFunction& tf, double s_front, double s_back, double length,
                     double inv_unit, RayColor& acc) {
  if (s_front == s_back) {
    ColorAttenuation v = tf.at(s_front);
    v.a *= inv_unit;
    integrate_linear_piece(v, v, length, acc);
    return;
  }
  for_each_piece(tf, s_front, s_back, length, inv_unit,
                 [&](const ColorAttenuation& f, const ColorAttenuation& b, double l) {
                   integrate_linear_piece(f, b, l, acc);
                 });
}

void integrate_additive(const TransferFunction& tf, double s_front, double s_back, double length,
                        double inv_unit, AdditiveSum& acc) {
  // Colour and attenuation linear over a piece: \int c tau over it is the
  // product of two linear functions, l (2 c_f t_f + c_f t_b + c_b t_f + 2 c_b t_b) / 6.
  auto piece = [&](const ColorAttenuation& f, const ColorAttenuation& b, double l) {
    auto emitted = [&](double cf, double cb) {
      return l * (2 * cf * f.a + cf * b.a + cb * f.a + 2 * cb * b.a) / 6;
    };
    acc.r += emitted(f.r, b.r);
    acc.g += emitted(f.g, b.g);
    acc.b += emitted(f.b, b.b);
    acc.depth += 0.5 * l * (f.a + b.a);
  };
  if (s_front == s_back) {
    ColorAttenuation v = tf.at(s_front);
    v.a *= inv_unit;
    piece(v, v, length);
    return;
  }
  for_each_piece(tf, s_front, s_back, length, inv_unit, piece);
}

RayColor value_color(const TransferFunction& tf, double s) {
  const ColorAttenuation v = tf.at(s);
  const double opacity = -std::expm1(-v.a);
  return {v.r * opacity, v.g * opacity, v.b * opacity, opacity};
}

namespace {
// The names in the enum's order.
constexpr const char* kIntegratorNames[] = {"paper", "exact"};
}  // namespace

const char* integrator_name(Integrator integrator) { return kIntegratorNames[int(integrator)]; }

std::optional<Integrator> parse_integrator(std::string_view name) {
  for (size_t i = 0; i < std::size(kIntegratorNames); ++i)
    if (name == kIntegratorNames[i]) return Integrator(i);
  return std::nullopt;
}

std::span<const char* const> integrator_names() { return kIntegratorNames; }

namespace {
constexpr const char* kBlendNames[] = {"composite", "maximum", "minimum", "average", "additive", "isosurface"};
}  // namespace

const char* blend_name(BlendMode mode) { return kBlendNames[int(mode)]; }

std::optional<BlendMode> parse_blend(std::string_view name) {
  for (size_t i = 0; i < std::size(kBlendNames); ++i)
    if (name == kBlendNames[i]) return BlendMode(i);
  return std::nullopt;
}

std::span<const char* const> blend_names() { return kBlendNames; }

}  // namespace tetcast
