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
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <vector>

#include "io/reader_registry.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// VTK point k of a quadratic tet is TetGen's point kTetgenEdgeOrder[k].
// (The order was found from the coordinates `tetgen -o2` writes; the
// tests check it the same way.)
constexpr int kTetgenEdgeOrder[10] = {0, 1, 2, 3, 6, 7, 9, 5, 8, 4};

// Whitespace-separated numbers with '#' comments, and line numbers for messages.
class Words {
 public:
  Words(const std::string& path, std::string_view data) : path_(path), data_(data) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_ + ": line " + std::to_string(line_) + ": " + what);
  }

  // Skips spaces and comments, but not line ends.
  void skip_blank() {
    while (pos_ < data_.size()) {
      const char c = data_[pos_];
      if (c == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == ',') {
        ++pos_;
      } else {
        break;
      }
    }
  }
  void skip_all() {
    while (true) {
      skip_blank();
      if (pos_ < data_.size() && data_[pos_] == '\n') {
        ++pos_;
        ++line_;
      } else {
        return;
      }
    }
  }
  // Whether the current line has another word.
  bool more_on_line() {
    skip_blank();
    return pos_ < data_.size() && data_[pos_] != '\n';
  }
  bool at_end() {
    skip_all();
    return pos_ >= data_.size();
  }

  std::string_view word(const char* what) {
    skip_all();
    const size_t start = pos_;
    while (pos_ < data_.size() && !std::strchr(" \t\r\n#,", data_[pos_])) ++pos_;
    if (start == pos_) fail("file ends, expected " + std::string(what) + " (truncated)");
    return data_.substr(start, pos_ - start);
  }
  // A word that must be on the current line.
  std::string_view word_on_line(const char* what) {
    if (!more_on_line()) fail("the line ends, expected " + std::string(what));
    return word(what);
  }

  int64_t integer(std::string_view w, const char* what) const {
    int64_t v = 0;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc() || p != w.data() + w.size()) fail("expected " + std::string(what) + " (an integer), found \"" + text(w) + "\"");
    return v;
  }
  double real(std::string_view w, const char* what) const {
    double v = 0;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec == std::errc::result_out_of_range) return std::strtod(std::string(w).c_str(), nullptr);
    if (ec != std::errc() || p != w.data() + w.size()) fail("expected " + std::string(what) + " (a number), found \"" + text(w) + "\"");
    return v;
  }
  int64_t integer_on_line(const char* what) { return integer(word_on_line(what), what); }
  double real_on_line(const char* what) { return real(word_on_line(what), what); }
  int64_t next_integer(const char* what) { return integer(word(what), what); }

  // The header's optional fields default when the line ends early.
  int64_t optional_integer(const char* what, int64_t fallback) {
    return more_on_line() ? integer(word(what), what) : fallback;
  }

  // Refuses a count the remaining bytes cannot hold (`min_bytes` a record).
  uint64_t count(int64_t n, uint64_t min_bytes, const char* what) const {
    if (n < 0) fail(std::string(what) + " is negative");
    // The last record may lack its line end.
    const uint64_t left = data_.size() - pos_ + 1;
    if (uint64_t(n) > left / min_bytes)
      fail(std::string(what) + " is " + std::to_string(n) + " but the " + std::to_string(left) +
           " bytes left hold at most " + std::to_string(left / min_bytes) + " (wrong count or truncated)");
    return uint64_t(n);
  }

 private:
  static std::string text(std::string_view s) {
    std::string out;
    for (char c : s.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
    return out;
  }

  std::string path_;
  std::string_view data_;
  size_t pos_ = 0;
  size_t line_ = 1;
};

struct NodeFile {
  int64_t base = 0;  // the first point's index
};

NodeFile read_node_file(const std::string& path, CellMesh& mesh) {
  const FileContents file(path);
  Words w(path, file.bytes());
  const uint64_t n = w.count(w.next_integer("the point count"), 8, "the point count");
  const int64_t dim = w.optional_integer("the dimension", 3);
  const int64_t attributes = w.optional_integer("the attribute count", 0);
  const int64_t markers = w.optional_integer("the boundary marker flag", 0);
  if (dim != 3) w.fail("dimension " + std::to_string(dim) + " (only 3 is a volume mesh)");
  if (attributes < 0 || attributes > 64) w.fail("attribute count " + std::to_string(attributes) + " (0 to 64 are supported)");
  if (markers != 0 && markers != 1) w.fail("boundary marker flag " + std::to_string(markers) + " (0 or 1)");
  w.count(int64_t(n), uint64_t(2 * (4 + attributes + markers)), "the point count");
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
    const double x = w.real_on_line("x"), y = w.real_on_line("y"), z = w.real_on_line("z");
    mesh.add_point(x, y, z);
    for (DataArray& a : arrays) a.values.push_back(w.real_on_line("an attribute or boundary marker"));
    if (w.more_on_line()) w.fail("point " + std::to_string(index) + " has more values than the header says");
  }
  if (!w.at_end()) w.fail("more lines after the " + std::to_string(n) + " points the header says");
  mesh.point_data = std::move(arrays);
  return info;
}

void read_ele_file(const std::string& path, const NodeFile& nodes, CellMesh& mesh) {
  const FileContents file(path);
  Words w(path, file.bytes());
  const uint64_t n = w.count(w.next_integer("the tet count"), 10, "the tet count");
  const int64_t per = w.optional_integer("the nodes per tet", 4);
  const int64_t attributes = w.optional_integer("the attribute count", 0);
  if (per != 4 && per != 10) w.fail(std::to_string(per) + " nodes per tet (4 or 10)");
  if (attributes < 0 || attributes > 64) w.fail("attribute count " + std::to_string(attributes) + " (0 to 64 are supported)");
  w.count(int64_t(n), uint64_t(2 * (1 + per + attributes)), "the tet count");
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
      const int64_t p = w.integer_on_line("a node index") - nodes.base;
      if (p < 0 || uint64_t(p) >= points)
        w.fail("tet " + std::to_string(index) + " has node " + std::to_string(p + nodes.base) + " but the points are " +
               std::to_string(nodes.base) + " to " + std::to_string(int64_t(points) - 1 + nodes.base) + " (out of range)");
      file_ids[k] = uint32_t(p);
    }
    for (int k = 0; k < per; ++k) ids[k] = file_ids[per == 4 ? k : kTetgenEdgeOrder[k]];
    mesh.add_cell(type, std::span<const uint32_t>(ids, size_t(per)));
    for (DataArray& a : arrays) a.values.push_back(w.real_on_line("an attribute"));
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
  size_t at = 0;
  while (at < head.size()) {
    size_t end = head.find('\n', at);
    if (end == std::string_view::npos) end = head.size();
    std::string_view line = head.substr(at, end - at);
    at = end + 1;
    line = line.substr(0, line.find('#'));
    std::vector<int64_t> numbers;
    size_t i = 0;
    bool bad = false;
    while (i < line.size()) {
      while (i < line.size() && std::strchr(" \t\r,", line[i])) ++i;
      if (i >= line.size()) break;
      int64_t v = 0;
      auto [p, ec] = std::from_chars(line.data() + i, line.data() + line.size(), v);
      if (ec != std::errc()) {
        bad = true;
        break;
      }
      numbers.push_back(v);
      i = size_t(p - line.data());
      if (i < line.size() && !std::strchr(" \t\r,", line[i])) {
        bad = true;
        break;
      }
    }
    if (bad) return false;
    if (numbers.empty()) continue;
    if (numbers.size() > 4 || numbers[0] < 0) return false;
    if (node) return (numbers.size() < 2 || numbers[1] == 3) && (numbers.size() < 4 || numbers[3] == 0 || numbers[3] == 1);
    return numbers.size() <= 3 && (numbers.size() < 2 || numbers[1] == 4 || numbers[1] == 10);
  }
  return false;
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
