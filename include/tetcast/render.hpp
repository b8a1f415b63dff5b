#pragma once
// Rendering: prepare a mesh once (Prep.I), then render any number of views.
// render() is reentrant and thread-safe: it reads the prepared mesh and
// keeps per-frame data in the call, or in the FrameBuffers it is given.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <span>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "tetcast/camera.hpp"
#include "tetcast/integrator.hpp"
#include "tetcast/isa.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/progress.hpp"
#include "tetcast/shading.hpp"
#include "tetcast/transfer_function.hpp"

namespace tetcast {


inline constexpr size_t kMaxIsoValues = 16;

struct RenderOptions {
  Camera camera;
  TransferFunction transfer = TransferFunction::default_function();
  Integrator integrator = Integrator::exact;  // of the composite blend
  BlendMode blend = BlendMode::composite;
  // Isosurfaces drawn during the walk, in data units (at most
  // kMaxIsoValues): every crossing along a ray, found exactly in each tet,
  // composited in depth order with the volume (composite blend) or alone
  // (isosurface blend); cell data has none inside its cells. Each is
  // coloured by the transfer function at its value, or all by iso_color
  // (RGB in [0, 1]), with opacity iso_opacity. With isosurfaces the output
  // depth is the first surface's, where a ray meets one.
  std::vector<double> iso_values;
  std::optional<glm::dvec3> iso_color;
  double iso_opacity = 1;
  // Lighting of the volume and the isosurfaces, and the gradient opacity
  // (tetcast/shading.hpp; docs/design.md, "Shading"): composite and
  // isosurface blends only, point data only (cell data, constant in each
  // cell, has no gradient: render() refuses it). Off by default.
  Shading shading;
  std::optional<std::pair<double, double>> scalar_range;  // default: data
  double unit_distance = 1.0;   // attenuation is divided by it
  double max_alpha = 0.995;     // early ray termination; 1 disables it
  glm::dvec4 background{0, 0, 0, 0};  // straight RGBA behind the volume
  int threads = 0;              // 0 = all cores
  Isa isa = Isa::automatic;     // an unsupported one makes render() throw
  // Intermixing with opaque geometry drawn before: per pixel (rows from the
  // top, width x height values), the window depth in [0, 1] of the camera's
  // projection (what a z-buffer holds) where rays end. Empty: no limit.
  // Not owned: it must outlive the render() call.
  std::span<const float> depth_limit;
  // When set, RenderResult::depth gets, per pixel, the window depth at which
  // the ray's accumulated opacity first reaches this value (1 where it
  // never does), so other renderers can composite with the image.
  std::optional<double> depth_opacity;
  // Bytes a frame may take (image, per-pixel lists, projected points);
  // 0 = what the machine has available. A frame estimated above it is
  // refused before allocating; a render that cannot get its memory throws
  // Error either way, and the prepared mesh stays usable.
  uint64_t max_memory = 0;
  // Polled between tiles (a Python module's Ctrl-C, a GUI's stop button):
  // once it holds true the render stops and throws Error("render:
  // cancelled"). Not owned: it must outlive the render() call. Null: never.
  const std::atomic<bool>* cancel = nullptr;
  // Called as the frame's tiles are cast ("frame": tiles done / tiles);
  // see progress.hpp. Each render() counts on its own, so concurrent
  // renders may share options, but then the callback must guard itself.
  Progress progress;
};

// Premultiplied float RGBA, rows from the top, background composited.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;
  const float* pixel(int i, int j) const { return &rgba[4 * (size_t(j) * width + i)]; }
};

struct RenderStats {
  int width = 0, height = 0;
  uint64_t active_pixels = 0;      // pixels whose ray enters the mesh
  uint64_t samples = 0;            // ray-tet segments integrated
  uint64_t degenerate_pixels = 0;  // rays through an edge or vertex (tie rule used)
  uint64_t fallback_pixels = 0;    // rays that needed the last-resort search
  uint64_t redone_pixels = 0;      // rays the packet walk handed to the scalar path
  uint64_t lost_pixels = 0;        // of them, rays that still could not be
                                   // followed: filled with their neighbours' mean
  uint64_t near_zone_pixels = 0;   // rays walked in world space from the near plane
                                   // (a camera close to or inside the mesh)
  uint64_t overlapping_pixels = 0; // rays through parts of the mesh that overlap in
                                   // space: each stretch integrated once, from the
                                   // part entered first
  double prep1_s = 0, prep2_s = 0, visibility_s = 0, raycast_s = 0, total_s = 0;
  uint64_t frame_bytes = 0;        // per-frame data: screen points + pixel lists
  std::string isa;                 // the kernels that ran ("scalar", "avx512", ...)
  int lanes = 1;                   // rays per packet
  double lane_use = 1;             // samples / (packet steps x lanes)
};

struct MeshInfo {
  // The mesh as read: the counts of the paper's Table 1.
  uint64_t points = 0, tets = 0, triangles = 0, boundary_triangles = 0;
  // The mesh as rendered, after dropping degenerate tets and those whose
  // scalar is NaN (dropped_no_value).
  uint64_t render_tets = 0, render_boundary_triangles = 0, components = 0;
  uint64_t dropped_degenerate = 0, dropped_no_value = 0, reoriented = 0;
  // Faces between two tets on the same side of them (folded or tangled
  // cells): boundary faces of both, and both tets are rendered.
  uint64_t folded_faces = 0;
  uint64_t dropped_inverted = 0;  // always 0: folded tets are rendered (folded_faces)
  Bounds bounds;
  double scalar_min = 0, scalar_max = 0;
  uint64_t memory_bytes = 0;       // prepared mesh (points, scalars, tets, neighbours, boundary)
  std::vector<std::string> warnings;  // e.g. degenerate tets dropped
};

class PreparedMesh;

// Prep.I: validation, orientation, connectivity. Degenerate (zero-volume)
// tets and tets whose scalar is NaN (at a point, or in the cell) are
// dropped, counted and reported in MeshInfo::warnings (NaN renders
// transparent); tets with negative orientation are reoriented; faces
// between two tets on one side of them (folded meshes) and non-manifold
// faces (three or more tets) become boundary, with a warning. The scalar
// range leaves NaN out.
std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, int threads = 0);

struct PrepareOptions {
  int threads = 0;    // 0 = all cores
  Progress progress;  // "prepare", as Prep.I goes (progress.hpp)
};
std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, const PrepareOptions& options);

MeshInfo mesh_info(const PreparedMesh& mesh);

// Other scalars on a prepared mesh, without Prep.I: a new time step or
// another array. The result shares `mesh`'s points, tets, links and
// boundary (nothing of them is copied) and holds only its own scalars; both
// meshes stay valid and immutable, so either renders on any thread while the
// other is made. Point values: one per point given to prepare() (in that
// order; Prep.I's renumbering of large meshes is undone here). Cell values:
// one per cell of the file the mesh was split from (TetMesh::tet_cell's
// numbering), or per tet given to prepare() for meshes made from arrays;
// they are rendered constant within each cell (CellDataMode::exact), each
// kept tet taking its cell's value. Throws Error for a wrong count or a
// value that is not finite.
enum class ScalarAssociation { point, cell };
std::shared_ptr<const PreparedMesh> with_scalars(const std::shared_ptr<const PreparedMesh>& mesh,
                                                 std::span<const double> values,
                                                 ScalarAssociation association = ScalarAssociation::point,
                                                 std::string name = "");
// The array `selection` picks among `arrays`' point or cell data (another
// time step of the file `mesh` was read from, read by read_time_step), as
// with_scalars above. Throws Error when the values cannot be put on the
// prepared tets without splitting the cells again: a point count other than
// the file's, cell data averaged to the points (CellDataMode::average), or
// a mesh whose split added points (polyhedra); scalars_need_prepare says so
// beforehand.
std::shared_ptr<const PreparedMesh> with_scalars(const std::shared_ptr<const PreparedMesh>& mesh,
                                                 const CellMesh& arrays, const ScalarSelection& selection = {});
// Why `arrays` cannot go onto `mesh` by with_scalars (empty when they can).
// A step read whole (with points) must have the prepared points, unmoved,
// and as many cells.
std::string scalars_need_prepare(const PreparedMesh& mesh, const CellMesh& arrays,
                                 const ScalarSelection& selection = {});
// The name of the scalar a prepared mesh renders.
const std::string& scalar_name(const PreparedMesh& mesh);

// What a prepared mesh renders, read-only: its tets (the split mesh: points,
// tets, the cells they came from, the source), and its scalars per point or
// per tet (the other is empty) as with_scalars last set them.
const TetMesh& prepared_tets(const PreparedMesh& mesh);
const std::vector<double>& prepared_point_scalars(const PreparedMesh& mesh);
const std::vector<double>& prepared_cell_scalars(const PreparedMesh& mesh);
// Whether two prepared meshes share their geometry (one came from the
// other by with_scalars, so both keep one copy of the tets and Prep.I).
bool share_geometry(const PreparedMesh& a, const PreparedMesh& b);

// The defaults of a first image that depend on the mesh, the ones `tetcast
// render` takes without --unit-distance or --tf: ParaView's unit distance
// (the bounding-box diagonal over the cube root of the 3D cells read), and
// the automatic opacity from the scalar's histogram coloured by `colors`
// over the scalar range (the data's, or `range`).
double mesh_unit_distance(const PreparedMesh& mesh);
TransferFunction mesh_transfer_function(const PreparedMesh& mesh, const ColorMap& colors,
                                        std::optional<std::pair<double, double>> range = std::nullopt);
double prepare_seconds(const PreparedMesh& mesh);

struct RenderResult {
  Image image;
  RenderStats stats;
  // Window depth per pixel (rows from the top) when options.depth_opacity
  // is set; else empty.
  std::vector<float> depth;
};

RenderResult render(const PreparedMesh& mesh, const RenderOptions& options);

// The arrays a frame is built in (projected points, boundary candidates,
// pixel lists), kept for the next frame by a renderer that draws frame
// after frame (the VTK mapper, the Python module's meshes): fresh memory is
// paged in on first touch, and two threads paging in a frame's pixel lists
// at once built them about a tenth slower (docs/performance.md, "Kept
// frame arrays"). Each array keeps the room of the largest frame since
// release(). A render given buffers that another render (or bytes() or
// release()) is using makes its own arrays instead, so renders on several
// threads may share one object; it must not be destroyed or assigned to
// while a render uses it.
namespace detail {
struct FrameArrays;  // (the library's own: src/render/frame.cpp)
}
class FrameBuffers {
 public:
  FrameBuffers();
  ~FrameBuffers();
  FrameBuffers(FrameBuffers&&) noexcept;
  FrameBuffers& operator=(FrameBuffers&&) noexcept;
  uint64_t bytes() const;  // the room held; 0 while a render is using it
  bool release();          // frees it; false (nothing freed) while a render is using it

 private:

  friend RenderResult render(const PreparedMesh&, const RenderOptions&, FrameBuffers&);
  std::unique_ptr<detail::FrameArrays> arrays_;
};

// render() in `buffers`' arrays.
RenderResult render(const PreparedMesh& mesh, const RenderOptions& options, FrameBuffers& buffers);

// The per-frame data render() would hold for these options (screen points
// and pixel lists, as RenderStats::frame_bytes), found by running only
// Prep.II and visibility.
uint64_t frame_bytes(const PreparedMesh& mesh, const RenderOptions& options);

// Writes PNG (straight 8-bit RGBA) or EXR (premultiplied float RGBA), by the
// extension, through a temporary file, so the image is whole or absent.
void write_image(const Image& image, const std::string& path);

// The bytes of `image` as the file `path` would hold them (PNG or EXR by
// the extension), for callers that want bytes or stage several files
// before committing them. Throws Error naming `path` for another extension
// or a bad image.
std::string encode_image(const Image& image, const std::string& path);

// Throws Error unless `path` ends in .png or .exr (any case).
void check_image_extension(const std::string& path);

}  // namespace tetcast
