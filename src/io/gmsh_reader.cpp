// Gmsh MSH reader: versions 2.2 and 4.1, ASCII and binary.
//
// A file is a sequence of sections "$Name" ... "$EndName". Read are
// $MeshFormat, $Nodes, $Elements, $NodeData and $ElementData; every other
// section ($PhysicalNames, $Entities, $PartitionedEntities, $Periodic,
// $ElementNodeData, ...) is skipped to its "$End" line. Headers are text
// even in binary files; binary blocks are in the writer's byte order,
// which the integer 1 after the format line tells.
//
// Node tags are arbitrary positive numbers (sparse, any order): they are
// mapped to point indices. Element types become VTK types. Corners are in
// VTK's order for every type (Gmsh lists the corners first, as VTK does);
// the extra points of the quadratic types (tet10, hex20, hex27, prism15,
// prism18, pyramid13, pyramid14) are reordered to VTK's order, those of
// higher orders are kept in Gmsh's order after the corners (the split only
// uses corners). An element type this reader does not know is skipped with
// a warning in ASCII files, where its line can be skipped, and is an error
// in binary ones, where its size is unknown.
//
// $NodeData / $ElementData: string tag 0 is the name, real tag 0 the time,
// integer tags the time step, the component count and the value count.
// Blocks of one name and step (partitions) are merged. The time steps are
// the distinct integer step tags, ascending; LoadOptions::time_step picks
// one (-1 = the last) and every array takes its block of that step, or of
// its latest earlier step (data that does not change), or its first.
#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "io/binary_decoder.hpp"
#include "io/file_contents.hpp"
#include "io/reader_registry.hpp"
#include "io/text_cursor.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// --- element types ------------------------------------------------------------

// vtk_from_gmsh[k]: the Gmsh node that is VTK's point k (Gmsh and VTK put
// the edge and face nodes of the quadratic shapes in different orders).
// tet10: Gmsh's edges 8 and 9 are (3,2) and (3,1), VTK's (1,3) and (2,3).
constexpr int8_t kTet10[] = {0, 1, 2, 3, 4, 5, 6, 7, 9, 8};
// hex20: Gmsh's edges are 8 (0,1) 9 (0,3) 10 (0,4) 11 (1,2) 12 (1,5)
// 13 (2,3) 14 (2,6) 15 (3,7) 16 (4,5) 17 (4,7) 18 (5,6) 19 (6,7); VTK's go
// round the bottom, round the top, then up the four sides.
constexpr int8_t kHex20[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15};
// hex27: then the face centres, Gmsh bottom, -y, -x, +x, +y, top; VTK -x,
// +x, -y, +y, bottom, top; then the body centre.
constexpr int8_t kHex27[] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  11, 13, 9,  16, 18,
                             19, 17, 10, 12, 14, 15, 22, 23, 21, 24, 20, 25, 26};
// prism15: Gmsh's edges 6 (0,1) 7 (0,2) 8 (0,3) 9 (1,2) 10 (1,4) 11 (2,5)
// 12 (3,4) 13 (3,5) 14 (4,5); VTK's: bottom round, top round, the sides.
constexpr int8_t kPrism15[] = {0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11};
// prism18: then the quad face centres, Gmsh (0,1,4,3) (0,2,5,3) (1,2,5,4),
// VTK (0,1,4,3) (1,2,5,4) (2,0,3,5).
constexpr int8_t kPrism18[] = {0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11, 15, 17, 16};
// pyramid13: Gmsh's edges 5 (0,1) 6 (0,3) 7 (0,4) 8 (1,2) 9 (1,4) 10 (2,3)
// 11 (2,4) 12 (3,4); VTK's: the base round, then up to the apex.
constexpr int8_t kPyramid13[] = {0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12};
constexpr int8_t kPyramid14[] = {0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12, 13};

struct ElementType {
  int gmsh;
  uint8_t vtk;
  int nodes;
  std::span<const int8_t> order;  // empty: VTK point k is Gmsh node k
};

constexpr ElementType kElementTypes[] = {
    {1, kLine, 2, {}},
    {2, kTriangle, 3, {}},
    {3, kQuad, 4, {}},
    {4, kTetra, 4, {}},
    {5, kHexahedron, 8, {}},
    {6, kWedge, 6, {}},
    {7, kPyramid, 5, {}},
    {8, kQuadraticEdge, 3, {}},
    {9, kQuadraticTriangle, 6, {}},
    {10, kBiquadraticQuad, 9, {}},
    {11, kQuadraticTetra, 10, kTet10},
    {12, kTriquadraticHexahedron, 27, kHex27},
    {13, kBiquadraticQuadraticWedge, 18, kPrism18},
    {14, kLagrangePyramid, 14, kPyramid14},  // VTK has no 14-point pyramid
    {15, kVertex, 1, {}},
    {16, kQuadraticQuad, 8, {}},
    {17, kQuadraticHexahedron, 20, kHex20},
    {18, kQuadraticWedge, 15, kPrism15},
    {19, kQuadraticPyramid, 13, kPyramid13},
    {20, kLagrangeTriangle, 9, {}},
    {21, kLagrangeTriangle, 10, {}},
    {22, kLagrangeTriangle, 12, {}},
    {23, kLagrangeTriangle, 15, {}},
    {24, kLagrangeTriangle, 15, {}},
    {25, kLagrangeTriangle, 21, {}},
    {26, kCubicLine, 4, {}},
    {27, kLagrangeCurve, 5, {}},
    {28, kLagrangeCurve, 6, {}},
    {29, kLagrangeTetrahedron, 20, {}},
    {30, kLagrangeTetrahedron, 35, {}},
    {31, kLagrangeTetrahedron, 56, {}},
    {36, kLagrangeQuadrilateral, 16, {}},
    {37, kLagrangeQuadrilateral, 25, {}},
    {38, kLagrangeQuadrilateral, 36, {}},
    {90, kLagrangeWedge, 40, {}},
    {91, kLagrangeWedge, 75, {}},
    {92, kLagrangeHexahedron, 64, {}},
    {93, kLagrangeHexahedron, 125, {}},
};

constexpr int kMaxNodesPerElement = 125;

const ElementType* find_element_type(int64_t gmsh) {
  for (const ElementType& t : kElementTypes)
    if (t.gmsh == gmsh) return &t;
  return nullptr;
}

// --- tag -> index maps ----------------------------------------------------------

// Gmsh's node and element tags: a dense table when the tags are compact
// (the usual 1..N), else a sorted list searched by bisection.
class TagMap {
 public:
  static constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

  // Returns the first tag that occurs twice, or nothing.
  std::optional<uint64_t> build(const std::vector<uint64_t>& tags) {
    dense_.clear();
    sorted_.clear();
    uint64_t max = 0;
    for (uint64_t t : tags) max = std::max(max, t);
    if (max <= 4 * uint64_t(tags.size()) + 1024) {
      dense_.assign(max + 1, kNone);
      for (size_t i = 0; i < tags.size(); ++i) {
        if (dense_[tags[i]] != kNone) return tags[i];
        dense_[tags[i]] = uint32_t(i);
      }
      return std::nullopt;
    }
    sorted_.reserve(tags.size());
    for (size_t i = 0; i < tags.size(); ++i) sorted_.push_back({tags[i], uint32_t(i)});
    std::sort(sorted_.begin(), sorted_.end());
    for (size_t i = 1; i < sorted_.size(); ++i)
      if (sorted_[i].first == sorted_[i - 1].first) return sorted_[i].first;
    return std::nullopt;
  }

  uint32_t find(uint64_t tag) const {
    if (!sorted_.empty() || dense_.empty()) {
      auto it = std::lower_bound(sorted_.begin(), sorted_.end(), std::pair<uint64_t, uint32_t>{tag, 0});
      return it != sorted_.end() && it->first == tag ? it->second : kNone;
    }
    return tag < dense_.size() ? dense_[tag] : kNone;
  }

 private:
  std::vector<uint32_t> dense_;
  std::vector<std::pair<uint64_t, uint32_t>> sorted_;
};

// --- data arrays over time steps --------------------------------------------------

struct DataStep {
  double time = 0;
  std::vector<double> values;  // tuple-major, one tuple per point or cell
  std::vector<uint8_t> given;  // whether the file gave each tuple
  size_t given_count = 0;
};

struct DataSeries {
  std::string name;
  bool cell = false;
  int components = 1;
  std::map<int64_t, DataStep> steps;  // by Gmsh's integer time step
};

constexpr int kMaxComponents = 16;

// --- the parser ----------------------------------------------------------------

class MshParser {
 public:
  MshParser(const std::string& path, std::string_view data, const LoadOptions& options)
      : path_(path), in_(data, {}, path), bin_(data, io::ByteOrder::little, path_), options_(options) {}

  CellMesh parse();

 private:
  // Messages say where: "$Section, line N" in text, "byte N" in binary data.
  [[noreturn]] void fail(const std::string& what) const { in_.fail(what); }
  bool binary() const { return in_.binary(); }

  int64_t integer(const char* what) { return in_.next_integer(what); }
  double real(const char* what) { return in_.next_real(what); }

  // A count read from the file, refused unless the bytes left could hold
  // that many items of at least `min_bytes` each.
  uint64_t checked_count(int64_t n, uint64_t min_bytes, const std::string& what) const {
    return in_.checked_count(n, min_bytes, what);
  }

  // --- binary values, in the writer's byte order ---
  void need(uint64_t bytes, const char* what) const {
    if (bytes > in_.remaining()) fail("file ends inside " + std::string(what) + " (truncated)");
  }
  template <class T>
  T binary_value(const char* what) {
    need(sizeof(T), what);
    const T v = bin_.at<T>(in_.offset());
    in_.advance(sizeof(T));
    return v;
  }
  int32_t bin_int(const char* what) { return binary_value<int32_t>(what); }
  // A size_t field of 4.1 binary files: 8 bytes, or 4 (data-size 4).
  uint64_t bin_size(const char* what) {
    return size_bytes_ == 8 ? binary_value<uint64_t>(what) : binary_value<uint32_t>(what);
  }
  // An integer field that is int in binary files (or size_t if `size_t_field`).
  int64_t field(const char* what, bool size_t_field = false) {
    if (!binary()) return integer(what);
    if (size_t_field) {
      const uint64_t v = bin_size(what);
      if (v > uint64_t(std::numeric_limits<int64_t>::max())) fail(std::string(what) + " is too large");
      return int64_t(v);
    }
    return bin_int(what);
  }
  double value(const char* what) { return binary() ? binary_value<double>(what) : real(what); }

  // --- sections ---
  void expect_end(const std::string& name) {
    in_.skip_space();
    const std::string_view l = in_.rest_of_line();
    if (l != "$End" + name) fail("expected \"$End" + name + "\", found " + io::quoted(l));
  }
  void skip_section(const std::string& name) {
    const std::string end = "$End" + name;
    const std::string_view data = in_.text();
    size_t at = in_.offset();
    while (true) {
      at = data.find(end, at);
      if (at == std::string_view::npos) fail("file ends before \"" + end + "\" (truncated)");
      if (at == 0 || data[at - 1] == '\n') break;
      ++at;
    }
    in_.seek(at);
    expect_end(name);
  }

  void read_format();
  void read_nodes();
  void read_nodes_v2();
  void read_nodes_v4();
  void add_node(uint64_t tag, double x, double y, double z);
  void finish_nodes();
  void read_elements();
  void read_elements_v2();
  void read_elements_v4();
  void add_element(uint64_t tag, const ElementType& type, const uint64_t* node_tags);
  void read_data(bool cell);
  void finish_data(CellMesh& mesh);

  std::string path_;
  io::TextCursor in_;
  io::BinaryDecoder bin_;  // its byte order is set by $MeshFormat
  const LoadOptions& options_;

  bool v4_ = false;
  int size_bytes_ = 8;  // a size_t in 4.1 binary files

  CellMesh mesh_;
  bool have_nodes_ = false, have_elements_ = false;
  std::vector<uint64_t> node_tags_, element_tags_;
  TagMap nodes_, elements_;
  std::map<std::string, size_t> skipped_types_;  // unknown element type -> count
  std::vector<DataSeries> series_;
  uint64_t allocated_values_ = 0;
};

void MshParser::read_format() {
  const std::string_view l = in_.rest_of_line();
  // "version file-type data-size"
  io::TextCursor words(l);
  const std::string_view version = words.word(), file_type = words.word(), data_size = words.word();
  if (data_size.empty()) fail("expected \"version file-type data-size\", found " + io::quoted(l));
  if (version == "4.1") v4_ = true;
  else if (!(version == "2" || version == "2.0" || version == "2.1" || version == "2.2"))
    fail("MSH version " + io::printable(version) + " is not supported (2.2 and 4.1 are)");
  if (file_type != "0" && file_type != "1") fail("file-type must be 0 (ASCII) or 1 (binary), not " + io::printable(file_type));
  in_.set_binary(file_type == "1");
  if (binary()) {
    if (v4_ && data_size == "4") size_bytes_ = 4;
    else if (data_size != "8")
      fail("data-size " + io::printable(data_size) + " is not supported (8" + std::string(v4_ ? " or 4" : "") + ")");
    // The integer 1 in the writer's byte order.
    need(4, "the byte-order check");
    if (io::load<uint32_t>(in_.here(), io::ByteOrder::little) == 1) bin_ = {in_.text(), io::ByteOrder::little, path_};
    else if (io::load<uint32_t>(in_.here(), io::ByteOrder::big) == 1) bin_ = {in_.text(), io::ByteOrder::big, path_};
    else fail("the byte-order check after the format line is not the integer 1 in either byte order");
    in_.advance(4);
  }
  expect_end("MeshFormat");
}

void MshParser::add_node(uint64_t tag, double x, double y, double z) {
  node_tags_.push_back(tag);
  mesh_.add_point(x, y, z);
}

void MshParser::finish_nodes() {
  if (node_tags_.size() > std::numeric_limits<uint32_t>::max() - 1) fail("more than 2^32-2 nodes");
  if (auto dup = nodes_.build(node_tags_)) fail("node tag " + std::to_string(*dup) + " occurs twice");
  have_nodes_ = true;
}

void MshParser::read_nodes() {
  if (have_nodes_) fail("a second $Nodes section (only one is supported)");
  if (v4_) read_nodes_v4();
  else read_nodes_v2();
  finish_nodes();
}

void MshParser::read_nodes_v2() {
  const uint64_t n = checked_count(integer("the node count"), binary() ? 28 : 8, "the node count");
  if (binary()) in_.rest_of_line();  // the rest of the count's line; binary data follow
  memory::check_file(path_, n, 0, 0);
  node_tags_.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    const int64_t tag = binary() ? bin_int("a node tag") : integer("a node tag");
    if (tag <= 0) fail("node tag " + std::to_string(tag) + " is not positive");
    const double x = value("a coordinate"), y = value("a coordinate"), z = value("a coordinate");
    add_node(uint64_t(tag), x, y, z);
  }
}

void MshParser::read_nodes_v4() {
  const bool b = binary();
  const uint64_t blocks = checked_count(field("the entity block count", true), b ? 20 : 8, "the entity block count");
  const uint64_t total = checked_count(field("the node count", true), b ? 32 : 8, "the node count");
  field("the smallest node tag", true);
  field("the largest node tag", true);
  memory::check_file(path_, total, 0, 0);
  node_tags_.reserve(total);
  for (uint64_t k = 0; k < blocks; ++k) {
    const int64_t dim = field("the entity dimension");
    field("the entity tag");
    const int64_t parametric = field("the parametric flag");
    if (dim < 0 || dim > 3) fail("entity dimension " + std::to_string(dim) + " is not 0 to 3");
    const int extra = parametric ? int(dim) : 0;  // u, (u v), (u v w)
    const uint64_t n = checked_count(field("the block's node count", true), b ? size_bytes_ + 24 : 8,
                                     "the block's node count");
    if (node_tags_.size() + n > total)
      fail("the blocks have more nodes than the " + std::to_string(total) + " the section header says");
    for (uint64_t i = 0; i < n; ++i) {
      const int64_t tag = field("a node tag", true);
      if (tag <= 0) fail("node tag " + std::to_string(tag) + " is not positive");
      node_tags_.push_back(uint64_t(tag));
    }
    for (uint64_t i = 0; i < n; ++i) {
      const double x = value("a coordinate"), y = value("a coordinate"), z = value("a coordinate");
      mesh_.add_point(x, y, z);
      for (int e = 0; e < extra; ++e) value("a parametric coordinate");
    }
  }
  if (node_tags_.size() != total)
    fail("the blocks have " + std::to_string(node_tags_.size()) + " nodes, the section header says " +
         std::to_string(total));
}

void MshParser::add_element(uint64_t tag, const ElementType& type, const uint64_t* node_tags) {
  uint32_t ids[kMaxNodesPerElement];
  for (int k = 0; k < type.nodes; ++k) {
    const int g = type.order.empty() ? k : type.order[size_t(k)];
    const uint32_t id = nodes_.find(node_tags[g]);
    if (id == TagMap::kNone)
      fail("element " + std::to_string(tag) + " refers to node tag " + std::to_string(node_tags[g]) +
           ", which is not in $Nodes");
    ids[k] = id;
  }
  element_tags_.push_back(tag);
  mesh_.add_cell(type.vtk, std::span<const uint32_t>(ids, size_t(type.nodes)));
}

void MshParser::read_elements() {
  if (have_elements_) fail("a second $Elements section (only one is supported)");
  if (!have_nodes_) fail("$Elements before $Nodes");
  if (v4_) read_elements_v4();
  else read_elements_v2();
  if (element_tags_.size() > std::numeric_limits<uint32_t>::max() - 1) fail("more than 2^32-2 elements");
  if (auto dup = elements_.build(element_tags_)) fail("element tag " + std::to_string(*dup) + " occurs twice");
  have_elements_ = true;
  for (const auto& [type, count] : skipped_types_)
    mesh_.warnings.push_back(path_ + ": skipped " + std::to_string(count) + " elements of Gmsh type " + type +
                             ", which tetcast does not know");
}

void MshParser::read_elements_v2() {
  const uint64_t n = checked_count(integer("the element count"), binary() ? 12 : 8, "the element count");
  uint64_t nodes[kMaxNodesPerElement];
  if (!binary()) {
    for (uint64_t i = 0; i < n; ++i) {
      const int64_t tag = integer("an element tag");
      const int64_t gmsh = integer("an element type");
      const ElementType* type = find_element_type(gmsh);
      if (!type) {  // its line can be skipped
        in_.rest_of_line();
        ++skipped_types_[std::to_string(gmsh)];
        continue;
      }
      const int64_t tags = integer("the element's tag count");
      if (tags < 0 || tags > 1000) fail("element " + std::to_string(tag) + " has " + std::to_string(tags) + " tags");
      for (int64_t t = 0; t < tags; ++t) integer("an element tag");
      for (int k = 0; k < type->nodes; ++k) {
        const int64_t v = integer("a node tag");
        nodes[k] = v < 0 ? 0 : uint64_t(v);
      }
      if (tag <= 0) fail("element tag " + std::to_string(tag) + " is not positive");
      add_element(uint64_t(tag), *type, nodes);
    }
    return;
  }
  in_.rest_of_line();  // the rest of the count's line; binary data follow
  // Blocks of elements of one type: type, count, tag count, then the elements.
  uint64_t done = 0;
  while (done < n) {
    const int32_t gmsh = bin_int("an element block header");
    const int32_t count = bin_int("an element block header");
    const int32_t tags = bin_int("an element block header");
    const ElementType* type = find_element_type(gmsh);
    if (!type) fail("unknown element type " + std::to_string(gmsh) + " (its size is unknown, so a binary file cannot be read past it)");
    if (count <= 0 || uint64_t(count) > n - done)
      fail("an element block of " + std::to_string(count) + " elements, but " + std::to_string(n - done) + " are left");
    if (tags < 0 || tags > 1000) fail("an element block with " + std::to_string(tags) + " tags per element");
    need(uint64_t(count) * 4 * uint64_t(1 + tags + type->nodes), "an element block");
    for (int32_t e = 0; e < count; ++e) {
      const int32_t tag = bin_int("an element tag");
      for (int32_t t = 0; t < tags; ++t) bin_int("an element tag");
      for (int k = 0; k < type->nodes; ++k) {
        const int32_t v = bin_int("a node tag");
        nodes[k] = v < 0 ? 0 : uint64_t(v);
      }
      if (tag <= 0) fail("element tag " + std::to_string(tag) + " is not positive");
      add_element(uint64_t(tag), *type, nodes);
    }
    done += uint64_t(count);
  }
}

void MshParser::read_elements_v4() {
  const bool b = binary();
  const uint64_t blocks = checked_count(field("the entity block count", true), b ? 20 : 8, "the entity block count");
  const uint64_t total = checked_count(field("the element count", true), b ? 2 * size_bytes_ : 4, "the element count");
  field("the smallest element tag", true);
  field("the largest element tag", true);
  uint64_t done = 0;
  uint64_t nodes[kMaxNodesPerElement];
  for (uint64_t k = 0; k < blocks; ++k) {
    field("the entity dimension");
    field("the entity tag");
    const int64_t gmsh = field("the element type");
    const uint64_t n = checked_count(field("the block's element count", true), b ? 2 * size_bytes_ : 4,
                                     "the block's element count");
    if (n > total - done) fail("the blocks have more elements than the " + std::to_string(total) + " the header says");
    const ElementType* type = find_element_type(gmsh);
    if (!type) {
      if (binary()) fail("unknown element type " + std::to_string(gmsh) + " (its size is unknown, so a binary file cannot be read past it)");
      in_.rest_of_line();  // the block header's end
      for (uint64_t e = 0; e < n; ++e) in_.rest_of_line();
      skipped_types_[std::to_string(gmsh)] += n;
      done += n;
      continue;
    }
    if (b) need(n * uint64_t(size_bytes_) * uint64_t(1 + type->nodes), "an element block");
    for (uint64_t e = 0; e < n; ++e) {
      const int64_t tag = field("an element tag", true);
      for (int j = 0; j < type->nodes; ++j) {
        const int64_t v = field("a node tag", true);
        nodes[j] = v < 0 ? 0 : uint64_t(v);
      }
      if (tag <= 0) fail("element tag " + std::to_string(tag) + " is not positive");
      add_element(uint64_t(tag), *type, nodes);
    }
    done += n;
  }
  if (done != total)
    fail("the blocks have " + std::to_string(done) + " elements, the section header says " + std::to_string(total));
}

// The text tags of a data section, then its values by node or element tag.
void MshParser::read_data(bool cell) {
  const char* kind = cell ? "element" : "node";
  if (!(cell ? have_elements_ : have_nodes_)) fail(std::string("data before the ") + (cell ? "$Elements" : "$Nodes"));
  std::string name = cell ? "element data" : "node data";
  double time = 0;
  int64_t step = 0, components = 1, count = 0;
  const int64_t strings = integer("the string tag count");
  if (strings < 0 || strings > 100) fail("string tag count " + std::to_string(strings));
  in_.skip_space();
  for (int64_t i = 0; i < strings; ++i) {
    std::string_view s = in_.rest_of_line();
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
    if (i == 0) name = std::string(s);
  }
  const int64_t reals = integer("the real tag count");
  if (reals < 0 || reals > 100) fail("real tag count " + std::to_string(reals));
  for (int64_t i = 0; i < reals; ++i) {
    const double t = real("a real tag");
    if (i == 0) time = t;
  }
  const int64_t ints = integer("the integer tag count");
  if (ints < 3 || ints > 100) fail("integer tag count " + std::to_string(ints) + " (3 or more are needed: step, components, count)");
  for (int64_t i = 0; i < ints; ++i) {
    const int64_t v = integer("an integer tag");
    if (i == 0) step = v;
    if (i == 1) components = v;
    if (i == 2) count = v;
  }
  if (components < 1 || components > kMaxComponents)
    fail("\"" + name + "\" has " + std::to_string(components) + " components (1 to " + std::to_string(kMaxComponents) + " are supported)");
  const size_t tuples = cell ? mesh_.types.size() : mesh_.point_count();
  const uint64_t each = binary() ? 4 + 8 * uint64_t(components) : 2 * uint64_t(1 + components);
  const uint64_t n = checked_count(count, each, "the value count of \"" + name + "\"");
  if (n > tuples)
    fail("\"" + name + "\" has " + std::to_string(n) + " values but there are " + std::to_string(tuples) + " " + kind + "s");
  if (binary()) in_.rest_of_line();  // the rest of the last tag's line; binary data follow

  auto it = std::find_if(series_.begin(), series_.end(),
                         [&](const DataSeries& s) { return s.name == name && s.cell == cell; });
  if (it == series_.end()) {
    series_.push_back({name, cell, int(components), {}});
    it = series_.end() - 1;
  }
  if (it->components != components)
    fail("\"" + name + "\" has " + std::to_string(components) + " components here, " +
         std::to_string(it->components) + " in an earlier block");
  DataStep& d = it->steps[step];
  if (d.given.empty() && tuples) {
    // Sparse blocks of many steps must not allocate far more than the file holds.
    allocated_values_ += uint64_t(tuples) * uint64_t(components);
    if (allocated_values_ > in_.text().size() + 4096)
      fail("the data blocks would need " + std::to_string(allocated_values_) +
           " values, more than a file of this size can give (too many sparse blocks)");
    d.time = time;
    d.values.assign(tuples * size_t(components), 0.0);
    d.given.assign(tuples, 0);
  }
  const TagMap& map = cell ? elements_ : nodes_;
  for (uint64_t i = 0; i < n; ++i) {
    const int64_t tag = binary() ? bin_int("a tag") : integer("a tag");
    const uint32_t index = tag > 0 ? map.find(uint64_t(tag)) : TagMap::kNone;
    if (index == TagMap::kNone)
      fail("\"" + name + "\" gives a value for " + kind + " tag " + std::to_string(tag) + ", which is not in the mesh");
    if (d.given[index]) fail("\"" + name + "\" gives " + kind + " tag " + std::to_string(tag) + " twice");
    d.given[index] = 1;
    ++d.given_count;
    for (int64_t c = 0; c < components; ++c) d.values[size_t(index) * size_t(components) + size_t(c)] = value("a value");
  }
}

// Picks each array's time step and checks that it covers the mesh.
void MshParser::finish_data(CellMesh& mesh) {
  std::map<int64_t, double> times;
  for (const DataSeries& s : series_)
    for (const auto& [step, d] : s.steps) times.try_emplace(step, d.time);
  if (times.empty()) return;
  std::vector<int64_t> steps;
  for (const auto& [step, t] : times) {
    steps.push_back(step);
    mesh.times.push_back(t);
  }
  const int want = options_.time_step;
  if (want < -1 || want >= int(steps.size()))
    throw Error(path_ + ": time step " + std::to_string(want) + " was asked for, but the file has " +
                std::to_string(steps.size()) + " (0 to " + std::to_string(steps.size() - 1) + ", or -1 for the last)");
  const size_t chosen = want < 0 ? steps.size() - 1 : size_t(want);
  mesh.time_step = int(chosen);
  for (DataSeries& s : series_) {
    auto it = s.steps.upper_bound(steps[chosen]);
    if (it != s.steps.begin()) --it;  // the latest step up to the chosen one, else the first
    DataStep& d = it->second;
    const size_t tuples = d.given.size();
    if (s.cell) {
      // Cells of fewer dimensions are not rendered; a 3D cell must have a value.
      for (size_t c = 0; c < tuples; ++c)
        if (!d.given[c] && cell_dimension(mesh.types[c]) == 3)
          throw Error(path_ + ": $ElementData \"" + s.name + "\" (step " + std::to_string(it->first) +
                      ") has no value for element " + std::to_string(element_tags_[c]) + " (it gives " +
                      std::to_string(d.given_count) + " of " + std::to_string(tuples) + ")");
      mesh.cell_data.push_back({s.name, s.components, std::move(d.values)});
    } else {
      if (d.given_count != tuples)
        throw Error(path_ + ": $NodeData \"" + s.name + "\" (step " + std::to_string(it->first) + ") gives values for " +
                    std::to_string(d.given_count) + " of the " + std::to_string(tuples) + " nodes");
      mesh.point_data.push_back({s.name, s.components, std::move(d.values)});
    }
  }
}

CellMesh MshParser::parse() {
  mesh_.source = path_;
  bool have_format = false;
  while (!in_.at_end()) {
    const std::string_view head = in_.rest_of_line();
    if (head.empty() || head[0] != '$') fail("expected a section (\"$Name\"), found " + io::quoted(head));
    const std::string name(head.substr(1));
    in_.set_context(name.empty() ? std::string() : "$" + name);  // messages name the section
    if (name == "MeshFormat") {
      read_format();
      have_format = true;
      in_.set_context({});
      continue;
    }
    if (!have_format) fail("the file does not start with $MeshFormat");
    if (name == "Nodes") read_nodes();
    else if (name == "Elements") read_elements();
    else if (name == "NodeData") read_data(false);
    else if (name == "ElementData") read_data(true);
    else {
      skip_section(name);
      in_.set_context({});
      continue;
    }
    expect_end(name);
    in_.set_context({});
  }
  if (!have_format) fail("no $MeshFormat section: not a Gmsh MSH file");
  if (!have_nodes_) fail("no $Nodes section");
  if (!have_elements_) fail("no $Elements section");
  finish_data(mesh_);
  mesh_.format = std::string("Gmsh MSH ") + (v4_ ? "4.1" : "2.2") + (binary() ? " binary" : " ASCII");
  return std::move(mesh_);
}

io::Match match_gmsh(const io::FileProbe& probe) {
  std::string_view h = probe.head;
  if (h.size() >= 3 && std::memcmp(h.data(), "\xEF\xBB\xBF", 3) == 0) h.remove_prefix(3);
  size_t start = 0;
  while (start < h.size() && (h[start] == ' ' || h[start] == '\t' || h[start] == '\r' || h[start] == '\n')) ++start;
  const bool content = h.substr(start, 11) == "$MeshFormat";
  const bool ext = probe.extension == ".msh";
  if (content) return ext ? io::kContentAndExtensionMatch : io::kContentMatch;
  return ext ? io::kExtensionMatch : io::kNoMatch;
}

CellMesh read_gmsh(const std::string& path, const LoadOptions& options, progress::Meter&) {
  const FileContents file(path);
  return MshParser(path, file.bytes(), options).parse();
}

}  // namespace

const io::ReaderEntry io::kGmshReader = {"Gmsh MSH", &match_gmsh, &read_gmsh};

}  // namespace tetcast
