// The walk on packets: the tile walker, its integration policies, and the
// walk_tile kernel.
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/edge_tests-inl.hpp"
#include "simd/packet_kernels.hpp"
#include "simd/segment_integration-inl.hpp"
#include "simd/transfer_pack-inl.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// Packets walked together per tile (measured on Blunt Fin, paper
// integrator, AVX-512: with gathers 29 cycles per sample with 1, 21 with 2,
// 29 with 3, 26 with 4; with the row loads 13.0 with 1, 12.7 with 2, 22
// with 3: more packets spill registers and leave lanes idle at the end of
// a tile).
constexpr int kGroups = 2;

// (Local vertices of face f of a tet in outward order: kFaceVertices,
// simd/link_encoding.hpp.)
constexpr auto& kFace = kFaceVertices;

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
// Ray casting: one ray per lane, every lane in its own tet.
//
// A lane enters tet T through face (a, b, c) (outward order, all edge
// tests negative) and d is the opposite point. The exit is one of the
// three faces through d, decided by the signs of the edges d->a, d->b,
// d->c alone: the face opposite a, (d, c, b), when d->c is positive and
// d->b negative; cyclically for b and c. Exactly one holds for consistent
// signs; a lane where none holds is redone on the double-precision path.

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
  F surface_z{};  // screen Z of the first isosurface met (SurfacesIntegration)
  // Lit per ray: the unit direction towards the eye and the half vector
  // of it and the light (world).
  F to_eye[3]{}, half[3]{};
  // Lit smooth: the points' gradients (WalkInputs::point_gradients) in the
  // entry face's slots, and the gradient at z and where the segment ends,
  // in the screen form the scalar s has (world gradient times -Z in
  // perspective frames, so that it is linear in the screen).
  F entry_g[3][3]{}, g[3]{}, g_back[3]{};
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
  static constexpr bool kSurfaces = false;
};
struct ExactIntegration {
  static constexpr bool kExact = true;
  static constexpr LaneBlend kBlend = LaneBlend::composite;
  static constexpr bool kSurfaces = false;
};
// Isosurfaces during the walk (WalkInputs::iso_*): every crossing of a
// value inside a segment is composited at its place, with the Volume
// integrated piece by piece between them (the composite blend with iso
// values), or alone (kWithVolume false: the isosurface blend).
template <class Volume, bool kVolume>
struct SurfacesIntegration {
  static constexpr bool kExact = Volume::kExact;
  static constexpr LaneBlend kBlend = LaneBlend::composite;
  static constexpr bool kSurfaces = true;
  static constexpr bool kWithVolume = kVolume;
};
// color[0] the extreme so far, color[1] its screen Z.
template <bool kMax>
struct ExtremeBlend {
  static constexpr bool kExact = false;
  static constexpr LaneBlend kBlend = kMax ? LaneBlend::maximum : LaneBlend::minimum;
  static constexpr bool kSurfaces = false;
};
// color[0] the integral of the scalar, color[1] the length, color[2] the
// screen Z where the ray entered the mesh.
struct AverageBlend {
  static constexpr bool kExact = false;
  static constexpr LaneBlend kBlend = LaneBlend::average;
  static constexpr bool kSurfaces = false;
};

// A lit integration (WalkInputs::shade_rows or point_gradients): the
// base integration with the segment's attenuation scaled by the gradient
// opacity G, then what each volume piece added, d, becomes D d_rgb + S d_a
// (each channel at most d_a), and each isosurface's colour likewise.
// Where D, S and G come from:
enum class LitBy {
  tet_light,   // flat normals, rays along one direction: read per tet
  tet_normal,  // flat normals, rays of many directions: per lane from the tet's normal
  smooth,      // smooth normals: per lane from the gradient interpolated
               // from the points' (carried on the entry face like the scalar)
};
template <class Base, LitBy kBy>
struct Lit : Base {
  static constexpr LitBy kLitBy = kBy;
  static constexpr bool kPerRay = kBy != LitBy::tet_light;
  static constexpr bool kSmooth = kBy == LitBy::smooth;
};
template <class Integration>
constexpr bool kLit = false;
template <class Base, LitBy kBy>
constexpr bool kLit<Lit<Base, kBy>> = true;
template <class Integration>
constexpr bool kSmoothLit = false;
template <class Base>
constexpr bool kSmoothLit<Lit<Base, LitBy::smooth>> = true;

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
      if constexpr (Integration::kSurfaces) L.surface_z[k] = __builtin_inff();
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
      if constexpr (kLit<Integration>) {
        if constexpr (Integration::kPerRay) start_light(L, k, dx / -L.k[k], dy / -L.k[k], dz / -L.k[k]);
      }
    } else if constexpr (kLit<Integration>) {
      const float* e = in_.shade_light.view_to_eye;
      if constexpr (Integration::kPerRay) start_light(L, k, e[0], e[1], e[2]);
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
    if constexpr (kSmoothLit<Integration>) {
      for (int c = 0; c < 3; ++c) {
        float at[3];
        for (int n = 0; n < 3; ++n) at[n] = L.entry_g[n][c][k] = in_.point_gradients[4 * size_t(v[n]) + c];
        L.g[c][k] = sum == 0 ? (at[0] + at[1] + at[2]) / 3 : (w[0] * at[0] + w[1] * at[1] + w[2] * at[2]) / sum;
      }
    }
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
    // With isosurfaces, the first one's depth where the ray met one.
    float depth = L.depth[k];
    if constexpr (Integration::kSurfaces)
      if (L.surface_z[k] < __builtin_inff()) depth = L.surface_z[k];
    if (out_.depth) out_.depth[local] = depth;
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
    const F moved = fraction_to(L.z, z_exit, z_front);
    L.s = behind ? L.s + (s_exit - L.s) * moved : L.s;
    if constexpr (kSmoothLit<Integration>)
      for (int c = 0; c < 3; ++c) L.g[c] = behind ? L.g[c] + (L.g_back[c] - L.g[c]) * moved : L.g[c];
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
  // What a step finds before it integrates (see step()).
  struct StepExit {
    Edge<W> da, db, dc;  // the edges d -> slot 0, 1, 2 at the pixel
    I exits[3];          // the exit is the face opposite slot j's point
    I next, d_next, rot_next, found;  // the link across it, and whether there is one
    I d;                 // d, opposite the entry face: its row, relative to the pixel
    F dx, dy, dz, ds;
    F e[3], len2;        // the exit face's weights in the slots
    I ok, ends;          // the lanes that stepped, and those whose rays end in this tet
  };
  [[gnu::always_inline]] inline StepExit find_exit(Lanes<W>& L) const;
  [[gnu::always_inline]] inline void carry_exit_face(Lanes<W>& L, StepExit& x) const;
  [[gnu::always_inline]] inline void segment_to_exit(Lanes<W>& L, StepExit& x);
  [[gnu::always_inline]] inline void move_to_next(Lanes<W>& L, const StepExit& x);
  void integrate(Lanes<W>& L, I ok, F s_back, F length, F z_back);
  // Lit: D, S and G (see Lit) of each lane's segment, from what
  // SegmentNormals holds: the tet's row (flat), or the world gradients at
  // the segment's ends (smooth), the light then taken at fraction u.
  struct SegmentLight {
    F diffuse, specular, opacity;
  };
  struct SegmentNormals {
    F row[4];
    F front[3], back[3];
  };
  SegmentNormals segment_normals(const Lanes<W>& L, F z_back) const;
  SegmentLight light_at(const Lanes<W>& L, const SegmentNormals& n, F u) const;
  SegmentLight blinn_phong(const Lanes<W>& L, const F normal[3], F opacity) const;
  F gradient_opacity(F magnitude) const;
  void start_light(Lanes<W>& L, int k, float eye_x, float eye_y, float eye_z) const;
  // The paper's formulas over front -> back, lit: with the attenuation
  // scaled by G. (The exact integrator scales the length instead: its
  // emission is c tau, so scaling tau is scaling the length; the paper's
  // emission is c.)
  static void paper_segment(const F front[4], const F back[4], F length, F color[4], const SegmentLight* light) {
    if (!light) return integrate_paper<W>(front, back, length, color);
    const F f[4] = {front[0], front[1], front[2], front[3] * light->opacity};
    const F b[4] = {back[0], back[1], back[2], back[3] * light->opacity};
    integrate_paper<W>(f, b, length, color);
  }
  // What a piece of the volume added to the colour (`before`: the colour
  // before it), lit. Lanes not ok added nothing.
  static void light_added(Lanes<W>& L, const F before[4], const SegmentLight& light) {
    const F added_a = L.color[3] - before[3];
    for (int c = 0; c < 3; ++c)
      L.color[c] = before[c] + vmin(light.diffuse * (L.color[c] - before[c]) + light.specular * added_a, added_a);
  }
  void integrate_volume(Lanes<W>& L, I todo, F s0, F s1, F length, const SegmentLight* light);
  void integrate_with_surfaces(Lanes<W>& L, I ok, F s_back, F length, F z_back, const SegmentNormals* normals);
  void attend(Lanes<W>& L, uint32_t bits, I ok, I leave, I stop, I overrun);
};

// One step of every lane: the exit face and the link across it
// (find_exit), the exit face carried into the entry slots
// (carry_exit_face), the segment to the exit integrated (segment_to_exit),
// and the lane moved into the next tet or retired (move_to_next). Each is
// inlined into step(), and step() into run().
template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::step(Lanes<W>& L) {
  StepExit x = find_exit(L);
  carry_exit_face(L, x);
  segment_to_exit(L, x);
  move_to_next(L, x);
  prefetch(L);
}

template <int W, class Scalars, class Integration>
auto TileWalker<W, Scalars, Integration>::find_exit(Lanes<W>& L) const -> StepExit {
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
  const I rotation = (second >> kPointBits) & 3;
  const I place = lut16<W>(kFacePlace, 4 * exit_vertex + L.face);
  const I rot_next = lut16<W>(kMod3, rotation - place - exit_slot + 6);
  // (A rotation of 3: the link's tets do not list the face in opposite
  // orders, never so between kept tets; the ray is redone.)
  const I found = L.live & (exit_a | exit_b | exit_c) & (rotation != 3);
  StepExit x{da, db, dc, {exit_a, exit_b, exit_c}, next, d_next, rot_next, found, id, rxd, ryd, zd, sd, {}, {}, {}, {}};
  return x;
}

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::carry_exit_face(Lanes<W>& L, StepExit& x) const {
  const Edge<W>&da = x.da, &db = x.db, &dc = x.dc;
  const I exit_a = x.exits[0], exit_b = x.exits[1], exit_c = x.exits[2];
  const I* exits = x.exits;
  // The exit face is the entry face with d in slot j: the next tet's entry
  // face, in its outward order up to rotation. Its edge values at the pixel
  // (slot k+1 -> k+2) are the old one opposite j and two edges through d;
  // minus them are the exit face's barycentric weights, of one sign by the
  // tests above (up to rounding where a sign came from the exact test), so
  // the interpolation is convex.
  const F e0 = exit_a ? L.entry_e[0] : exit_c ? -db.value : dc.value;
  const F e1 = exit_b ? L.entry_e[1] : exit_a ? -dc.value : da.value;
  const F e2 = exit_c ? L.entry_e[2] : exit_b ? -da.value : db.value;
  const F len2 = exit_a ? vmax(db.len2, dc.len2) : exit_b ? vmax(dc.len2, da.len2) : vmax(da.len2, db.len2);
  for (int slot = 0; slot < 3; ++slot) {
    L.entry_id[slot] = exits[slot] ? x.d : L.entry_id[slot];
    L.entry_x[slot] = exits[slot] ? x.dx : L.entry_x[slot];
    L.entry_y[slot] = exits[slot] ? x.dy : L.entry_y[slot];
    L.entry_z[slot] = exits[slot] ? x.dz : L.entry_z[slot];
    L.entry_s[slot] = exits[slot] ? x.ds : L.entry_s[slot];
  }
  if constexpr (kSmoothLit<Integration>) {
    F dg[4];
    load_rows4<W>(in_.point_gradients, L.d_rows, dg);
    for (int slot = 0; slot < 3; ++slot)
      for (int c = 0; c < 3; ++c) L.entry_g[slot][c] = exits[slot] ? dg[c] : L.entry_g[slot][c];
  }
  L.entry_e[0] = e0;
  L.entry_e[1] = e1;
  L.entry_e[2] = e2;
  x.e[0] = e0, x.e[1] = e1, x.e[2] = e2, x.len2 = len2;
}

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::segment_to_exit(Lanes<W>& L, StepExit& x) {
  const F e0 = x.e[0], e1 = x.e[1], e2 = x.e[2], len2 = x.len2;
  const F sum = e0 + e1 + e2;
  // Seen edge-on (projected area at rounding level): the ray lies in the
  // face's plane, so it leaves where it is.
  // A lane whose weights overflowed (absurd coordinates) is redone in double.
  const I ok = x.found & ((sum - sum) == 0);
  const I edge_on = ~(-sum > 4e-6f * len2);
  const F inv = 1.0f / (edge_on ? splat<F>(1.0f) : sum);
  F z_exit = edge_on ? L.z
                     : vmax(L.z, (e0 * L.entry_z[0] + e1 * L.entry_z[1] + e2 * L.entry_z[2]) * inv);
  F s_exit = edge_on ? L.s : (e0 * L.entry_s[0] + e1 * L.entry_s[1] + e2 * L.entry_s[2]) * inv;
  if constexpr (kSmoothLit<Integration>)
    for (int c = 0; c < 3; ++c)
      L.g_back[c] = edge_on ? L.g[c] : (e0 * L.entry_g[0][c] + e1 * L.entry_g[1][c] + e2 * L.entry_g[2][c]) * inv;
  // A ray that ends inside this tet (far plane, opaque geometry) stops
  // there; the screen scalar (and gradient) is linear in Z along the ray.
  const I ends = ok & (z_exit >= L.z_end);
  if (mask_bits<W>(ends)) {
    const F z_stop = vmax(L.z, L.z_end);
    const F cut = fraction_to(L.z, z_exit, z_stop);
    s_exit = ends ? L.s + (s_exit - L.s) * cut : s_exit;
    if constexpr (kSmoothLit<Integration>)
      for (int c = 0; c < 3; ++c) L.g_back[c] = ends ? L.g[c] + (L.g_back[c] - L.g[c]) * cut : L.g_back[c];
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
  if (x.da.zeros | x.db.zeros | x.dc.zeros) [[unlikely]] {
    uint32_t degenerate = mask_bits<W>(ok & ((e0 == 0) | (e1 == 0) | (e2 == 0)));
    while (degenerate) {
      L.flags[__builtin_ctz(degenerate)] |= kPixelDegenerate;
      degenerate &= degenerate - 1;
    }
  }
  // A lane that is not ok is retired after (or was already): what it
  // carries no longer matters, so no blends.
  L.z = z_exit;
  L.s = s_exit;
  L.value = value_exit;
  if constexpr (kSmoothLit<Integration>)
    for (int c = 0; c < 3; ++c) L.g[c] = L.g_back[c];
  x.ok = ok, x.ends = ends;
}

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::move_to_next(Lanes<W>& L, const StepExit& x) {
  const I ok = x.ok, ends = x.ends, next = x.next;
  // A near tet ahead: the near zone's walk redoes this ray.
  I enters_near{};
  if (in_.near_tets) {
    const I t = next == -1 ? I{} : (next >> 2) & int32_t(kHandleTetMask);  // boundary lanes read word 0
    const I word = gather<W>(in_.near_tets, t >> 5);
    enters_near = ok & (next != -1) & (((word >> (t & 31)) & 1) != 0);
  }
  L.tet = ok ? (next >> 2) & int32_t(kHandleTetMask) : L.tet;
  L.face = ok ? next & 3 : L.face;
  L.d = ok ? x.d_next : L.d;
  L.rot = x.rot_next;  // (lanes not ok are retired, lanes entering anew start at 0)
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
}

template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::integrate(Lanes<W>& L, I ok, F s_back, F length, F z_back) {
  constexpr LaneBlend kBlend = Integration::kBlend;
  F before[4];
  SegmentNormals normals;
  SegmentLight lit;
  if constexpr (kLit<Integration>) {
    normals = segment_normals(L, z_back);
    if constexpr (!Integration::kSurfaces) {  // (which light each piece)
      lit = light_at(L, normals, splat<F>(0.5f));
      if constexpr (Integration::kExact) length *= lit.opacity;  // (see paper_segment)
      for (int c = 0; c < 4; ++c) before[c] = L.color[c];
    }
  }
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
  } else if constexpr (Integration::kSurfaces) {
    integrate_with_surfaces(L, ok, s_back, length, z_back, kLit<Integration> ? &normals : nullptr);
    return;  // (lit piece by piece)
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
    paper_segment(front, back, length, L.color, kLit<Integration> ? &lit : nullptr);
    for (int c = 0; c < 4; ++c) L.front[c] = back[c];  // lanes not ok are retired
  }
  if constexpr (kLit<Integration>) light_added(L, before, lit);
}

template <int W, class Scalars, class Integration>
auto TileWalker<W, Scalars, Integration>::segment_normals(const Lanes<W>& L, F z_back) const -> SegmentNormals {
  SegmentNormals n;
  if constexpr (kSmoothLit<Integration>) {
    // World gradients: the screen form divided by -Z in perspective.
    const F front = in_.perspective ? -1.0f / L.z : splat<F>(1.0f);
    const F back = in_.perspective ? -1.0f / z_back : splat<F>(1.0f);
    for (int c = 0; c < 3; ++c) {
      n.front[c] = L.g[c] * front;
      n.back[c] = L.g_back[c] * back;
    }
  } else {
    load_rows4<W>(in_.shade_rows, L.tet_rows, n.row);
  }
  return n;
}

template <int W, class Scalars, class Integration>
auto TileWalker<W, Scalars, Integration>::light_at(const Lanes<W>& L, const SegmentNormals& n, F u) const
    -> SegmentLight {
  if constexpr (Integration::kLitBy == LitBy::tet_light) {
    return {n.row[0], n.row[1], n.row[2]};
  } else if constexpr (Integration::kLitBy == LitBy::tet_normal) {
    return blinn_phong(L, n.row, n.row[3]);
  } else {
    // The gradient is linear along the segment (in world distance, as u).
    F g[3];
    for (int c = 0; c < 3; ++c) g[c] = n.front[c] + u * (n.back[c] - n.front[c]);
    const F magnitude = vsqrt<W>(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const F inv = magnitude > 0 ? 1.0f / (magnitude > 0 ? magnitude : splat<F>(1.0f)) : F{};
    const F normal[3] = {g[0] * inv, g[1] * inv, g[2] * inv};  // zero: no normal
    return blinn_phong(L, normal, gradient_opacity(magnitude));
  }
}

// D and S of a unit normal (zero: none, the ambient term alone).
template <int W, class Scalars, class Integration>
auto TileWalker<W, Scalars, Integration>::blinn_phong(const Lanes<W>& L, const F n[3], F opacity) const
    -> SegmentLight {
  // Two-sided: the normal turned towards the eye (n.e < 0: flipped).
  const ShadeLight& s = in_.shade_light;
  const F n_eye = n[0] * L.to_eye[0] + n[1] * L.to_eye[1] + n[2] * L.to_eye[2];
  const F side = n_eye < 0 ? splat<F>(-1.0f) : splat<F>(1.0f);
  F n_light = side * n_eye, n_half = n_light;  // a headlight: l = h = e
  if (!s.headlight) {
    n_light = side * (n[0] * s.to_light[0] + n[1] * s.to_light[1] + n[2] * s.to_light[2]);
    n_half = side * (n[0] * L.half[0] + n[1] * L.half[1] + n[2] * L.half[2]);
  }
  const F diffuse = s.ambient + s.diffuse * vmax(n_light, F{});
  const F specular = s.specular > 0 ? s.specular * vpow01<W>(vmax(n_half, F{}), s.power) : F{};
  return {diffuse, specular, opacity};
}

// vtkVolumeProperty's gradient opacity at each lane's magnitude
// (WalkInputs::gradient_opacity_*): linear between its points, constant
// beyond its ends; 1 without points.
template <int W, class Scalars, class Integration>
auto TileWalker<W, Scalars, Integration>::gradient_opacity(F magnitude) const -> F {
  const int n = in_.gradient_opacity_points;
  if (n == 0) return splat<F>(1.0f);
  const float *m = in_.gradient_magnitudes, *o = in_.gradient_opacities;
  F out = splat<F>(o[0]);
  for (int k = 1; k < n; ++k) {
    const F t = vmin(splat<F>(1.0f), (magnitude - m[k - 1]) * (1.0f / (m[k] - m[k - 1])));
    out = magnitude > m[k - 1] ? o[k - 1] + t * (o[k] - o[k - 1]) : out;
  }
  return out;
}

// Lane k's ray towards the eye (unit) and its half vector with the light.
template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::start_light(Lanes<W>& L, int k, float eye_x, float eye_y,
                                                      float eye_z) const {
  const float e[3] = {eye_x, eye_y, eye_z};
  const ShadeLight& s = in_.shade_light;
  float h[3], length2 = 0;
  for (int c = 0; c < 3; ++c) {
    L.to_eye[c][k] = e[c];
    h[c] = s.headlight ? e[c] : e[c] + s.to_light[c];
    length2 += h[c] * h[c];
  }
  // (l = -e: no half vector, and no specular light, as blinn_phong has it)
  const float inv = length2 > 0 ? 1 / __builtin_sqrtf(length2) : 0.0f;
  for (int c = 0; c < 3; ++c) L.half[c][k] = h[c] * inv;
}

// The volume over a piece s0 -> s1 of the segment in the lanes of `todo`
// (the front values at s0), lit by `light` when not null; the others keep
// their colour and front.
template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::integrate_volume(Lanes<W>& L, I todo, F s0, F s1, F length,
                                                           const SegmentLight* light) {
  F before[4];
  if (light)
    for (int c = 0; c < 4; ++c) before[c] = L.color[c];
  if constexpr (Integration::kExact) {
    integrate_exact<W>(in_, transfer_, todo, s0, s1, length, L.front, L.color, L.below, odds_);
  } else {
    F back[4];
    transfer_.at(s1, back);
    paper_segment(L.front, back, todo ? length : F{}, L.color, light);
    for (int c = 0; c < 4; ++c) L.front[c] = todo ? back[c] : L.front[c];
  }
  if (light) light_added(L, before, *light);
}

// The segment L.value -> s_back with the isosurfaces it crosses: value v
// lies in (front, back] going up, [back, front) going down (half open,
// so a value on the face between two segments counts once), crossed at
// the fraction u = (v - front) / (back - front). The crossings in ray
// order are the values in ascending order going up, descending going
// down (WalkInputs::iso_s ascends). A lane stops where its opacity
// reaches max_alpha, as the scalar path's ray modes do.
template <int W, class Scalars, class Integration>
void TileWalker<W, Scalars, Integration>::integrate_with_surfaces(Lanes<W>& L, I ok, F s_back, F length,
                                                                   F z_back, const SegmentNormals* normals) {
  const F s_front = L.value, ds = s_back - s_front;
  const I up = ds > 0;
  const F inv_ds = 1.0f / (ds == 0 ? splat<F>(1.0f) : ds);
  F from{}, s_from = s_front;  // the fraction integrated so far, and the scalar there
  I stopped{};
  // The volume from `from` to `to` of the segment (s0 -> s1), lit at its
  // middle, as the scalar path lights each piece.
  auto volume_piece = [&](I todo, F s0, F s1, F to) {
    F piece = todo ? length * (to - from) : F{};
    if constexpr (kLit<Integration>) {
      const SegmentLight light = light_at(L, *normals, 0.5f * (from + to));
      if constexpr (Integration::kExact) piece *= light.opacity;  // (see paper_segment)
      integrate_volume(L, todo, s0, s1, piece, &light);
    } else {
      integrate_volume(L, todo, s0, s1, piece, nullptr);
    }
  };
  const int n = in_.iso_count;
  for (int j = 0; j < n; ++j) {
    const int ascending = j, descending = n - 1 - j;
    const F v = up ? splat<F>(in_.iso_s[ascending]) : splat<F>(in_.iso_s[descending]);
    I open = ok & ~stopped & (up ? (s_front < v) & (v <= s_back) : (s_back <= v) & (v < s_front));
    if (!mask_bits<W>(open)) continue;
    const F u = vmin(splat<F>(1.0f), vmax(F{}, (v - s_front) * inv_ds));
    if constexpr (Integration::kWithVolume) {
      volume_piece(open, s_from, open ? v : s_from, u);
      stopped |= open & (L.color[3] >= in_.max_alpha);
      open &= ~stopped;
    }
    const F visible = 1.0f - L.color[3];
    F surface[4];
    for (int c = 0; c < 4; ++c)
      surface[c] = up ? splat<F>(in_.iso_rgba[4 * ascending + c]) : splat<F>(in_.iso_rgba[4 * descending + c]);
    if constexpr (kLit<Integration>) {  // (lit as the volume, at most its opacity; unlit, D is 1 and S 0)
      const SegmentLight light = light_at(L, *normals, u);
      for (int c = 0; c < 3; ++c) surface[c] = vmin(light.diffuse * surface[c] + light.specular * surface[3], surface[3]);
    }
    for (int c = 0; c < 4; ++c) L.color[c] = open ? vfma<W>(visible, surface[c], L.color[c]) : L.color[c];
    const I first = open & (L.surface_z == __builtin_inff());
    if (mask_bits<W>(first)) {
      F z = L.z + u * (z_back - L.z);
      if (in_.perspective) {  // Z = -1/h, h linear along the ray
        const F h_front = -1.0f / L.z, h_back = -1.0f / z_back;
        z = -1.0f / (h_front + u * (h_back - h_front));
      }
      L.surface_z = first ? z : L.surface_z;
    }
    stopped |= open & (L.color[3] >= in_.max_alpha);
    from = open ? u : from;
    s_from = open ? v : s_from;
  }
  if constexpr (Integration::kWithVolume) {
    const I rest = ok & ~stopped;
    volume_piece(rest, s_from, s_back, splat<F>(1.0f));
  }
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

// Lit frames (point data): the composite blend with or without
// isosurfaces, or the isosurface blend.
template <int W, LitBy kBy>
void walk_lit_tile(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out) {
  auto run = [&](auto integration) {
    TileWalker<W, PointScalars, Lit<decltype(integration), kBy>>(in, rect, out).run();
  };
  if (in.blend == kBlendIsosurface)
    run(SurfacesIntegration<PaperIntegration, false>{});
  else if (in.iso_count > 0 && in.exact)
    run(SurfacesIntegration<ExactIntegration, true>{});
  else if (in.iso_count > 0)
    run(SurfacesIntegration<PaperIntegration, true>{});
  else if (in.exact)
    run(ExactIntegration{});
  else
    run(PaperIntegration{});
}

template <int W, class Scalars>
void walk_tile_with(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out) {
  // (Cell data has no isosurfaces inside its cells, nor a gradient:
  // PacketWalk leaves them to the scalar path.)
  if constexpr (!Scalars::kPerCell) {
    if (in.point_gradients) {
      walk_lit_tile<W, LitBy::smooth>(in, rect, out);
      return;
    }
    if (in.shade_rows) {
      if (in.shade_per_ray)
        walk_lit_tile<W, LitBy::tet_normal>(in, rect, out);
      else
        walk_lit_tile<W, LitBy::tet_light>(in, rect, out);
      return;
    }
    if (in.blend == kBlendIsosurface) {
      TileWalker<W, Scalars, SurfacesIntegration<PaperIntegration, false>>(in, rect, out).run();
      return;
    }
    if (in.iso_count > 0) {
      if (in.exact)
        TileWalker<W, Scalars, SurfacesIntegration<ExactIntegration, true>>(in, rect, out).run();
      else
        TileWalker<W, Scalars, SurfacesIntegration<PaperIntegration, true>>(in, rect, out).run();
      return;
    }
  }
  if (in.blend == kBlendMaximum)
    TileWalker<W, Scalars, ExtremeBlend<true>>(in, rect, out).run();
  else if (in.blend == kBlendMinimum)
    TileWalker<W, Scalars, ExtremeBlend<false>>(in, rect, out).run();
  else if (in.blend == kBlendAverage)
    TileWalker<W, Scalars, AverageBlend>(in, rect, out).run();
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
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
