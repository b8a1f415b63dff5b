// Legacy VTK UNSTRUCTURED_GRID reader (ASCII and big-endian BINARY,
// versions 2.0 to 5.1). The file is read into memory once and parsed in
// place: headers as whitespace-separated words, ASCII numbers with
// std::from_chars, binary blocks by offset. Every count is checked against
// the bytes left before anything is allocated, so no input can make the
// reader crash or allocate absurd amounts.
#include <algorithm>
#include <cctype>
#include <charconv>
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

constexpr int kTetraType = 10;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

std::string quoted(std::string_view s) {
  constexpr size_t kMax = 40;  // keep messages readable for binary garbage
  std::string out = "\"";
  for (char c : s.substr(0, kMax)) out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  if (s.size() > kMax) out += "...";
  return out + "\"";
}

// --- data types ------------------------------------------------------------

enum class Kind { signed_int, unsigned_int, real, text };

struct DataType {
  Kind kind;
  unsigned bytes;
};

std::optional<DataType> parse_data_type(std::string_view word) {
  struct Entry {
    const char* name;
    DataType type;
  };
  // "long" is 8 bytes as VTK writes it on LP64 systems; "vtkIdType" is
  // written as a 32-bit int by VTK's legacy writer.
  static constexpr Entry kTypes[] = {
      {"float", {Kind::real, 4}},          {"double", {Kind::real, 8}},
      {"char", {Kind::signed_int, 1}},     {"signed_char", {Kind::signed_int, 1}},
      {"unsigned_char", {Kind::unsigned_int, 1}},
      {"short", {Kind::signed_int, 2}},    {"unsigned_short", {Kind::unsigned_int, 2}},
      {"int", {Kind::signed_int, 4}},      {"unsigned_int", {Kind::unsigned_int, 4}},
      {"long", {Kind::signed_int, 8}},     {"unsigned_long", {Kind::unsigned_int, 8}},
      {"long_long", {Kind::signed_int, 8}}, {"unsigned_long_long", {Kind::unsigned_int, 8}},
      {"vtkidtype", {Kind::signed_int, 4}},
      {"vtktypeint8", {Kind::signed_int, 1}},   {"vtktypeuint8", {Kind::unsigned_int, 1}},
      {"vtktypeint16", {Kind::signed_int, 2}},  {"vtktypeuint16", {Kind::unsigned_int, 2}},
      {"vtktypeint32", {Kind::signed_int, 4}},  {"vtktypeuint32", {Kind::unsigned_int, 4}},
      {"vtktypeint64", {Kind::signed_int, 8}},  {"vtktypeuint64", {Kind::unsigned_int, 8}},
      {"vtktypefloat32", {Kind::real, 4}},      {"vtktypefloat64", {Kind::real, 8}},
      {"string", {Kind::text, 0}},         {"utf8_string", {Kind::text, 0}},
  };
  const std::string name = lower(word);
  for (const Entry& e : kTypes)
    if (name == e.name) return e.type;
  return std::nullopt;
}

uint64_t load_big_endian(const char* p, unsigned bytes) {
  uint64_t v = 0;
  for (unsigned i = 0; i < bytes; ++i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

double decode_real(const char* p, DataType t) {
  const uint64_t bits = load_big_endian(p, t.bytes);
  if (t.kind == Kind::real) {
    if (t.bytes == 4) {
      float f;
      const uint32_t b32 = static_cast<uint32_t>(bits);
      std::memcpy(&f, &b32, 4);
      return f;
    }
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  if (t.kind == Kind::unsigned_int) return static_cast<double>(bits);
  const unsigned shift = 64 - 8 * t.bytes;  // sign-extend from the top bit
  return static_cast<double>(static_cast<int64_t>(bits << shift) >> shift);
}

int64_t decode_integer(const char* p, DataType t) {
  const uint64_t bits = load_big_endian(p, t.bytes);
  if (t.kind == Kind::unsigned_int)
    return bits > uint64_t(std::numeric_limits<int64_t>::max()) ? std::numeric_limits<int64_t>::max()
                                                                 : static_cast<int64_t>(bits);
  const unsigned shift = 64 - 8 * t.bytes;
  return static_cast<int64_t>(bits << shift) >> shift;
}

template <class Number>
bool parse_number(std::string_view token, Number& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  return ec == std::errc() && end == token.data() + token.size();
}

bool parse_real(std::string_view token, double& out) { return parse_number(token, out); }

// ASCII values of a float array are rounded to float, as VTK stores them,
// so that an ASCII file and its binary twin read the same.
bool parse_real(std::string_view token, DataType t, double& out) {
  if (t.kind != Kind::real || t.bytes != 4) return parse_number(token, out);
  float f;
  if (!parse_number(token, f)) return false;
  out = f;
  return true;
}

bool parse_integer(std::string_view token, int64_t& out) { return parse_number(token, out); }

const char* cell_type_name(int64_t type) {
  switch (type) {
    case 1: return " (vertex)";
    case 3: return " (line)";
    case 5: return " (triangle)";
    case 7: return " (polygon)";
    case 8: return " (pixel)";
    case 9: return " (quad)";
    case 11: return " (voxel)";
    case 12: return " (hexahedron)";
    case 13: return " (wedge)";
    case 14: return " (pyramid)";
    case 24: return " (quadratic tetrahedron)";
    default: return "";
  }
}

// --- cursor over the file ----------------------------------------------------

// Position in the file, and the primitive reads. Locations in messages are
// lines in ASCII files and byte offsets in binary ones.
class Cursor {
 public:
  Cursor(const std::string& file, std::string_view data) : file_(file), data_(data) {}

  void set_binary(bool binary) { binary_ = binary; }
  bool binary() const { return binary_; }
  size_t remaining() const { return data_.size() - pos_; }
  const char* here() const { return data_.data() + pos_; }
  void advance(size_t bytes) { pos_ += bytes; }

  std::string where() const {
    if (binary_) return file_ + ": byte " + std::to_string(pos_) + ": ";
    return file_ + ": line " + std::to_string(line_) + ": ";
  }
  [[noreturn]] void fail(const std::string& what) const { throw Error(where() + what); }

  bool at_end() {
    skip_space();
    return pos_ >= data_.size();
  }

  // The next whitespace-separated word, across lines; empty at the end.
  std::string_view word() {
    skip_space();
    return take_word();
  }

  // The next word on the current line; empty if the line has no more.
  std::string_view word_on_line() {
    while (pos_ < data_.size() && is_space(data_[pos_]) && data_[pos_] != '\n') ++pos_;
    return take_word();
  }

  // The rest of the current line, consuming its newline.
  std::string_view line() {
    const size_t start = pos_;
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
    std::string_view text = data_.substr(start, pos_ - start);
    if (pos_ < data_.size()) {
      ++pos_;
      ++line_;
    }
    while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
    return text;
  }

  // Ends a header line: nothing else may follow on it. Binary data starts
  // right after its newline, so exactly one newline is consumed.
  void end_line(std::string_view section) {
    const std::string_view extra = word_on_line();
    if (!extra.empty()) fail(std::string(section) + ": unexpected " + quoted(extra) + " at the end of the line");
    if (pos_ < data_.size()) {
      ++pos_;  // the '\n'
      ++line_;
    }
  }

  // Whether the next word is `keyword` (not consumed). Where binary data
  // may follow, whitespace ahead may be data, so only the exact position
  // is looked at.
  bool next_is(std::string_view keyword, bool data_may_follow) {
    if (!binary_ || !data_may_follow) skip_space();
    if (remaining() < keyword.size()) return false;
    if (lower(data_.substr(pos_, keyword.size())) != lower(keyword)) return false;
    return remaining() == keyword.size() || is_space(data_[pos_ + keyword.size()]);
  }

 private:
  void skip_space() {
    while (pos_ < data_.size() && is_space(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view take_word() {
    const size_t start = pos_;
    while (pos_ < data_.size() && !is_space(data_[pos_])) ++pos_;
    return data_.substr(start, pos_ - start);
  }

  const std::string& file_;
  std::string_view data_;
  size_t pos_ = 0;
  size_t line_ = 1;
  bool binary_ = false;
};

// --- the reader ----------------------------------------------------------------

// A run of values, described for messages: "POINTS: expected 55 points".
struct Block {
  std::string what;
  size_t items;
  size_t per_item;
  const char* unit;
};

enum class Section { none, point, cell };

class VtkReader {
 public:
  VtkReader(const std::string& path, std::string_view data, const std::string& scalar)
      : path_(path), in_(path, data), requested_(scalar) {}

  TetMesh read() {
    read_header();
    while (!in_.at_end()) read_keyword();
    return assemble();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { in_.fail(what); }
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(path_ + ": " + what); }

  // --- header lines and counts

  void read_header() {
    std::string first = lower(in_.line());
    first.erase(std::remove_if(first.begin(), first.end(), is_space), first.end());
    if (first.rfind("#vtkdatafile", 0) != 0)
      fail_file("not a legacy VTK file (the first line should be \"# vtk DataFile Version x.y\")");
    in_.line();  // the title, free text
    const std::string format = lower(in_.word());
    if (format == "binary") in_.set_binary(true);
    else if (format != "ascii") fail("expected ASCII or BINARY, found " + quoted(format));
    in_.end_line("format");
    if (lower(in_.word()) != "dataset") fail("expected DATASET UNSTRUCTURED_GRID");
    const std::string_view kind = in_.word_on_line();
    if (lower(kind) != "unstructured_grid")
      fail("DATASET " + std::string(kind) + " is not supported; only UNSTRUCTURED_GRID is");
    in_.end_line("DATASET");
  }

  size_t count_on_line(const std::string& section, const char* what) {
    const std::string_view word = in_.word_on_line();
    uint64_t n = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), n);
    if (word.empty() || ec != std::errc() || end != word.data() + word.size())
      fail(section + ": expected " + what + ", found " + (word.empty() ? "the end of the line" : quoted(word)));
    return static_cast<size_t>(n);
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
    if (in_.binary() && t.kind != Kind::text) {
      if (total > room / t.bytes)
        fail(b.what + ": expected " + std::to_string(b.items) + " " + b.unit + " (" +
             std::to_string(b.per_item * t.bytes) + " bytes each), file ends after " +
             std::to_string(room / t.bytes / std::max<size_t>(b.per_item, 1)) + " (truncated)");
    } else if (t.kind == Kind::text ? total > room + 1    // a string takes its length byte or newline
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
    if (t.kind == Kind::text) fail(b.what + ": the data type must be numeric");
    const size_t total = checked_total(b, t);
    for (size_t i = 0; i < total; ++i) {
      if (in_.binary()) {
        sink(i, decode_real(in_.here(), t));
        in_.advance(t.bytes);
        continue;
      }
      const std::string_view token = value_token(b, i);
      double v;
      if (!parse_real(token, t, v)) fail_not_number(b, i, token);
      sink(i, v);
    }
  }

  // Calls sink(i, value) for each value of the block, as int64.
  template <class Sink>
  void read_integers(const Block& b, DataType t, Sink&& sink) {
    if (t.kind != Kind::signed_int && t.kind != Kind::unsigned_int)
      fail(b.what + ": the data type must be an integer type");
    const size_t total = checked_total(b, t);
    for (size_t i = 0; i < total; ++i) {
      if (in_.binary()) {
        sink(i, decode_integer(in_.here(), t));
        in_.advance(t.bytes);
        continue;
      }
      const std::string_view token = value_token(b, i);
      int64_t v;
      if (!parse_integer(token, v)) fail_not_number(b, i, token);
      sink(i, v);
    }
  }

  void skip_values(const Block& b, DataType t) {
    if (t.kind == Kind::text) return skip_strings(b);
    if (in_.binary()) {
      in_.advance(checked_total(b, t) * t.bytes);
      return;
    }
    read_reals(b, t, [](size_t, double) {});
  }

  // String arrays: one string per line in ASCII; in binary each string has
  // a big-endian length of 1, 2, 4 or 8 bytes, chosen by its top two bits.
  void skip_strings(const Block& b) {
    const size_t total = checked_total(b, DataType{Kind::text, 0});
    for (size_t i = 0; i < total; ++i) {
      if (!in_.binary()) {
        if (in_.remaining() == 0) fail_truncated(b, i);
        in_.line();
        continue;
      }
      if (in_.remaining() == 0) fail_truncated(b, i);
      const unsigned tag = static_cast<unsigned char>(*in_.here()) >> 6;
      const unsigned header = tag == 3 ? 1 : tag == 2 ? 2 : tag == 1 ? 4 : 8;
      if (in_.remaining() < header) fail_truncated(b, i);
      const uint64_t mask = header == 8 ? ~uint64_t(0) : (uint64_t(1) << (8 * header - 2)) - 1;
      const uint64_t length = load_big_endian(in_.here(), header) & mask;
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
    if (key == "point_data") return start_section(Section::point, "POINT_DATA");
    if (key == "cell_data") return start_section(Section::cell, "CELL_DATA");
    if (key == "field") return read_field();
    if (key == "metadata") return skip_metadata();
    if (section_ != Section::none && read_attribute(key)) return;
    double number;
    if (parse_real(word, number))
      fail("expected a keyword, found the number " + quoted(word) + " (more values than a count said?)");
    fail("unexpected keyword " + quoted(word));
  }

  void read_points() {
    if (points_) fail("a second POINTS section");
    const size_t n = count_on_line("POINTS", "a point count");
    const DataType t = type_on_line("POINTS");
    in_.end_line("POINTS");
    if (n > std::numeric_limits<uint32_t>::max()) fail("POINTS: " + std::to_string(n) + " points are more than 2^32-1");
    const Block b{"POINTS", n, 3, "points"};
    xyz_.resize(checked_total(b, t));
    read_reals(b, t, [&](size_t i, double v) { xyz_[i] = v; });
    points_ = n;
  }

  // Legacy: "CELLS n size" and a list of (count, indices...) per cell.
  // 5.1: "CELLS n_offsets n_connectivity", then OFFSETS and CONNECTIVITY.
  void read_cells() {
    if (!offsets_.empty()) fail("a second CELLS section");
    const size_t first = count_on_line("CELLS", "the cell count");
    const size_t second = count_on_line("CELLS", "the size of the cell list");
    in_.end_line("CELLS");
    if (in_.next_is("OFFSETS", true)) read_cells_51(first, second);
    else read_cells_legacy(first, second);
  }

  // Checks a point index of `cell` while it is read, so the message can
  // say where it is in the file.
  uint32_t checked_index(const char* section, size_t cell, int64_t index) {
    const int64_t limit = points_ ? static_cast<int64_t>(*points_)
                                  : int64_t(std::numeric_limits<uint32_t>::max()) + 1;
    if (index < 0 || index >= limit)
      fail(std::string(section) + ": cell " + std::to_string(cell) + " has point index " + std::to_string(index) +
           (points_ ? " but there are " + std::to_string(*points_) + " points" : std::string()) +
           " (out of range)");
    return static_cast<uint32_t>(index);
  }

  void read_cells_legacy(size_t cells, size_t size) {
    if (cells > size) fail("CELLS: " + std::to_string(cells) + " cells cannot fit in a list of size " + std::to_string(size));
    const Block b{"CELLS", size, 1, "values in the cell list"};
    const DataType t{Kind::signed_int, 4};
    checked_total(b, t);
    offsets_.reserve(cells + 1);
    offsets_.push_back(0);
    connectivity_.reserve(size - cells);
    size_t left = 0;  // indices still to come in the current cell
    read_integers(b, t, [&](size_t i, int64_t v) {
      const size_t cell = offsets_.size() - 1;
      if (left > 0) {
        connectivity_.push_back(checked_index("CELLS", cell - 1, v));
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
    in_.end_line("OFFSETS");
    const Block ob{"OFFSETS", offset_count, 1, "offsets"};
    offsets_.resize(checked_total(ob, offset_type));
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
    in_.end_line("CONNECTIVITY");
    const Block cb{"CONNECTIVITY", connectivity_size, 1, "point indices"};
    connectivity_.resize(checked_total(cb, index_type));
    size_t cell = 0;
    read_integers(cb, index_type, [&](size_t i, int64_t v) {
      while (offsets_[cell + 1] <= i) ++cell;
      connectivity_[i] = checked_index("CONNECTIVITY", cell, v);
    });
  }

  void read_cell_types() {
    if (types_read_) fail("a second CELL_TYPES section");
    const size_t n = count_on_line("CELL_TYPES", "the cell count");
    in_.end_line("CELL_TYPES");
    if (!offsets_.empty() && n != offsets_.size() - 1)
      fail("CELL_TYPES: " + std::to_string(n) + " types for " + std::to_string(offsets_.size() - 1) + " cells");
    const Block b{"CELL_TYPES", n, 1, "cell types"};
    read_integers(b, DataType{Kind::signed_int, 4}, [&](size_t i, int64_t type) {
      if (type != kTetraType)
        fail("cell " + std::to_string(i) + " has cell type " + std::to_string(type) + cell_type_name(type) +
             "; only tetrahedra (cell type 10) are supported");
    });
    types_read_ = true;
    type_count_ = n;
  }

  void start_section(Section section, const char* keyword) {
    section_count_ = count_on_line(keyword, "a count");
    in_.end_line(keyword);
    section_ = section;
    if (section == Section::point) point_data_count_ = section_count_;
  }

  // METADATA blocks (VTK 8+) run to the next empty line.
  void skip_metadata() {
    in_.end_line("METADATA");
    while (in_.remaining() > 0 && !in_.line().empty()) {
    }
  }

  // --- attributes

  // Reads one attribute of POINT_DATA or CELL_DATA; false if `key` is not one.
  bool read_attribute(const std::string& key) {
    if (key == "scalars") return read_scalars(), true;
    if (key == "lookup_table") return skip_lookup_table(), true;
    if (key == "color_scalars") return skip_color_scalars(), true;
    int per_point = 0;
    if (key == "vectors" || key == "normals") per_point = 3;
    else if (key == "tensors") per_point = 9;
    else if (key == "tensors6") per_point = 6;
    else if (key == "global_ids" || key == "pedigree_ids" || key == "edge_flags") per_point = 1;
    else if (key == "texture_coordinates") per_point = -1;  // dimension on the line
    else return false;
    std::string section = key;
    for (char& c : section) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const std::string name(word_on_line(section, "a name"));
    if (per_point < 0) per_point = int(count_on_line(section, "the dimension"));
    const DataType t = type_on_line(section);
    in_.end_line(section);
    skip_values(Block{section + " " + name, section_count_, size_t(per_point), "tuples"}, t);
    return true;
  }

  void read_scalars() {
    const std::string name(word_on_line("SCALARS", "a name"));
    const std::string_view type_word = word_on_line("SCALARS", "a data type");
    const std::string_view components = in_.word_on_line();
    size_t ncomp = 1;
    if (!components.empty()) {
      const auto [end, ec] = std::from_chars(components.data(), components.data() + components.size(), ncomp);
      if (ec != std::errc() || end != components.data() + components.size() || ncomp == 0)
        fail("SCALARS: expected a component count, found " + quoted(components));
    }
    in_.end_line("SCALARS");
    if (in_.next_is("LOOKUP_TABLE", true)) {
      in_.word();
      word_on_line("LOOKUP_TABLE", "a table name");
      in_.end_line("LOOKUP_TABLE");
    }
    read_array("SCALARS " + name, name, type_word, ncomp, section_count_);
  }

  void skip_lookup_table() {
    const std::string name(word_on_line("LOOKUP_TABLE", "a table name"));
    const size_t size = count_on_line("LOOKUP_TABLE", "the table size");
    in_.end_line("LOOKUP_TABLE");
    // RGBA entries: floats in ASCII, bytes in binary.
    const DataType t = in_.binary() ? DataType{Kind::unsigned_int, 1} : DataType{Kind::real, 4};
    skip_values(Block{"LOOKUP_TABLE " + name, size, 4, "entries"}, t);
  }

  void skip_color_scalars() {
    const std::string name(word_on_line("COLOR_SCALARS", "a name"));
    const size_t ncomp = count_on_line("COLOR_SCALARS", "the number of values");
    in_.end_line("COLOR_SCALARS");
    const DataType t = in_.binary() ? DataType{Kind::unsigned_int, 1} : DataType{Kind::real, 4};
    skip_values(Block{"COLOR_SCALARS " + name, section_count_, ncomp, "tuples"}, t);
  }

  // FIELD name n, then n arrays of "name ncomp ntuples type" and their data.
  void read_field() {
    const std::string field(word_on_line("FIELD", "a name"));
    const size_t arrays = count_on_line("FIELD", "the number of arrays");
    in_.end_line("FIELD");
    for (size_t a = 0; a < arrays; ++a) {
      const std::string_view name_word = in_.word();
      if (name_word.empty()) fail("FIELD " + field + ": expected " + std::to_string(arrays) + " arrays, file ends after " + std::to_string(a));
      const std::string name(name_word);
      if (lower(name) == "null_array") continue;  // VTK's placeholder for an empty slot
      const std::string what = "FIELD " + field + " array " + name;
      const size_t ncomp = count_on_line(what, "the component count");
      const size_t ntuples = count_on_line(what, "the tuple count");
      const std::string_view type_word = word_on_line(what, "a data type");
      in_.end_line(what);
      read_array(what, name, type_word, ncomp, ntuples);
      if (in_.next_is("METADATA", false)) {
        in_.word();
        skip_metadata();
      }
    }
  }

  // A data array: kept if it is the point scalar asked for, else skipped.
  void read_array(const std::string& what, const std::string& name, std::string_view type_word,
                  size_t ncomp, size_t ntuples) {
    const std::optional<DataType> type = parse_data_type(type_word);
    if (!type) fail(what + ": unsupported data type " + quoted(type_word));
    const Block b{what, ntuples, ncomp, "tuples"};
    const bool point_array = section_ == Section::point && ntuples == section_count_ && type->kind != Kind::text;
    if (point_array) array_names_.push_back(name);
    if (!point_array || have_scalar_ || !(requested_.empty() || requested_ == name))
      return skip_values(b, *type);
    std::vector<double> values(checked_total(b, *type));
    read_reals(b, *type, [&](size_t i, double v) { values[i] = v; });
    scalar_ = reduce_components(values, ncomp);
    scalar_name_ = name;
    have_scalar_ = true;
  }

  // One value per point: the value itself, or the magnitude of a vector.
  static std::vector<double> reduce_components(std::vector<double>& values, size_t ncomp) {
    if (ncomp == 1) return std::move(values);
    std::vector<double> out(values.size() / ncomp);
    for (size_t p = 0; p < out.size(); ++p) {
      double sum = 0;
      for (size_t c = 0; c < ncomp; ++c) sum += values[p * ncomp + c] * values[p * ncomp + c];
      out[p] = std::sqrt(sum);
    }
    return out;
  }

  // --- the result

  std::string available_arrays() const {
    if (array_names_.empty()) return "the file has no point arrays";
    std::string list = "available: ";
    for (size_t i = 0; i < array_names_.size(); ++i) list += (i ? ", " : "") + array_names_[i];
    return list;
  }

  void check_complete() const {
    if (!points_) fail_file("no POINTS section");
    if (offsets_.empty()) fail_file("no CELLS section");
    if (!types_read_) fail_file("no CELL_TYPES section");
    const size_t cells = offsets_.size() - 1;
    if (type_count_ != cells)
      fail_file("CELL_TYPES gives " + std::to_string(type_count_) + " types for " + std::to_string(cells) + " cells");
    if (!have_scalar_) {
      if (!requested_.empty()) fail_file("no point array named \"" + requested_ + "\"; " + available_arrays());
      fail_file("no point scalar array (POINT_DATA with SCALARS or FIELD arrays is needed)");
    }
    if (point_data_count_ != *points_)
      fail_file("POINT_DATA has " + std::to_string(point_data_count_) + " values for " + std::to_string(*points_) + " points");
  }

  TetMesh assemble() {
    check_complete();
    const size_t cells = offsets_.size() - 1;
    for (size_t c = 0; c < cells; ++c)
      if (offsets_[c + 1] - offsets_[c] != 4)
        fail_file("cell " + std::to_string(c) + " is a tetrahedron with " +
                  std::to_string(offsets_[c + 1] - offsets_[c]) + " points instead of 4");
    // All cells have 4 points, in order, so the connectivity is the tet array.
    TetMesh mesh = TetMesh::from_arrays(xyz_, connectivity_, scalar_, path_);
    mesh.scalar_name = scalar_name_;
    return mesh;
  }

  const std::string& path_;
  Cursor in_;
  const std::string& requested_;

  std::optional<size_t> points_;
  std::vector<double> xyz_;
  std::vector<size_t> offsets_;        // cell c is connectivity_[offsets_[c] .. offsets_[c+1])
  std::vector<uint32_t> connectivity_;
  bool types_read_ = false;
  size_t type_count_ = 0;

  Section section_ = Section::none;
  size_t section_count_ = 0;
  size_t point_data_count_ = 0;
  std::vector<std::string> array_names_;
  bool have_scalar_ = false;
  std::vector<double> scalar_;
  std::string scalar_name_;
};

}  // namespace

TetMesh read_vtk(const std::string& path, const std::string& scalar) {
  const FileContents file(path);
  return VtkReader(path, file.bytes(), scalar).read();
}

namespace {

io::Match match_legacy_vtk(const io::FileProbe& probe) {
  const bool content = probe.head.substr(0, 22).starts_with("# vtk DataFile Version");
  const bool ext = probe.extension == ".vtk";
  return content ? (ext ? io::kContentAndExtensionMatch : io::kContentMatch) : ext ? io::kExtensionMatch : io::kNoMatch;
}

CellMesh read_legacy_vtk_cells(const std::string& path, const LoadOptions& options) {
  TetMesh t = read_vtk(path, options.scalar);
  CellMesh m;
  m.source = path;
  m.x = std::move(t.x);
  m.y = std::move(t.y);
  m.z = std::move(t.z);
  m.types.assign(t.tet_count(), kTetra);
  m.connectivity = std::move(t.tets);
  m.offsets.resize(m.types.size() + 1);
  for (size_t c = 0; c <= m.types.size(); ++c) m.offsets[c] = 4 * c;
  m.point_data.push_back({t.scalar_name, 1, std::move(t.scalar)});
  return m;
}

}  // namespace

const io::ReaderEntry io::kLegacyVtkReader = {"legacy VTK", &match_legacy_vtk, &read_legacy_vtk_cells};

}  // namespace tetcast
