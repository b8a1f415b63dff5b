// TetGen .node / .ele reader. The path is either file of the pair; the
// other is found by replacing the extension.
//
// .node: "<points> <dimension 3> <attributes> <boundary markers 0|1>", then
// per point "<index> <x> <y> <z> [attributes...] [marker]". Attributes
// become point arrays "attribute_0", "attribute_1", ...; the marker the
// point array "boundary_marker".
// .ele: "<tets> <nodes per tet 4|10> <attributes>", then per tet
// "<index> <nodes...> [attributes...]". Attribute 0 (TetGen's region
// attribute, -A) becomes the cell array "region", further ones
// "region_1", ... Indices count from the first point's index in the .node
// file (0 or 1, TetGen's -z); points must be numbered consecutively from
// there, as TetGen writes them. '#' starts a comment anywhere on a line.
// 10-node tets (-o2) are quadratic tets; their edge points are put in
// VTK's order (TetGen's points 4..9 are the midpoints of the edges
// (2,3) (0,3) (0,1) (1,2) (1,3) (0,2); VTK's of (0,1) (1,2) (0,2) (0,3)
// (1,3) (2,3)).
#include <limits>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/file_contents.hpp"
#include "io/reader_registry.hpp"
#include "io/text_cursor.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// VTK point k of a quadratic tet is TetGen's point kTetgenEdgeOrder[k].
// (The order was found from the coordinates `tetgen -o2` writes; the
// tests check it the same way.)
constexpr int kTetgenEdgeOrder[10] = {0, 1, 2, 3, 6, 7, 9, 5, 8, 4};

// Numbers separated by whitespace or commas, '#' comments.
constexpr io::TextSyntax kSyntax{" \t\r\n,", "#"};

// The header's optional fields default when the line ends early.
int64_t optional_integer(io::TextCursor& in, const char* what, int64_t fallback) {
  return in.more_on_line() ? in.next_integer(what) : fallback;
}
int64_t integer_on_line(io::TextCursor& in, const char* what) { return in.integer(in.expect_word_on_line(what), what); }
double real_on_line(io::TextCursor& in, const char* what) { return in.real(in.expect_word_on_line(what), what); }

// Refuses a count the remaining bytes cannot hold (`min_bytes` a record);
// the last record may lack its line end.
uint64_t checked_count(const io::TextCursor& in, int64_t n, uint64_t min_bytes, const char* what) {
  return in.checked_count(n, min_bytes, what, 1);
}

struct NodeFile {
  int64_t base = 0;  // the first point's index
};

NodeFile read_node_file(const std::string& path, CellMesh& mesh) {
  const FileContents file(path);
  io::TextCursor w(file.bytes(), kSyntax, path);
  const uint64_t n = checked_count(w, w.next_integer("the point count"), 8, "the point count");
  const int64_t dim = optional_integer(w, "the dimension", 3);
  const int64_t attributes = optional_integer(w, "the attribute count", 0);
  const int64_t markers = optional_integer(w, "the boundary marker flag", 0);
  if (dim != 3) w.fail("dimension " + std::to_string(dim) + " (only 3 is a volume mesh)");
  if (attributes < 0 || attributes > 64) w.fail("attribute count " + std::to_string(attributes) + " (0 to 64 are supported)");
  if (markers != 0 && markers != 1) w.fail("boundary marker flag " + std::to_string(markers) + " (0 or 1)");
  checked_count(w, int64_t(n), uint64_t(2 * (4 + attributes + markers)), "the point count");
  if (n > std::numeric_limits<uint32_t>::max()) w.fail("more than 2^32-1 points");
  memory::check_file(path, n, 0, 0);
  mesh.x.reserve(n);
  mesh.y.reserve(n);
  mesh.z.reserve(n);
  std::vector<DataArray> arrays(size_t(attributes + markers));
  for (int64_t a = 0; a < attributes; ++a) arrays[size_t(a)].name = "attribute_" + std::to_string(a);
  if (markers) arrays.back().name = "boundary_marker";
  for (DataArray& a : arrays) a.values.reserve(n);
  NodeFile info;
  for (uint64_t i = 0; i < n; ++i) {
    const int64_t index = w.next_integer("a point index");
    if (i == 0) {
      if (index != 0 && index != 1) w.fail("the first point's index is " + std::to_string(index) + " (0 or 1)");
      info.base = index;
    } else if (index != info.base + int64_t(i)) {
      w.fail("point index " + std::to_string(index) + " where " + std::to_string(info.base + int64_t(i)) +
             " was expected (points are numbered consecutively)");
    }
    const double x = real_on_line(w, "x"), y = real_on_line(w, "y"), z = real_on_line(w, "z");
    mesh.add_point(x, y, z);
    for (DataArray& a : arrays) a.values.push_back(real_on_line(w, "an attribute or boundary marker"));
    if (w.more_on_line()) w.fail("point " + std::to_string(index) + " has more values than the header says");
  }
  if (!w.at_end()) w.fail("more lines after the " + std::to_string(n) + " points the header says");
  mesh.point_data = std::move(arrays);
  return info;
}

void read_ele_file(const std::string& path, const NodeFile& nodes, CellMesh& mesh) {
  const FileContents file(path);
  io::TextCursor w(file.bytes(), kSyntax, path);
  const uint64_t n = checked_count(w, w.next_integer("the tet count"), 10, "the tet count");
  const int64_t per = optional_integer(w, "the nodes per tet", 4);
  const int64_t attributes = optional_integer(w, "the attribute count", 0);
  if (per != 4 && per != 10) w.fail(std::to_string(per) + " nodes per tet (4 or 10)");
  if (attributes < 0 || attributes > 64) w.fail("attribute count " + std::to_string(attributes) + " (0 to 64 are supported)");
  checked_count(w, int64_t(n), uint64_t(2 * (1 + per + attributes)), "the tet count");
  const uint8_t type = per == 4 ? kTetra : kQuadraticTetra;
  memory::check_file(path, mesh.point_count(), n, n * uint64_t(per));
  mesh.types.reserve(n);
  mesh.connectivity.reserve(n * uint64_t(per));
  mesh.offsets.reserve(n + 1);
  std::vector<DataArray> arrays(static_cast<size_t>(attributes));
  for (int64_t a = 0; a < attributes; ++a) arrays[size_t(a)].name = a == 0 ? "region" : "region_" + std::to_string(a);
  const uint64_t points = mesh.point_count();
  for (uint64_t t = 0; t < n; ++t) {
    const int64_t index = w.next_integer("a tet index");
    uint32_t file_ids[10], ids[10];
    for (int k = 0; k < per; ++k) {
      const int64_t p = integer_on_line(w, "a node index") - nodes.base;
      if (p < 0 || uint64_t(p) >= points)
        w.fail("tet " + std::to_string(index) + " has node " + std::to_string(p + nodes.base) + " but the points are " +
               std::to_string(nodes.base) + " to " + std::to_string(int64_t(points) - 1 + nodes.base) + " (out of range)");
      file_ids[k] = uint32_t(p);
    }
    for (int k = 0; k < per; ++k) ids[k] = file_ids[per == 4 ? k : kTetgenEdgeOrder[k]];
    mesh.add_cell(type, std::span<const uint32_t>(ids, size_t(per)));
    for (DataArray& a : arrays) a.values.push_back(real_on_line(w, "an attribute"));
    if (w.more_on_line()) w.fail("tet " + std::to_string(index) + " has more values than the header says");
  }
  if (!w.at_end()) w.fail("more lines after the " + std::to_string(n) + " tets the header says");
  mesh.cell_data = std::move(arrays);
}

// path with its extension (.node or .ele) replaced.
std::string sibling(const std::string& path, const char* extension) {
  return path.substr(0, path.find_last_of('.')) + extension;
}

CellMesh read_tetgen(const std::string& path, const LoadOptions&, progress::Meter&) {
  const std::string node_path = sibling(path, ".node"), ele_path = sibling(path, ".ele");
  CellMesh mesh;
  mesh.source = path;
  const NodeFile nodes = read_node_file(node_path, mesh);
  read_ele_file(ele_path, nodes, mesh);
  mesh.format = "TetGen .node/.ele";
  return mesh;
}

// The first line that is not blank or a comment, as numbers.
bool plausible_header(std::string_view head, bool node) {
  io::TextCursor in(head, kSyntax);
  if (in.at_end()) return false;
  std::vector<int64_t> numbers;
  while (in.more_on_line()) {
    int64_t v = 0;
    if (io::parse_number(in.word_on_line(), v) != std::errc()) return false;
    numbers.push_back(v);
  }
  if (numbers.size() > 4 || numbers[0] < 0) return false;
  if (node) return (numbers.size() < 2 || numbers[1] == 3) && (numbers.size() < 4 || numbers[3] == 0 || numbers[3] == 1);
  return numbers.size() <= 3 && (numbers.size() < 2 || numbers[1] == 4 || numbers[1] == 10);
}

io::Match match_tetgen(const io::FileProbe& probe) {
  const bool node = probe.extension == ".node", ele = probe.extension == ".ele";
  if (!node && !ele) return io::kNoMatch;
  // The numbers alone are too generic to claim a file without the extension.
  return plausible_header(probe.head, node) ? io::kContentAndExtensionMatch : io::kExtensionMatch;
}

}  // namespace

const io::ReaderEntry io::kTetgenReader = {"TetGen .node/.ele", &match_tetgen, &read_tetgen};

}  // namespace tetcast
