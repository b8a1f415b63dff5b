// Legacy VTK reader (ASCII and big-endian BINARY, versions 2.0 to 5.1):
// UNSTRUCTURED_GRID with every cell type (the classic "CELLS n size" list
// and the 5.1 OFFSETS/CONNECTIVITY arrays; polyhedra as VTK writes them, a
// face stream in place of the point list), STRUCTURED_GRID,
// RECTILINEAR_GRID and STRUCTURED_POINTS, with every POINT_DATA and
// CELL_DATA array. The file is read into memory once and parsed in place:
// headers as whitespace-separated words and ASCII numbers with the text
// cursor, binary blocks with the binary decoder. Every count is checked against
// the bytes left before anything is allocated, so no input can make the
// reader crash or allocate absurd amounts.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/binary_decoder.hpp"
#include "io/file_contents.hpp"
#include "io/reader_registry.hpp"
#include "io/text_cursor.hpp"
#include "io/whole_mesh_readers.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

using io::quoted;

// Words are separated by any whitespace; there are no comments.
constexpr io::TextSyntax kSyntax{" \t\n\r\f\v"};

// --- data types ------------------------------------------------------------

// A data type of the file: a number type, or strings.
struct DataType {
  io::NumberType number = io::NumberType::f32;
  bool text = false;
  size_t bytes() const { return io::number_size(number); }
};
constexpr DataType kText{io::NumberType::u8, true};

std::optional<DataType> parse_data_type(std::string_view word) {
  using enum io::NumberType;
  struct Entry {
    const char* name;
    DataType type;
  };
  // "long" is 8 bytes as VTK writes it on LP64 systems; "vtkIdType" is
  // written as a 32-bit int by VTK's legacy writer.
  static constexpr Entry kTypes[] = {
      {"float", {f32}},          {"double", {f64}},
      {"char", {i8}},            {"signed_char", {i8}},      {"unsigned_char", {u8}},
      {"short", {i16}},          {"unsigned_short", {u16}},
      {"int", {i32}},            {"unsigned_int", {u32}},
      {"long", {i64}},           {"unsigned_long", {u64}},
      {"long_long", {i64}},      {"unsigned_long_long", {u64}},
      {"vtkidtype", {i32}},
      {"vtktypeint8", {i8}},     {"vtktypeuint8", {u8}},
      {"vtktypeint16", {i16}},   {"vtktypeuint16", {u16}},
      {"vtktypeint32", {i32}},   {"vtktypeuint32", {u32}},
      {"vtktypeint64", {i64}},   {"vtktypeuint64", {u64}},
      {"vtktypefloat32", {f32}}, {"vtktypefloat64", {f64}},
      {"string", kText},         {"utf8_string", kText},
  };
  const std::string name = lower(word);
  for (const Entry& e : kTypes)
    if (name == e.name) return e.type;
  return std::nullopt;
}

// VTK's numbers may carry a '+' sign, which from_chars does not take.
template <class Number>
bool parse_number(std::string_view token, Number& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  return io::parse_number(token, out) == std::errc();
}

bool parse_value(std::string_view token, DataType, int64_t& out) { return parse_number(token, out); }

// ASCII values of a float array are rounded to float, as VTK stores them,
// so that an ASCII file and its binary twin read the same.
bool parse_value(std::string_view token, DataType t, double& out) {
  if (t.number != io::NumberType::f32) return parse_number(token, out);
  float f;
  if (!parse_number(token, f)) return false;
  out = f;
  return true;
}

// --- the reader ----------------------------------------------------------------

// A run of values, described for messages: "POINTS: expected 55 points".
struct Block {
  std::string what;
  size_t items;
  size_t per_item;
  const char* unit;
};

enum class Section { none, point, cell };
enum class Dataset { unstructured_grid, structured_grid, rectilinear_grid, structured_points };

// Point counts of the cell types that have a fixed number of points.
int fixed_point_count(int type) {
  switch (type) {
    case kVertex: return 1;
    case kLine: return 2;
    case kTriangle: return 3;
    case kPixel: case kQuad: case kTetra: case kCubicLine: return 4;
    case kPyramid: return 5;
    case kWedge: case kQuadraticTriangle: case kQuadraticLinearQuad: return 6;
    case kBiquadraticTriangle: return 7;
    case kVoxel: case kHexahedron: case kQuadraticQuad: return 8;
    case kBiquadraticQuad: return 9;
    case kPentagonalPrism: case kQuadraticTetra: return 10;
    case kHexagonalPrism: case kQuadraticLinearWedge: return 12;
    case kQuadraticPyramid: return 13;
    case kQuadraticWedge: return 15;
    case kBiquadraticQuadraticWedge: return 18;
    case kTriquadraticPyramid: return 19;
    case kQuadraticHexahedron: return 20;
    case kBiquadraticQuadraticHexahedron: return 24;
    case kTriquadraticHexahedron: return 27;
    default: return -1;  // any number (polygons, polyhedra, Lagrange and Bezier cells, ...)
  }
}

std::string type_label(int type) {
  const char* name = cell_type_name(type);
  return name ? std::string(name) : "type " + std::to_string(type);
}

// A value of a cell list beyond the points, and where it is.
struct BadId {
  const char* section;
  size_t cell;
  int64_t value;
  size_t offset;
};
constexpr size_t kMaxBadIds = 1 << 20;

class VtkReader {
 public:
  VtkReader(const std::string& path, std::string_view data)
      : path_(path), in_(data, kSyntax, path), bin_(data, io::ByteOrder::big, path_), file_size_(data.size()) {}

  CellMesh read() {
    read_header();
    while (!in_.at_end()) read_keyword();
    return assemble();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { in_.fail(what); }
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(path_ + ": " + what); }

  // Ends a header line: nothing else may follow on it. Binary data starts
  // right after its newline, so exactly one newline is consumed.
  void end_line(std::string_view section) {
    const std::string_view extra = in_.word_on_line();
    if (!extra.empty()) fail(std::string(section) + ": unexpected " + quoted(extra) + " at the end of the line");
    in_.rest_of_line();
  }

  // Whether the next word is `keyword`, in any case (not consumed). Where
  // binary data may follow, whitespace ahead may be data, so only the exact
  // position is looked at.
  bool next_is(std::string_view keyword, bool data_may_follow) {
    if (!in_.binary() || !data_may_follow) in_.skip_space();
    if (in_.remaining() < keyword.size()) return false;
    if (lower({in_.here(), keyword.size()}) != lower(keyword)) return false;
    return in_.remaining() == keyword.size() || in_.is_space(in_.here()[keyword.size()]);
  }

  // --- header lines and counts

  void read_header() {
    std::string first = lower(in_.rest_of_line());
    first.erase(std::remove_if(first.begin(), first.end(), [&](char c) { return in_.is_space(c); }), first.end());
    if (first.rfind("#vtkdatafile", 0) != 0)
      fail_file("not a legacy VTK file (the first line should be \"# vtk DataFile Version x.y\")");
    in_.rest_of_line();  // the title, free text
    const std::string format = lower(in_.word());
    if (format == "binary") in_.set_binary(true);
    else if (format != "ascii") fail("expected ASCII or BINARY, found " + quoted(format));
    end_line("format");
    if (lower(in_.word()) != "dataset") fail("expected DATASET and the kind of data set");
    const std::string_view kind = in_.word_on_line();
    const std::string k = lower(kind);
    if (k == "unstructured_grid") dataset_ = Dataset::unstructured_grid;
    else if (k == "structured_grid") dataset_ = Dataset::structured_grid;
    else if (k == "rectilinear_grid") dataset_ = Dataset::rectilinear_grid;
    else if (k == "structured_points") dataset_ = Dataset::structured_points;
    else if (k == "polydata") fail("legacy VTK POLYDATA has no 3D cells (points, lines and polygons only)");
    else if (kind.empty()) fail("DATASET: expected the kind of data set on the same line");
    else
      fail("DATASET " + quoted(kind) +
           " is not supported; the legacy VTK data sets read are UNSTRUCTURED_GRID, STRUCTURED_GRID, "
           "RECTILINEAR_GRID and STRUCTURED_POINTS");
    kind_ = std::string(kind);
    for (char& c : kind_) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    end_line("DATASET");
  }

  size_t count_on_line(const std::string& section, const char* what) {
    const std::string_view word = in_.word_on_line();
    uint64_t n = 0;
    if (io::parse_number(word, n) != std::errc())
      fail(section + ": expected " + what + ", found " + (word.empty() ? "the end of the line" : quoted(word)));
    return static_cast<size_t>(n);
  }

  double real_on_line(const std::string& section, const char* what) {
    const std::string_view word = in_.word_on_line();
    double v = 0;
    if (!parse_number(word, v) || !std::isfinite(v))
      fail(section + ": expected " + what + ", found " + (word.empty() ? "the end of the line" : quoted(word)));
    return v;
  }

  std::string_view word_on_line(const std::string& section, const char* what) {
    const std::string_view word = in_.word_on_line();
    if (word.empty()) fail(section + ": expected " + what + " on the same line");
    return word;
  }

  DataType type_on_line(const std::string& section) {
    const std::string_view word = word_on_line(section, "a data type");
    const std::optional<DataType> type = parse_data_type(word);
    if (!type) fail(section + ": unsupported data type " + quoted(word));
    return *type;
  }

  // --- runs of values

  // Total number of values, refusing counts that the rest of the file
  // cannot hold (before the caller allocates anything for them).
  size_t checked_total(const Block& b, DataType t) {
    size_t total = 0;
    if (__builtin_mul_overflow(b.items, b.per_item, &total))
      fail(b.what + ": count " + std::to_string(b.items) + " is too large");
    const size_t room = in_.remaining();
    if (in_.binary() && !t.text) {
      if (total > room / t.bytes())
        fail(b.what + ": expected " + std::to_string(b.items) + " " + b.unit + " (" +
             std::to_string(b.per_item * t.bytes()) + " bytes each), file ends after " +
             std::to_string(room / t.bytes() / std::max<size_t>(b.per_item, 1)) + " (truncated)");
    } else if (t.text ? total > room + 1              // a string takes its length byte or newline
                      : total > room / 2 + 1) {  // a number, a digit and a separator
      fail(b.what + ": expected " + std::to_string(b.items) + " " + b.unit + ", but only " +
           std::to_string(room) + " bytes are left in the file (truncated)");
    }
    return total;
  }

  [[noreturn]] void fail_truncated(const Block& b, size_t done) {
    fail(b.what + ": expected " + std::to_string(b.items) + " " + b.unit + ", file ends after " +
         std::to_string(done / std::max<size_t>(b.per_item, 1)) + " (truncated)");
  }

  // The next ASCII value token; fails at the end of the file.
  std::string_view value_token(const Block& b, size_t done) {
    const std::string_view token = in_.word();
    if (token.empty()) fail_truncated(b, done);
    return token;
  }

  [[noreturn]] void fail_not_number(const Block& b, size_t done, std::string_view token) {
    fail(b.what + ": expected " + std::to_string(b.items) + " " + b.unit + ", found " + quoted(token) +
         " after " + std::to_string(done / std::max<size_t>(b.per_item, 1)));
  }

  // Calls sink(i, value) for each value of the block, as double.
  template <class Sink>
  void read_reals(const Block& b, DataType t, Sink&& sink) {
    if (t.text) fail(b.what + ": the data type must be numeric");
    read_numbers<double>(b, t, sink);
  }

  // Calls sink(i, value) for each value of the block, as int64.
  template <class Sink>
  void read_integers(const Block& b, DataType t, Sink&& sink) {
    if (t.text || io::is_real(t.number)) fail(b.what + ": the data type must be an integer type");
    read_numbers<int64_t>(b, t, sink);
  }

  template <class Number, class Sink>
  void read_numbers(const Block& b, DataType t, Sink&& sink) {
    const size_t total = checked_total(b, t);
    if (in_.binary()) {
      // The cursor is on each value while the sink looks at it, so that a
      // message about the value names its byte.
      const size_t start = in_.offset(), bytes = t.bytes();
      bin_.each<Number>(start, total, t.number, [&](size_t i, Number v) {
        in_.seek(start + i * bytes);
        sink(i, v);
      });
      in_.seek(start + total * bytes);
      return;
    }
    for (size_t i = 0; i < total; ++i) {
      const std::string_view token = value_token(b, i);
      Number v;
      if (!parse_value(token, t, v)) fail_not_number(b, i, token);
      sink(i, v);
    }
  }

  std::vector<double> read_values(const Block& b, DataType t) {
    std::vector<double> values(checked_total(b, t));
    read_reals(b, t, [&](size_t i, double v) { values[i] = v; });
    return values;
  }

  void skip_values(const Block& b, DataType t) {
    if (t.text) return skip_strings(b);
    if (in_.binary()) {
      in_.advance(checked_total(b, t) * t.bytes());
      return;
    }
    read_reals(b, t, [](size_t, double) {});
  }

  // String arrays: one string per line in ASCII; in binary each string has
  // a big-endian length of 1, 2, 4 or 8 bytes, chosen by its top two bits.
  void skip_strings(const Block& b) {
    const size_t total = checked_total(b, kText);
    for (size_t i = 0; i < total; ++i) {
      if (!in_.binary()) {
        if (in_.remaining() == 0) fail_truncated(b, i);
        in_.rest_of_line();
        continue;
      }
      if (in_.remaining() == 0) fail_truncated(b, i);
      const unsigned tag = static_cast<unsigned char>(*in_.here()) >> 6;
      using enum io::NumberType;
      const io::NumberType length_type = tag == 3 ? u8 : tag == 2 ? u16 : tag == 1 ? u32 : u64;
      const size_t header = io::number_size(length_type);
      if (in_.remaining() < header) fail_truncated(b, i);
      const uint64_t mask = header == 8 ? ~uint64_t(0) : (uint64_t(1) << (8 * header - 2)) - 1;
      const uint64_t length = bin_.value_at<uint64_t>(in_.offset(), length_type) & mask;
      if (length > in_.remaining() - header) fail_truncated(b, i);
      in_.advance(header + length);
    }
  }

  // --- keywords

  void read_keyword() {
    const std::string_view word = in_.word();
    const std::string key = lower(word);
    if (key == "points") return read_points();
    if (key == "cells") return read_cells();
    if (key == "cell_types") return read_cell_types();
    if (key == "dimensions") return read_dimensions();
    if (key == "origin") return read_triple("ORIGIN", Dataset::structured_points, origin_);
    if (key == "spacing" || key == "aspect_ratio")
      return read_triple(key == "spacing" ? "SPACING" : "ASPECT_RATIO", Dataset::structured_points, spacing_);
    if (key == "x_coordinates") return read_coordinates("X_COORDINATES", 0);
    if (key == "y_coordinates") return read_coordinates("Y_COORDINATES", 1);
    if (key == "z_coordinates") return read_coordinates("Z_COORDINATES", 2);
    if (key == "point_data") return start_section(Section::point, "POINT_DATA");
    if (key == "cell_data") return start_section(Section::cell, "CELL_DATA");
    if (key == "field") return read_field();
    if (key == "metadata") return skip_metadata();
    if (section_ != Section::none && read_attribute(key)) return;
    double number;
    if (parse_number(word, number))
      fail("expected a keyword, found the number " + quoted(word) + " (more values than a count said?)");
    fail("unexpected keyword " + quoted(word) + " in a " + kind_ + " data set");
  }

  // Fails unless the data set is one of `allowed`.
  void expect_dataset(const char* section, std::initializer_list<Dataset> allowed) {
    if (std::find(allowed.begin(), allowed.end(), dataset_) == allowed.end())
      fail(std::string(section) + " does not belong in a " + kind_ + " data set");
  }

  void read_points() {
    expect_dataset("POINTS", {Dataset::unstructured_grid, Dataset::structured_grid});
    if (points_) fail("a second POINTS section");
    const size_t n = count_on_line("POINTS", "a point count");
    const DataType t = type_on_line("POINTS");
    end_line("POINTS");
    if (n > std::numeric_limits<uint32_t>::max()) fail("POINTS: " + std::to_string(n) + " points are more than 2^32-1");
    const Block b{"POINTS", n, 3, "points"};
    const size_t values = checked_total(b, t);
    memory::check_file(path_, n, 0, 0);
    memory::resize_huge(xyz_, values);
    read_reals(b, t, [&](size_t i, double v) {
      if (!std::isfinite(v))
        fail("POINTS: point " + std::to_string(i / 3) + ": coordinate " + "xyz"[i % 3] + " is " +
             (std::isnan(v) ? "NaN" : "Inf"));
      xyz_[i] = v;
    });
    points_ = n;
  }

  void read_dimensions() {
    expect_dataset("DIMENSIONS", {Dataset::structured_grid, Dataset::rectilinear_grid, Dataset::structured_points});
    if (dims_) fail("a second DIMENSIONS line");
    std::array<size_t, 3> d{};
    uint64_t product = 1;
    for (size_t& n : d) {
      n = count_on_line("DIMENSIONS", "three point counts");
      if (n < 1 || n > size_t(std::numeric_limits<int>::max()) || __builtin_mul_overflow(product, n, &product) ||
          product > std::numeric_limits<uint32_t>::max())
        fail("DIMENSIONS: " + std::to_string(n) + " is not a usable point count (each must be at least 1, "
             "and the grid at most 2^32-1 points)");
    }
    end_line("DIMENSIONS");
    dims_ = d;
  }

  void read_triple(const char* section, Dataset dataset, std::array<double, 3>& out) {
    expect_dataset(section, {dataset});
    for (double& v : out) v = real_on_line(section, "three numbers");
    end_line(section);
  }

  void read_coordinates(const char* section, int axis) {
    expect_dataset(section, {Dataset::rectilinear_grid});
    if (coordinates_read_[axis]) fail(std::string("a second ") + section + " section");
    const size_t n = count_on_line(section, "a coordinate count");
    const DataType t = type_on_line(section);
    end_line(section);
    coordinates_[axis] = read_values(Block{section, n, 1, "coordinates"}, t);
    for (size_t i = 0; i < n; ++i)
      if (!std::isfinite(coordinates_[axis][i])) fail(std::string(section) + ": coordinate " + std::to_string(i) + " is not finite");
    coordinates_read_[axis] = true;
  }

  // --- cells

  // Legacy: "CELLS n size" and a list of (count, indices...) per cell.
  // 5.1: "CELLS n_offsets n_connectivity", then OFFSETS and CONNECTIVITY.
  // A polyhedron's list is its face stream (face count, then each face's
  // point count and ids), so its values are only known to be point ids
  // once the cell types are read.
  void read_cells() {
    expect_dataset("CELLS", {Dataset::unstructured_grid});
    if (!offsets_.empty()) fail("a second CELLS section");
    const size_t first = count_on_line("CELLS", "the cell count");
    const size_t second = count_on_line("CELLS", "the size of the cell list");
    end_line("CELLS");
    if (next_is("OFFSETS", true)) read_cells_51(first, second);
    else read_cells_legacy(first, second);
  }

  // A value of the cell list: a point id, unless the cell turns out to be a
  // polyhedron. Ids beyond the points are noted with where they are, and
  // reported at the end for cells that are not polyhedra.
  uint32_t cell_value(const char* section, size_t cell, int64_t value) {
    const bool negative = value < 0, huge = value > int64_t(std::numeric_limits<uint32_t>::max());
    if (negative || huge || (points_ && uint64_t(value) >= *points_)) {
      const BadId bad{section, cell, value, in_.offset()};
      if (negative || huge) fail_bad_id(bad);
      if (bad_ids_.size() < kMaxBadIds) bad_ids_.push_back(bad);
      else fail_bad_id(bad);  // more than any polyhedron count could explain
    }
    return static_cast<uint32_t>(value);
  }

  void read_cells_legacy(size_t cells, size_t size) {
    if (cells > size) fail("CELLS: " + std::to_string(cells) + " cells cannot fit in a list of size " + std::to_string(size));
    const Block b{"CELLS", size, 1, "values in the cell list"};
    const DataType t{io::NumberType::i32};
    checked_total(b, t);
    // After the byte check: a count the file cannot hold is refused as such.
    memory::check_file(path_, points_.value_or(0), cells, size - cells);
    memory::reserve_huge(offsets_, cells + 1);
    offsets_.push_back(0);
    memory::reserve_huge(connectivity_, size - cells);
    size_t left = 0;  // values still to come in the current cell
    read_integers(b, t, [&](size_t i, int64_t v) {
      const size_t cell = offsets_.size() - 1;
      if (left > 0) {
        connectivity_.push_back(cell_value("CELLS", cell - 1, v));
        --left;
        return;
      }
      if (cell == cells) fail("CELLS: the list has more than the " + std::to_string(cells) + " cells the header gives");
      if (v < 0 || uint64_t(v) > size - i - 1)
        fail("CELLS: cell " + std::to_string(cell) + " has " + std::to_string(v) + " points, more than the list holds");
      offsets_.push_back(connectivity_.size() + size_t(v));
      left = size_t(v);
    });
    if (offsets_.size() - 1 != cells)
      fail("CELLS: the list holds " + std::to_string(offsets_.size() - 1) + " cells, not the " +
           std::to_string(cells) + " the header gives");
  }

  void read_cells_51(size_t offset_count, size_t connectivity_size) {
    in_.word();  // OFFSETS
    const DataType offset_type = type_on_line("OFFSETS");
    end_line("OFFSETS");
    const Block ob{"OFFSETS", offset_count, 1, "offsets"};
    const size_t offsets = checked_total(ob, offset_type);
    // After the byte check: a count the file cannot hold is refused as such.
    memory::check_file(path_, points_.value_or(0), offset_count ? offset_count - 1 : 0, connectivity_size);
    memory::resize_huge(offsets_, offsets);
    read_integers(ob, offset_type, [&](size_t i, int64_t v) {
      const int64_t previous = i == 0 ? 0 : int64_t(offsets_[i - 1]);
      if (v < previous || uint64_t(v) > connectivity_size || (i == 0 && v != 0))
        fail("OFFSETS: offset " + std::to_string(i) + " is " + std::to_string(v) +
             ", outside [" + std::to_string(previous) + ", " + std::to_string(connectivity_size) + "]");
      offsets_[i] = size_t(v);
    });
    if (offsets_.empty()) offsets_.push_back(0);
    if (offsets_.back() != connectivity_size)
      fail("OFFSETS: the last offset is " + std::to_string(offsets_.back()) + ", not the connectivity size " +
           std::to_string(connectivity_size));
    if (lower(in_.word()) != "connectivity") fail("expected CONNECTIVITY after OFFSETS");
    const DataType index_type = type_on_line("CONNECTIVITY");
    end_line("CONNECTIVITY");
    const Block cb{"CONNECTIVITY", connectivity_size, 1, "point indices"};
    memory::resize_huge(connectivity_, checked_total(cb, index_type));
    size_t cell = 0;
    read_integers(cb, index_type, [&](size_t i, int64_t v) {
      while (offsets_[cell + 1] <= i) ++cell;
      connectivity_[i] = cell_value("CONNECTIVITY", cell, v);
    });
  }

  void read_cell_types() {
    expect_dataset("CELL_TYPES", {Dataset::unstructured_grid});
    if (types_read_) fail("a second CELL_TYPES section");
    const size_t n = count_on_line("CELL_TYPES", "the cell count");
    end_line("CELL_TYPES");
    if (!offsets_.empty() && n != offsets_.size() - 1)
      fail("CELL_TYPES: " + std::to_string(n) + " types for " + std::to_string(offsets_.size() - 1) + " cells");
    const Block b{"CELL_TYPES", n, 1, "cell types"};
    const DataType t{io::NumberType::i32};
    memory::resize_huge(types_, checked_total(b, t));
    read_integers(b, t, [&](size_t i, int64_t type) {
      if (type < 0 || type > 255 || cell_dimension(int(type)) < 0)
        fail("CELL_TYPES: cell " + std::to_string(i) + " has cell type " + std::to_string(type) +
             ", which is not a VTK cell type (unknown)");
      types_[i] = static_cast<uint8_t>(type);
    });
    types_read_ = true;
  }

  // --- attributes

  void start_section(Section section, const char* keyword) {
    const size_t count = count_on_line(keyword, "a count");
    end_line(keyword);
    if ((section == Section::point ? point_section_ : cell_section_))
      fail(std::string("a second ") + keyword + " section");
    (section == Section::point ? point_section_ : cell_section_) = count;
    section_ = section;
    section_count_ = count;
  }

  // METADATA blocks (VTK 8+) run to the next empty line.
  void skip_metadata() {
    end_line("METADATA");
    while (in_.remaining() > 0 && !in_.rest_of_line().empty()) {
    }
  }

  // Reads one attribute of POINT_DATA or CELL_DATA; false if `key` is not one.
  bool read_attribute(const std::string& key) {
    if (key == "scalars") return read_scalars(), true;
    if (key == "lookup_table") return skip_lookup_table(), true;
    if (key == "color_scalars") return read_color_scalars(), true;
    int per_tuple = 0;
    if (key == "vectors" || key == "normals") per_tuple = 3;
    else if (key == "tensors") per_tuple = 9;
    else if (key == "tensors6") per_tuple = 6;
    else if (key == "global_ids" || key == "pedigree_ids" || key == "edge_flags") per_tuple = 1;
    else if (key == "texture_coordinates") per_tuple = -1;  // dimension on the line
    else return false;
    std::string section = key;
    for (char& c : section) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const std::string name(word_on_line(section, "a name"));
    if (per_tuple < 0) {
      const size_t dimension = count_on_line(section, "the dimension");
      if (dimension < 1 || dimension > 3) fail(section + ": the dimension must be 1, 2 or 3, not " + std::to_string(dimension));
      per_tuple = int(dimension);
    }
    const std::string_view type_word = word_on_line(section, "a data type");
    end_line(section);
    read_array(section + " " + name, name, type_word, size_t(per_tuple), section_count_);
    return true;
  }

  void read_scalars() {
    const std::string name(word_on_line("SCALARS", "a name"));
    const std::string_view type_word = word_on_line("SCALARS", "a data type");
    const std::string_view components = in_.word_on_line();
    size_t ncomp = 1;
    if (!components.empty()) {
      if (io::parse_number(components, ncomp) != std::errc() || ncomp == 0)
        fail("SCALARS: expected a component count, found " + quoted(components));
    }
    end_line("SCALARS");
    if (next_is("LOOKUP_TABLE", true)) {
      in_.word();
      word_on_line("LOOKUP_TABLE", "a table name");
      end_line("LOOKUP_TABLE");
    }
    if (section_ == Section::point && active_scalars_.empty()) active_scalars_ = name;
    read_array("SCALARS " + name, name, type_word, ncomp, section_count_);
  }

  void skip_lookup_table() {
    const std::string name(word_on_line("LOOKUP_TABLE", "a table name"));
    const size_t size = count_on_line("LOOKUP_TABLE", "the table size");
    end_line("LOOKUP_TABLE");
    // RGBA entries: floats in ASCII, bytes in binary.
    const DataType t{in_.binary() ? io::NumberType::u8 : io::NumberType::f32};
    skip_values(Block{"LOOKUP_TABLE " + name, size, 4, "entries"}, t);
  }

  // Colours: bytes in binary, floats in [0, 1] in ASCII. Kept as VTK holds
  // them, bytes 0..255, so that both encodings read the same.
  void read_color_scalars() {
    const std::string name(word_on_line("COLOR_SCALARS", "a name"));
    const size_t ncomp = count_on_line("COLOR_SCALARS", "the number of values");
    end_line("COLOR_SCALARS");
    if (ncomp < 1 || ncomp > 4) fail("COLOR_SCALARS: " + std::to_string(ncomp) + " values per colour (1 to 4 expected)");
    const DataType t{in_.binary() ? io::NumberType::u8 : io::NumberType::f32};
    if (section_ == Section::point && active_scalars_.empty()) active_scalars_ = name;
    const std::string what = "COLOR_SCALARS " + name;
    DataArray a{name, int(ncomp), read_values(Block{what, section_count_, ncomp, "tuples"}, t)};
    if (!in_.binary())
      for (double& v : a.values) v = std::floor(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5);
    keep_array(std::move(a));
  }

  // FIELD name n, then n arrays of "name ncomp ntuples type" and their data.
  // FIELD data of the data set itself (outside POINT_DATA and CELL_DATA) is
  // read past: it has no place on points or cells.
  void read_field() {
    const std::string field(word_on_line("FIELD", "a name"));
    const size_t arrays = count_on_line("FIELD", "the number of arrays");
    end_line("FIELD");
    for (size_t a = 0; a < arrays; ++a) {
      const std::string_view name_word = in_.word();
      if (name_word.empty()) fail("FIELD " + field + ": expected " + std::to_string(arrays) + " arrays, file ends after " + std::to_string(a));
      const std::string name(name_word);
      if (lower(name) == "null_array") continue;  // VTK's placeholder for an empty slot
      const std::string what = "FIELD " + field + " array " + name;
      const size_t ncomp = count_on_line(what, "the component count");
      const size_t ntuples = count_on_line(what, "the tuple count");
      const std::string_view type_word = word_on_line(what, "a data type");
      end_line(what);
      if (section_ == Section::none) {
        const std::optional<DataType> type = parse_data_type(type_word);
        if (!type) fail(what + ": unsupported data type " + quoted(type_word));
        skip_values(Block{what, ntuples, ncomp, "tuples"}, *type);
      } else {
        if (ntuples != section_count_)
          fail(what + ": " + std::to_string(ntuples) + " tuples, but " + section_name() + " gives " +
               std::to_string(section_count_) + " (mismatched array length)");
        read_array(what, name, type_word, ncomp, ntuples);
      }
      if (next_is("METADATA", false)) {
        in_.word();
        skip_metadata();
      }
    }
  }

  const char* section_name() const { return section_ == Section::point ? "POINT_DATA" : "CELL_DATA"; }

  // An array of the current section; string arrays are skipped with a warning.
  void read_array(const std::string& what, const std::string& name, std::string_view type_word,
                  size_t ncomp, size_t ntuples) {
    const std::optional<DataType> type = parse_data_type(type_word);
    if (!type) fail(what + ": unsupported data type " + quoted(type_word));
    if (ncomp < 1 || ncomp > size_t(std::numeric_limits<int>::max()))
      fail(what + ": " + std::to_string(ncomp) + " components is not a usable component count");
    const Block b{what, ntuples, ncomp, "tuples"};
    if (type->text) {
      skip_values(b, *type);
      warnings_.push_back(path_ + ": " + what + ": a string array, skipped");
      return;
    }
    keep_array(DataArray{name, int(ncomp), read_values(b, *type)});
  }

  void keep_array(DataArray&& a) {
    (section_ == Section::point ? point_data_ : cell_data_).push_back(std::move(a));
  }

  // --- the result

  [[noreturn]] void fail_bad_id(const BadId& b) const {
    throw Error(in_.where_at(b.offset) + b.section + ": cell " + std::to_string(b.cell) + " has point index " +
                std::to_string(b.value) +
                (points_ ? " but there are " + std::to_string(*points_) + " points" : std::string()) +
                " (out of range)");
  }

  void check_sections(size_t points, size_t cells) const {
    if (point_section_ && *point_section_ != points)
      fail_file("POINT_DATA has " + std::to_string(*point_section_) + " values for " + std::to_string(points) + " points");
    if (cell_section_ && *cell_section_ != cells)
      fail_file("CELL_DATA has " + std::to_string(*cell_section_) + " values for " + std::to_string(cells) + " cells");
  }

  CellMesh assemble() {
    CellMesh mesh;
    mesh.source = path_;
    mesh.format = "legacy VTK " + kind_;
    if (dataset_ == Dataset::unstructured_grid) assemble_unstructured(mesh);
    else assemble_structured(mesh);
    mesh.point_data = std::move(point_data_);
    mesh.cell_data = std::move(cell_data_);
    mesh.active_scalars = active_scalars_;
    mesh.warnings = std::move(warnings_);
    return mesh;
  }

  void take_points(CellMesh& mesh) {
    const size_t n = xyz_.size() / 3;
    for (std::vector<double>* v : {&mesh.x, &mesh.y, &mesh.z}) memory::resize_huge(*v, n);
    for (size_t i = 0; i < n; ++i) {
      mesh.x[i] = xyz_[3 * i];
      mesh.y[i] = xyz_[3 * i + 1];
      mesh.z[i] = xyz_[3 * i + 2];
    }
    xyz_ = {};
  }

  void assemble_unstructured(CellMesh& mesh) {
    if (!points_) fail_file("no POINTS section");
    if (offsets_.empty()) fail_file("no CELLS section");
    if (!types_read_) fail_file("no CELL_TYPES section");
    const size_t cells = offsets_.size() - 1;
    if (types_.size() != cells)
      fail_file("CELL_TYPES gives " + std::to_string(types_.size()) + " types for " + std::to_string(cells) + " cells");
    check_sections(*points_, cells);
    for (const BadId& b : bad_ids_)
      if (types_[b.cell] != kPolyhedron) fail_bad_id(b);
    // More points than the type has: finite-element exporters write a
    // hexahedron with its 20 nodes under the linear type. VTK takes the
    // type's points from the front of the list (the corners) and leaves the
    // rest, and so does the split; fewer points cannot be a cell.
    size_t longer = 0, first_longer = 0;
    for (size_t c = 0; c < cells; ++c) {
      const int expected = fixed_point_count(types_[c]);
      const size_t n = offsets_[c + 1] - offsets_[c];
      if (expected < 0 || n == size_t(expected)) continue;
      if (n < size_t(expected))
        fail_file("cell " + std::to_string(c) + " is a " + type_label(types_[c]) + " with " + std::to_string(n) +
                  " points instead of " + std::to_string(expected));
      if (longer++ == 0) first_longer = c;
    }
    if (longer) {
      const size_t c = first_longer;
      warnings_.push_back(path_ + ": " + std::to_string(longer) + (longer == 1 ? " cell has" : " cells have") +
                          " more points than their type (the first: cell " + std::to_string(c) + ", a " +
                          type_label(types_[c]) + " with " + std::to_string(offsets_[c + 1] - offsets_[c]) +
                          " points, not " + std::to_string(fixed_point_count(types_[c])) +
                          "); only the type's points, the first ones (its corners), are used, as VTK does");
    }
    take_points(mesh);
    const bool polyhedra = std::find(types_.begin(), types_.end(), uint8_t(kPolyhedron)) != types_.end();
    if (!polyhedra) {
      mesh.types = std::move(types_);
      mesh.offsets.assign(offsets_.begin(), offsets_.end());
      mesh.connectivity = std::move(connectivity_);
      return;
    }
    mesh.types.reserve(cells);
    mesh.offsets.reserve(cells + 1);
    mesh.connectivity.reserve(connectivity_.size());
    for (size_t c = 0; c < cells; ++c) {
      const std::span<const uint32_t> values(connectivity_.data() + offsets_[c], offsets_[c + 1] - offsets_[c]);
      if (types_[c] == kPolyhedron) add_polyhedron(mesh, c, values);
      else mesh.add_cell(types_[c], values);
    }
  }

  // A polyhedron as VTK writes it: its face count, then per face its point
  // count and point ids. Its points are the ids its faces use.
  void add_polyhedron(CellMesh& mesh, size_t c, std::span<const uint32_t> stream) {
    auto bad = [&](const std::string& what) {
      fail_file("cell " + std::to_string(c) + " (polyhedron): " + what);
    };
    if (stream.empty()) bad("no face stream (a polyhedron's cell list starts with its face count)");
    const size_t faces = stream[0];
    if (faces > stream.size() / 2) bad(std::to_string(faces) + " faces cannot fit in its " + std::to_string(stream.size()) + " values");
    std::vector<uint32_t> points;
    size_t k = 1;
    for (size_t f = 0; f < faces; ++f) {
      if (k >= stream.size()) bad("its face stream ends before face " + std::to_string(f));
      const size_t n = stream[k++];
      if (n > stream.size() - k) bad("face " + std::to_string(f) + " has " + std::to_string(n) + " points, more than the stream holds");
      for (size_t i = 0; i < n; ++i, ++k) {
        if (stream[k] >= *points_)
          bad("face " + std::to_string(f) + " has point index " + std::to_string(stream[k]) + " but there are " +
              std::to_string(*points_) + " points (out of range)");
        points.push_back(stream[k]);
      }
    }
    if (k != stream.size())
      bad(std::to_string(stream.size() - k) + " values are left after its " + std::to_string(faces) + " faces");
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    mesh.add_polyhedron(points, stream.subspan(1));
  }

  std::array<size_t, 3> grid_dims() const {
    if (!dims_) fail_file("no DIMENSIONS line");
    return *dims_;
  }

  void assemble_structured(CellMesh& mesh) {
    const auto [ni, nj, nk] = grid_dims();
    const size_t points = ni * nj * nk;
    if (dataset_ == Dataset::structured_grid) {
      if (!points_) fail_file("no POINTS section");
      if (*points_ != points)
        fail_file("POINTS has " + std::to_string(*points_) + " points, DIMENSIONS " + dims_text() + " needs " +
                  std::to_string(points));
      take_points(mesh);
    } else {
      // The points are implied, not stored: refuse grids far larger than
      // anything the file could hold data for before making them.
      constexpr uint64_t kFreePoints = 1 << 16;
      if (points > kFreePoints + 2 * uint64_t(file_size_))
        fail_file("DIMENSIONS " + dims_text() + " is " + std::to_string(points) + " points, more than a file of " +
                  std::to_string(file_size_) + " bytes can have data for");
      if (dataset_ == Dataset::rectilinear_grid) rectilinear_points(mesh);
      else uniform_points(mesh);
    }
    // Cells as VTK counts them: a flat grid has quads (or lines).
    const size_t vtk_cells = std::max<size_t>(ni - 1, 1) * std::max<size_t>(nj - 1, 1) * std::max<size_t>(nk - 1, 1);
    check_sections(points, vtk_cells);
    mesh.structured_dims = {int(ni), int(nj), int(nk)};
    if (ni == 1 || nj == 1 || nk == 1) {
      // No 3D cells: the split says so; cell data has no cells to go on.
      if (!cell_data_.empty())
        warnings_.push_back(path_ + ": the grid " + dims_text() + " is flat; its CELL_DATA was dropped");
      cell_data_.clear();
    }
  }

  std::string dims_text() const {
    const auto d = *dims_;
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
  }

  void rectilinear_points(CellMesh& mesh) {
    static constexpr const char* kNames[3] = {"X_COORDINATES", "Y_COORDINATES", "Z_COORDINATES"};
    const auto d = *dims_;
    for (int a = 0; a < 3; ++a) {
      if (!coordinates_read_[a]) fail_file(std::string("no ") + kNames[a] + " section");
      if (coordinates_[a].size() != d[a])
        fail_file(std::string(kNames[a]) + " has " + std::to_string(coordinates_[a].size()) + " values, DIMENSIONS " +
                  dims_text() + " needs " + std::to_string(d[a]));
    }
    fill_grid(mesh, [&](int a, size_t i) { return coordinates_[a][i]; });
  }

  void uniform_points(CellMesh& mesh) {
    fill_grid(mesh, [&](int a, size_t i) { return origin_[a] + double(i) * spacing_[a]; });
  }

  template <class Coordinate>
  void fill_grid(CellMesh& mesh, Coordinate&& coordinate) {
    const auto [ni, nj, nk] = *dims_;
    const size_t n = ni * nj * nk;
    for (std::vector<double>* v : {&mesh.x, &mesh.y, &mesh.z}) memory::resize_huge(*v, n);
    size_t p = 0;
    for (size_t k = 0; k < nk; ++k)
      for (size_t j = 0; j < nj; ++j)
        for (size_t i = 0; i < ni; ++i, ++p) {
          mesh.x[p] = coordinate(0, i);
          mesh.y[p] = coordinate(1, j);
          mesh.z[p] = coordinate(2, k);
        }
  }

  const std::string& path_;
  io::TextCursor in_;
  io::BinaryDecoder bin_;  // legacy VTK's binary data is big-endian
  size_t file_size_;
  Dataset dataset_ = Dataset::unstructured_grid;
  std::string kind_;

  std::optional<size_t> points_;
  std::vector<double> xyz_;
  std::vector<size_t> offsets_;  // cell c is connectivity_[offsets_[c] .. offsets_[c+1])
  std::vector<uint32_t> connectivity_;
  std::vector<BadId> bad_ids_;
  std::vector<uint8_t> types_;
  bool types_read_ = false;

  std::optional<std::array<size_t, 3>> dims_;
  std::array<double, 3> origin_{0, 0, 0}, spacing_{1, 1, 1};
  std::array<std::vector<double>, 3> coordinates_;
  std::array<bool, 3> coordinates_read_{false, false, false};

  Section section_ = Section::none;
  size_t section_count_ = 0;
  std::optional<size_t> point_section_, cell_section_;
  std::vector<DataArray> point_data_, cell_data_;
  std::string active_scalars_;
  std::vector<std::string> warnings_;
};

CellMesh read_legacy_vtk(const std::string& path, const LoadOptions&, progress::Meter&) {
  const FileContents file(path);
  return VtkReader(path, file.bytes()).read();
}

io::Match match_legacy_vtk(const io::FileProbe& probe) {
  const bool content = probe.head.substr(0, 22).starts_with("# vtk DataFile Version");
  const bool ext = probe.extension == ".vtk";
  return content ? (ext ? io::kContentAndExtensionMatch : io::kContentMatch) : ext ? io::kExtensionMatch : io::kNoMatch;
}

}  // namespace

TetMesh read_vtk(const std::string& path, const std::string& scalar) {
  progress::Meter quiet(nullptr, "read");
  CellMesh cells = read_legacy_vtk(path, LoadOptions{}, quiet);
  return TetMesh::from_cells(cells, ScalarSelection{scalar});
}

const io::ReaderEntry io::kLegacyVtkReader = {"legacy VTK", &match_legacy_vtk, &read_legacy_vtk};

}  // namespace tetcast
