#pragma once
// The one interface between tetcast and its packet kernels.
//
// The kernels are compiled once per instruction set of the table
// (tetcast/isa_table.def: kernels_<name>.cpp, each with its own compiler
// flags) from the same code, and chosen at run time by packet_kernels(isa). Everything that crosses this interface is plain
// data (pointers, counts, PODs), so no inline function or template
// compiled for a wider instruction set can leak into the generic code.
//
// The packet path works on float screen coordinates. Its edge tests use
// the same canonical evaluation and tie rule as the scalar reference
// (simd/edge_function.hpp), so shared edges stay consistent and rays are
// not lost; a ray the packet walk cannot follow is flagged and redone on
// the double-precision scalar path.
#include <cstdint>

#include "simd/link_encoding.hpp"
#include "tetcast/isa.hpp"

namespace tetcast::simd {

using tetcast::Isa;  // (one enum: tetcast/isa_table.def)

// Screen space in float (see view/view_transform.hpp for the frame).
struct ScreenF {
  const float *x, *y, *z, *s;
  // The same values side by side, x, y, z, s of point i at rows[4 i ..
  // 4 i + 3]: the walk reads a new point with one 16-byte load per lane
  // (walk_tile needs them; visibility does not).
  const float* rows = nullptr;
};

// An entry of a pixel's list: where its ray enters the mesh.
struct PixelEntry {
  double depth;   // Z where the ray crosses the boundary triangle
  uint32_t face;  // face handle (4 * tet + face) of that triangle
};

// Square screen tiles: the unit of parallel work and of lane refill.
inline constexpr int kTileSize = 16;
inline constexpr int kTilePixels = kTileSize * kTileSize;

struct TileRect {
  int x0, y0, x1, y1;  // pixels [x0, x1) x [y0, y1)
};

// Pixel lists are stored tile by tile: kTileSlots offsets per tile (tiles
// in row order, a tile's pixels in row order, then one more for the end of
// its last list), the list of slot q being entries[offset[q] ..
// offset[q+1]). So a tile's lists are one range of the entries that can lie
// anywhere, and the thread building or walking a tile owns all of it. The
// slots of an edge tile past the image stay empty.
// (static: each file gets its own copy, compiled for its own instruction
// set, so no copy built for a wider one can stand in for the generic code's)
inline constexpr int kTileSlots = kTilePixels + 1;
static constexpr int tiles_across(int width) { return (width + kTileSize - 1) / kTileSize; }
// Tile (tx, ty) of a width x height image, cut at the image's edges.
static constexpr TileRect tile_rect(int tx, int ty, int width, int height) {
  const int x0 = tx * kTileSize, y0 = ty * kTileSize;
  return {x0, y0, width < x0 + kTileSize ? width : x0 + kTileSize, height < y0 + kTileSize ? height : y0 + kTileSize};
}
static constexpr uint64_t list_slot(int i, int j, int width) {
  const uint64_t tile = uint64_t(j / kTileSize) * tiles_across(width) + i / kTileSize;
  return tile * kTileSlots + (j % kTileSize) * kTileSize + i % kTileSize;
}

// A front-facing boundary triangle (outward order u, v, w) and the
// inclusive pixel range whose centres may lie inside it.
struct TriangleCandidate {
  uint32_t face, u, v, w;
  int32_t i0, i1, j0, j1;
};

struct VisibilityTile {
  TileRect rect;
  const TriangleCandidate* candidates;
  const uint32_t* items;  // indices into candidates
  uint32_t count;
};

// Transfer function as segments, for the packet integrators:
// value(s) = base[k] + (clamp(s, lo[0], lo[n-1]) - lo[k]) * slope[k] on the
// segment k, the last with lo[k] <= s (as TransferFunction::at); attenuation
// already divided by the unit distance. All arrays have `points` entries;
// the last segment is the constant last point.
struct TransferTable {
  int points;
  const float* lo;
  const float *r, *g, *b, *a;
  const float *dr, *dg, *db, *da;
};

// (WalkInputs::links' encoding: simd/link_encoding.hpp.)

// Blinn-Phong for rays of many directions (WalkInputs::shade_per_ray):
// D = ambient + diffuse max(n.l, 0) and S = specular max(n.h, 0)^power,
// with n the tet's normal turned towards the eye, l the unit direction
// towards the light (the eye's for a headlight) and h the half vector of
// l and the eye's direction. Without `shade` (gradient opacity alone):
// ambient 1, the others 0.
struct ShadeLight {
  float ambient = 1, diffuse = 0, specular = 0, power = 1;
  bool headlight = true;
  float to_light[3] = {};  // unit, world; unused for a headlight
  float view_to_eye[3] = {};  // orthographic frames: every ray's direction to the eye (unit)
};

struct WalkInputs {
  ScreenF screen;
  const uint32_t* tets;        // 4 point indices per tet, positively oriented (read on entry)
  // 8 per tet: 4 face handles (or 0xFFFFFFFF), then the point of each
  // neighbour off the shared face and its rotation of the face
  // (Connectivity::links)
  const uint32_t* links;
  const uint32_t* list_offset; // pixel lists: prefix sums, one per list slot + 1
  const PixelEntry* entries;
  int image_width;
  TransferTable transfer;
  bool exact;                  // the `exact` integrator, else the paper's (composite blend)
  // erfcx (intervals 0 .. n-1) and Dawson's D (n .. 2n-1) on [0, n / per_unit]
  // as cubics in the offset t in [0, 1) within each interval: c0 + c1 t + ...
  const float* special[4];
  int special_intervals, special_per_unit;
  float max_alpha;
  uint32_t step_limit;         // more steps than tets means a cycle
  // Cell data rendered exactly: the normalised scalar of every tet, constant
  // within it (in place of screen.s); null for point data.
  const float* cell_s = nullptr;
  // Perspective frames (view/view_transform.hpp): screen Z = -1/h and the
  // screen scalar is s/h; a segment's world length is k (h1 - h0) with
  // k = |ray_matrix (X, Y, 1)| (row-major). Orthographic: Z is the length.
  bool perspective = false;
  float ray_matrix[9] = {};
  // Per image pixel (row-major): the screen Z where the ray ends (far
  // plane, opaque geometry); null: nowhere.
  const float* z_end = nullptr;
  float z_far = __builtin_inff();  // the end of every ray where z_end is null
  // Per image pixel: 1 = cast elsewhere (the near zone), 0 = here; null: all here.
  const uint8_t* skip = nullptr;
  // WalkTileOutput::depth gets the screen Z where the accumulated opacity
  // first reaches this; above 1: not wanted.
  float depth_opacity = 2;
  // Per image pixel, 4 floats: the premultiplied colour the ray already
  // has (the near zone's start); null: none.
  const float* initial_rgba = nullptr;
  // Bit t of near_tets[t / 32]: tet t is near (view/near_zone.hpp), and a
  // ray about to enter it is flagged kPixelRedo; null: none is.
  const uint32_t* near_tets = nullptr;
  // The blend mode (BlendKind); the maximum, minimum and average blends'
  // opacity 1 - e^-a takes the transfer function's attenuation a before
  // the table divided it by the unit distance: a = table a * unit_distance.
  int blend = 0;
  float unit_distance = 1;
  // Isosurfaces (point data only): iso_count normalised scalars in
  // ascending order, each with its premultiplied RGBA (4 floats).
  int iso_count = 0;
  const float* iso_s = nullptr;
  const float* iso_rgba = nullptr;
  // Prefetch each lane's next rows (links, the new point's screen
  // row) during the step (PacketWalk decides: it pays only where the rows
  // do not fit the cache).
  bool prefetch = true;
  // Shading with flat normals (point data; the composite blend, with or
  // without isosurfaces, and the isosurface blend): a segment's
  // contribution d becomes D d_rgb + S d_a and its attenuation is scaled
  // by G (gradient opacity); a surface's colour is lit with D and S too.
  // Per tet, 4 floats; null: unshaded. Along one direction (orthographic,
  // shade_per_ray false) the light is constant in each tet: D, S, G, 0.
  // Per ray (perspective): the tet's unit normal (zero where the gradient
  // is) and G, with D and S from shade_light per lane.
  const float* shade_rows = nullptr;
  bool shade_per_ray = false;
  ShadeLight shade_light = {};
  // Smooth normals instead (shade_rows null): per point, 4 floats, the
  // gradient (world units), in perspective frames times -Z (the point's
  // screen Z, as the screen scalar is s / h), then 0; lit per lane as
  // above. Their gradient opacity: points (magnitude ascending, opacity),
  // as vtkVolumeProperty's; none: 1.
  const float* point_gradients = nullptr;
  int gradient_opacity_points = 0;
  const float* gradient_magnitudes = nullptr;
  const float* gradient_opacities = nullptr;
};

// The blend modes the kernels have (tetcast::BlendMode's values; the
// additive blend runs on the scalar path, and so do isosurfaces of cell data).
enum BlendKind : int {
  kBlendComposite = 0,
  kBlendMaximum = 1,
  kBlendMinimum = 2,
  kBlendAverage = 3,
  kBlendIsosurface = 5
};

enum PixelFlag : uint8_t {
  kPixelActive = 1,      // the ray entered the mesh
  kPixelDegenerate = 2,  // it crossed an edge or vertex exactly (tie rule used)
  kPixelRedo = 4,        // the packet walk could not follow it: redo it in double
  kPixelOverlap = 8,     // it entered a part of the mesh before where it left another
};

struct WalkTileOutput {
  float* rgba;       // kTilePixels x 4, premultiplied, before the background
  uint8_t* flags;    // kTilePixels PixelFlag bits
  uint64_t samples;  // ray-tet segments integrated in the tile
  uint64_t lane_steps;  // packet steps x lanes: samples / lane_steps is lane use
  float* depth = nullptr;  // kTilePixels screen Z (infinity: never), when depth_opacity <= 1
};

inline constexpr uint32_t kTileHitSlack = 16;

struct PacketKernels {
  Isa isa;
  int lanes;
  const char* name;
  // Visibility of one tile. Appends each hit, {depth, face} to entries[]
  // and its tile-local pixel (row-major) to pixels[], in the order of the
  // candidates; returns how many. A candidate is tested only at the pixel
  // centres of its range clipped to the tile, so there are at most as many
  // hits as those centres, summed over the candidates; the room needed is
  // that plus kTileHitSlack (vector stores may write beyond the last hit).
  uint32_t (*tile_hits)(const ScreenF& screen, const VisibilityTile& tile, PixelEntry* entries,
                        uint16_t* pixels);
  // Ray casting of one tile, lanes refilled from the tile's pixels. The
  // rect is a tile of the grid (x0 and y0 multiples of kTileSize): its
  // lists are the tile's slots.
  void (*walk_tile)(const WalkInputs& in, const TileRect& rect, WalkTileOutput& out);
  // The packet point-in-triangle test alone (tests and benchmarks):
  // inside[k] = 1 when (px[k], py[k]) is inside triangle (u, v, w) with
  // all edge tests negative (front-facing), the visibility rule.
  void (*points_in_triangle)(const ScreenF& screen, uint32_t u, uint32_t v, uint32_t w,
                             const float* px, const float* py, uint32_t n, uint8_t* inside);
  // The walk's integrator alone (tests and benchmarks): n segments, s0 ->
  // s1 over length, each composited behind rgba[4k .. 4k+3] in place.
  void (*integrate_segments)(const WalkInputs& in, const float* s0, const float* s1,
                             const float* length, uint32_t n, float* rgba);
};

// The kernels for `isa`, or null when this build or CPU cannot run them
// (or isa is scalar, the generic reference path, or automatic).
const PacketKernels* packet_kernels(Isa isa);

}  // namespace tetcast::simd
