#pragma once
// Prep.I: view-independent connectivity of a tetrahedral mesh.
//
// Local numbering: face f of a tet is the triangle opposite its vertex f.
// After build_connectivity every tet is positively oriented, and
// kFaceVertices lists each face's vertices in outward order (the
// right-hand normal points out of the tet).
#include <cstdint>
#include <string>
#include <vector>

#include "memory/cache_lines.hpp"
#include "simd/link_encoding.hpp"
#include "tetcast/mesh.hpp"

namespace tetcast::progress {
class Meter;
}

namespace tetcast {

// (Faces, face handles and the links' halves: simd/link_encoding.hpp.)

// Connectivity::links, starting on a cache line so that no tet's 32-byte
// row spans two.
using LinkTable = memory::CacheLineVector<uint32_t>;

// The second half of a link: the other tet's point off the shared
// triangle in the low 30 bits, and in the top two the rotation r with which
// that tet lists the triangle (simd/link_encoding.hpp). Both tets positively oriented, they list it
// in opposite orders: vertex kFaceVertices[f][i] of this tet's face f is
// vertex kFaceVertices[g][(r - i) mod 3] of the other's face g. A walk
// that knows where its face's points are in one tet thus knows where they
// are in the next without reading its row. r is 3 where the orders do not
// match so (never: tets on one side of a face are not linked; the packet
// walk would redo such a ray).

struct Connectivity {
  // 8 per tet, one row for a walk to read: for faces 0..3, the handle of
  // the same triangle seen from the tet on the other side (kNoNeighbor on
  // the boundary), then for faces 0..3 that tet's point off the triangle
  // and its rotation of the triangle (above; 0 on the boundary). A walk
  // entering a tet thus knows its new point and where the triangle's points
  // are in the tet with the link that led there, and reads the point's
  // coordinates beside the link's row, not after it.
  LinkTable links;
  uint32_t neighbor(uint32_t h) const { return links[8 * size_t(handle_tet(h)) + handle_face(h)]; }
  uint32_t& neighbor(uint32_t h) { return links[8 * size_t(handle_tet(h)) + handle_face(h)]; }
  // The raw second half (link_point, link_rotation).
  uint32_t opposite(uint32_t h) const { return links[8 * size_t(handle_tet(h)) + 4 + handle_face(h)]; }
  uint32_t& opposite(uint32_t h) { return links[8 * size_t(handle_tet(h)) + 4 + handle_face(h)]; }
  size_t handles() const { return links.size() / 2; }
  // Handles of all boundary faces (triangles with one tet), ascending.
  std::vector<uint32_t> boundary_faces;
  // Their points, three per face in outward order (kFaceVertices): what
  // visibility reads each frame, in face order, without going through the
  // faces' scattered tets.
  std::vector<uint32_t> boundary_points;
  // The mesh as read (the paper's Table 1 counts these):
  uint64_t input_tets = 0;
  uint64_t triangles = 0;            // unique triangles of all input tets
  uint64_t input_boundary = 0;       // of them, triangles with one tet
  // What was done to make it renderable:
  uint64_t dropped_degenerate = 0;   // zero-volume tets
  uint64_t dropped_no_value = 0;     // tets whose scalar is NaN (at a point or in the cell)
  uint64_t folded_faces = 0;         // shared faces whose two tets lie on one side: not linked
  uint64_t reoriented = 0;           // negative tets whose vertices were swapped
  uint64_t components = 0;           // connected parts of the kept tets
  double input_volume = 0;           // the input tets' unsigned volumes, summed
  std::vector<std::string> warnings;
};

// Orients every tet positively (swapping two vertices where needed),
// finds the unique triangles and links neighbours. Zero-volume tets (flat
// against their extents along x, y and z) and tets whose scalar is NaN
// (at one of their points, or in their cell for cell data) are dropped,
// counted and reported in `warnings`; the faces they leave become
// boundary faces, which the per-pixel lists step over. A face whose two
// tets lie on the same side of it (a folded or tangled mesh) links
// neither: it is a boundary face of both, both are rendered, and the
// faces are counted with a warning. A triangle shared by three or more
// tets (non-manifold: the mesh overlaps itself, as in files whose
// coincident nodes were never merged) links none of them and is boundary
// on every side, with a warning. Throws Error naming mesh.source when no
// tet is left. Expected O(n): faces are bucketed by their smallest vertex
// (counting sort), then matched within each small bucket. `mesh.tets` is
// rewritten to the kept tets.
// `meter` (may be null) is counted from 0 to `share` of its stage, by
// chunks of tets and points.
// `complete`: later leaves the links' second halves and the boundary
// faces (complete_links) to a caller that renumbers the mesh first and
// completes them after (Prep.I's curve order), so that they are made once.
enum class LinkCompletion { now, later };
Connectivity build_connectivity(TetMesh& mesh, progress::Meter* meter = nullptr, double share = 1,
                                LinkCompletion complete = LinkCompletion::now);

// Renumbers points and tets along a Morton curve (points by their position,
// tets by their smallest point), rewriting the tets, their links, the
// boundary faces and the per-point and per-tet arrays. Walks then touch
// fewer pages and cache lines on large meshes. The counts and warnings of
// build_connectivity keep the numbering of the input. `point_source`, when
// given, gets each new point's old index (for scalars given later).
void order_along_curve(TetMesh& mesh, Connectivity& conn, std::vector<uint32_t>* point_source = nullptr);
// Below this size prepare() leaves the order alone: on Blunt Fin (187 k
// tets) the curve order makes the walk about 11% faster but costs as much
// time as the rest of Prep.I; on a 6.5 M-tet grid it is 6% and about a
// third of Prep.I, on 50 M tets the walk is memory-bound and gains more.
inline constexpr size_t kCurveOrderTets = size_t(1) << 20;

// What follows every change of the neighbours: each link's point off its
// face (the links' second halves) from the neighbours and the tets, and
// the boundary faces.
void complete_links(const TetMesh& mesh, Connectivity& conn);

}  // namespace tetcast
