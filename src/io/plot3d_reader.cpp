// PLOT3D whole-grid reader (single block, XYZ and optional Q file). The
// files carry no description of their own layout, so it is inferred: byte
// order, Fortran record markers and a leading block count are tried in
// turn, and precision and IBLANK are told apart by the file size.
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "tetcast/error.hpp"
#include "io/reader_registry.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

using Dims = std::array<int32_t, 3>;

// One way of reading the header: byte order, record markers, block count.
struct Layout {
  bool big_endian = true;
  bool markers = false;
  bool block_count = false;
  Dims dims{};
  size_t body = 0;  // offset of the record after the dimensions
};

std::string describe(const Layout& l) {
  std::string s = l.big_endian ? "big-endian" : "little-endian";
  s += l.markers ? ", Fortran record markers" : ", no record markers";
  if (l.block_count) s += ", block count 1";
  return s;
}

std::string dims_text(const Dims& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

uint64_t point_count(const Dims& d) { return uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]); }

// Reads fixed-size numbers of one byte order from a file buffer. Callers
// check the range first.
class Bytes {
 public:
  Bytes(std::string_view data, bool big_endian) : data_(data), big_(big_endian) {}

  size_t size() const { return data_.size(); }

  uint64_t word(size_t offset, int bytes) const {
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) {
      const int byte = big_ ? i : bytes - 1 - i;
      v = (v << 8) | static_cast<unsigned char>(data_[offset + size_t(byte)]);
    }
    return v;
  }
  int32_t int32(size_t offset) const { return static_cast<int32_t>(word(offset, 4)); }

  // A float32 or float64 value, as double.
  double real(size_t offset, int bytes) const {
    const uint64_t bits = word(offset, bytes);
    if (bytes == 4) {
      const uint32_t b32 = static_cast<uint32_t>(bits);
      float f;
      std::memcpy(&f, &b32, 4);
      return f;
    }
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }

 private:
  std::string_view data_;
  bool big_;
};

// Reads an int32 record marker at `offset` if it is inside the file.
bool marker_is(const Bytes& b, size_t offset, uint64_t value) {
  return offset + 4 <= b.size() && uint64_t(uint32_t(b.int32(offset))) == value;
}

// The dimensions under one layout guess, or nothing if they make no sense:
// markers that disagree, a block count other than 1, dims that are not
// positive or need more points than the file could hold.
std::optional<Layout> try_layout(std::string_view data, bool big, bool markers, bool block_count) {
  const Bytes b(data, big);
  Layout l{big, markers, block_count, {}, 0};
  size_t at = 0;
  if (block_count) {
    if (markers && !marker_is(b, at, 4)) return std::nullopt;
    at += markers ? 4 : 0;
    if (at + 4 > b.size() || b.int32(at) != 1) return std::nullopt;
    at += 4;
    if (markers && !marker_is(b, at, 4)) return std::nullopt;
    at += markers ? 4 : 0;
  }
  if (markers && !marker_is(b, at, 12)) return std::nullopt;
  at += markers ? 4 : 0;
  if (at + 12 > b.size()) return std::nullopt;
  for (int a = 0; a < 3; ++a) {
    l.dims[a] = b.int32(at + 4 * size_t(a));
    if (l.dims[a] <= 0 || uint64_t(l.dims[a]) > b.size()) return std::nullopt;
  }
  at += 12;
  if (markers && !marker_is(b, at, 12)) return std::nullopt;
  l.body = at + (markers ? 4 : 0);
  if (point_count(l.dims) > b.size()) return std::nullopt;  // at least a byte a point
  return l;
}

// Every plausible layout, those with more evidence first: record markers
// and a block count are checked values, whereas a plain file could also
// read a marker (12) as its first dimension.
std::vector<Layout> plausible_layouts(std::string_view data) {
  std::vector<Layout> found;
  for (bool big : {true, false})
    for (bool markers : {true, false})
      for (bool block_count : {true, false})
        if (auto l = try_layout(data, big, markers, block_count)) found.push_back(*l);
  return found;
}

// Whether a record of `length` bytes at `offset` fits in the file (ending
// exactly at its end if asked) and, with markers, is framed by them.
bool record_fits(const Bytes& b, const Layout& l, size_t offset, uint64_t length, bool exact_end) {
  const uint64_t total = length + (l.markers ? 8 : 0);
  if (offset + total > b.size()) return false;
  if (exact_end && offset + total != b.size()) return false;
  return !l.markers || (marker_is(b, offset, length) && marker_is(b, offset + 4 + length, length));
}

// The grid as read from the XYZ file.
struct Grid {
  Layout layout;
  int precision = 4;  // bytes per value
  bool iblank = false;
  std::vector<double> x, y, z;
};

[[noreturn]] void fail_grid_size(const std::string& path, std::string_view data, const std::vector<Layout>& layouts) {
  if (data.size() < 12)
    throw Error(path + ": byte " + std::to_string(data.size()) +
                ": file ends, expected a 12-byte PLOT3D header of grid dimensions (truncated)");
  if (layouts.empty())
    throw Error(path + ": not a PLOT3D grid: the first bytes are not 3 positive grid dimensions "
                       "consistent with the file size (" + std::to_string(data.size()) + " bytes) in either byte order");
  const Layout& l = layouts.front();
  const uint64_t n = point_count(l.dims);
  const uint64_t need = l.body + 12 * n + (l.markers ? 8 : 0);
  const bool short_file = data.size() < need;
  throw Error(path + ": byte " + std::to_string(data.size()) + ": " + (short_file ? "file ends, " : "") +
              "expected " + std::to_string(need) + " bytes for a " + dims_text(l.dims) + " float32 grid (" +
              describe(l) + "; float64 would need " + std::to_string(need + 12 * n) + ", IBLANK adds " +
              std::to_string(4 * n) + "), the file has " + std::to_string(data.size()) +
              (short_file ? " (truncated)" : " (inconsistent size)"));
}

Grid read_grid(const std::string& path) {
  const FileContents file(path);
  const std::string_view data = file.bytes();
  const std::vector<Layout> layouts = plausible_layouts(data);
  for (const Layout& l : layouts) {
    const Bytes b(data, l.big_endian);
    const uint64_t n = point_count(l.dims);
    for (int precision : {4, 8})
      for (bool iblank : {false, true}) {
        if (!record_fits(b, l, l.body, n * (3 * uint64_t(precision) + (iblank ? 4 : 0)), true)) continue;
        Grid g{l, precision, iblank, std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
        const size_t start = l.body + (l.markers ? 4 : 0);
        std::vector<double>* axes[3] = {&g.x, &g.y, &g.z};
        for (int a = 0; a < 3; ++a)
          for (size_t i = 0; i < n; ++i)
            (*axes[a])[i] = b.real(start + (size_t(a) * n + i) * size_t(precision), precision);
        return g;  // IBLANK values are ignored: every point is kept
      }
  }
  fail_grid_size(path, data, layouts);
}

// --- Q file -------------------------------------------------------------------

constexpr int kQVariables = 5;  // density, momentum x/y/z, stagnation energy

struct Solution {
  std::array<std::vector<double>, kQVariables> q;
};

Layout find_q_layout(const std::string& path, std::string_view data, const Grid& grid,
                     const std::string& grid_path) {
  const std::vector<Layout> layouts = plausible_layouts(data);
  for (const Layout& l : layouts)
    if (l.dims == grid.layout.dims) return l;
  if (data.size() < 12)
    throw Error(path + ": byte " + std::to_string(data.size()) +
                ": file ends, expected a 12-byte PLOT3D q header of grid dimensions (truncated)");
  if (layouts.empty())
    throw Error(path + ": not a PLOT3D q file: the first bytes are not 3 positive grid dimensions in either byte order");
  throw Error(path + ": q file dims " + dims_text(layouts.front().dims) + " do not match the grid dims " +
              dims_text(grid.layout.dims) + " of " + grid_path + " (dims mismatch)");
}

Solution read_solution(const std::string& path, const Grid& grid, const std::string& grid_path) {
  const FileContents file(path);
  const std::string_view data = file.bytes();
  const Layout l = find_q_layout(path, data, grid, grid_path);
  const Bytes b(data, l.big_endian);
  const int p = grid.precision;
  const uint64_t n = point_count(l.dims);
  // Record 1 after the dims: fsmach, alpha, re, time (unused here).
  const uint64_t header = 4 * uint64_t(p);
  const uint64_t values = kQVariables * n * uint64_t(p);
  const size_t data_record = l.body + header + (l.markers ? 8 : 0);
  const uint64_t need = data_record + values + (l.markers ? 8 : 0);
  if (need > data.size())
    throw Error(path + ": byte " + std::to_string(data.size()) + ": file ends, expected " + std::to_string(need) +
                " bytes for 4 header values and 5 x " + std::to_string(n) + (p == 4 ? " float32" : " float64") +
                " q values (" + describe(l) + "), the file has " + std::to_string(data.size()) + " (truncated)");
  // Anything after the values is ignored (Blunt Fin has 484 zero bytes).
  if (!record_fits(b, l, l.body, header, false) || !record_fits(b, l, data_record, values, false))
    throw Error(path + ": byte " + std::to_string(l.body) + ": the Fortran record markers do not match "
                "the expected record lengths " + std::to_string(header) + " and " + std::to_string(values));
  Solution s;
  const size_t start = data_record + (l.markers ? 4 : 0);
  for (int v = 0; v < kQVariables; ++v) {
    s.q[v].resize(n);
    for (size_t i = 0; i < n; ++i) s.q[v][i] = b.real(start + (size_t(v) * n + i) * size_t(p), p);
  }
  return s;
}

// --- derived quantities -----------------------------------------------------------

constexpr double kGamma = 1.4;

enum class Quantity { density, momentum_x, momentum_y, momentum_z, energy, velocity_magnitude, pressure };

struct QuantityName {
  const char* name;
  Quantity quantity;
};

constexpr QuantityName kQuantities[] = {
    {"density", Quantity::density},       {"pressure", Quantity::pressure},
    {"energy", Quantity::energy},         {"velocity-magnitude", Quantity::velocity_magnitude},
    {"momentum-x", Quantity::momentum_x}, {"momentum-y", Quantity::momentum_y},
    {"momentum-z", Quantity::momentum_z},
};

Quantity parse_quantity(const std::string& name, const std::string& path) {
  if (name.empty()) return Quantity::density;
  std::string valid;
  for (const QuantityName& q : kQuantities) {
    if (name == q.name) return q.quantity;
    valid += (valid.empty() ? "" : ", ") + std::string(q.name);
  }
  throw Error(path + ": unknown PLOT3D quantity \"" + name + "\"; valid: " + valid);
}

double quantity_at(const Solution& s, Quantity quantity, size_t i) {
  const double rho = s.q[0][i];
  const double m2 = s.q[1][i] * s.q[1][i] + s.q[2][i] * s.q[2][i] + s.q[3][i] * s.q[3][i];
  switch (quantity) {
    case Quantity::density: return rho;
    case Quantity::momentum_x: return s.q[1][i];
    case Quantity::momentum_y: return s.q[2][i];
    case Quantity::momentum_z: return s.q[3][i];
    case Quantity::energy: return s.q[4][i];
    case Quantity::velocity_magnitude: return std::sqrt(m2) / rho;
    case Quantity::pressure: return (kGamma - 1) * (s.q[4][i] - 0.5 * m2 / rho);
  }
  return 0;
}

}  // namespace

TetMesh read_plot3d(const std::string& xyz_path, const std::string& q_path, const std::string& quantity) {
  const std::string& named = q_path.empty() ? xyz_path : q_path;
  const Quantity which = parse_quantity(quantity, named);
  if (q_path.empty() && !quantity.empty())
    throw Error(xyz_path + ": the PLOT3D quantity \"" + quantity + "\" needs a q file");

  Grid grid = read_grid(xyz_path);
  const Dims& d = grid.layout.dims;
  if (d[0] < 2 || d[1] < 2 || d[2] < 2)
    throw Error(xyz_path + ": grid " + dims_text(d) + " is not a volume (at least 2 points in each direction are needed)");
  if (point_count(d) > std::numeric_limits<uint32_t>::max())
    throw Error(xyz_path + ": grid " + dims_text(d) + " has more than 2^32-1 points");

  TetMesh mesh;
  mesh.source = xyz_path;
  mesh.x = std::move(grid.x);
  mesh.y = std::move(grid.y);
  mesh.z = std::move(grid.z);
  if (q_path.empty()) {
    mesh.scalar.assign(mesh.x.size(), 0.0);
    mesh.scalar_name = "none";
  } else {
    const Solution s = read_solution(q_path, grid, xyz_path);
    mesh.scalar.resize(mesh.x.size());
    for (size_t i = 0; i < mesh.scalar.size(); ++i) mesh.scalar[i] = quantity_at(s, which, i);
    mesh.scalar_name = quantity.empty() ? "density" : quantity;
  }
  mesh.tets = split_structured_grid(d[0], d[1], d[2]);
  validate_mesh(mesh);
  return mesh;
}

namespace {

io::Match match_plot3d(const io::FileProbe& probe) {
  const bool ext = probe.extension == ".xyz" || probe.extension == ".bin" || probe.extension == ".x" ||
                   probe.extension == ".p3d";
  return ext ? io::kExtensionMatch : io::kNoMatch;
}

CellMesh read_plot3d_cells(const std::string& path, const LoadOptions& options) {
  TetMesh t = read_plot3d(path, options.q_file, options.scalar);
  CellMesh m;
  m.source = path;
  m.x = std::move(t.x);
  m.y = std::move(t.y);
  m.z = std::move(t.z);
  (void)t.tets;
  const Grid g = read_grid(path);
  m.structured_dims = {g.layout.dims[0], g.layout.dims[1], g.layout.dims[2]};
  m.point_data.push_back({t.scalar_name, 1, std::move(t.scalar)});
  return m;
}

}  // namespace

const io::ReaderEntry io::kPlot3dReader = {"PLOT3D", &match_plot3d, &read_plot3d_cells};

}  // namespace tetcast
