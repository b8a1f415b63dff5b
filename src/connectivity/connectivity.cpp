#include "connectivity/connectivity.hpp"

#include <algorithm>
#include <mutex>
#include <atomic>
#include <cmath>
#include <numeric>
#include <sstream>

#include <tbb/parallel_for.h>

#include "tetcast/huge_pages.hpp"
#include "progress/meter.hpp"
#include "tetcast/error.hpp"

namespace tetcast {
namespace {

// Six times the signed volume, and the product of the tet's extents along
// x, y and z, so that "zero volume" is judged relative to the tet's own
// shape: both scale alike when an axis is stretched, so a grid scaled by
// 1e6 in one direction, or a 1e6:1 needle along an axis, keeps its tets,
// while a sliver (four nearly coplanar points in a plane not along the
// axes) is flat against its extents. |6V| is at most 6 times the product,
// and the determinant's rounding is a few ulps of it, whatever the shape.
struct TetShape {
  double volume6;
  double extents;
};

TetShape tet_shape(const TetMesh& m, const uint32_t* v) {
  double e[3][3];
  for (int k = 0; k < 3; ++k) {
    e[k][0] = m.x[v[k + 1]] - m.x[v[0]];
    e[k][1] = m.y[v[k + 1]] - m.y[v[0]];
    e[k][2] = m.z[v[k + 1]] - m.z[v[0]];
  }
  double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
               e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
               e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
  double extents = 1;
  for (int a = 0; a < 3; ++a) {
    double lo = 0, hi = 0;  // relative to v[0]
    for (int k = 0; k < 3; ++k) lo = std::min(lo, e[k][a]), hi = std::max(hi, e[k][a]);
    extents *= hi - lo;
  }
  return {det, extents};
}

// Relative volume below which a tet counts as flat. Far above rounding
// (~1e-16) and far below any tet a solver would produce.
constexpr double kDegenerateRelativeVolume = 1e-12;

// kNoValue: the rendered scalar is NaN at one of its points (or in its
// cell), so the tet has no value to render and is left out (transparent).
enum TetState : uint8_t { kKeep, kFlat, kNoValue };

// True when the tet has no value to render: NaN in its cell (cell data),
// else at one of its points.
bool no_value(const TetMesh& mesh, size_t t) {
  if (!mesh.cell_scalar.empty()) return std::isnan(mesh.cell_scalar[t]);
  const uint32_t* v = &mesh.tets[4 * t];
  return std::isnan(mesh.scalar[v[0]]) || std::isnan(mesh.scalar[v[1]]) || std::isnan(mesh.scalar[v[2]]) ||
         std::isnan(mesh.scalar[v[3]]);
}

// Orients tets positively in place and marks flat ones and those without
// a value.
std::vector<uint8_t> orient_tets(TetMesh& mesh, Connectivity& conn, progress::Meter& meter) {
  constexpr size_t kChunk = 4096;
  const size_t n = mesh.tet_count();
  std::vector<uint8_t> state;
  memory::assign_huge(state, n, uint8_t(kKeep));
  std::atomic<uint64_t> flipped{0};
  // The volume by fixed chunks, added in order: the same sum on any
  // number of threads.
  std::vector<double> volume6((n + kChunk - 1) / kChunk, 0.0);
  tbb::parallel_for(size_t(0), volume6.size(), [&](size_t c) {
    uint64_t local = 0;
    double sum = 0;
    for (size_t t = c * kChunk; t < std::min(n, (c + 1) * kChunk); ++t) {
      uint32_t* v = &mesh.tets[4 * t];
      TetShape shape = tet_shape(mesh, v);
      sum += std::abs(shape.volume6);
      if (no_value(mesh, t)) {
        state[t] = kNoValue;
      } else if (!(std::abs(shape.volume6) > kDegenerateRelativeVolume * shape.extents)) {
        state[t] = kFlat;
      } else if (shape.volume6 < 0) {
        std::swap(v[2], v[3]);
        ++local;
      }
    }
    flipped += local;
    volume6[c] = sum;
    meter.add(1);
  });
  conn.reoriented = flipped.load();
  conn.input_volume = std::accumulate(volume6.begin(), volume6.end(), 0.0) / 6;
  return state;
}

// True when the outward order (p,q,r) is an even permutation (a rotation)
// of the ascending order. The two tets of an interior triangle must see it
// with opposite parity, i.e. lie on opposite sides of it.
bool even_order(uint32_t p, uint32_t q, uint32_t r) {
  return int(p < q) + int(q < r) + int(r < p) == 2;
}

// The face handles grouped by their smallest vertex. Only the handle is
// kept (4 bytes a face, not the 12 of the face's vertices): match_bucket
// reads the vertices back from the tets, which costs less than the
// memory of a 12-byte record for every one of the 4n faces.
struct FaceBuckets {
  std::vector<uint32_t> offset;  // per vertex, prefix sums
  uint32_t* handles;             // 4 per tet (the caller's room)
};

// Counting sort of the 4n faces by smallest vertex, in parallel: the
// slots within a bucket are taken in any order (atomic counters), and
// match_bucket sorts each bucket, so the result does not depend on it.
// Of a tet's faces, the three around its smallest vertex go to that
// vertex's bucket and the fourth to the second smallest's: two counter
// updates per tet, not four.
FaceBuckets bucket_faces(const TetMesh& mesh, uint32_t* room) {
  const size_t n = mesh.tet_count();
  FaceBuckets b{{}, room};
  memory::assign_huge(b.offset, mesh.point_count() + 1, 0u);
  // fn(tet, corner of the smallest vertex, corner of the second smallest)
  auto for_tets = [&](auto&& fn) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](auto range) {
      for (size_t t = range.begin(); t != range.end(); ++t) {
        const uint32_t* v = &mesh.tets[4 * t];
        int low = 0, second = 1;
        if (v[1] < v[0]) low = 1, second = 0;
        for (int c = 2; c < 4; ++c) {
          if (v[c] < v[low]) second = low, low = c;
          else if (v[c] < v[second]) second = c;
        }
        fn(t, low, second);
      }
    });
  };
  auto add = [](uint32_t& counter, uint32_t k) {
    return std::atomic_ref<uint32_t>(counter).fetch_add(k, std::memory_order_relaxed);
  };
  for_tets([&](size_t t, int low, int second) {
    const uint32_t* v = &mesh.tets[4 * t];
    add(b.offset[v[low] + 1], 3);
    add(b.offset[v[second] + 1], 1);
  });
  std::partial_sum(b.offset.begin(), b.offset.end(), b.offset.begin());
  std::vector<uint32_t> cursor = memory::copy_huge<uint32_t>(b.offset.begin(), b.offset.end() - 1);
  for_tets([&](size_t t, int low, int second) {
    const uint32_t* v = &mesh.tets[4 * t];
    uint32_t at = add(cursor[v[low]], 3);
    for (int f = 0; f < 4; ++f)
      if (f != low) b.handles[at++] = face_handle(uint32_t(t), f);
    b.handles[add(cursor[v[second]], 1)] = face_handle(uint32_t(t), low);
  });
  return b;
}

std::string face_text(uint32_t a, uint32_t b, uint32_t c) {
  return "points " + std::to_string(a) + ", " + std::to_string(b) + ", " + std::to_string(c);
}

constexpr uint64_t kNoFold = ~uint64_t(0);

// Links of the input tets, before anything is dropped.
struct Links {
  LinkTable neighbor;  // 4 per input tet (the links to be)
  std::atomic<uint64_t> triangles{0}, boundary{0};
  std::atomic<uint64_t> non_manifold{0};  // triangles of three or more tets
  std::string first_non_manifold;
  std::atomic<uint64_t> folded{0};  // faces whose two tets lie on the same side
  // The folded face whose tets come first: lower tet << 32 | higher tet,
  // the least over all (the same on any number of threads).
  std::atomic<uint64_t> first_folded{kNoFold};
};

// What matching counts, per range of buckets (added to Links once).
struct MatchCounts {
  uint64_t triangles = 0, boundary = 0, non_manifold = 0, folded = 0;
  uint64_t first_folded = kNoFold;
};

// A face of a bucket: the other two vertices as one key (mid, high), and
// whether the tet lists them in an even order (a rotation of ascending),
// taken from one read of the tet's row.
struct KeyedFace {
  uint64_t key;
  uint32_t handle;
  bool even;
};

KeyedFace keyed_face(const TetMesh& mesh, uint32_t handle) {
  const uint32_t* v = &mesh.tets[4 * size_t(handle_tet(handle))];
  const int* fv = kFaceVertices[handle_face(handle)];
  uint32_t s[3] = {v[fv[0]], v[fv[1]], v[fv[2]]};
  const bool even = even_order(s[0], s[1], s[2]);
  std::sort(s, s + 3);
  return {uint64_t(s[1]) << 32 | s[2], handle, even};
}

// What matching reads besides the tets: each tet's state, or null when
// every tet is kept (the common case, which then reads none).
struct MatchInput {
  const TetMesh& mesh;
  const uint8_t* state;
  bool kept(uint32_t handle) const { return !state || state[handle_tet(handle)] == kKeep; }
};

// Links two tet faces that see one triangle, if both tets are kept. Tets
// on the same side of it (folded: both see its vertices in an order of the
// same parity) are not linked: the face is a boundary face of both, so a
// ray leaves one there and the pixel lists take it on (into the other tet,
// or wherever the mesh goes on), and a walk never crosses from one tet
// into another that overlaps it.
void link_pair(const MatchInput& in, const KeyedFace& a, const KeyedFace& b, Links& links, MatchCounts& counts) {
  if (!in.kept(a.handle) || !in.kept(b.handle)) return;
  if (a.even == b.even) {
    ++counts.folded;
    const uint64_t lo = std::min(handle_tet(a.handle), handle_tet(b.handle));
    const uint64_t hi = std::max(handle_tet(a.handle), handle_tet(b.handle));
    counts.first_folded = std::min(counts.first_folded, lo << 32 | hi);
    return;
  }
  links.neighbor[a.handle] = b.handle;
  links.neighbor[b.handle] = a.handle;
}

// Buckets up to this size are paired by scanning (quadratic, but short
// and well predicted); larger ones, and any with a non-manifold triangle,
// are sorted.
constexpr size_t kScanBucket = 48;

// Pairs the faces of a small bucket by scanning for equal keys. Returns
// false, having linked nothing and counted nothing, when a triangle has
// three or more faces: the sorted path then names it.
bool pair_by_scan(const MatchInput& in, const KeyedFace* faces, size_t k, Links& links, MatchCounts& counts) {
  uint32_t partner[kScanBucket];
  uint8_t taken[kScanBucket] = {};
  size_t pairs = 0, singles = 0;
  for (size_t i = 0; i < k; ++i) {
    if (taken[i]) continue;
    size_t found = 0;
    for (size_t j = i + 1; j < k; ++j)
      if (faces[j].key == faces[i].key) {
        if (found++) return false;
        taken[j] = 1;
        partner[pairs] = uint32_t(i);
        partner[pairs + 1] = uint32_t(j);
      }
    if (found) pairs += 2; else ++singles;
  }
  for (size_t p = 0; p < pairs; p += 2)
    link_pair(in, faces[partner[p]], faces[partner[p + 1]], links, counts);
  counts.triangles += pairs / 2 + singles;
  counts.boundary += singles;
  return true;
}

// Matches the faces of one bucket. A triangle of three or more tets (the
// mesh overlaps itself there) links none of them: it is boundary on every
// side, so rays leave and the pixel lists take them on again. Returns the
// description of the first such triangle, or "".
std::string match_bucket(const MatchInput& in, uint32_t low, const uint32_t* first_handle,
                         const uint32_t* last_handle, std::vector<KeyedFace>& faces, Links& links,
                         MatchCounts& counts) {
  faces.clear();
  for (const uint32_t* h = first_handle; h != last_handle; ++h) faces.push_back(keyed_face(in.mesh, *h));
  if (faces.size() <= kScanBucket && pair_by_scan(in, faces.data(), faces.size(), links, counts))
    return "";
  std::sort(faces.begin(), faces.end(), [](const KeyedFace& a, const KeyedFace& b) {
    return a.key != b.key ? a.key < b.key : a.handle < b.handle;
  });
  std::string first;
  for (auto run = faces.begin(); run != faces.end();) {
    auto stop = run + 1;
    while (stop != faces.end() && stop->key == run->key) ++stop;
    ++counts.triangles;
    const size_t count = size_t(stop - run);
    counts.boundary += count == 1;
    if (count == 2) link_pair(in, run[0], run[1], links, counts);
    if (count > 2) {
      ++counts.non_manifold;
      if (first.empty()) {
        std::string tets;
        for (auto f = run; f != stop; ++f) tets += (f == run ? "" : ", ") + std::to_string(handle_tet(f->handle));
        first = "the triangle (" + face_text(low, uint32_t(run->key >> 32), uint32_t(run->key)) +
                ") is shared by " + std::to_string(count) + " tets (" + tets + ")";
      }
    }
    run = stop;
  }
  return first;
}

// `state`: each tet's (orient_tets), or null when every tet is kept.
void match_faces(const TetMesh& mesh, const uint8_t* state, Links& links, progress::Meter& meter) {
  // Connectivity::links' room (8 words a tet) from the start: the faces'
  // buckets take its second halves (made only later, from the links) and
  // the neighbours its first, so that matching touches no memory the links
  // do not keep (fresh pages are most of Prep.I's cost on a large mesh).
  const size_t n = mesh.tet_count();
  memory::resize_huge(links.neighbor, 8 * n);
  const FaceBuckets b = bucket_faces(mesh, links.neighbor.data() + 4 * n);
  std::fill_n(links.neighbor.data(), 4 * n, kNoNeighbor);
  const uint32_t points = uint32_t(mesh.point_count());
  const MatchInput in{mesh, state};
  // The lowest bucket with a non-manifold triangle names it, whatever the threads.
  std::mutex first_lock;
  uint32_t first_bucket = points;
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, points, 1024), [&](auto range) {
    std::vector<KeyedFace> faces;
    MatchCounts counts;
    for (uint32_t v = range.begin(); v != range.end(); ++v) {
      const uint32_t* h = b.handles;
      std::string bad = match_bucket(in, v, h + b.offset[v], h + b.offset[v + 1], faces, links, counts);
      if (bad.empty()) continue;
      std::lock_guard<std::mutex> hold(first_lock);
      if (v < first_bucket) {
        first_bucket = v;
        links.first_non_manifold = std::move(bad);
      }
    }
    links.triangles += counts.triangles;
    links.boundary += counts.boundary;
    links.non_manifold += counts.non_manifold;
    links.folded += counts.folded;
    uint64_t first = links.first_folded.load();
    while (counts.first_folded < first && !links.first_folded.compare_exchange_weak(first, counts.first_folded)) {
    }
    meter.add(range.size());
  });
}

// Renumbers the kept tets and their links in place: kept tets keep their
// order, so a tet's new slot is never after its old one and every entry is
// read before it is overwritten.
void compact_in_place(TetMesh& mesh, const std::vector<uint8_t>& state, LinkTable& neighbor) {
  const size_t n = mesh.tet_count();
  std::vector<uint32_t> new_index;
  memory::assign_huge(new_index, n, kNoNeighbor);
  uint32_t kept = 0;
  for (size_t t = 0; t < n; ++t)
    if (state[t] == kKeep) new_index[t] = kept++;
  for (size_t t = 0; t < n; ++t) {
    if (state[t] != kKeep) continue;
    const uint32_t nt = new_index[t];
    uint32_t links[4];
    for (int f = 0; f < 4; ++f) {
      const uint32_t other = neighbor[4 * t + f];
      links[f] = other != kNoNeighbor && state[handle_tet(other)] == kKeep
                     ? face_handle(new_index[handle_tet(other)], handle_face(other))
                     : kNoNeighbor;
    }
    std::copy_n(links, 4, &neighbor[face_handle(nt, 0)]);
    std::copy_n(&mesh.tets[4 * t], 4, &mesh.tets[4 * size_t(nt)]);
    if (!mesh.cell_scalar.empty()) mesh.cell_scalar[nt] = mesh.cell_scalar[t];
    if (!mesh.tet_cell.empty()) mesh.tet_cell[nt] = mesh.tet_cell[t];
  }
  neighbor.resize(4 * size_t(kept));
  mesh.tets.resize(4 * size_t(kept));
  mesh.tets = memory::copy_huge<uint32_t>(mesh.tets.begin(), mesh.tets.end());  // (shrunk)
  if (!mesh.cell_scalar.empty()) mesh.cell_scalar.resize(kept);
  if (!mesh.tet_cell.empty()) mesh.tet_cell.resize(kept);
}

}  // namespace

namespace {

// Moves the table of the neighbour of every handle (4 per tet, at its
// start) into the first halves of Connectivity::links' rows of n tets, in
// place: the table's capacity should hold 8 per tet (else it grows, and for
// a while both sizes are held), so that Prep.I's peak memory holds one
// table, not two.
void spread_to_link_rows(LinkTable& table, size_t n) {
  table.resize(8 * n);
  // Row t moves from word 4t to word 8t, last rows first. Rows [a, b) with
  // 2a >= b land at or beyond word 4b, past every row not yet moved, so
  // each such range moves in parallel.
  for (size_t b = n; b > 1;) {
    const size_t a = (b + 1) / 2;
    tbb::parallel_for(tbb::blocked_range<size_t>(a, b, 1 << 12), [&](auto range) {
      for (size_t t = range.begin(); t != range.end(); ++t) std::copy_n(&table[4 * t], 4, &table[8 * t]);
    });
    b = a;
  }
}

// Keeps the tets marked kKeep, renumbers them and their links (nothing to
// do when every tet is kept: the links then already are the result).
void compact(TetMesh& mesh, const std::vector<uint8_t>& state, bool all_kept, Links& links, Connectivity& conn,
             LinkCompletion complete) {
  if (!all_kept) compact_in_place(mesh, state, links.neighbor);
  spread_to_link_rows(links.neighbor, mesh.tet_count());
  conn.links = std::move(links.neighbor);
  if (complete == LinkCompletion::now) complete_links(mesh, conn);
}

// "FILE: ", or nothing for a mesh made in memory (whose source is no file).
std::string prefix(const TetMesh& mesh) {
  return mesh.source.empty() || mesh.source == "<memory>" ? "" : mesh.source + ": ";
}

// What the tets without a value were: how many points (point data) or
// cells (cell data) hold NaN, and the first.
std::string describe_no_value(const TetMesh& mesh, const std::vector<uint8_t>& state) {
  const std::string array = "the scalar \"" + mesh.scalar_name + "\"";
  if (mesh.cell_scalar.empty()) {
    uint64_t points = 0;
    size_t first = mesh.scalar.size();
    for (size_t p = 0; p < mesh.scalar.size(); ++p)
      if (std::isnan(mesh.scalar[p])) first = std::min(first, p), ++points;
    return array + " is NaN at " + std::to_string(points) + (points == 1 ? " point" : " points") +
           " (the first: point " + std::to_string(first) + ")";
  }
  // Cells: the source cells of the tets (tets of one cell are adjacent).
  uint64_t cells = 0;
  size_t first = state.size();
  for (size_t t = 0; t < state.size(); ++t) {
    if (state[t] != kNoValue) continue;
    const size_t cell = mesh.tet_cell.empty() ? t : mesh.tet_cell[t];
    if (first == state.size()) first = cell;
    cells += t == 0 || state[t - 1] != kNoValue || mesh.tet_cell.empty() || mesh.tet_cell[t - 1] != cell;
  }
  return array + " is NaN in " + std::to_string(cells) + (cells == 1 ? " cell" : " cells") + " (the first: cell " +
         std::to_string(first) + ")";
}

void report_dropped(const TetMesh& mesh, const std::vector<uint8_t>& state, Connectivity& conn) {
  auto first = [&](uint8_t which) {
    return size_t(std::find(state.begin(), state.end(), which) - state.begin());
  };
  conn.dropped_degenerate = size_t(std::count(state.begin(), state.end(), uint8_t(kFlat)));
  conn.dropped_no_value = size_t(std::count(state.begin(), state.end(), uint8_t(kNoValue)));
  if (conn.dropped_degenerate)
    conn.warnings.push_back(prefix(mesh) + "dropped " + std::to_string(conn.dropped_degenerate) +
                            " degenerate (zero-volume) tets; the first is tet " +
                            std::to_string(first(kFlat)));
  std::string no_value;
  if (conn.dropped_no_value) {
    no_value = describe_no_value(mesh, state);
    conn.warnings.push_back(prefix(mesh) + no_value + ": the " + std::to_string(conn.dropped_no_value) +
                            " tets there are not rendered (transparent)");
  }
  if (conn.dropped_degenerate + conn.dropped_no_value < state.size()) return;
  if (conn.dropped_degenerate == 0 && !state.empty())
    throw Error(prefix(mesh) + no_value + ", and every tet has a NaN value: nothing to render");
  throw Error(prefix(mesh) + "no tetrahedron with non-zero volume" +
              (conn.dropped_no_value ? " and a scalar value (" + no_value + ")" : std::string()));
}

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving
    x = parent[x];
  }
  return x;
}

uint64_t count_components(const Connectivity& conn, size_t tets) {
  std::vector<uint32_t> parent;
  memory::resize_huge(parent, tets);
  std::iota(parent.begin(), parent.end(), 0u);
  for (uint32_t h = 0; h < conn.handles(); ++h) {
    uint32_t other = conn.neighbor(h);
    if (other == kNoNeighbor || other < h) continue;
    uint32_t a = find_root(parent, handle_tet(h)), b = find_root(parent, handle_tet(other));
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  uint64_t roots = 0;
  for (uint32_t t = 0; t < tets; ++t) roots += parent[t] == t;
  return roots;
}

}  // namespace

Connectivity build_connectivity(TetMesh& mesh, progress::Meter* meter, double share, LinkCompletion complete) {
  if (mesh.tet_count() >= (1u << 30))
    throw Error(prefix(mesh) + "too many tets (" + std::to_string(mesh.tet_count()) +
                "); fewer than 2^30 are supported");
  if (mesh.point_count() > kMaxPoints)
    throw Error(prefix(mesh) + "too many points (" + std::to_string(mesh.point_count()) +
                "); at most 2^30 are supported");
  Connectivity conn;
  conn.input_tets = mesh.tet_count();
  progress::Meter quiet(nullptr, "prepare");
  progress::Meter& m = meter ? *meter : quiet;
  // Rough shares of the passes (matching the faces takes longest); the
  // meter only needs them to grow.
  m.phase(0, 0.2 * share, (mesh.tet_count() + 4095) / 4096);
  std::vector<uint8_t> state = orient_tets(mesh, conn, m);
  const bool all_kept = std::all_of(state.begin(), state.end(), [](uint8_t s) { return s == kKeep; });
  Links links;
  m.phase(0.2 * share, 0.8 * share, mesh.point_count());
  match_faces(mesh, all_kept ? nullptr : state.data(), links, m);
  conn.triangles = links.triangles.load();
  conn.input_boundary = links.boundary.load();
  if (links.non_manifold.load())
    conn.warnings.push_back(prefix(mesh) + std::to_string(links.non_manifold.load()) +
                            " non-manifold faces (triangles of three or more tets: the mesh overlaps itself "
                            "there) are treated as boundary; the first: " + links.first_non_manifold);
  conn.folded_faces = links.folded.load();
  if (conn.folded_faces) {
    const uint64_t first = links.first_folded.load();
    conn.warnings.push_back(prefix(mesh) + std::to_string(conn.folded_faces) +
                            " faces lie between two tets on the same side of them (folded or tangled cells): "
                            "they are boundary faces of both, and both tets are rendered; the first: tets " +
                            std::to_string(first >> 32) + " and " + std::to_string(first & 0xFFFFFFFFu));
  }
  report_dropped(mesh, state, conn);
  m.phase(0.8 * share, 0.95 * share, 1);
  compact(mesh, state, all_kept, links, conn, complete);
  m.add(1);
  conn.components = count_components(conn, mesh.tet_count());
  m.phase(share, share, 1);  // (reports `share`: the caller's part comes after)
  return conn;
}

namespace {

// The handles without a neighbour, ascending, gathered in parallel blocks.
std::vector<uint32_t> boundary_handles(const Connectivity& conn) {
  constexpr size_t kBlock = size_t(1) << 16;
  const size_t handles = conn.handles(), blocks = (handles + kBlock - 1) / kBlock;
  std::vector<size_t> start(blocks + 1, 0);
  auto for_blocks = [&](auto&& fn) {
    tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
      const size_t end = std::min(handles, (b + 1) * kBlock);
      for (size_t h = b * kBlock; h < end; ++h)
        if (conn.neighbor(uint32_t(h)) == kNoNeighbor) fn(b, uint32_t(h));
    });
  };
  for_blocks([&](size_t b, uint32_t) { ++start[b + 1]; });
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<uint32_t> out;
  memory::resize_huge(out, start.back());
  std::vector<size_t> cursor(start.begin(), start.end() - 1);
  for_blocks([&](size_t b, uint32_t h) { out[cursor[b]++] = h; });
  return out;
}

}  // namespace

namespace {

// The second half of link h (Connectivity::links): the point of `other`
// off the shared triangle, and the rotation with which `other` lists it.
uint32_t second_half(const TetMesh& mesh, uint32_t h, uint32_t other) {
  const uint32_t* mine = &mesh.tets[4 * size_t(handle_tet(h))];
  const uint32_t* theirs = &mesh.tets[4 * size_t(handle_tet(other))];
  const int* face = kFaceVertices[handle_face(h)];
  const int* other_face = kFaceVertices[handle_face(other)];
  uint32_t rotation = kNoRotation;
  for (uint32_t r = 0; r < 3; ++r)
    if (theirs[other_face[r]] == mine[face[0]] && theirs[other_face[(r + 2) % 3]] == mine[face[1]] &&
        theirs[other_face[(r + 1) % 3]] == mine[face[2]])
      rotation = r;
  return theirs[handle_face(other)] | rotation << kPointBits;
}

}  // namespace

void complete_links(const TetMesh& mesh, Connectivity& conn) {
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(conn.handles()), 1 << 14), [&](auto range) {
    for (uint32_t h = range.begin(); h != range.end(); ++h) {
      const uint32_t other = conn.neighbor(h);
      conn.opposite(h) = other == kNoNeighbor ? 0 : second_half(mesh, h, other);
    }
  });
  conn.boundary_faces = boundary_handles(conn);
  memory::resize_huge(conn.boundary_points, 3 * conn.boundary_faces.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, conn.boundary_faces.size(), 1 << 14), [&](auto range) {
    for (size_t k = range.begin(); k != range.end(); ++k) {
      const uint32_t h = conn.boundary_faces[k];
      const uint32_t* t = &mesh.tets[4 * size_t(handle_tet(h))];
      for (int n = 0; n < 3; ++n) conn.boundary_points[3 * k + n] = t[kFaceVertices[handle_face(h)][n]];
    }
  });
}

}  // namespace tetcast
