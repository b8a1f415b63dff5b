// The edge test on packets, shared by visibility and the walk.
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/exact_sum.hpp"
#include "simd/packet_kernels.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// ---------------------------------------------------------------------------
// The edge test, W pixels at a time.
//
// Visibility and the test kernel use the same canonical evaluation as the
// scalar reference: from the lower point index to the higher one, negated
// for the other direction, exact zeros decided by the symbolic tie rule,
// so two triangles that share an edge see bitwise-opposite values and
// signs. The walk evaluates its edges in another form (walk_edge) with the
// same exact signs.
template <int W>
struct Edge {
  typename Pack<W>::F value;  // twice the signed area of (a, b, p), direction a -> b
  typename Pack<W>::F len2;   // squared projected length of the edge
  typename Pack<W>::I pos, neg;  // sign masks (both 0 for a zero-length edge)
  uint32_t zeros = 0;  // walk_edge: lanes whose value is an exact zero
};

// The signs of the edge lo -> hi (lower point index first) at p, and its
// value e. Signs the rounding cannot have flipped come from e (Shewchuk's
// bound for this expression in float); the rest are computed exactly,
// lane by lane, with the tie rule for exact zeros.
template <int W>
inline void canonical_edge(typename Pack<W>::F lx, typename Pack<W>::F ly, typename Pack<W>::F hx,
                           typename Pack<W>::F hy, typename Pack<W>::F dx, typename Pack<W>::F dy,
                           typename Pack<W>::F px, typename Pack<W>::F py, typename Pack<W>::F& e,
                           typename Pack<W>::I& pos, typename Pack<W>::I& neg) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const F left = dx * (py - ly), right = dy * (px - lx);
  e = left - right;
  const F bound = 1.8e-7f * (F(I(left) & 0x7FFFFFFF) + F(I(right) & 0x7FFFFFFF));
  pos = e > bound;
  neg = e < -bound;
  uint32_t unsure = mask_bits<W>(~(pos | neg));
  while (unsure) [[unlikely]] {
    const int k = __builtin_ctz(unsure);
    unsure &= unsure - 1;
    int sign = exact::float_edge_sign(lx[k], ly[k], hx[k], hy[k], px[k], py[k]);
    if (sign == 0) sign = exact::tie_sign(float(lx[k]), float(ly[k]), float(hx[k]), float(hy[k]));
    pos[k] = sign > 0 ? -1 : 0;
    neg[k] = sign < 0 ? -1 : 0;
  }
}

// The walk's edge from the new point d to a carried point q, both given
// relative to the pixel centre p: the value is (d - p) x (q - p), equal to
// the canonical form's in exact arithmetic, with Shewchuk's error bound
// for exactly this expression. The signs are exact either way (lanes
// within the bound are computed exactly, exact zeros by the tie rule on
// the canonical order), so every tet around an edge sees the same signs,
// and the carried differences save the canonical form's per-lane swaps.
template <int W>
inline Edge<W> walk_edge(const ScreenF& sp, typename Pack<W>::I live, typename Pack<W>::I id,
                         typename Pack<W>::F dx, typename Pack<W>::F dy, typename Pack<W>::I iq,
                         typename Pack<W>::F qx, typename Pack<W>::F qy, typename Pack<W>::F px,
                         typename Pack<W>::F py) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const F left = dx * qy, right = dy * qx;
  Edge<W> e;
  e.value = left - right;
  const F bound = 1.8e-7f * (F(I(left) & 0x7FFFFFFF) + F(I(right) & 0x7FFFFFFF));
  e.pos = e.value > bound;
  e.neg = e.value < -bound;
  const F ex = qx - dx, ey = qy - dy;
  e.len2 = ex * ex + ey * ey;
  // Retired lanes hold stale points (often all equal): never exact work.
  uint32_t unsure = mask_bits<W>(live & ~(e.pos | e.neg));
  while (unsure) [[unlikely]] {
    const int k = __builtin_ctz(unsure);
    unsure &= unsure - 1;
    const bool flip = id[k] > iq[k];  // d -> q runs from the higher index
    const uint32_t lo = uint32_t(flip ? iq[k] : id[k]), hi = uint32_t(flip ? id[k] : iq[k]);
    int sign = exact::float_edge_sign(sp.x[lo], sp.y[lo], sp.x[hi], sp.y[hi], px[k], py[k]);
    if (sign == 0) {
      e.value[k] = 0;
      e.zeros |= 1u << k;
      sign = exact::tie_sign(sp.x[lo], sp.y[lo], sp.x[hi], sp.y[hi]);
    }
    if (flip) sign = -sign;
    e.pos[k] = sign > 0 ? -1 : 0;
    e.neg[k] = sign < 0 ? -1 : 0;
  }
  return e;
}

// The scalar form for one lane's bookkeeping (interpolation at an entry
// face): values only, so it needs no tie rule.
inline float edge_value(uint32_t ia, float ax, float ay, uint32_t ib, float bx, float by, float px,
                        float py) {
  const bool flip = ia > ib;
  const float lx = flip ? bx : ax, ly = flip ? by : ay, hx = flip ? ax : bx, hy = flip ? ay : by;
  const float e = (hx - lx) * (py - ly) - (hy - ly) * (px - lx);
  return flip ? -e : e;
}

// A triangle's three edges, ordered canonically once (lower point index
// first) and broadcast to all lanes.
template <int W>
struct TrianglePack {
  typename Pack<W>::F lx[3], ly[3], hx[3], hy[3], dx[3], dy[3];
  bool flip[3];
};

template <int W>
inline TrianglePack<W> triangle_pack(const ScreenF& sp, uint32_t u, uint32_t v, uint32_t w) {
  using F = typename Pack<W>::F;
  const uint32_t ids[3] = {u, v, w};
  TrianglePack<W> t;
  for (int k = 0; k < 3; ++k) {
    const uint32_t a = ids[k], b = ids[k == 2 ? 0 : k + 1];
    t.flip[k] = a > b;
    const uint32_t lo = t.flip[k] ? b : a, hi = t.flip[k] ? a : b;
    t.lx[k] = splat<F>(sp.x[lo]);
    t.ly[k] = splat<F>(sp.y[lo]);
    t.hx[k] = splat<F>(sp.x[hi]);
    t.hy[k] = splat<F>(sp.y[hi]);
    t.dx[k] = t.hx[k] - t.lx[k];
    t.dy[k] = t.hy[k] - t.ly[k];
  }
  return t;
}

// Lanes whose pixel centre a front-facing triangle covers: all three edge
// tests negative (the visibility rule); value[k] is the edge k -> k+1.
template <int W>
inline typename Pack<W>::I front_inside(const TrianglePack<W>& t, typename Pack<W>::F px,
                                        typename Pack<W>::F py, typename Pack<W>::F value[3]) {
  typename Pack<W>::I inside = ~typename Pack<W>::I{};
  for (int k = 0; k < 3; ++k) {
    typename Pack<W>::F e;
    typename Pack<W>::I pos, neg;
    canonical_edge<W>(t.lx[k], t.ly[k], t.hx[k], t.hy[k], t.dx[k], t.dy[k], px, py, e, pos, neg);
    value[k] = t.flip[k] ? -e : e;
    inside &= t.flip[k] ? pos : neg;
  }
  return inside;
}

}  // namespace
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
