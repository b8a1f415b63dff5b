// Exodus II files (.e .exo .ex2 .exii .g .gen): netCDF classic, 64-bit
// offset, CDF5 or netCDF-4 (HDF5) containers read with the Exodus II
// library. Element blocks become cells (VTK types and VTK node order),
// nodal variables point data, element variables cell data, all at one
// time step (LoadOptions::time_step, the last by default).
//
// The Exodus library trusts the file: it reads whole variables into
// buffers sized by other dimensions and scalar attributes into scalars.
// So before the library sees a file, check_container() checks through
// netCDF that every variable the library will read has the shape the
// Exodus format gives it, that no variable claims more bytes than the file
// can hold, and that the attributes read into fixed buffers fit them.
#if TETCAST_HAVE_EXODUS
#include <exodusII.h>
#include <fcntl.h>
#include <netcdf.h>
#endif
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

#include "io/reader_registry.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {
namespace {
#if TETCAST_HAVE_EXODUS

// The Exodus library keeps global state (its list of open files, options).
std::mutex exodus_mutex;

constexpr size_t kNameBuffer = 1024;  // per name; the file's len_name is checked to be below it
constexpr size_t kMaxNameLength = 256;
constexpr size_t kMaxTypeName = 64;   // an element type name ("HEX27")

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw Error(path + ": " + what); }

std::string nc_message(int status) { return nc_strerror(status); }

// --- the container checks -----------------------------------------------------

// A netCDF file opened only to look at its structure.
class NetcdfFile {
 public:
  explicit NetcdfFile(const std::string& path) : path_(path) {
    const int status = nc_open(path.c_str(), NC_NOWRITE, &id_);
    if (status != NC_NOERR) fail(path, "cannot be opened as netCDF/HDF5 (" + nc_message(status) + ")");
  }
  ~NetcdfFile() { nc_close(id_); }
  NetcdfFile(const NetcdfFile&) = delete;
  NetcdfFile& operator=(const NetcdfFile&) = delete;
  int id() const { return id_; }

 private:
  std::string path_;
  int id_ = -1;
};

std::optional<size_t> dimension_length(int ncid, const std::string& name) {
  int dimid;
  size_t length;
  if (nc_inq_dimid(ncid, name.c_str(), &dimid) != NC_NOERR) return std::nullopt;
  if (nc_inq_dimlen(ncid, dimid, &length) != NC_NOERR) return std::nullopt;
  return length;
}

std::string dimension_name(int ncid, int dimid) {
  char name[NC_MAX_NAME + 1] = {};
  if (nc_inq_dimname(ncid, dimid, name) != NC_NOERR) return "?";
  return name;
}

// The dimensions the Exodus format gives a variable the library reads
// (in its order; "a|b" for either), or nothing for a variable it does not
// read. Older files size names by len_string, newer ones by len_name.
std::optional<std::vector<std::string>> expected_dimensions(const std::string& var) {
  using V = std::vector<std::string>;
  static const std::string kNameLength = "len_name|len_string";
  static const std::regex connect("connect([0-9]+)"), nodal("vals_nod_var([0-9]+)"),
      element("vals_elem_var([0-9]+)eb([0-9]+)"), property("eb_prop[0-9]+"), counts("ebepecnt([0-9]+)");
  std::smatch m;
  if (var == "coordx" || var == "coordy" || var == "coordz") return V{"num_nodes"};
  if (var == "coord") return V{"num_dim", "num_nodes"};
  if (var == "coor_names") return V{"num_dim", kNameLength};
  if (var == "eb_status" || std::regex_match(var, property)) return V{"num_el_blk"};
  if (var == "eb_names") return V{"num_el_blk", kNameLength};
  if (var == "time_whole") return V{"time_step"};
  if (var == "name_nod_var") return V{"num_nod_var", kNameLength};
  if (var == "name_elem_var") return V{"num_elem_var", kNameLength};
  if (var == "vals_nod_var") return V{"time_step", "num_nod_var", "num_nodes"};
  if (var == "elem_var_tab") return V{"num_el_blk", "num_elem_var"};
  if (std::regex_match(var, m, connect)) return V{"num_el_in_blk" + m[1].str(), "num_nod_per_el" + m[1].str()};
  if (std::regex_match(var, m, counts)) return V{"num_el_in_blk" + m[1].str()};
  if (std::regex_match(var, m, nodal)) return V{"time_step", "num_nodes"};
  if (std::regex_match(var, m, element)) return V{"time_step", "num_el_in_blk" + m[2].str()};
  return std::nullopt;
}

// Whether `name` is one of the "|"-separated `choices`.
bool one_of(const std::string& name, std::string_view choices) {
  while (true) {
    const size_t bar = choices.find('|');
    if (choices.substr(0, bar) == name) return true;
    if (bar == std::string_view::npos) return false;
    choices.remove_prefix(bar + 1);
  }
}

size_t type_size(nc_type type) {
  switch (type) {
    case NC_BYTE: case NC_UBYTE: case NC_CHAR: return 1;
    case NC_SHORT: case NC_USHORT: return 2;
    case NC_INT: case NC_UINT: case NC_FLOAT: return 4;
    case NC_INT64: case NC_UINT64: case NC_DOUBLE: return 8;
    default: return 8;  // strings, user types: the library never reads them here
  }
}

// The largest variable a file of `file_size` bytes can hold. Classic
// files store every value; netCDF-4 files may compress (deflate reaches
// about 1000:1) or leave chunks unwritten, so they get a generous bound.
uint64_t byte_bound(int format, uint64_t file_size) {
  const bool hdf5 = format == NC_FORMAT_NETCDF4 || format == NC_FORMAT_NETCDF4_CLASSIC;
  return hdf5 ? std::max<uint64_t>(uint64_t(64) << 20, file_size * 1024) : file_size;
}

void check_variable(const std::string& path, int ncid, int varid, uint64_t bound) {
  char name_buffer[NC_MAX_NAME + 1] = {};
  nc_type type;
  int rank = 0;
  int dims[NC_MAX_VAR_DIMS];
  int attributes = 0;
  if (nc_inq_var(ncid, varid, name_buffer, &type, &rank, nullptr, &attributes) != NC_NOERR ||
      rank < 0 || rank > NC_MAX_VAR_DIMS || nc_inq_vardimid(ncid, varid, dims) != NC_NOERR)
    fail(path, "netCDF variable " + std::to_string(varid) + " cannot be inquired");
  const std::string name = name_buffer;
  uint64_t bytes = type_size(type);
  for (int d = 0; d < rank; ++d) {
    size_t length = 0;
    if (nc_inq_dimlen(ncid, dims[d], &length) != NC_NOERR) fail(path, "variable \"" + name + "\": a bad dimension");
    if (length && bytes > bound / length) bytes = bound + 1;
    else bytes *= length;
  }
  if (bytes > bound)
    fail(path, "variable \"" + name + "\" claims more bytes than the file of " + std::to_string(bound) +
                   " bytes can hold (corrupt or truncated)");
  if (const auto expected = expected_dimensions(name)) {
    bool same = rank == int(expected->size());
    for (int d = 0; same && d < rank; ++d) same = one_of(dimension_name(ncid, dims[d]), (*expected)[size_t(d)]);
    if (!same) {
      std::string want;
      for (const std::string& e : *expected) want += (want.empty() ? "" : ", ") + e;
      fail(path, "variable \"" + name + "\" does not have the dimensions (" + want + ") of Exodus II");
    }
  }
  // The element type is read into a fixed buffer.
  if (name.starts_with("connect")) {
    size_t length = 0;
    if (nc_inq_attlen(ncid, varid, "elem_type", &length) == NC_NOERR && length > kMaxTypeName)
      fail(path, "variable \"" + name + "\": the element type name is " + std::to_string(length) + " characters long");
  }
}

// Scalar global attributes the library reads into one number, and the
// title it reads into 81 characters.
void check_global_attributes(const std::string& path, int ncid) {
  static const char* const kScalars[] = {"version", "api_version", "api version", "floating_point_word_size",
                                         "floating point word size", "file_size", "maximum_name_length",
                                         "int64_status"};
  for (const char* name : kScalars) {
    size_t length = 0;
    if (nc_inq_attlen(ncid, NC_GLOBAL, name, &length) == NC_NOERR && length != 1)
      fail(path, std::string("the global attribute \"") + name + "\" has " + std::to_string(length) +
                     " values instead of one");
  }
  size_t title = 0;
  if (nc_inq_attlen(ncid, NC_GLOBAL, "title", &title) == NC_NOERR && title > MAX_LINE_LENGTH + 1)
    fail(path, "the title is longer than Exodus II's " + std::to_string(MAX_LINE_LENGTH) + " characters");
}

// The header of a netCDF classic file (CDF-1, CDF-2 64-bit offset, CDF-5),
// walked before the netCDF library parses it: the library sizes its tables
// by the counts there before it knows they fit the file, and reads data
// past the end of a truncated file as zeros. So every count must fit the
// bytes left, and every variable's data must lie inside the file.
class ClassicHeader {
 public:
  ClassicHeader(const std::string& path, std::string_view bytes) : path_(path), bytes_(bytes) {
    version_ = uint8_t(bytes[3]);
  }

  void check() {
    pos_ = 4;
    const uint64_t records = count();
    const bool streaming = version_ != 5 && records == 0xFFFFFFFFull;
    const uint64_t dims = list(kDimensionTag, 8);
    std::vector<uint64_t> lengths;
    for (uint64_t d = 0; d < dims; ++d) {
      skip_name();
      lengths.push_back(count());
    }
    skip_attributes();
    const uint64_t vars = list(kVariableTag, 16);
    struct Extent {
      std::string name;
      uint64_t begin;
      unsigned __int128 size;  // of the whole variable, or of one record
      bool record;
    };
    std::vector<Extent> extents;
    unsigned __int128 record_size = 0;
    for (uint64_t v = 0; v < vars; ++v) {
      Extent e{name(), 0, 0, false};
      const uint64_t rank = count();
      if (rank > NC_MAX_VAR_DIMS) bad("variable \"" + e.name + "\" has " + std::to_string(rank) + " dimensions");
      unsigned __int128 values = 1;
      for (uint64_t d = 0; d < rank; ++d) {
        const uint64_t id = count();
        if (id >= lengths.size()) bad("variable \"" + e.name + "\" uses dimension " + std::to_string(id) + ", which is not defined");
        if (d == 0 && lengths[id] == 0) e.record = true;
        else values *= lengths[id];
        if (values > (unsigned __int128)(1) << 80) bad("variable \"" + e.name + "\" is impossibly large");
      }
      skip_attributes();
      e.size = values * type_size(value_type("variable \"" + e.name + "\""));
      (void)count();                             // vsize: computed above instead (it saturates)
      e.begin = version_ == 1 ? word() : word64();
      extents.push_back(std::move(e));
    }
    // One record holds every record variable's slice, each padded to 4
    // bytes unless there is only one.
    const size_t record_variables = size_t(std::count_if(extents.begin(), extents.end(), [](const Extent& e) { return e.record; }));
    for (const Extent& e : extents)
      if (e.record) record_size += record_variables == 1 ? e.size : (e.size + 3) / 4 * 4;
    for (const Extent& e : extents) {
      unsigned __int128 end = e.begin;
      if (!e.record) end += e.size;
      else if (!streaming && records > 0) end += (unsigned __int128)(records - 1) * record_size + e.size;
      if (end > bytes_.size())
        bad("the data of variable \"" + e.name + "\" ends past the end of the file of " + std::to_string(bytes_.size()) +
            " bytes (truncated or corrupt)");
    }
  }

 private:
  static constexpr uint32_t kDimensionTag = 0x0A, kVariableTag = 0x0B, kAttributeTag = 0x0C;

  [[noreturn]] void bad(const std::string& what) const { fail(path_, "netCDF header: " + what); }

  void need(uint64_t n) const {
    if (n > bytes_.size() - pos_) bad("it ends early (truncated or corrupt)");
  }
  uint32_t word() {
    need(4);
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v = (v << 8) | uint8_t(bytes_[pos_++]);
    return v;
  }
  uint64_t word64() {
    const uint64_t high = word();
    return (high << 32) | word();
  }
  // A count (NON_NEG): 32 bits, 64 in CDF-5.
  uint64_t count() { return version_ == 5 ? word64() : word(); }
  // A list's tag and count; each element takes at least `min_bytes`.
  uint64_t list(uint32_t tag, uint64_t min_bytes) {
    const uint32_t t = word();
    const uint64_t n = count();
    if (t == 0 && n == 0) return 0;
    if (t != tag || n > (bytes_.size() - pos_) / min_bytes) bad("a list of " + std::to_string(n) + " items does not fit the file");
    return n;
  }
  void skip_padded(uint64_t n) {
    const uint64_t padded = (n + 3) / 4 * 4;
    if (padded < n) bad("an item is impossibly large");
    need(padded);
    pos_ += padded;
  }
  std::string name() {
    const uint64_t n = count();
    need(n);
    std::string s(bytes_.substr(pos_, n));
    skip_padded(n);
    return s;
  }
  void skip_name() { (void)name(); }
  // A value type the container can hold: byte to double (1-6), and in CDF-5
  // also the unsigned and 64-bit ones (7-11). The library sizes others as
  // 0 and then divides by that size (found by fuzzing: SIGFPE in its
  // NC_check_vlen on a variable of type 12, a string).
  nc_type value_type(const std::string& of) {
    const uint32_t type = word();
    const uint32_t last = version_ == 5 ? NC_UINT64 : NC_DOUBLE;
    if (type < NC_BYTE || type > last)
      bad(of + " has value type " + std::to_string(type) + ", which a CDF-" + std::to_string(version_) +
          " file cannot hold");
    return nc_type(type);
  }
  void skip_attributes() {
    const uint64_t n = list(kAttributeTag, 12);
    for (uint64_t a = 0; a < n; ++a) {
      const std::string attribute = name();
      const size_t size = type_size(value_type("attribute \"" + attribute + "\""));
      const uint64_t values = count();
      if (values > bytes_.size() / size) bad("an attribute of " + std::to_string(values) + " values does not fit the file");
      skip_padded(values * size);
    }
  }

  std::string path_;
  std::string_view bytes_;
  uint8_t version_ = 1;
  size_t pos_ = 0;
};

// Checks what the Exodus library will trust (see the top of the file).
void check_container(const std::string& path) {
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, "cannot open: " + ec.message());
  {
    const FileContents contents(path);
    const std::string_view bytes = contents.bytes();
    if (bytes.size() >= 4 && bytes.starts_with("CDF") && (bytes[3] == 1 || bytes[3] == 2 || bytes[3] == 5))
      ClassicHeader(path, bytes).check();
  }
  const NetcdfFile file(path);
  const int ncid = file.id();
  int format = 0;
  if (nc_inq_format(ncid, &format) != NC_NOERR) fail(path, "cannot tell the netCDF format");
  if (!dimension_length(ncid, "num_dim") || (!dimension_length(ncid, "num_nodes") && !dimension_length(ncid, "num_el_blk")))
    fail(path, "a netCDF/HDF5 file but not Exodus II (it has no num_dim, num_nodes or num_el_blk dimension)");
  for (const char* name_length : {"len_name", "len_string"})
    if (const auto length = dimension_length(ncid, name_length); length && *length + 1 > kNameBuffer)
      fail(path, "names of " + std::to_string(*length) + " characters (" + name_length + ") are too long");
  check_global_attributes(path, ncid);
  int variables = 0;
  if (nc_inq_nvars(ncid, &variables) != NC_NOERR) fail(path, "cannot count the netCDF variables");
  const uint64_t bound = byte_bound(format, file_size);
  for (int v = 0; v < variables; ++v) check_variable(path, ncid, v, bound);
}

// --- element types --------------------------------------------------------------

struct CellKind {
  uint8_t type = kEmptyCell;
  int points = 0;               // how many of the element's nodes the cell keeps
  const int* order = nullptr;   // VTK point k is the element's node order[k]; null = same order
};

// Exodus numbers mid-edge nodes bottom, vertical, top; VTK bottom, top, vertical.
constexpr int kHex20[20] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 16, 17, 18, 19, 12, 13, 14, 15};
// ... and nodes 21-27 as centre, -z, +z, -x, +x, -y, +y faces; VTK as -x,
// +x, -y, +y, -z, +z, centre (the mapping of VTK's own Exodus reader).
constexpr int kHex27[27] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 16, 17,
                            18, 19, 12, 13, 14, 15, 23, 24, 25, 26, 21, 22, 20};
constexpr int kWedge15[15] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14, 9, 10, 11};
constexpr int kWedge18[18] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14, 9, 10, 11, 15, 16, 17};

std::string upper_letters(std::string_view type) {
  std::string s;
  for (char c : type) {
    if (std::isalpha(static_cast<unsigned char>(c))) s += char(std::toupper(static_cast<unsigned char>(c)));
    else if (std::isdigit(static_cast<unsigned char>(c)) || c == ' ' || c == '\0') break;
  }
  return s;
}

// The cell for an element type name (any case, with or without its node
// count) with `nodes` nodes per element; kEmptyCell for a type not read.
CellKind cell_kind(std::string_view type_name, int64_t nodes) {
  const std::string t = upper_letters(type_name);
  auto family = [&](std::initializer_list<const char*> names) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return t == n; });
  };
  // The exact higher-order layouts VTK has, else the linear cell of the corners.
  if (family({"TETRA", "TET", "TETRAHEDRON"})) {
    if (nodes >= 10) return {kQuadraticTetra, 10, nullptr};
    return {kTetra, 4, nullptr};
  }
  if (family({"HEX", "HEXAHEDRON"})) {
    if (nodes == 20) return {kQuadraticHexahedron, 20, kHex20};
    if (nodes >= 27) return {kTriquadraticHexahedron, 27, kHex27};
    return {kHexahedron, 8, nullptr};
  }
  if (family({"WEDGE", "PRISM"})) {
    if (nodes == 15) return {kQuadraticWedge, 15, kWedge15};
    if (nodes >= 18) return {kBiquadraticQuadraticWedge, 18, kWedge18};
    return {kWedge, 6, nullptr};
  }
  if (family({"PYRAMID", "PYRA"})) {
    if (nodes >= 13) return {kQuadraticPyramid, 13, nullptr};
    return {kPyramid, 5, nullptr};
  }
  if (family({"QUAD", "SHELL", "QUADRILATERAL"})) {
    if (nodes == 8) return {kQuadraticQuad, 8, nullptr};
    if (nodes >= 9) return {kBiquadraticQuad, 9, nullptr};
    return {kQuad, 4, nullptr};
  }
  if (family({"TRI", "TRIANGLE", "TRISHELL"})) {
    if (nodes == 6) return {kQuadraticTriangle, 6, nullptr};
    if (nodes >= 7) return {kBiquadraticTriangle, 7, nullptr};
    return {kTriangle, 3, nullptr};
  }
  if (family({"BAR", "BEAM", "TRUSS", "ROD", "EDGE", "LINE"})) {
    if (nodes >= 3) return {kQuadraticEdge, 3, nullptr};
    return {kLine, 2, nullptr};
  }
  if (family({"SPHERE", "CIRCLE", "POINT", "NODE"})) return {kVertex, 1, nullptr};
  return {};
}

// --- reading --------------------------------------------------------------------

// The Exodus file, closed on every way out.
class ExodusFile {
 public:
  explicit ExodusFile(const std::string& path) : path_(path) {
    int compute_word_size = 8, io_word_size = 0;
    float version = 0;
    id_ = ex_open(path.c_str(), EX_READ | EX_ALL_INT64_API, &compute_word_size, &io_word_size, &version);
    if (id_ < 0) fail(path, "a netCDF/HDF5 file but not Exodus II (the Exodus library cannot open it)");
  }
  ~ExodusFile() { ex_close(id_); }
  ExodusFile(const ExodusFile&) = delete;
  ExodusFile& operator=(const ExodusFile&) = delete;
  int id() const { return id_; }
  // Throws "PATH: cannot read WHAT" unless the Exodus call succeeded.
  void check(int status, const std::string& what) const {
    if (status < 0) fail(path_, "cannot read " + what + " (corrupt or not Exodus II)");
  }

 private:
  std::string path_;
  int id_ = -1;
};

struct Block {
  int64_t id = 0;
  int64_t elements = 0;
  int64_t nodes_per_element = 0;
  std::string type_name;
  CellKind kind;
};

class ExodusReader {
 public:
  ExodusReader(const std::string& path, const LoadOptions& options)
      : path_(path), options_(options), file_(path) {}

  CellMesh read() {
    mesh_.source = path_;
    mesh_.format = "Exodus II";
    ex_init_params init{};
    file_.check(ex_get_init_ext(file_.id(), &init), "the header (ex_get_init)");
    // Only the arrays of a time step (LoadOptions::arrays_only): the nodes
    // are counted, the blocks sized, neither is read.
    if (options_.arrays_only) {
      if (init.num_nodes < 0 || uint64_t(init.num_nodes) > UINT32_MAX)
        fail(path_, std::to_string(init.num_nodes) + " nodes: not a count tetcast can hold");
      nodes_ = size_t(init.num_nodes);
    } else {
      read_points(init);
      nodes_ = mesh_.point_count();
    }
    read_blocks(init);
    read_times();
    if (mesh_.time_step >= 0) {
      read_point_data();
      read_cell_data();
    }
    return std::move(mesh_);
  }

 private:
  void read_points(const ex_init_params& init) {
    if (init.num_nodes < 0 || uint64_t(init.num_nodes) > UINT32_MAX)
      fail(path_, std::to_string(init.num_nodes) + " nodes: not a count tetcast can hold");
    if (init.num_nodes == 0) return;
    memory::check_file(path_, uint64_t(init.num_nodes), init.num_elem > 0 ? uint64_t(init.num_elem) : 0, 0);
    if (!has_variable("coordx") && !has_variable("coord")) fail(path_, "the nodes have no coordinates");
    const size_t n = size_t(init.num_nodes);
    memory::charge(path_, 24 * uint64_t(n), "the coordinates of " + std::to_string(n) + " nodes");
    mesh_.x.assign(n, 0.0);
    mesh_.y.assign(n, 0.0);
    mesh_.z.assign(n, 0.0);
    file_.check(ex_get_coord(file_.id(), mesh_.x.data(), init.num_dim >= 2 ? mesh_.y.data() : nullptr,
                             init.num_dim >= 3 ? mesh_.z.data() : nullptr),
                "the node coordinates");
  }

  void read_blocks(const ex_init_params& init) {
    if (init.num_elem_blk <= 0) return;
    if (!has_variable("eb_prop1")) fail(path_, "the element block ids (eb_prop1) are missing");
    std::vector<int64_t> ids(size_t(init.num_elem_blk));  // eb_prop1 is checked to have this many
    file_.check(ex_get_ids(file_.id(), EX_ELEM_BLOCK, ids.data()), "the element block ids");
    std::vector<int64_t> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
      fail(path_, "element block id " + std::to_string(*twice) + " is used twice");
    for (size_t b = 0; b < ids.size(); ++b) read_block(b, ids[b]);
  }

  void read_block(size_t index, int64_t id) {
    Block block;
    block.id = id;
    char type_name[kMaxTypeName + MAX_STR_LENGTH + 2] = {};
    int64_t edges = 0, faces = 0, attributes = 0;
    const std::string where = "element block " + std::to_string(id);
    file_.check(ex_get_block(file_.id(), EX_ELEM_BLOCK, id, type_name, &block.elements, &block.nodes_per_element,
                             &edges, &faces, &attributes),
                where);
    block.type_name = type_name;
    if (block.elements <= 0) return;
    block.kind = cell_kind(block.type_name, block.nodes_per_element);
    if (block.kind.type == kEmptyCell) {
      skip(block, "tetcast does not read this element type");
      return;
    }
    if (block.nodes_per_element < block.kind.points)
      fail(path_, where + ": " + block.type_name + " elements with " + std::to_string(block.nodes_per_element) +
                      " nodes (too few)");
    if (options_.arrays_only) {
      block_cells_.push_back(size_t(block.elements));
      blocks_.push_back(block);
      block_index_.push_back(index);
      return;
    }
    const std::string connect = "connect" + std::to_string(index + 1);
    if (!has_variable(connect)) fail(path_, where + ": its connectivity (" + connect + ") is missing");
    const uint64_t values = uint64_t(block.elements) * uint64_t(block.nodes_per_element);  // checked against the file
    // The block as the library gives it, and its cells as kept.
    memory::charge(path_, 8 * values + uint64_t(block.elements) * (9 + 4 * uint64_t(block.kind.points)),
                   where + "'s connectivity");
    std::vector<int64_t> nodes(values);
    file_.check(ex_get_conn(file_.id(), EX_ELEM_BLOCK, id, nodes.data(), nullptr, nullptr), where + "'s connectivity");
    add_cells(block, nodes);
    blocks_.push_back(block);
    block_index_.push_back(index);
  }

  void add_cells(const Block& block, const std::vector<int64_t>& nodes) {
    const size_t per = size_t(block.nodes_per_element);
    const CellKind& kind = block.kind;
    const int64_t n = int64_t(mesh_.point_count());
    std::vector<uint32_t> cell(size_t(kind.points));
    for (int64_t e = 0; e < block.elements; ++e) {
      const int64_t* element = &nodes[size_t(e) * per];
      for (int k = 0; k < kind.points; ++k) {
        const int64_t node = element[kind.order ? kind.order[k] : k];
        if (node < 1 || node > n)
          fail(path_, "element block " + std::to_string(block.id) + ", element " + std::to_string(e + 1) +
                          ": node " + std::to_string(node) + " is not one of the " + std::to_string(n) + " nodes");
        cell[size_t(k)] = uint32_t(node - 1);
      }
      mesh_.add_cell(kind.type, cell);
    }
    block_cells_.push_back(size_t(block.elements));
  }

  void skip(const Block& block, const std::string& why) {
    mesh_.warnings.push_back(path_ + ": the " + std::to_string(block.elements) + " elements of block " +
                             std::to_string(block.id) + " (type \"" + block.type_name + "\") are left out: " + why);
  }

  void read_times() {
    if (options_.time_step < -1) fail(path_, "time step " + std::to_string(options_.time_step) + " is not valid (-1 = the last)");
    const int64_t steps = ex_inquire_int(file_.id(), EX_INQ_TIME);
    if (steps < 0) fail(path_, "cannot read the number of time steps");
    if (steps == 0) {
      if (options_.time_step > 0) fail(path_, "time step " + std::to_string(options_.time_step) + " asked for, but the file has no time steps");
      return;
    }
    if (!has_variable("time_whole")) fail(path_, "the time values (time_whole) are missing");
    mesh_.times.assign(size_t(steps), 0.0);  // time_whole is checked to have this many
    file_.check(ex_get_all_times(file_.id(), mesh_.times.data()), "the time values");
    const int64_t step = options_.time_step < 0 ? steps - 1 : options_.time_step;
    if (step >= steps)
      fail(path_, "time step " + std::to_string(options_.time_step) + " is out of range: the file has " +
                      std::to_string(steps) + " time steps (0 to " + std::to_string(steps - 1) + ")");
    mesh_.time_step = int(step);
  }

  std::vector<std::string> variable_names(ex_entity_type type) {
    int count = 0;
    file_.check(ex_get_variable_param(file_.id(), type, &count), "the number of variables");
    if (count <= 0) return {};
    // Each name buffer holds the file's len_name (checked) and the library's own limit.
    std::vector<std::vector<char>> buffers(size_t(count), std::vector<char>(kNameBuffer, '\0'));
    std::vector<char*> pointers;
    for (auto& b : buffers) pointers.push_back(b.data());
    ex_set_max_name_length(file_.id(), int(kMaxNameLength));
    file_.check(ex_get_variable_names(file_.id(), type, count, pointers.data()), "the variable names");
    std::vector<std::string> names;
    for (auto& b : buffers) {
      b.back() = '\0';
      std::string name = b.data();
      while (!name.empty() && name.back() == ' ') name.pop_back();
      names.push_back(name.empty() ? "variable " + std::to_string(names.size() + 1) : name);
    }
    return names;
  }

  void read_point_data() {
    const std::vector<std::string> names = variable_names(EX_NODAL);
    const size_t n = nodes_;
    // All of them at once first: unwritten variables take no room in an
    // HDF5 file, so the file's size does not bound them.
    memory::check_room(path_, 8 * uint64_t(n) * names.size(),
                       std::to_string(names.size()) + " nodal variables of " + std::to_string(n) + " nodes");
    std::vector<DataArray> arrays;
    for (size_t v = 0; v < names.size(); ++v) {
      memory::charge(path_, 8 * uint64_t(n), "nodal variable \"" + names[v] + "\"");
      DataArray a{names[v], 1, std::vector<double>(n, 0.0)};
      if (n) {
        if (!has_variable("vals_nod_var" + std::to_string(v + 1)) && !has_variable("vals_nod_var"))
          fail(path_, "the values of nodal variable \"" + names[v] + "\" are missing");
        file_.check(ex_get_var(file_.id(), mesh_.time_step + 1, EX_NODAL, int(v + 1), 1, int64_t(n), a.values.data()),
                    "nodal variable \"" + names[v] + "\"");
      }
      arrays.push_back(std::move(a));
    }
    mesh_.point_data = group_vectors(path_, std::move(arrays));
  }

  void read_cell_data() {
    const std::vector<std::string> names = variable_names(EX_ELEM_BLOCK);
    if (names.empty() || blocks_.empty()) return;
    int64_t block_count = 0;
    block_count = ex_inquire_int(file_.id(), EX_INQ_ELEM_BLK);
    if (block_count <= 0) return;
    std::vector<int> truth(size_t(block_count) * names.size(), 1);
    file_.check(ex_get_truth_table(file_.id(), EX_ELEM_BLOCK, int(block_count), int(names.size()), truth.data()),
                "the element variable truth table");
    const uint64_t cells = mesh_.cell_count();
    memory::check_room(path_, 8 * cells * names.size(),
                       std::to_string(names.size()) + " element variables of " + std::to_string(cells) + " elements");
    std::vector<DataArray> arrays;
    for (size_t v = 0; v < names.size(); ++v) {
      memory::charge(path_, 8 * cells, "element variable \"" + names[v] + "\"");
      DataArray a{names[v], 1, {}};
      a.values.reserve(mesh_.cell_count());
      std::vector<std::string> missing;
      for (size_t b = 0; b < blocks_.size(); ++b) {
        const Block& block = blocks_[b];
        const size_t begin = a.values.size();
        a.values.resize(begin + block_cells_[b], 0.0);
        if (!truth[block_index_[b] * names.size() + v]) {
          missing.push_back(std::to_string(block.id));
          continue;
        }
        const std::string var = "vals_elem_var" + std::to_string(v + 1) + "eb" + std::to_string(block_index_[b] + 1);
        if (!has_variable(var)) fail(path_, "the values of element variable \"" + names[v] + "\" on block " + std::to_string(block.id) + " are missing");
        file_.check(ex_get_var(file_.id(), mesh_.time_step + 1, EX_ELEM_BLOCK, int(v + 1), block.id,
                               block.elements, a.values.data() + begin),
                    "element variable \"" + names[v] + "\" of block " + std::to_string(block.id));
      }
      if (!missing.empty()) {
        std::string list;
        for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
        mesh_.warnings.push_back(path_ + ": element variable \"" + names[v] + "\" is not defined on block(s) " + list +
                                 "; it is 0 there");
      }
      arrays.push_back(std::move(a));
    }
    mesh_.cell_data = group_vectors(path_, std::move(arrays));
  }

  // Components written as NAME_x NAME_y NAME_z (or NAMEX NAMEY NAMEZ, any
  // case), one after the other, become one 3-component array NAME.
  static std::vector<DataArray> group_vectors(const std::string& path, std::vector<DataArray> arrays) {
    std::vector<DataArray> out;
    for (size_t i = 0; i < arrays.size();) {
      std::string prefix;
      if (i + 2 < arrays.size() && vector_triple(arrays[i].name, arrays[i + 1].name, arrays[i + 2].name, prefix)) {
        memory::charge(path, 24 * uint64_t(arrays[i].values.size()), "the vector \"" + prefix + "\"");
        DataArray v{prefix, 3, std::vector<double>(arrays[i].values.size() * 3)};
        for (size_t t = 0; t < arrays[i].values.size(); ++t)
          for (size_t c = 0; c < 3; ++c) v.values[3 * t + c] = arrays[i + c].values[t];
        for (size_t c = 0; c < 3; ++c) std::vector<double>().swap(arrays[i + c].values);
        memory::release(24 * uint64_t(v.tuples()));  // the components, now freed
        out.push_back(std::move(v));
        i += 3;
      } else {
        out.push_back(std::move(arrays[i++]));
      }
    }
    return out;
  }

  static bool vector_triple(const std::string& a, const std::string& b, const std::string& c, std::string& prefix) {
    if (a.size() < 2 || a.size() != b.size() || a.size() != c.size()) return false;
    const size_t stem = a.size() - 1;
    if (a.compare(0, stem, b, 0, stem) != 0 || a.compare(0, stem, c, 0, stem) != 0) return false;
    auto is = [](char ch, char want) { return std::tolower(static_cast<unsigned char>(ch)) == want; };
    if (!is(a[stem], 'x') || !is(b[stem], 'y') || !is(c[stem], 'z')) return false;
    prefix = a.substr(0, stem);
    if (prefix.back() == '_') prefix.pop_back();
    return !prefix.empty();
  }

  bool has_variable(const std::string& name) const {
    int varid;
    return nc_inq_varid(file_.id(), name.c_str(), &varid) == NC_NOERR;
  }

  std::string path_;
  LoadOptions options_;
  size_t nodes_ = 0;  // the nodes' count (read or, arrays only, counted)
  ExodusFile file_;
  CellMesh mesh_;
  std::vector<Block> blocks_;           // the blocks whose elements became cells
  std::vector<size_t> block_index_;     // their 0-based positions in the file
  std::vector<size_t> block_cells_;     // their cell counts
};

bool hdf5_file(const std::string& path) {
  const FileContents head(path, 8);
  return head.bytes() == std::string_view("\x89HDF\r\n\x1a\n", 8);
}

// The mesh a child process read, sent through a pipe: sizes, then bytes.
// With `count_only`, only the size is added up (to count the message
// against the memory limit before it is made).
class MeshWriter {
 public:
  explicit MeshWriter(bool count_only = false) : count_only_(count_only) {}
  std::string bytes;
  uint64_t size = 0;
  void put(const void* p, size_t n) {
    size += n;
    if (!count_only_) bytes.append(static_cast<const char*>(p), n);
  }
  void number(uint64_t v) { put(&v, sizeof v); }
  void text(const std::string& t) {
    number(t.size());
    put(t.data(), t.size());
  }
  template <class T>
  void values(const std::vector<T>& v) {
    number(v.size());
    put(v.data(), v.size() * sizeof(T));
  }
  void arrays(const std::vector<DataArray>& list) {
    number(list.size());
    for (const DataArray& a : list) {
      text(a.name);
      number(uint64_t(a.components));
      values(a.values);
    }
  }
  void mesh(const CellMesh& m) {
    values(m.x), values(m.y), values(m.z);
    values(m.types), values(m.offsets), values(m.connectivity);
    arrays(m.point_data), arrays(m.cell_data);
    values(m.times);
    number(uint64_t(int64_t(m.time_step)));
    number(m.warnings.size());
    for (const std::string& w : m.warnings) text(w);
  }

 private:
  bool count_only_;
};

// Reads what MeshWriter wrote, checking every size against the bytes left
// (a child whose memory a corrupt file damaged may send anything).
class MeshReader {
 public:
  MeshReader(const std::string& path, std::string_view bytes) : path_(path), bytes_(bytes) {}
  uint64_t number() {
    need(sizeof(uint64_t));
    uint64_t v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string text() {
    const uint64_t n = number();
    need(n);
    std::string t(bytes_.substr(pos_, n));
    pos_ += n;
    return t;
  }
  template <class T>
  void values(std::vector<T>& v) {
    const uint64_t n = number();
    if (n > (bytes_.size() - pos_) / sizeof(T)) broken();
    v.resize(n);
    if (n) std::memcpy(v.data(), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  void arrays(std::vector<DataArray>& list) {
    const uint64_t n = number();
    if (n > bytes_.size() - pos_) broken();
    list.resize(n);
    for (DataArray& a : list) {
      a.name = text();
      const uint64_t components = number();
      if (components > 1u << 20) broken();
      a.components = int(components);
      values(a.values);
    }
  }
  CellMesh mesh() {
    CellMesh m;
    values(m.x), values(m.y), values(m.z);
    values(m.types), values(m.offsets), values(m.connectivity);
    arrays(m.point_data), arrays(m.cell_data);
    values(m.times);
    const int64_t step = int64_t(number());
    if (step < -1 || step >= int64_t(m.times.size())) broken();
    m.time_step = int(step);
    const uint64_t warnings = number();
    if (warnings > bytes_.size() - pos_) broken();
    for (uint64_t w = 0; w < warnings; ++w) m.warnings.push_back(text());
    if (pos_ != bytes_.size()) broken();
    return m;
  }

 private:
  [[noreturn]] void broken() const { fail(path_, "the process that read this HDF5 file sent a broken mesh: the file is corrupt"); }
  void need(uint64_t n) const {
    if (n > bytes_.size() - pos_) broken();
  }
  std::string path_;
  std::string_view bytes_;
  size_t pos_ = 0;
};

void write_all(int fd, std::string_view bytes) {
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += size_t(n);
  }
}

CellMesh read_checked(const std::string& path, const LoadOptions& options) {
  check_container(path);
  return ExodusReader(path, options).read();
}

// libhdf5 damages its memory on some corrupt files (fuzzing found bad
// frees and wild reads inside nc_open), and no check before it can rule
// that out. So an HDF5 file is read in a child process, which sends the
// mesh (or its Error) back through a pipe; a child that dies means a
// corrupt file, and whatever the library did to memory dies with it.
CellMesh read_in_a_child(const std::string& path, const LoadOptions& options) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) fail(path, "cannot create a pipe to read the HDF5 file");
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    fail(path, "cannot fork to read the HDF5 file");
  }
  if (child == 0) {
    ::close(pipe_fds[0]);
    // A crash ends the child quietly, whatever handlers the parent set.
    for (const int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, STDERR_FILENO);
    // Every message is its length, then 'M' and the mesh or 'E' and an error.
    auto send = [&](char kind, std::string_view payload) {
      const uint64_t length = payload.size() + 1;
      write_all(pipe_fds[1], std::string_view(reinterpret_cast<const char*>(&length), sizeof length));
      write_all(pipe_fds[1], std::string_view(&kind, 1));
      write_all(pipe_fds[1], payload);
    };
    int code = 0;
    try {
      const CellMesh mesh = read_checked(path, options);
      // The message holds the mesh once more (this process's limit is the
      // read's: it was forked with it).
      MeshWriter size(true);
      size.mesh(mesh);
      memory::charge(path, size.size, "the mesh once more, to send it from the process that read the HDF5 file");
      MeshWriter out;
      out.bytes.reserve(size.size);
      out.mesh(mesh);
      send('M', out.bytes);
    } catch (const Error& e) {
      send('E', e.what());
    } catch (const std::bad_alloc&) {
      send('E', path + ": out of memory while reading (the limit is " + memory::format_bytes(memory::read_bytes_used() + memory::read_bytes_left()) + ")");
    } catch (...) {
      code = 3;
    }
    ::_exit(code);
  }
  ::close(pipe_fds[1]);
  // The message's length first: what it takes here is counted before it is
  // read (and again for the mesh made from it).
  std::string message;
  std::optional<memory::TemporaryCharge> message_room;
  uint64_t length = 0;
  size_t have = 0;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(pipe_fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    size_t at = 0;
    while (have < sizeof length && at < size_t(n)) reinterpret_cast<char*>(&length)[have++] = buffer[at++];
    if (have == sizeof length && !message_room) {
      try {
        message_room.emplace(path, length, "the mesh the process that read the HDF5 file sends");
        message.reserve(length);
      } catch (...) {
        ::close(pipe_fds[0]);  // the child stops on a broken pipe
        ::waitpid(child, nullptr, 0);
        throw;
      }
    }
    message.append(buffer + at, size_t(n) - at);
  }
  ::close(pipe_fds[0]);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0)
    if (errno != EINTR) fail(path, "lost the process that read the HDF5 file");
  // Killed (the system's out-of-memory killer sends SIGKILL): not the file's fault.
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
    fail(path, "the process that read this HDF5 file was killed (signal 9), most likely because the system ran out of "
               "memory (try a lower --max-memory)");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || message.empty() || message.size() != length)
    fail(path, "the HDF5 library failed on this file (" +
                   (WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                        : "exit status " + std::to_string(WEXITSTATUS(status))) +
                   "): it is corrupt");
  if (message[0] == 'E') throw Error(message.substr(1));
  if (message[0] != 'M') fail(path, "the process that read this HDF5 file sent nonsense: the file is corrupt");
  memory::charge(path, message.size(), "the mesh the process that read the HDF5 file sent");
  CellMesh mesh = MeshReader(path, std::string_view(message).substr(1)).mesh();
  mesh.source = path;
  mesh.format = "Exodus II";
  return mesh;
}

CellMesh read_exodus(const std::string& path, const LoadOptions& options, progress::Meter&) {
  const std::lock_guard<std::mutex> lock(exodus_mutex);
  ex_opts(0);  // the library reports failures through return values, not on stderr
  if (hdf5_file(path)) return read_in_a_child(path, options);
  return read_checked(path, options);
}

#else  // built without the Exodus II library (CMakeLists.txt: TETCAST_WITH_EXODUS)

CellMesh read_exodus(const std::string& path, const LoadOptions&, progress::Meter&) {
  throw Error(path + ": an Exodus II file, and this build of tetcast has no Exodus II reader "
              "(built without libexodusii)");
}

#endif

// --- recognising ------------------------------------------------------------------

bool netcdf_or_hdf5(std::string_view head) {
  static constexpr std::string_view kHdf5("\x89HDF\r\n\x1a\n", 8);
  if (head.starts_with(kHdf5)) return true;
  return head.size() >= 4 && head.starts_with("CDF") && (head[3] == 1 || head[3] == 2 || head[3] == 5);
}

io::Match match_exodus(const io::FileProbe& probe) {
  static constexpr std::string_view kExtensions[] = {".e", ".exo", ".ex2", ".exii", ".g", ".gen"};
  const bool ext = std::find(std::begin(kExtensions), std::end(kExtensions), probe.extension) != std::end(kExtensions);
  if (!netcdf_or_hdf5(probe.head)) return ext ? io::kExtensionMatch : io::kNoMatch;
  // Exodus's dimension names are in a classic file's header and near the
  // start of an HDF5 one. A netCDF file without them is claimed weakly, so
  // that it is refused as "netCDF but not Exodus II" unless another reader
  // knows it.
  const bool exodus = probe.head.find("num_nodes") != std::string_view::npos ||
                      probe.head.find("num_el_blk") != std::string_view::npos;
  if (!exodus) return io::kExtensionMatch;
  return ext ? io::kContentAndExtensionMatch : io::kContentMatch;
}

}  // namespace

const io::ReaderEntry io::kExodusReader = {"Exodus II", &match_exodus, &read_exodus};

}  // namespace tetcast
