// The packet kernels, written once for the W = kLanes lanes of any
// instruction set and compiled once per instruction set of the table by
// kernels_<isa>.cpp (which defines TETCAST_KERNEL_ISA). What differs between
// instruction sets is in simd/vec.hpp. Interface and rules:
// simd/packet_kernels.hpp.
#include "simd/exact_sum.hpp"
#include "simd/packet_kernels.hpp"
#include "simd/vec.hpp"


namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

constexpr uint32_t kNoNeighbor = 0xFFFFFFFFu;

// Packets walked together per tile (measured on Blunt Fin, paper
// integrator, AVX-512: with gathers 29 cycles per sample with 1, 21 with 2,
// 29 with 3, 26 with 4; with the row loads 13.0 with 1, 12.7 with 2, 22
// with 3: more packets spill registers and leave lanes idle at the end of
// a tile).
constexpr int kGroups = 2;

// Local vertices of face f of a tet in outward order; f is the opposite
// vertex (the same table as connectivity's kFaceVertices).
constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

// Tables of 16 small values, read per lane by lut16:
// kFace[f][m] at 4f + m, the place m of vertex a in kFace[f] at 4f + a,
// and x mod 3 at x.
template <class Entry>
constexpr ByteTable16 byte_table(Entry entry) {
  ByteTable16 t{};
  for (int x = 0; x < 16; ++x) t.v[x] = uint8_t(entry(x));
  return t;
}
constexpr ByteTable16 kFaceVertex = byte_table([](int x) { return x % 4 < 3 ? kFace[x / 4][x % 4] : 0; });
constexpr ByteTable16 kFacePlace = byte_table([](int x) {
  for (int m = 0; m < 3; ++m)
    if (kFace[x / 4][m] == x % 4) return m;
  return 0;
});
constexpr ByteTable16 kMod3 = byte_table([](int x) { return x % 3; });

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

// ---------------------------------------------------------------------------
// Visibility: each candidate triangle of a tile is tested on blocks of
// pixel centres (4x4 for 16 lanes, 4x2 for 8, 2x2 for 4), so the lanes
// follow the shape of small triangles.
template <int W>
struct BlockShape {
  static constexpr int width = W == 4 ? 2 : 4;
  static constexpr int shift = W == 4 ? 1 : 2;  // log2(width)
  static constexpr int height = W / width;
};

template <int W>
uint32_t tile_hits(const ScreenF& sp, const VisibilityTile& tile, PixelEntry* entries, uint16_t* pixels) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  using Shape = BlockShape<W>;
  const I lane = lane_index<I>();
  const I ox = lane & (Shape::width - 1), oy = lane >> Shape::shift;
  const TileRect& r = tile.rect;
  uint32_t appended = 0;
  for (uint32_t n = 0; n < tile.count; ++n) {
    const TriangleCandidate& c = tile.candidates[tile.items[n]];
    const int i0 = c.i0 > r.x0 ? c.i0 : r.x0, i1 = c.i1 < r.x1 - 1 ? c.i1 : r.x1 - 1;
    const int j0 = c.j0 > r.y0 ? c.j0 : r.y0, j1 = c.j1 < r.y1 - 1 ? c.j1 : r.y1 - 1;
    const TrianglePack<W> t = triangle_pack<W>(sp, c.u, c.v, c.w);
    const float zu = sp.z[c.u], zv = sp.z[c.v], zw = sp.z[c.w];
    for (int j = j0; j <= j1; j += Shape::height)
      for (int i = i0; i <= i1; i += Shape::width) {
        const I pi = ox + i, pj = oy + j;
        const F px = __builtin_convertvector(pi, F) + 0.5f;
        const F py = __builtin_convertvector(pj, F) + 0.5f;
        F e[3];
        const I inside = front_inside<W>(t, px, py, e) & (pi <= i1) & (pj <= j1);
        const uint32_t bits = mask_bits<W>(inside);
        // (Compress stores append without a branch on the hits: on AVX-512
        // the branch was mispredicted often, and an empty block appends
        // nothing.)
        if (!kCompressStore && !bits) continue;
        // Barycentric weights from the edge values, as the scalar path.
        const F sum = e[0] + e[1] + e[2];
        const F interpolated = (e[1] * zu + e[2] * zv + e[0] * zw) /
                               (sum == 0 ? splat<F>(1.0f) : sum);
        const F depth = sum == 0 ? splat<F>((zu + zv + zw) / 3) : interpolated;
        appended += append_lanes<W>(bits, depth, (pj - r.y0) * kTileSize + (pi - r.x0), c.face,
                                    entries + appended, pixels + appended);
      }
  }
  return appended;
}

template <int W>
void points_in_triangle(const ScreenF& sp, uint32_t u, uint32_t v, uint32_t w, const float* px,
                        const float* py, uint32_t n, uint8_t* inside) {
  using F = typename Pack<W>::F;
  const TrianglePack<W> t = triangle_pack<W>(sp, u, v, w);
  for (uint32_t first = 0; first < n; first += W) {
    F x{}, y{};
    const uint32_t count = n - first < W ? n - first : W;
    if (count == W) {
      __builtin_memcpy(&x, px + first, sizeof x);
      __builtin_memcpy(&y, py + first, sizeof y);
    } else {
      for (uint32_t k = 0; k < count; ++k) {
        x[k] = px[first + k];
        y[k] = py[first + k];
      }
    }
    F e[3];
    const uint32_t bits = mask_bits<W>(front_inside<W>(t, x, y, e));
    for (uint32_t k = 0; k < count; ++k) inside[first + k] = (bits >> k) & 1;
  }
}

// ---------------------------------------------------------------------------
// Ray casting: one ray per lane, every lane in its own tet.
//
// A lane enters tet T through face (a, b, c) (outward order, all edge
// tests negative) and d is the opposite point. The exit is one of the
// three faces through d, decided by the signs of the edges d->a, d->b,
// d->c alone: the face opposite a, (d, c, b), when d->c is positive and
// d->b negative; cyclically for b and c. Exactly one holds for consistent
// signs; a lane where none holds is redone on the double-precision path.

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

#include "simd/exact_integration.hpp"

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
struct Lanes {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  I live{}, tet{}, face{}, steps{}, samples{};
  F px{}, py{}, z{}, s{};
  // The scalar at z as integrated (s itself, or s * h for perspective
  // frames), the screen Z where the ray ends, the ray's length per unit h
  // (perspective), and the screen Z where the opacity reached the
  // threshold of the output depth.
  F value{}, z_end{}, k{}, depth{};
  // Where the ray last left the mesh: parts overlapping in space are
  // integrated only beyond it (each stretch once, from the part entered
  // first, as the scalar path and the reference).
  F covered{};
  F color[4]{};  // premultiplied, front to back
  F front[4]{};  // transfer function at value
  I below{};     // how many transfer function control points are <= value
  // The tet's point opposite the entry face (from the link that led here,
  // WalkInputs::links), and where the entry face's slots are in the tet:
  // slot s holds vertex kFace[face][(rot + s) mod 3].
  I d{}, rot{};
  RowIndex<W> tet_rows, d_rows;  // tet and d, taken out of the vectors (see prefetch())
  // The entry face's points in three slots, in the tet's outward order up
  // to rotation: the previous exit face, or the list entry's face (see
  // step()). entry_e[j] is the edge value at the pixel of the edge between
  // the other two slots, slot j+1 -> slot j+2 (negative on entry).
  I entry_id[3]{};
  // entry_x and entry_y relative to the pixel centre (see walk_edge).
  F entry_x[3]{}, entry_y[3]{}, entry_z[3]{}, entry_s[3]{}, entry_e[3]{};
  uint32_t cursor[W], end[W];
  int pixel[W];
  uint8_t flags[W];
};

// Where the walk's scalars come from: the point field, interpolated on the
// entry and exit faces, or one constant per tet (cell data rendered
// exactly: the homogeneous integral within each cell).
struct PointScalars {
  static constexpr bool kPerCell = false;
};
struct CellScalars {
  static constexpr bool kPerCell = true;
};

// How the walk integrates a segment: a policy the walker is compiled for
// (the paper's formulas, or the exact model piece by piece between the
// transfer function's points), so neither carries the other's code.
// The blend modes other than composite are policies of the same kind
// (tetcast's ray modes, src/integration/ray_modes.hpp): they keep their
// state in the lane's colour and turn it into the pixel at the end.
enum class LaneBlend { composite, maximum, minimum, average };
struct PaperIntegration {
  static constexpr bool kExact = false;
  static constexpr LaneBlend kBlend = LaneBlend::composite;
};
struct ExactIntegration {
  static constexpr bool kExact = true;
  static constexpr LaneBlend kBlend = LaneBlend::composite;
};
// color[0] the extreme so far, color[1] its screen Z.
template <bool kMax>
struct ExtremeBlend {
  static constexpr bool kExact = false;
  static constexpr LaneBlend kBlend = kMax ? LaneBlend::maximum : LaneBlend::minimum;
};
// color[0] the integral of the scalar, color[1] the length, color[2] the
// screen Z where the ray entered the mesh.
struct AverageBlend {
  static constexpr bool kExact = false;
  static constexpr LaneBlend kBlend = LaneBlend::average;
};

// The composite blend shaded flat (WalkInputs::shade_rows): the base
// integration, then what the segment added, d, becomes D d_rgb + S d_a
// (each channel at most d_a), with D and S of its tet.
template <class Base>
struct FlatShaded : Base {};
template <class Integration>
constexpr bool kFlatShaded = false;
template <class Base>
constexpr bool kFlatShaded<FlatShaded<Base>> = true;

template <int W, class Scalars, class Integration>
class TileWalker {
 public:
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;

  TileWalker(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out)
      : in_(in), rect_(rect), out_(out), transfer_(in.transfer) {}

  // kGroups packets in flight, stepped in turn: the walk is a chain of
  // dependent loads (link -> the next tet's links and its new point's
  // coordinates), and the other packets' chains fill each one's wait.
  void run() {
    queue_pixels();
    for (Lanes<W>& L : groups_) {
      for (int k = 0; k < W; ++k) start_pixel(L, k);
      prefetch(L);
    }
    for (bool any = true; any;) {
      any = false;
      for (Lanes<W>& L : groups_)
        if (mask_bits<W>(L.live)) {
          step(L);
          any = true;
        }
    }
  }

 private:
  const WalkInputs& in_;
  const TileRect& rect_;
  WalkTileOutput& out_;
  TransferPack<W> transfer_;
  Lanes<W> groups_[kGroups];
  uint16_t queue_[kTilePixels];
  int queued_ = 0, next_ = 0;
  OnePieceOdds odds_;  // of this tile's exact integration

  size_t image_index(int local) const {
    return size_t(rect_.y0 + local / kTileSize) * in_.image_width + rect_.x0 + local % kTileSize;
  }

  // The tile's pixels whose lists are not empty, in row order.
  void queue_pixels() {
    for (int j = rect_.y0; j < rect_.y1; ++j)
      for (int i = rect_.x0; i < rect_.x1; ++i) {
        const int local = (j - rect_.y0) * kTileSize + (i - rect_.x0);
        const size_t p = size_t(j) * in_.image_width + i;
        const uint64_t q = list_slot(i, j, in_.image_width);
        out_.flags[local] = 0;  // (and stays 0 where skipped: cast_packets counts on it)
        for (int c = 0; c < 4; ++c) out_.rgba[4 * local + c] = 0;
        if (out_.depth) out_.depth[local] = __builtin_inff();
        if (in_.skip && in_.skip[p]) continue;
        if (in_.list_offset[q + 1] > in_.list_offset[q]) queue_[queued_++] = uint16_t(local);
      }
  }

  // Gives lane k the tile's next ray, or retires it.
  void start_pixel(Lanes<W>& L, int k) {
    if (next_ == queued_) {
      L.live[k] = 0;
      L.tet[k] = 0;  // keeps the retired lane's loads in bounds
      L.face[k] = 0;
      L.d[k] = 0;
      return;
    }
    const int local = queue_[next_++];
    const size_t p = image_index(local);
    L.live[k] = -1;
    L.pixel[k] = local;
    L.flags[k] = kPixelActive;
    const uint64_t q = list_slot(rect_.x0, rect_.y0, in_.image_width) + local;
    L.cursor[k] = in_.list_offset[q];
    L.end[k] = in_.list_offset[q + 1];
    L.px[k] = float(rect_.x0 + local % kTileSize) + 0.5f;
    L.py[k] = float(rect_.y0 + local / kTileSize) + 0.5f;
    if constexpr (Integration::kBlend == LaneBlend::composite) {
      for (int c = 0; c < 4; ++c) L.color[c][k] = in_.initial_rgba ? in_.initial_rgba[4 * p + c] : 0.0f;
    } else {
      const float none = Integration::kBlend == LaneBlend::minimum ? __builtin_inff() : -__builtin_inff();
      L.color[0][k] = Integration::kBlend == LaneBlend::average ? 0.0f : none;
      L.color[1][k] = Integration::kBlend == LaneBlend::average ? 0.0f : __builtin_inff();
      L.color[2][k] = __builtin_inff();
      L.color[3][k] = 0;
    }
    L.samples[k] = 0;
    L.z_end[k] = in_.z_end ? in_.z_end[p] : in_.z_far;
    L.depth[k] = __builtin_inff();
    L.covered[k] = -__builtin_inff();
    if (in_.perspective) {
      const float* m = in_.ray_matrix;
      const float x = L.px[k], y = L.py[k];
      const float dx = m[0] * x + m[1] * y + m[2], dy = m[3] * x + m[4] * y + m[5];
      const float dz = m[6] * x + m[7] * y + m[8];
      L.k[k] = __builtin_sqrtf(dx * dx + dy * dy + dz * dz);
    }
    enter(L, k);
  }

  // Lane k enters the mesh at its list entry `cursor`.
  void enter(Lanes<W>& L, int k) {
    const PixelEntry& e = in_.entries[L.cursor[k]];
    const uint32_t tet = e.face >> 2, f = e.face & 3;
    L.tet[k] = int32_t(tet);
    L.face[k] = int32_t(f);
    L.d[k] = int32_t(in_.tets[4 * tet + f]);
    L.rot[k] = 0;
    L.z[k] = float(e.depth);
    L.steps[k] = 0;
    // The scalar at the entry point, interpolated on the entry face.
    const float px = L.px[k], py = L.py[k];
    uint32_t v[3];
    float p[3][4];  // x, y, z, s of v[n], read as rows into locals (the
                    // stores into L below could alias the screen arrays)
    for (int n = 0; n < 3; ++n) {
      v[n] = in_.tets[4 * tet + kFace[f][n]];
      __builtin_memcpy(p[n], in_.screen.rows + 4 * size_t(v[n]), sizeof p[n]);
      L.entry_id[n][k] = int32_t(v[n]);
      L.entry_x[n][k] = p[n][0] - px;
      L.entry_y[n][k] = p[n][1] - py;
      L.entry_z[n][k] = p[n][2];
      L.entry_s[n][k] = p[n][3];
    }
    float w[3];  // weight of v[n]: the edge v[n+1] -> v[n+2]
    for (int n = 0; n < 3; ++n) {
      const int a = (n + 1) % 3, b = (n + 2) % 3;
      w[n] = edge_value(v[a], p[a][0], p[a][1], v[b], p[b][0], p[b][1], px, py);
      L.entry_e[n][k] = w[n];
      if (w[n] == 0) L.flags[k] |= kPixelDegenerate;
    }
    const float sum = w[0] + w[1] + w[2];
    const float s = Scalars::kPerCell ? in_.cell_s[tet]
                    : sum == 0       ? (p[0][3] + p[1][3] + p[2][3]) / 3
                                     : (w[0] * p[0][3] + w[1] * p[1][3] + w[2] * p[2][3]) / sum;
    L.s[k] = s;
    // Perspective: the screen scalar is s/h, with h = -1/Z.
    const float value = in_.perspective && !Scalars::kPerCell ? s / -L.z[k] : s;
    L.value[k] = value;
    float tf[4];  // carried from segment to segment
    L.below[k] = transfer_.count_below(value);
    transfer_.at(value, L.below[k], tf);
    for (int c = 0; c < 4; ++c) L.front[c][k] = tf[c];
  }

  // Samples of rays redone on the scalar path are counted there.
  void finish_pixel(const Lanes<W>& L, int k) {
    const int local = L.pixel[k];
    if (!(L.flags[k] & kPixelRedo)) out_.samples += uint32_t(L.samples[k]);
    out_.flags[local] = L.flags[k];
    if constexpr (Integration::kBlend != LaneBlend::composite) {
      finish_value(L, k, local);
      return;
    }
    for (int c = 0; c < 4; ++c) out_.rgba[4 * local + c] = L.color[c][k];
    if (out_.depth) out_.depth[local] = L.depth[k];
  }

  // The maximum, minimum and average blends' pixel: the transfer
  // function's colour at the value, premultiplied by the opacity 1 - e^-a
  // of its attenuation a, and the depth where the value lies (the
  // average's: where the ray entered), if that opacity reaches depth_opacity.
  void finish_value(const Lanes<W>& L, int k, int local) {
    const bool average = Integration::kBlend == LaneBlend::average;
    const float value = average ? L.color[0][k] / L.color[1][k] : L.color[0][k];
    const bool any = average ? L.color[1][k] > 0 : __builtin_fabsf(value) < __builtin_inff();
    float rgba[4] = {0, 0, 0, 0}, depth = __builtin_inff();
    if (any) {
      const TransferTable& t = in_.transfer;
      const float s = __builtin_fminf(__builtin_fmaxf(value, t.lo[0]), t.lo[t.points - 1]);
      int seg = 0;
      while (seg + 1 < t.points && t.lo[seg + 1] <= s) ++seg;
      const float u = s - t.lo[seg];
      const float a = (t.a[seg] + u * t.da[seg]) * in_.unit_distance;
      const float opacity = -__builtin_expm1f(-__builtin_fmaxf(a, 0.0f));
      rgba[0] = (t.r[seg] + u * t.dr[seg]) * opacity;
      rgba[1] = (t.g[seg] + u * t.dg[seg]) * opacity;
      rgba[2] = (t.b[seg] + u * t.db[seg]) * opacity;
      rgba[3] = opacity;
      if (opacity >= in_.depth_opacity) depth = average ? L.color[2][k] : L.color[1][k];
    }
    for (int c = 0; c < 4; ++c) out_.rgba[4 * local + c] = rgba[c];
    if (out_.depth) out_.depth[local] = depth;
  }

  // Lane k left the mesh, and its next entry lies before where it left:
  // parts of the mesh overlap in space. Parts touching along a face
  // (duplicated points) meet again at the same depth up to rounding, so
  // only a deeper overlap counts.
  bool overlaps(const Lanes<W>& L, int k) const {
    const float scale = __builtin_fmaxf(__builtin_fabsf(L.entry_z[0][k]),
                                        __builtin_fmaxf(__builtin_fabsf(L.entry_z[1][k]), __builtin_fabsf(L.entry_z[2][k])));
    return float(in_.entries[L.cursor[k]].depth) < L.covered[k] - 1e-5f * scale;
  }

  // How far z_cut lies along the segment z0 -> z1 (0 for an empty one):
  // where a cut segment's screen scalar is, the scalar being linear in Z.
  static F fraction_to(F z0, F z1, F z_cut) {
    const F run = z1 - z0;
    return run > 0 ? (z_cut - z0) / (run > 0 ? run : splat<F>(1.0f)) : F{};
  }

  // Lanes in `behind` start this segment before `covered`: their front
  // moves to it (or to the exit, when all of the segment is covered), so
  // only the rest is integrated. The screen scalar is linear in Z.
  void skip_covered(Lanes<W>& L, I behind, F z_exit, F s_exit) const {
    const F z_front = vmin(L.covered, z_exit);
    L.s = behind ? L.s + (s_exit - L.s) * fraction_to(L.z, z_exit, z_front) : L.s;
    L.z = behind ? z_front : L.z;
    if constexpr (!Scalars::kPerCell) {
      const F value = in_.perspective ? L.s / -L.z : L.s;
      L.value = behind ? value : L.value;
      L.below = behind ? transfer_.count_below(L.value, false) : L.below;
      F front[4];  // (the lanes not behind keep theirs)
      transfer_.at(L.value, L.below, front);
      for (int c = 0; c < 4; ++c) L.front[c] = behind ? front[c] : L.front[c];
    }
  }

  // Asks for the rows of the lanes' next links and points as soon as they
  // are known: a prefetch does not hold up the instructions behind it as a
  // load would, so the other packets' steps run while the rows come.
  // (Where the rows are in the cache anyway, the prefetches are only
  // instructions.)
  void prefetch(Lanes<W>& L) const {
    L.tet_rows = RowIndex<W>(L.tet);
    L.d_rows = RowIndex<W>(L.d);
    if (!in_.prefetch) return;
    for (int k = 0; k < W; ++k) {
      const size_t row = 4 * size_t(uint32_t(L.tet_rows.at[k]));
      __builtin_prefetch(in_.links + 2 * row);
      __builtin_prefetch(in_.screen.rows + 4 * size_t(uint32_t(L.d_rows.at[k])));
    }
  }
  // (Inlined into run(): GCC stopped doing so once the walker had three
  // template parameters, and the walk ran 5-15% slower.)
  [[gnu::always_inline]] inline void step(Lanes<W>& L);
  void integrate(Lanes<W>& L, I ok, F s_back, F length, F z_back);
  // FlatShaded: the light of each lane's tet on what its segment added
  // to the colour (`before`: the colour before the segment). Lanes not ok
  // added nothing.
  void shade_added(Lanes<W>& L, const F before[4]) const {
    F light[4];
    load_rows4<W>(in_.shade_rows, L.tet_rows, light);
    const F added_a = L.color[3] - before[3];
    for (int c = 0; c < 3; ++c) L.color[c] = before[c] + vmin(light[0] * (L.color[c] - before[c]) + light[1] * added_a, added_a);
  }
  void attend(Lanes<W>& L, uint32_t bits, I ok, I leave, I stop, I overrun);
};

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::step(Lanes<W>& L) {
  const ScreenF& sp = in_.screen;
  // The entry face's points are carried from the previous step in three
  // slots (a face shared by two tets has the same points in opposite
  // orders), so the only new point is d, opposite the entry face, and it
  // came with the link that led here: its row is read beside the tet's
  // row of links (one load per lane and row, cheaper than gathers), not
  // after it. The tet's own row of points is not read: the slots' places
  // in the tet (rot) say which link to take.
  I links[8];
  F d4[4];
  load_rows4<W>(sp.rows, L.d_rows, d4);
  load_rows8<W>(in_.links, L.tet_rows, links);
  const I *nb = links, *op = links + 4;
  const I id = L.d;
  const F xd = d4[0], yd = d4[1], zd = d4[2], sd = d4[3];
  const F rxd = xd - L.px, ryd = yd - L.py;
  const Edge<W> da = walk_edge<W>(sp, L.live, id, rxd, ryd, L.entry_id[0], L.entry_x[0], L.entry_y[0], L.px, L.py);
  const Edge<W> db = walk_edge<W>(sp, L.live, id, rxd, ryd, L.entry_id[1], L.entry_x[1], L.entry_y[1], L.px, L.py);
  const Edge<W> dc = walk_edge<W>(sp, L.live, id, rxd, ryd, L.entry_id[2], L.entry_x[2], L.entry_y[2], L.px, L.py);
  // Slots a, b, c = 0, 1, 2. The exit is the face opposite slot j's point;
  // the next tet is the neighbour across from that point.
  const I exit_a = dc.pos & db.neg, exit_b = da.pos & dc.neg, exit_c = db.pos & da.neg;
  // The exit slot's point is the tet's vertex exit_vertex; the link across
  // that face gives the next tet, its new point d_next and its rotation of
  // the shared face (Connectivity::links): d moves into the exit slot, and
  // is vertex place(exit_vertex, face) of kFace[exit_vertex], so in the
  // next tet slot s holds vertex
  // kFace[next face][(rotation - place - exit_slot + s) mod 3].
  const I exit_slot = (exit_b & 1) | (exit_c & 2);  // (at most one exit is set)
  const I exit_vertex = lut16<W>(kFaceVertex, 4 * L.face + lut16<W>(kMod3, L.rot + exit_slot));
  const I at0 = exit_vertex == 0, at1 = exit_vertex == 1, at2 = exit_vertex == 2;
  const I next = at0 ? nb[0] : at1 ? nb[1] : at2 ? nb[2] : nb[3];
  const I second = at0 ? op[0] : at1 ? op[1] : at2 ? op[2] : op[3];  // 0 on the boundary
  const I d_next = second & int32_t(kLinkPointMask);
  const I rotation = (second >> kLinkPointBits) & 3;
  const I place = lut16<W>(kFacePlace, 4 * exit_vertex + L.face);
  const I rot_next = lut16<W>(kMod3, rotation - place - exit_slot + 6);
  // (A rotation of 3: the link's tets do not list the face in opposite
  // orders, never so between kept tets; the ray is redone.)
  const I found = L.live & (exit_a | exit_b | exit_c) & (rotation != 3);

  // The exit face is the entry face with d in slot j: the next tet's entry
  // face, in its outward order up to rotation. Its edge values at the pixel
  // (slot k+1 -> k+2) are the old one opposite j and two edges through d;
  // minus them are the exit face's barycentric weights, of one sign by the
  // tests above (up to rounding where a sign came from the exact test), so
  // the interpolation is convex.
  const I exits[3] = {exit_a, exit_b, exit_c};
  const F e0 = exit_a ? L.entry_e[0] : exit_c ? -db.value : dc.value;
  const F e1 = exit_b ? L.entry_e[1] : exit_a ? -dc.value : da.value;
  const F e2 = exit_c ? L.entry_e[2] : exit_b ? -da.value : db.value;
  const F len2 = exit_a ? vmax(db.len2, dc.len2) : exit_b ? vmax(dc.len2, da.len2) : vmax(da.len2, db.len2);
  for (int slot = 0; slot < 3; ++slot) {
    L.entry_id[slot] = exits[slot] ? id : L.entry_id[slot];
    L.entry_x[slot] = exits[slot] ? rxd : L.entry_x[slot];
    L.entry_y[slot] = exits[slot] ? ryd : L.entry_y[slot];
    L.entry_z[slot] = exits[slot] ? zd : L.entry_z[slot];
    L.entry_s[slot] = exits[slot] ? sd : L.entry_s[slot];
  }
  L.entry_e[0] = e0;
  L.entry_e[1] = e1;
  L.entry_e[2] = e2;
  const F sum = e0 + e1 + e2;
  // Seen edge-on (projected area at rounding level): the ray lies in the
  // face's plane, so it leaves where it is.
  // A lane whose weights overflowed (absurd coordinates) is redone in double.
  const I ok = found & ((sum - sum) == 0);
  const I edge_on = ~(-sum > 4e-6f * len2);
  const F inv = 1.0f / (edge_on ? splat<F>(1.0f) : sum);
  F z_exit = edge_on ? L.z
                     : vmax(L.z, (e0 * L.entry_z[0] + e1 * L.entry_z[1] + e2 * L.entry_z[2]) * inv);
  F s_exit = edge_on ? L.s : (e0 * L.entry_s[0] + e1 * L.entry_s[1] + e2 * L.entry_s[2]) * inv;
  // A ray that ends inside this tet (far plane, opaque geometry) stops
  // there; the screen scalar is linear in Z along the ray.
  const I ends = ok & (z_exit >= L.z_end);
  if (mask_bits<W>(ends)) {
    const F z_stop = vmax(L.z, L.z_end);
    s_exit = ends ? L.s + (s_exit - L.s) * fraction_to(L.z, z_exit, z_stop) : s_exit;
    z_exit = ends ? z_stop : z_exit;
  }
  if constexpr (Scalars::kPerCell) s_exit = L.s = L.value = gather<W>(in_.cell_s, L.tet);

  // A part entered before where the ray left another: skip what is
  // covered (rare, so out of line).
  const I behind = ok & (L.z < L.covered);
  if (mask_bits<W>(behind)) [[unlikely]] skip_covered(L, behind, z_exit, s_exit);

  // Perspective: s = (s/h) h and the length k (h1 - h0), h = -1/Z.
  F value_exit = s_exit, length = z_exit - L.z;
  if (in_.perspective) {
    const F zz = z_exit * L.z;
    length = L.k * length / (zz > 0 ? zz : splat<F>(1.0f));
    if constexpr (!Scalars::kPerCell) value_exit = s_exit / -z_exit;
  }
  integrate(L, ok, value_exit, ok ? length : F{}, z_exit);
  if (Integration::kBlend == LaneBlend::composite && in_.depth_opacity <= 1) {
    const I reached = ok & (L.color[3] >= in_.depth_opacity) & (L.depth == __builtin_inff());
    L.depth = reached ? z_exit : L.depth;
  }
  L.samples -= ok;  // a true mask is -1
  out_.lane_steps += W;
  // An exact zero among the exit face's values: the ray crossed its edge
  // or a vertex. New ones come only from walk_edge's exact path (outside
  // its bound a value is not zero); the kept one was flagged when made.
  if (da.zeros | db.zeros | dc.zeros) [[unlikely]] {
    uint32_t degenerate = mask_bits<W>(ok & ((e0 == 0) | (e1 == 0) | (e2 == 0)));
    while (degenerate) {
      L.flags[__builtin_ctz(degenerate)] |= kPixelDegenerate;
      degenerate &= degenerate - 1;
    }
  }

  // A lane that is not ok is retired below (or was already): what it
  // carries no longer matters, so no blends.
  L.z = z_exit;
  L.s = s_exit;
  L.value = value_exit;
  // A near tet ahead: the near zone's walk redoes this ray.
  I enters_near{};
  if (in_.near_tets) {
    const I t = next == -1 ? I{} : (next >> 2) & 0x3FFFFFFF;  // boundary lanes read word 0
    const I word = gather<W>(in_.near_tets, t >> 5);
    enters_near = ok & (next != -1) & (((word >> (t & 31)) & 1) != 0);
  }
  L.tet = ok ? (next >> 2) & 0x3FFFFFFF : L.tet;
  L.face = ok ? next & 3 : L.face;
  L.d = ok ? d_next : L.d;
  L.rot = rot_next;  // (lanes not ok are retired, lanes entering anew start at 0)
  L.steps += 1;
  const I leave = ok & (next == -1);
  // (The other blends never stop early.)
  const I opaque = Integration::kBlend == LaneBlend::composite ? ok & (L.color[3] >= in_.max_alpha) : I{};
  const I stop = opaque | (ok & ends);
  const I overrun = (L.live & (L.steps > int32_t(in_.step_limit))) | enters_near;
  const uint32_t walked = mask_bits<W>((L.live & ~ok) | leave | (ok & ends) | overrun);
  // Two branches where the integration is inline: one on what the
  // traversal decided, known before the integration is done, and one on
  // the opacity, which waits for it. As one branch, a lane leaving the
  // mesh (in about one step in five) was found mispredicted only at the
  // end of the integration: AVX-512's exact walk 3-6% slower, paper 1-2%.
  // (AVX2's exact walk, with its integration out of line, was 0.6-1%
  // faster with one branch; its paper walk 0.5-2% slower.)
  if constexpr (kVectorRegisters >= 32 || !Integration::kExact) {
    if (walked) [[unlikely]] {
      attend(L, walked | mask_bits<W>(opaque), ok, leave, stop, overrun);
    } else if (const uint32_t reached = mask_bits<W>(opaque)) [[unlikely]] {
      attend(L, reached, ok, leave, stop, overrun);
    }
  } else if (const uint32_t attention = walked | mask_bits<W>(opaque)) {
    attend(L, attention, ok, leave, stop, overrun);
  }
  prefetch(L);
}

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::integrate(Lanes<W>& L, I ok, F s_back, F length, F z_back) {
  constexpr LaneBlend kBlend = Integration::kBlend;
  F before[4];
  if constexpr (kFlatShaded<Integration>)
    for (int c = 0; c < 4; ++c) before[c] = L.color[c];
  if constexpr (kBlend == LaneBlend::maximum || kBlend == LaneBlend::minimum) {
    // The segment's extreme is at one of its ends (L.value: the front).
    constexpr bool kMax = kBlend == LaneBlend::maximum;
    const I back = kMax ? s_back > L.value : s_back < L.value;
    const F v = back ? s_back : L.value, z = back ? z_back : L.z;
    const I better = ok & (kMax ? v > L.color[0] : v < L.color[0]);
    L.color[0] = better ? v : L.color[0];
    L.color[1] = better ? z : L.color[1];
  } else if constexpr (kBlend == LaneBlend::average) {
    // (length is 0 in lanes not ok)
    L.color[0] += 0.5f * (L.value + s_back) * length;
    L.color[1] += length;
    L.color[2] = ok ? vmin(L.color[2], L.z) : L.color[2];
  } else if constexpr (Integration::kExact) {
    // Per cell, the segment is flat at the cell's value.
    if constexpr (Scalars::kPerCell) {
      L.below = transfer_.count_below(s_back, false);
      transfer_.at(s_back, L.below, L.front);
    }
    integrate_exact<W>(in_, transfer_, ok, L.value, s_back, length, L.front, L.color, L.below, odds_);
  } else {
    F back[4];
    transfer_.at(s_back, back);
    // Per cell, the front of the segment has the cell's value too.
    const F* front = Scalars::kPerCell ? back : L.front;
    integrate_paper<W>(front, back, length, L.color);
    for (int c = 0; c < 4; ++c) L.front[c] = back[c];  // lanes not ok are retired
  }
  if constexpr (kFlatShaded<Integration>) shade_added(L, before);
}

// Lanes that finished a ray, left a part of the mesh, or could not go on.
template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::attend(Lanes<W>& L, uint32_t bits, I ok, I leave, I stop, I overrun) {
  while (bits) {
    const int k = __builtin_ctz(bits);
    bits &= bits - 1;
    if (!ok[k] || overrun[k]) {
      L.flags[k] |= kPixelRedo;
      finish_pixel(L, k);
      start_pixel(L, k);
    } else if (stop[k] || ++L.cursor[k] == L.end[k]) {
      finish_pixel(L, k);
      start_pixel(L, k);
    } else if (leave[k]) {
      L.covered[k] = __builtin_fmaxf(L.covered[k], L.z[k]);
      if (overlaps(L, k)) L.flags[k] |= kPixelOverlap;
      enter(L, k);  // the next entry of the pixel's list
    }
  }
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

template <int W, class Scalars>
void walk_shaded_tile(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out) {
  if constexpr (!Scalars::kPerCell) {
    if (in.exact)
      TileWalker<W, Scalars, FlatShaded<ExactIntegration>>(in, rect, out).run();
    else
      TileWalker<W, Scalars, FlatShaded<PaperIntegration>>(in, rect, out).run();
  }
}

template <int W, class Scalars>
void walk_tile_with(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out) {
  if (in.blend == kBlendMaximum)
    TileWalker<W, Scalars, ExtremeBlend<true>>(in, rect, out).run();
  else if (in.blend == kBlendMinimum)
    TileWalker<W, Scalars, ExtremeBlend<false>>(in, rect, out).run();
  else if (in.blend == kBlendAverage)
    TileWalker<W, Scalars, AverageBlend>(in, rect, out).run();
  else if (in.shade_rows && !Scalars::kPerCell)  // (cell data has no gradient)
    walk_shaded_tile<W, Scalars>(in, rect, out);
  else if (in.exact)
    TileWalker<W, Scalars, ExactIntegration>(in, rect, out).run();
  else
    TileWalker<W, Scalars, PaperIntegration>(in, rect, out).run();
}

template <int W>
void walk_tile(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out) {
  if (in.cell_s)
    walk_tile_with<W, CellScalars>(in, rect, out);
  else
    walk_tile_with<W, PointScalars>(in, rect, out);
}

}  // namespace

extern constinit const PacketKernels kKernels = {kIsa,
                                                  kLanes,
                                                  isa_name(kIsa),
                                                  &tile_hits<kLanes>,
                                                  &walk_tile<kLanes>,
                                                  &points_in_triangle<kLanes>,
                                                  &integrate_segments<kLanes>};

}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
