// The transfer function on packets (WalkInputs::transfer as per-lane look-ups).
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/packet_kernels.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// The transfer function per lane (the packet `paper` integrator).
template <int W>
struct TransferPack {
  SmallTable<W> lo, r, g, b, a, dr, dg, db, da;
  int points = 0;
  float first = 0, last = 0;
  bool steps = false;  // two control points at one s: a jump there
  const TransferTable* table = nullptr;

  explicit TransferPack(const TransferTable& t) : table(&t) {
    for (int p = 0; p + 1 < t.points; ++p) steps |= t.lo[p] == t.lo[p + 1];
    lo = {t.lo, t.points};
    const float* values[8] = {t.r, t.g, t.b, t.a, t.dr, t.dg, t.db, t.da};
    SmallTable<W>* tables[8] = {&r, &g, &b, &a, &dr, &dg, &db, &da};
    for (int c = 0; c < 8; ++c) *tables[c] = {values[c], t.points};
    points = t.points;
    first = t.lo[0];
    last = t.lo[t.points - 1];
  }

  // How many control points are <= s (or < s when `strict`). Up to 32,
  // compared with every point (independent compares; a binary search is a
  // chain of dependent table reads, slower here).
  typename Pack<W>::I count_below(typename Pack<W>::F s, bool strict) const {
    using I = typename Pack<W>::I;
    I c{};
    if (points <= 32) {
#pragma GCC unroll 32
      for (int p = 0; p < 32; ++p) {
        if (p == points) break;
        c -= strict ? s > lo.data[p] : s >= lo.data[p];  // true is -1
      }
      return c;
    }
    int step = 1;
    while (2 * step <= points) step *= 2;
    for (; step >= 1; step /= 2) {
      const I cand = c + step;
      const I safe = (cand <= points ? cand : splat<I>(points)) - 1;
      const typename Pack<W>::F v = lo[safe];
      c = (cand <= points) & (strict ? v < s : v <= s) ? cand : c;
    }
    return c;
  }
  // Both counts. Without steps, the points < s are those <= s but one
  // that equals s: one table read instead of a second pass, which pays
  // from about 8 points.
  void count_below(typename Pack<W>::F s, typename Pack<W>::I& le, typename Pack<W>::I& lt) const {
    using I = typename Pack<W>::I;
    le = count_below(s, false);
    if (steps || points <= 8) {
      lt = count_below(s, true);
      return;
    }
    const I below = le - 1;
    lt = ((le > 0) & (lo[vmax(below, I{})] == s)) ? below : le;
  }
  typename Pack<W>::I clamp_segment(typename Pack<W>::I k) const {
    using I = typename Pack<W>::I;
    return vmin(vmax(k, I{}), splat<I>(points - 1));
  }
  // The values of segment k (linear, clamped to the ends) at s.
  void value(typename Pack<W>::I k, typename Pack<W>::F s, typename Pack<W>::F out[4]) const {
    s = vmin(vmax(s, splat<typename Pack<W>::F>(first)), splat<typename Pack<W>::F>(last));
    const typename Pack<W>::F t = s - lo[k];
    out[0] = vfma<W>(t, dr[k], r[k]);
    out[1] = vfma<W>(t, dg[k], g[k]);
    out[2] = vfma<W>(t, db[k], b[k]);
    out[3] = vfma<W>(t, da[k], a[k]);
  }
  // TransferFunction::at: at a control point, the segment above it.
  // `below` is count_below(s, false) when the caller has it.
  void at(typename Pack<W>::F s, typename Pack<W>::I below, typename Pack<W>::F out[4]) const {
    value(clamp_segment(below - 1), s, out);
  }
  void at(typename Pack<W>::F s, typename Pack<W>::F out[4]) const { at(s, count_below(s, false), out); }
  // The same for one value (a lane entering the mesh), in scalar code.
  // Up to 32 points, every point compared without a branch on the
  // result: the loop's length is the same for every ray, and its exit is
  // predicted (AVX2's exact walk 3.5% faster than stopping at the first
  // point above s). Beyond, stopping there.
  int count_below(float s) const {
    int c = 0;
    if (points <= 32) {
      for (int p = 0; p < points; ++p) c += lo.data[p] <= s;
    } else {
      while (c < points && lo.data[c] <= s) ++c;
    }
    return c;
  }
  void at(float s, int below, float out[4]) const {
    const TransferTable& t = *table;
    const int k = below < 1 ? 0 : below > points ? points - 1 : below - 1;
    // Compared, not fmaxf and fminf: GCC makes those library calls. NaN
    // goes to `first`, as with fmaxf (and as value() does on packets).
    s = s > first ? s : first;
    s = s < last ? s : last;
    const float d = s - t.lo[k];
    out[0] = __builtin_fmaf(d, t.dr[k], t.r[k]);
    out[1] = __builtin_fmaf(d, t.dg[k], t.g[k]);
    out[2] = __builtin_fmaf(d, t.db[k], t.b[k]);
    out[3] = __builtin_fmaf(d, t.da[k], t.a[k]);
  }
};

}  // namespace
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
