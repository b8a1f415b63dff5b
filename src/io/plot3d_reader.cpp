// PLOT3D whole-grid reader: XYZ and optional Q file, one block or several
// (a leading block count), either byte order, with or without Fortran
// record markers, float32 or float64, with or without IBLANK. The files
// carry no description of their own layout, so it is inferred: byte order,
// record markers and a block count are tried in turn, and precision and
// IBLANK are told apart by the file size.
//
// Layout of a multi-block file (records in brackets when it has markers):
//   [nblocks] [ni nj nk of every block] then per block [x..., y..., z..., iblank...]
// and its Q file: the same header, then per block
//   [fsmach alpha re time] [density..., momentum x/y/z..., energy...].
//
// One block is returned as an implicit structured block (the checkerboard
// five-tet split, the paper's counts); several are made explicit, appended
// and welded (blocks share their interface points by coordinate). The Q
// variables become point arrays: "density", "momentum" (3 components),
// "momentum-x/-y/-z", "energy", "pressure", "velocity-magnitude"; the
// active scalars are "density". Without a Q file there are no arrays.
// IBLANK values are read past and ignored: every point is kept.
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "io/binary_decoder.hpp"
#include "io/file_contents.hpp"
#include "io/reader_registry.hpp"
#include "io/whole_mesh_readers.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

using Dims = std::array<int32_t, 3>;

// One way of reading the header: byte order, record markers, block count.
struct Layout {
  bool big_endian = true;
  bool markers = false;
  bool block_count = false;
  std::vector<Dims> blocks;
  size_t body = 0;  // offset of the first record after the dimensions
};

std::string describe(const Layout& l) {
  std::string s = l.big_endian ? "big-endian" : "little-endian";
  s += l.markers ? ", Fortran record markers" : ", no record markers";
  if (l.block_count) s += ", block count " + std::to_string(l.blocks.size());
  return s;
}

std::string dims_text(const Dims& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

std::string blocks_text(const std::vector<Dims>& blocks) {
  if (blocks.size() == 1) return dims_text(blocks[0]);
  std::string s = std::to_string(blocks.size()) + " blocks (";
  for (size_t b = 0; b < blocks.size() && b < 4; ++b) s += (b ? ", " : "") + dims_text(blocks[b]);
  return s + (blocks.size() > 4 ? ", ...)" : ")");
}

uint64_t point_count(const Dims& d) { return uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]); }

// The numbers of a file buffer under a layout's byte order.
io::BinaryDecoder decoder(std::string_view data, bool big_endian) {
  return {data, big_endian ? io::ByteOrder::big : io::ByteOrder::little};
}

// Reads an int32 record marker at `offset` if it is inside the buffer.
bool marker_is(const io::BinaryDecoder& b, size_t offset, uint64_t value) {
  return b.fits(offset, 1, 4) && b.at<uint32_t>(offset) == value;
}

// The dimensions under one layout guess, or nothing if they make no sense:
// markers that disagree, a block count that is not positive, dims that are
// not positive or need more points than a file of `file_size` bytes could
// hold. `data` may be only the head of the file.
std::optional<Layout> try_layout(std::string_view data, uint64_t file_size, bool big, bool markers,
                                 bool block_count) {
  const io::BinaryDecoder b = decoder(data, big);
  Layout l{big, markers, block_count, {}, 0};
  size_t at = 0;
  uint64_t blocks = 1;
  if (block_count) {
    if (markers && !marker_is(b, at, 4)) return std::nullopt;
    at += markers ? 4 : 0;
    if (at + 4 > b.size()) return std::nullopt;
    const int32_t n = b.at<int32_t>(at);
    if (n < 1 || uint64_t(n) > file_size / 12) return std::nullopt;
    blocks = uint64_t(n);
    at += 4;
    if (markers && !marker_is(b, at, 4)) return std::nullopt;
    at += markers ? 4 : 0;
  }
  if (markers && !marker_is(b, at, 12 * blocks)) return std::nullopt;
  at += markers ? 4 : 0;
  if (at + 12 * blocks > b.size()) return std::nullopt;
  uint64_t points = 0;
  l.blocks.resize(blocks);
  for (uint64_t k = 0; k < blocks; ++k)
    for (int a = 0; a < 3; ++a) {
      const int32_t d = b.at<int32_t>(at + 12 * k + 4 * size_t(a));
      if (d <= 0 || uint64_t(d) > file_size) return std::nullopt;
      l.blocks[k][size_t(a)] = d;
    }
  for (const Dims& d : l.blocks) {
    points += point_count(d);
    if (points > file_size) return std::nullopt;  // at least a byte a point
  }
  at += 12 * blocks;
  if (markers && !marker_is(b, at, 12 * blocks)) return std::nullopt;
  l.body = at + (markers ? 4 : 0);
  return l;
}

// Every plausible layout, those with more evidence first: record markers
// and a block count are checked values, whereas a plain file could also
// read a marker (12) as its first dimension.
std::vector<Layout> plausible_layouts(std::string_view data, uint64_t file_size) {
  std::vector<Layout> found;
  for (bool big : {true, false})
    for (bool markers : {true, false})
      for (bool block_count : {true, false})
        if (auto l = try_layout(data, file_size, big, markers, block_count)) found.push_back(std::move(*l));
  return found;
}

// The bytes of one block's grid record.
uint64_t grid_record(const Dims& d, int precision, bool iblank) {
  return point_count(d) * (3 * uint64_t(precision) + (iblank ? 4 : 0));
}

// Whether the grid records fill the file exactly under this layout,
// precision and IBLANK choice (with markers that frame every record when
// `check_markers`; the head of a file cannot show them).
bool grid_fits(const io::BinaryDecoder& b, const Layout& l, uint64_t file_size, int precision, bool iblank,
               bool check_markers) {
  uint64_t at = l.body;
  for (const Dims& d : l.blocks) {
    const uint64_t length = grid_record(d, precision, iblank);
    if (check_markers && l.markers &&
        !(marker_is(b, at, length) && at + 4 + length <= b.size() && marker_is(b, at + 4 + length, length)))
      return false;
    at += length + (l.markers ? 8 : 0);
    if (at > file_size) return false;
  }
  return at == file_size;
}

// The grid as read from the XYZ file.
struct Grid {
  Layout layout;
  int precision = 4;  // bytes per value
  bool iblank = false;
  std::vector<std::array<std::vector<double>, 3>> blocks;  // x, y, z of each block
};

[[noreturn]] void fail_grid_size(const std::string& path, std::string_view data, const std::vector<Layout>& layouts) {
  if (data.size() < 12)
    throw Error(path + ": byte " + std::to_string(data.size()) +
                ": file ends, expected a 12-byte PLOT3D header of grid dimensions (truncated)");
  if (layouts.empty())
    throw Error(path + ": not a PLOT3D grid: the first bytes are not 3 positive grid dimensions "
                       "consistent with the file size (" + std::to_string(data.size()) + " bytes) in either byte order");
  const Layout& l = layouts.front();
  uint64_t need = l.body, n = 0;
  for (const Dims& d : l.blocks) {
    need += grid_record(d, 4, false) + (l.markers ? 8 : 0);
    n += point_count(d);
  }
  const bool short_file = data.size() < need;
  throw Error(path + ": byte " + std::to_string(data.size()) + ": " + (short_file ? "file ends, " : "") +
              "expected " + std::to_string(need) + " bytes for a " + blocks_text(l.blocks) + " float32 grid (" +
              describe(l) + "; float64 would need " + std::to_string(need + 12 * n) + ", IBLANK adds " +
              std::to_string(4 * n) + "), the file has " + std::to_string(data.size()) +
              (short_file ? " (truncated)" : " (inconsistent size)"));
}

// `n` values of `precision` bytes from `start` into `out`, counted on
// `meter` a chunk at a time (a block of 400^3 points is 64 M values).
void read_values(const io::BinaryDecoder& b, size_t start, size_t n, int precision, std::vector<double>& out,
                 progress::Meter& meter) {
  constexpr size_t kChunk = size_t(1) << 20;
  const io::NumberType type = precision == 4 ? io::NumberType::f32 : io::NumberType::f64;
  memory::resize_huge(out, n);
  for (size_t first = 0; first < n; first += kChunk) {
    const size_t count = std::min(n - first, kChunk);
    double* to = out.data() + first;
    b.each<double>(start + first * size_t(precision), count, type, [to](size_t i, double v) { to[i] = v; });
    meter.add(count);
  }
}

// The blocks' dimensions as the head of the file gives them (the first
// layout that fits the file's size, as recognising the format found it),
// or nothing when none fits: then the whole read says what is wrong.
std::optional<std::vector<Dims>> header_blocks(const std::string& path) {
  const FileContents head(path, 64 * 1024);
  for (const Layout& l : plausible_layouts(head.bytes(), head.file_size())) {
    const io::BinaryDecoder b = decoder(head.bytes(), l.big_endian);
    for (int precision : {4, 8})
      for (bool iblank : {false, true})
        if (grid_fits(b, l, head.file_size(), precision, iblank, false)) return l.blocks;
  }
  return std::nullopt;
}

// Refuses a grid whose mesh would not fit in the read's memory limit from
// its header alone, before the file is mapped (a 400^3 grid is 768 MB of
// float32 to read, 24 GiB to prepare): the same estimate load_mesh makes
// after the read, of the 5 or 6 tets of every hex with their links.
void check_grid_memory(const std::string& path) {
  const std::optional<std::vector<Dims>> blocks = header_blocks(path);
  if (!blocks) return;
  uint64_t points = 0, cells = 0;
  for (const Dims& d : *blocks) {
    points += point_count(d);
    cells += uint64_t(std::max(d[0] - 1, 0)) * uint64_t(std::max(d[1] - 1, 0)) * uint64_t(std::max(d[2] - 1, 0));
  }
  memory::check_grid(path, points, cells);
}

Grid read_grid(const std::string& path, progress::Meter& meter, double share) {
  check_grid_memory(path);
  const FileContents file(path);
  const std::string_view data = file.bytes();
  const std::vector<Layout> layouts = plausible_layouts(data, data.size());
  for (const Layout& l : layouts) {
    const io::BinaryDecoder b = decoder(data, l.big_endian);
    for (int precision : {4, 8})
      for (bool iblank : {false, true}) {
        if (!grid_fits(b, l, data.size(), precision, iblank, true)) continue;
        Grid g{l, precision, iblank, {}};
        uint64_t values = 0;
        for (const Dims& d : l.blocks) values += 3 * point_count(d);
        meter.phase(0, share, values);
        size_t at = l.body;
        for (const Dims& d : l.blocks) {
          const size_t n = point_count(d), start = at + (l.markers ? 4 : 0);
          auto& axes = g.blocks.emplace_back();
          for (int a = 0; a < 3; ++a)
            read_values(b, start + size_t(a) * n * size_t(precision), n, precision, axes[size_t(a)], meter);
          at += grid_record(d, precision, iblank) + (l.markers ? 8 : 0);
        }
        return g;
      }
    // Record markers that frame the header are strong evidence: a file
    // with them that does not fit is damaged, not another layout (a
    // truncated one can read as a plain grid of other dims).
    if (l.markers) break;
  }
  fail_grid_size(path, data, layouts);
}

// --- Q file -------------------------------------------------------------------

constexpr int kQVariables = 5;  // density, momentum x/y/z, stagnation energy

using BlockSolution = std::array<std::vector<double>, kQVariables>;

Layout find_q_layout(const std::string& path, std::string_view data, const Grid& grid,
                     const std::string& grid_path) {
  const std::vector<Layout> layouts = plausible_layouts(data, data.size());
  for (const Layout& l : layouts)
    if (l.blocks == grid.layout.blocks) return l;
  if (data.size() < 12)
    throw Error(path + ": byte " + std::to_string(data.size()) +
                ": file ends, expected a 12-byte PLOT3D q header of grid dimensions (truncated)");
  if (layouts.empty())
    throw Error(path + ": not a PLOT3D q file: the first bytes are not 3 positive grid dimensions in either byte order");
  throw Error(path + ": q file dims " + blocks_text(layouts.front().blocks) + " do not match the grid dims " +
              blocks_text(grid.layout.blocks) + " of " + grid_path + " (dims mismatch)");
}

std::vector<BlockSolution> read_solution(const std::string& path, const Grid& grid, const std::string& grid_path,
                                        progress::Meter& meter, double from) {
  const FileContents file(path);
  const std::string_view data = file.bytes();
  const Layout l = find_q_layout(path, data, grid, grid_path);
  const io::BinaryDecoder b = decoder(data, l.big_endian);
  const int p = grid.precision;
  uint64_t all = 0;
  for (const Dims& d : l.blocks) all += kQVariables * point_count(d);
  meter.phase(from, 1, all);
  const uint64_t frame = l.markers ? 8 : 0;
  std::vector<BlockSolution> out;
  size_t at = l.body;
  for (size_t k = 0; k < l.blocks.size(); ++k) {
    const uint64_t n = point_count(l.blocks[k]);
    // Record 1 of a block: fsmach, alpha, re, time (unused here).
    const uint64_t header = 4 * uint64_t(p);
    const uint64_t values = kQVariables * n * uint64_t(p);
    const uint64_t data_record = at + header + frame;
    const uint64_t need = data_record + values + frame;
    if (need > data.size())
      throw Error(path + ": byte " + std::to_string(data.size()) + ": file ends, expected " + std::to_string(need) +
                  " bytes for 4 header values and 5 x " + std::to_string(n) + (p == 4 ? " float32" : " float64") +
                  " q values" + (l.blocks.size() > 1 ? " of block " + std::to_string(k) : "") + " (" + describe(l) +
                  "), the file has " + std::to_string(data.size()) + " (truncated)");
    if (l.markers && !(marker_is(b, at, header) && marker_is(b, at + 4 + header, header) &&
                       marker_is(b, data_record, values) && marker_is(b, data_record + 4 + values, values)))
      throw Error(path + ": byte " + std::to_string(at) + ": the Fortran record markers do not match "
                  "the expected record lengths " + std::to_string(header) + " and " + std::to_string(values));
    BlockSolution s;
    const size_t start = data_record + (l.markers ? 4 : 0);
    for (int v = 0; v < kQVariables; ++v) read_values(b, start + size_t(v) * n * size_t(p), n, p, s[size_t(v)], meter);
    out.push_back(std::move(s));
    at = need;
  }
  // Anything after the values is ignored (Blunt Fin has 484 zero bytes).
  return out;
}

// --- derived quantities -----------------------------------------------------------

constexpr double kGamma = 1.4;

// The point arrays a Q file gives, by the names the old reader knew.
constexpr const char* kQuantities[] = {"density",    "pressure",   "energy",    "velocity-magnitude",
                                       "momentum-x", "momentum-y", "momentum-z", "momentum"};

void add_solution_arrays(CellMesh& m, BlockSolution&& s) {
  const size_t n = s[0].size();
  std::vector<double> pressure, speed, momentum;
  memory::resize_huge(pressure, n);
  memory::resize_huge(speed, n);
  memory::resize_huge(momentum, 3 * n);
  for (size_t i = 0; i < n; ++i) {
    const double rho = s[0][i];
    const double m2 = s[1][i] * s[1][i] + s[2][i] * s[2][i] + s[3][i] * s[3][i];
    speed[i] = std::sqrt(m2) / rho;
    pressure[i] = (kGamma - 1) * (s[4][i] - 0.5 * m2 / rho);
    for (int c = 0; c < 3; ++c) momentum[3 * i + size_t(c)] = s[size_t(1 + c)][i];
  }
  m.point_data.push_back({"density", 1, std::move(s[0])});
  m.point_data.push_back({"momentum", 3, std::move(momentum)});
  m.point_data.push_back({"momentum-x", 1, std::move(s[1])});
  m.point_data.push_back({"momentum-y", 1, std::move(s[2])});
  m.point_data.push_back({"momentum-z", 1, std::move(s[3])});
  m.point_data.push_back({"energy", 1, std::move(s[4])});
  m.point_data.push_back({"pressure", 1, std::move(pressure)});
  m.point_data.push_back({"velocity-magnitude", 1, std::move(speed)});
  m.active_scalars = "density";
}

// The old quantity names stay errors of their own: a name that is not one
// of them (nor NAME:component of one) is refused with the list.
void check_quantity(const std::string& scalar, const std::string& xyz_path, const std::string& q_path) {
  if (scalar.empty()) return;
  if (q_path.empty()) throw Error(xyz_path + ": the PLOT3D quantity \"" + scalar + "\" needs a q file");
  const std::string base = scalar.substr(0, scalar.rfind(':'));
  std::string valid;
  for (const char* q : kQuantities) {
    if (scalar == q || base == q) return;
    valid += (valid.empty() ? "" : ", ") + std::string(q);
  }
  throw Error(q_path + ": unknown PLOT3D quantity \"" + scalar + "\"; valid: " + valid);
}

CellMesh read_plot3d_cells(const std::string& path, const LoadOptions& options, progress::Meter& meter) {
  check_quantity(options.scalar, path, options.q_file);
  // The q file has 5 values a point to the grid's 3.
  const double grid_share = options.q_file.empty() ? 1 : 3.0 / 8;
  Grid grid = read_grid(path, meter, grid_share);
  const std::vector<Dims>& blocks = grid.layout.blocks;
  uint64_t total = 0;
  for (const Dims& d : blocks) {
    if (d[0] < 2 || d[1] < 2 || d[2] < 2)
      throw Error(path + ": grid " + dims_text(d) + " is not a volume (at least 2 points in each direction are needed)");
    total += point_count(d);
  }
  if (total > std::numeric_limits<uint32_t>::max())
    throw Error(path + ": grid " + blocks_text(blocks) + " has more than 2^32-1 points");
  std::vector<BlockSolution> solution;
  if (!options.q_file.empty()) solution = read_solution(options.q_file, grid, path, meter, grid_share);

  auto block_mesh = [&](size_t k) {
    CellMesh m;
    m.source = path;
    m.x = std::move(grid.blocks[k][0]);
    m.y = std::move(grid.blocks[k][1]);
    m.z = std::move(grid.blocks[k][2]);
    m.structured_dims = blocks[k];
    if (!solution.empty()) add_solution_arrays(m, std::move(solution[k]));
    return m;
  };
  CellMesh mesh;
  if (blocks.size() == 1) {
    mesh = block_mesh(0);
  } else {
    mesh.source = path;
    for (size_t k = 0; k < blocks.size(); ++k) append_piece(mesh, block_mesh(k));
    weld_points(mesh);
  }
  mesh.format = blocks.size() == 1 ? "PLOT3D" : "PLOT3D multi-block (" + std::to_string(blocks.size()) + " blocks)";
  return mesh;
}

io::Match match_plot3d(const io::FileProbe& probe) {
  const std::string_view e = probe.extension;
  const bool ext = e == ".xyz" || e == ".bin" || e == ".x" || e == ".p3d" || e == ".q";
  // No magic: the header's dims must fill the file exactly for some layout.
  for (const Layout& l : plausible_layouts(probe.head, probe.size)) {
    const io::BinaryDecoder b = decoder(probe.head, l.big_endian);
    for (int precision : {4, 8})
      for (bool iblank : {false, true})
        if (grid_fits(b, l, probe.size, precision, iblank, false))
          return ext ? io::kContentAndExtensionMatch : io::kContentMatch;
  }
  return ext ? io::kExtensionMatch : io::kNoMatch;
}

}  // namespace

TetMesh read_plot3d(const std::string& xyz_path, const std::string& q_path, const std::string& quantity) {
  LoadOptions options;
  options.q_file = q_path;
  options.scalar = quantity;
  progress::Meter meter(nullptr, "read");
  CellMesh cells = read_plot3d_cells(xyz_path, options, meter);
  cells.source = xyz_path;
  validate_cells(cells);
  return TetMesh::from_cells(cells, {quantity, CellDataMode::exact});
}

const io::ReaderEntry io::kPlot3dReader = {"PLOT3D", &match_plot3d, &read_plot3d_cells};

}  // namespace tetcast
