// A segment's colour and opacity on packets: the paper's formulas, and the
// exact model piece by piece between the transfer function's points; the
// integrate_segments test kernel.
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/exact_integration-inl.hpp"
#include "simd/packet_kernels.hpp"
#include "simd/transfer_pack-inl.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// The paper's formulas (bunyk97.md): colour and attenuation linear in z,
// opacity additive and clamped at 1.
template <int W>
inline void integrate_paper(const typename Pack<W>::F front[4], const typename Pack<W>::F back[4],
                            typename Pack<W>::F length, typename Pack<W>::F color[4]) {
  using F = typename Pack<W>::F;
  const F k1 = 0.5f * (1.0f - color[3]) * length, k2 = length * length * (1.0f / 24);
  // 3 f t_f + 5 b t_f + f t_b + 3 b t_b = f (3 t_f + t_b) + b (5 t_f + 3 t_b)
  const F p = vfma<W>(splat<F>(3.0f), front[3], back[3]);
  const F q = vfma<W>(splat<F>(5.0f), front[3], 3.0f * back[3]);
  for (int c = 0; c < 3; ++c) {
    const F second = vfma<W>(front[c], p, back[c] * q);
    color[c] = vfma<W>(k1, front[c] + back[c], vfma<W>(-k2, second, color[c]));
  }
  color[3] = vmin(splat<F>(1.0f), vfma<W>(0.5f * (front[3] + back[3]), length, color[3]));
}

// Whether every lane in `todo` goes from s0 to s1 without reaching a
// control point: both strictly between the points around s0 (`le` of them
// are <= s0). NaN lanes fail, and take the general path.
template <int W>
inline bool one_piece(const TransferPack<W>& tf, typename Pack<W>::I todo, typename Pack<W>::F s0,
                      typename Pack<W>::F s1, typename Pack<W>::I le) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const float inf = __builtin_inff();
  const F below = le > 0 ? tf.lo[tf.clamp_segment(le - 1)] : splat<F>(-inf);
  const F above = le < tf.points ? tf.lo[tf.clamp_segment(le)] : splat<F>(inf);
  const I inside = (below < s0) & (below < s1) & (s0 < above) & (s1 < above);
  return mask_bits<W>(todo & ~inside) == 0;
}

// Whether the one-piece check of integrate_exact is worth making: it pays
// where most packets cross no control point (fine meshes, few points) and
// costs a mispredicted branch where most do cross (many points). A
// saturating score of recent calls: +2 for a call of one piece, -3 for
// more, so the check runs while more than 3 in 5 calls are one piece.
struct OnePieceOdds {
  int score = 15;
  bool worth_checking() const { return score >= 8; }
  void record(bool one_piece) {
    score = one_piece ? (score > 13 ? 15 : score + 2) : (score < 3 ? 0 : score - 3);
  }
};

// Most segments of a fine mesh cross no control point: one piece, and
// `below` stays. (Always inlined: in the exact walker 1-4% faster than a
// call. When one walker served both integrators, inlining it cost the
// paper integrator's walk 6%.)
template <int W>
[[gnu::always_inline]] inline void integrate_one_piece(const WalkInputs& in, const TransferPack<W>& tf,
                                                       typename Pack<W>::I todo, typename Pack<W>::F s1,
                                                       typename Pack<W>::F length, typename Pack<W>::F front[4],
                                                       typename Pack<W>::F color[4], typename Pack<W>::I below) {
  typename Pack<W>::F back[4];
  tf.value(tf.clamp_segment(below - 1), s1, back);
  integrate_piece_onward<W>(in, todo, front, back, length, color);
}

// Where a lane's next piece of a segment s -> s1 ends (integrate_pieces),
// worked out before the piece is integrated.
template <int W>
struct NextPiece {
  typename Pack<W>::F end, length;
  typename Pack<W>::I segment;  // the transfer function's segment the piece lies in
  typename Pack<W>::I end_segment;  // the segment whose values the end takes
  typename Pack<W>::I n;        // n (see integrate_pieces) at the end
  typename Pack<W>::I todo;     // lanes with a piece after this one
};

// The lanes' travel along s: up (or flat) or down, and how a length along
// s becomes one along the ray.
template <int W>
struct Travel {
  typename Pack<W>::I up, flat, ahead, onward;
  typename Pack<W>::F s1, length, scale;
};

template <int W>
inline NextPiece<W> next_piece(const TransferPack<W>& tf, const Travel<W>& t, typename Pack<W>::I todo,
                               typename Pack<W>::I n, typename Pack<W>::F s) {
  using I = typename Pack<W>::I;
  NextPiece<W> p;
  p.segment = tf.clamp_segment(n - 1);
  const I next = n + t.ahead;
  const I has_next = (next >= 0) & (next < tf.points);
  const typename Pack<W>::F point = tf.lo[tf.clamp_segment(next)];
  p.end = has_next ? (t.up ? vmin(t.s1, point) : vmax(t.s1, point)) : t.s1;
  const I reached = has_next & (p.end == point);
  // A piece ending on a control point takes the point's own values (from
  // the segment beyond it going up, from this one going down, where
  // next == segment), as a fresh lookup there would.
  p.end_segment = reached ? next : p.segment;
  p.length = t.flat ? t.length : (p.end - s) * t.scale;
  p.n = n + (todo & reached & t.onward);
  // Done at s1, or with no control point left in the direction of travel
  // (then this piece ended at s1; also ends NaN lanes).
  p.todo = todo & ~((p.end == t.s1) | ~has_next);
  return p;
}

// The `exact` model over one segment per lane, s0 -> s1 over `length`:
// piece by piece between the control points that s crosses (the lanes
// loop together until the one with the most pieces is done). `front`
// holds the transfer function at s0 and is left at s1: a segment starts
// where the last one ended, so each piece looks up only its back (unless
// the function has steps, where the two sides differ). Likewise `below`,
// how many control points are <= s0, is left at the count for s1: the
// pieces cross the points one by one, so without steps the counts follow
// from it without comparing s with every point.
template <int W>
[[gnu::noinline]] void integrate_pieces(const WalkInputs& in, const TransferPack<W>& tf,
                                        typename Pack<W>::I todo, typename Pack<W>::F s0,
                                        typename Pack<W>::F s1, typename Pack<W>::F length,
                                        typename Pack<W>::F front[4], typename Pack<W>::F color[4],
                                        typename Pack<W>::I& below, OnePieceOdds& odds) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  // A lane goes up (or stays: flat) or down. n counts the control points
  // behind it: those <= s going up, those < s going down (points ascend,
  // strictly but at steps). The piece's segment is then n - 1 either way,
  // and the next point ahead is n up, n - 1 down.
  Travel<W> t;
  t.up = s1 >= s0;
  t.flat = s1 == s0;
  t.ahead = t.up ? I{} : splat<I>(-1);  // next point: n + ahead
  t.onward = t.up ? splat<I>(1) : splat<I>(-1);
  t.s1 = s1;
  t.length = length;
  t.scale = length / (t.flat ? splat<F>(1.0f) : s1 - s0);
  F s = s0;
  int pieces = 0;
  I n;
  if (tf.steps) n = t.up ? below : tf.count_below(s0, true);
  else n = below + (~t.up & (below > 0) & (tf.lo[tf.clamp_segment(below - 1)] == s0));  // true is -1
  if (kVectorRegisters >= 32 && !tf.steps) {
    // The first two pieces set up before either is integrated, so their
    // integrations overlap (only the colour each adds waits on the
    // other): a segment that reaches a control point most often crosses
    // one. With 32 vector registers: AVX-512's walk 0-1% faster with five
    // control points and 2-5% with thirty; AVX2's 2-6% slower.
    const NextPiece<W> a = next_piece<W>(tf, t, todo, n, s);
    const NextPiece<W> b = next_piece<W>(tf, t, a.todo, a.n, a.end);
    F back_a[4], back_b[4];
    tf.value(a.end_segment, a.end, back_a);
    tf.value(b.end_segment, b.end, back_b);
    integrate_piece_onward<W>(in, todo, front, back_a, a.length, color);
    pieces = 1;
    if (mask_bits<W>(a.todo)) {
      integrate_piece_onward<W>(in, a.todo, front, back_b, b.length, color);
      pieces = 2;
    }
    s = b.end;
    n = b.n;
    todo = b.todo;
  }
  while (mask_bits<W>(todo)) {
    ++pieces;
    const NextPiece<W> p = next_piece<W>(tf, t, todo, n, s);
    // Where the function jumps, the front takes the value of this piece.
    if (tf.steps) tf.value(p.segment, s, front);
    F back[4];
    tf.value(p.end_segment, p.end, back);
    integrate_piece_onward<W>(in, todo, front, back, p.length, color);
    s = p.end;
    n = p.n;
    todo = p.todo;
  }
  // Going down, n counts the points < s1; below counts those <= s1.
  // (A lane whose s0 is NaN comes back with a count the colour no longer
  // needs: its colour is NaN by then.)
  if (tf.steps) below = tf.count_below(s1, false);
  else below = t.up ? n : n - ((n < tf.points) & (tf.lo[tf.clamp_segment(n)] == s1));
  odds.record(pieces <= 1);
}

// The `exact` model over one segment per lane: one piece when no lane
// reaches a control point (while that is likely), else piece by piece.
template <int W>
[[gnu::always_inline]] inline void integrate_exact_inline(
    const WalkInputs& in, const TransferPack<W>& tf, typename Pack<W>::I todo, typename Pack<W>::F s0,
    typename Pack<W>::F s1, typename Pack<W>::F length, typename Pack<W>::F front[4],
    typename Pack<W>::F color[4], typename Pack<W>::I& below, OnePieceOdds& odds) {
  if (!tf.steps && odds.worth_checking() && one_piece(tf, todo, s0, s1, below)) {
    integrate_one_piece<W>(in, tf, todo, s1, length, front, color, below);
    odds.record(true);
  } else {
    integrate_pieces<W>(in, tf, todo, s0, s1, length, front, color, below, odds);
  }
}
template <int W>
inline void integrate_exact_call(const WalkInputs& in, const TransferPack<W>& tf, typename Pack<W>::I todo,
                                 typename Pack<W>::F s0, typename Pack<W>::F s1, typename Pack<W>::F length,
                                 typename Pack<W>::F front[4], typename Pack<W>::F color[4],
                                 typename Pack<W>::I& below, OnePieceOdds& odds) {
  integrate_exact_inline<W>(in, tf, todo, s0, s1, length, front, color, below, odds);
}
// Forced inline with 32 vector registers (AVX-512: the exact walk 2-3%
// faster than with a call); with 16 (AVX2, SSE4) left to GCC, since
// forcing it inline or out of line was 2-3% slower there.
template <int W>
[[gnu::always_inline]] inline void integrate_exact(const WalkInputs& in, const TransferPack<W>& tf,
                                                   typename Pack<W>::I todo, typename Pack<W>::F s0,
                                                   typename Pack<W>::F s1, typename Pack<W>::F length,
                                                   typename Pack<W>::F front[4], typename Pack<W>::F color[4],
                                                   typename Pack<W>::I& below, OnePieceOdds& odds) {
  if constexpr (kVectorRegisters >= 32) integrate_exact_inline<W>(in, tf, todo, s0, s1, length, front, color, below, odds);
  else integrate_exact_call<W>(in, tf, todo, s0, s1, length, front, color, below, odds);
}

template <int W>
void integrate_segments(const WalkInputs& in, const float* s0, const float* s1, const float* length,
                        uint32_t n, float* rgba) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  const TransferPack<W> tf(in.transfer);
  for (uint32_t first = 0; first < n; first += W) {
    F front{}, back{}, len{}, color[4]{};
    I todo{};
    const uint32_t count = n - first < W ? n - first : W;
    for (uint32_t k = 0; k < count; ++k) {
      front[k] = s0[first + k];
      back[k] = s1[first + k];
      len[k] = length[first + k];
      todo[k] = -1;
      for (int c = 0; c < 4; ++c) color[c][k] = rgba[4 * (first + k) + c];
    }
    F f[4];
    tf.at(front, f);
    if (in.exact) {
      I below = tf.count_below(front, false);
      OnePieceOdds odds;
      integrate_exact<W>(in, tf, todo, front, back, len, f, color, below, odds);
    } else {
      F b[4];
      tf.at(back, b);
      integrate_paper<W>(f, b, len, color);
    }
    for (uint32_t k = 0; k < count; ++k)
      for (int c = 0; c < 4; ++c) rgba[4 * (first + k) + c] = color[c][k];
  }
}

}  // namespace
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
