// VTK XML files: UnstructuredGrid (.vtu), StructuredGrid (.vts),
// RectilinearGrid (.vtr), ImageData (.vti), their parallel forms (.pvtu,
// .pvts, .pvtr, .pvti) and multiblock collections (.vtm, .vtpc), read
// without VTK. The XML structure is parsed with pugixml; the arrays are
// decoded by vtk_xml_arrays.cpp straight into the CellMesh vectors.
//
// Pieces (several <Piece> in one file, the files of a parallel file or of
// a multiblock) are appended and then welded by coordinate, which is how
// they share their interface points: the result is one seamless mesh.
#include <pugixml.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <type_traits>
#include <string>
#include <vector>

#include "io/file_contents.hpp"
#include "io/reader_registry.hpp"
#include "io/vtk_xml_arrays.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

using io::vtkxml::ArrayFormat;
using io::vtkxml::ArrayRef;
using io::vtkxml::Chunk;
using io::vtkxml::Compressor;
using io::vtkxml::FileEncoding;
using io::vtkxml::ScalarType;

constexpr size_t kMaxNesting = 8;  // parallel and multiblock files within each other

// The files being read, outermost first: a file that names one of them
// (itself, or a file that names it) would never end.
using Ancestors = std::vector<std::string>;

std::string str(uint64_t v) { return std::to_string(v); }
std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

// One parsed VTK XML file: its XML tree and how its arrays are encoded.
struct XmlFile {
  // Mapped lazily: a piece's counts are checked against the memory limit
  // before its data is read (then FileContents::prefetch).
  explicit XmlFile(const std::string& p) : path(p), contents(p, FileContents::Lazily{}) {}
  std::string path;
  FileContents contents;
  pugi::xml_document doc;
  pugi::xml_node root;  // <VTKFile>
  std::string type;     // its type attribute
  FileEncoding encoding;
  // The read's progress, counted by arrays (a serial file) or pieces (a
  // parallel or multiblock one); null for the files within those.
  progress::Meter* meter = nullptr;

  [[noreturn]] void fail(const std::string& what) const { throw Error(path + ": " + what); }
};

// Reads the file in ahead of its arrays, except raw appended ones, which
// the decoder reads a slice at a time (FileContents::read_in).
void prefetch(const XmlFile& f) {
  const FileEncoding& e = f.encoding;
  if (!(e.has_appended && !e.appended_base64 && e.compressor == Compressor::none)) f.contents.prefetch();
}

// The XML part of the file ends where appended data starts: raw appended
// bytes are not XML. The tree is parsed from the text before the '_'
// marker, closed by hand, and the rest is kept as the appended data.
void parse_xml(XmlFile& f) {
  const std::string_view bytes = f.contents.bytes();
  const size_t tag = bytes.find("<AppendedData");
  pugi::xml_parse_result result;
  std::string xml;
  if (tag == std::string_view::npos) {
    result = f.doc.load_buffer(bytes.data(), bytes.size(), pugi::parse_default, pugi::encoding_utf8);
  } else {
    const size_t close = bytes.find('>', tag);
    if (close == std::string_view::npos) f.fail("the <AppendedData> tag is not closed (truncated)");
    const size_t marker = bytes.find('_', close);
    if (marker == std::string_view::npos) f.fail("<AppendedData> has no '_' marker before its data (truncated)");
    for (size_t i = close + 1; i < marker; ++i)
      if (!std::isspace(static_cast<unsigned char>(bytes[i]))) f.fail("<AppendedData> does not start with the '_' marker");
    xml.reserve(close + 40);
    xml.append(bytes.substr(0, close + 1));
    if (bytes[close - 1] == '/') f.fail("<AppendedData/> is empty but the '_' marker follows");
    xml += "</AppendedData></VTKFile>";
    result = f.doc.load_buffer(xml.data(), xml.size(), pugi::parse_default, pugi::encoding_utf8);
    f.encoding.has_appended = true;
    f.encoding.appended = bytes.substr(marker + 1);
    f.encoding.file = &f.contents;
  }
  if (!result)
    f.fail(std::string("not well-formed XML (") + result.description() + " at byte " + str(uint64_t(result.offset)) + ")");
  f.root = f.doc.child("VTKFile");
  if (!f.root) f.fail("no <VTKFile> root element");
  f.type = f.root.attribute("type").as_string();
  if (f.type.empty()) f.fail("<VTKFile> has no type attribute");

  const std::string order = f.root.attribute("byte_order").as_string("LittleEndian");
  if (order != "LittleEndian" && order != "BigEndian") f.fail("unknown byte_order " + in_quotes(order));
  f.encoding.big_endian = order == "BigEndian";
  const std::string header = f.root.attribute("header_type").as_string("UInt32");
  if (header != "UInt32" && header != "UInt64") f.fail("unknown header_type " + in_quotes(header));
  f.encoding.header64 = header == "UInt64";
  const std::string compressor = f.root.attribute("compressor").as_string("");
  if (compressor.empty()) f.encoding.compressor = Compressor::none;
  else if (compressor == "vtkZLibDataCompressor") f.encoding.compressor = Compressor::zlib;
  else if (compressor == "vtkLZ4DataCompressor") f.encoding.compressor = Compressor::lz4;
  else if (compressor == "vtkLZMADataCompressor") f.encoding.compressor = Compressor::lzma;
  else f.fail("unknown compressor " + in_quotes(compressor));
  if (f.encoding.has_appended) {
    const pugi::xml_node appended = f.root.child("AppendedData");
    const std::string enc = appended.attribute("encoding").as_string("raw");
    if (enc != "raw" && enc != "base64") f.fail("<AppendedData> has unknown encoding " + in_quotes(enc));
    f.encoding.appended_base64 = enc == "base64";
  }
}

// ---------------------------------------------------------------- attributes

uint64_t count_attribute(const XmlFile& f, pugi::xml_node node, const char* name, const std::string& where) {
  const pugi::xml_attribute a = node.attribute(name);
  if (!a) f.fail(where + " has no " + name);
  const std::string_view s = a.value();
  const char* b = s.data();
  while (*b == ' ') ++b;
  const char* e = s.data() + s.size();
  while (e > b && e[-1] == ' ') --e;
  uint64_t v = 0;
  const auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e || b == e) f.fail(where + ": " + name + "=" + in_quotes(s) + " is not a count");
  return v;
}

template <class T>
std::vector<T> numbers_attribute(const XmlFile& f, pugi::xml_node node, const char* name, size_t n,
                                 const std::string& where) {
  std::vector<T> out;
  const std::string_view s = node.attribute(name).as_string();
  const char* p = s.data();
  const char* end = p + s.size();
  while (true) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (p == end) break;
    T v{};
    const auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc()) f.fail(where + ": " + name + "=" + in_quotes(s) + " is not " + str(n) + " numbers");
    out.push_back(v);
    p = r.ptr;
    if (out.size() > n) break;
  }
  if (out.size() != n) f.fail(where + ": " + name + "=" + in_quotes(s) + " is not " + str(n) + " numbers");
  return out;
}

// ---------------------------------------------------------------- destinations

// Room for n values of an array the file sizes (reserved, not zero-filled
// as resize would: one pass over memory fewer), counted against the read's
// memory limit first (memory::charge): `what` names the file and the array.
template <class T>
void reserve_counted(const std::string& what, std::vector<T>& v, size_t n) {
  memory::charge(what, uint64_t(n) * sizeof(T), std::to_string(n) + " values");
  memory::reserve_huge(v, n);
}

// Appends conv(0) .. conv(n-1) through a small buffer that stays in cache.
template <class T, class Conv>
void append_converted(std::vector<T>& dst, size_t n, Conv&& conv) {
  constexpr size_t kStep = 2048;
  T tmp[kStep];
  for (size_t done = 0; done < n;) {
    const size_t m = std::min(kStep, n - done);
    for (size_t i = 0; i < m; ++i) tmp[i] = conv(done + i);
    dst.insert(dst.end(), tmp, tmp + m);
    done += m;
  }
}

// ---------------------------------------------------------------- arrays

ArrayRef array_ref(const XmlFile& f, pugi::xml_node da, const std::string& what, ScalarType type) {
  ArrayRef a;
  a.what = f.path + ": " + what;
  a.type = type;
  const std::string format = da.attribute("format").as_string("ascii");
  if (format == "ascii") a.format = ArrayFormat::ascii;
  else if (format == "binary") a.format = ArrayFormat::binary;
  else if (format == "appended") a.format = ArrayFormat::appended;
  else f.fail(what + ": unknown format " + in_quotes(format));
  if (a.format == ArrayFormat::appended) {
    a.offset = count_attribute(f, da, "offset", what);
  } else {
    a.text = da.child_value();
  }
  return a;
}

// A structural array (Points, connectivity, ...): numeric or an error.
ArrayRef structural_array(const XmlFile& f, pugi::xml_node da, const std::string& what, int components) {
  const std::string type = da.attribute("type").as_string();
  const auto t = io::vtkxml::parse_scalar_type(type);
  if (!t) f.fail(what + " has type " + in_quotes(type) + "; a numeric type is needed");
  const int nc = da.attribute("NumberOfComponents").as_int(1);
  if (nc != components)
    f.fail(what + " has " + std::to_string(nc) + " components; " + std::to_string(components) + " are needed");
  return array_ref(f, da, what, *t);
}

template <class Store>
void decode_into(const XmlFile& f, const ArrayRef& a, uint64_t expected, const std::function<void()>& sized,
                 Store&& store) {
  io::vtkxml::decode_array(f.encoding, a, expected, sized, [&](const Chunk& c) {
    io::vtkxml::visit_chunk(c, [&](const auto* v, size_t n) { store(c.first, v, n); });
  });
  if (f.meter) f.meter->add(1);
}

// Integer values (ids, offsets, types): whole numbers in [lo, hi].
template <class T>
int64_t checked_integer(const ArrayRef& a, T v, uint64_t index, int64_t lo, int64_t hi) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!(v >= double(lo) && v <= double(hi)) || std::floor(v) != v)
      throw Error(a.what + ": value " + str(index) + " (" + std::to_string(v) + ") is not an integer in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int64_t(v);
  } else if constexpr (std::is_unsigned_v<T>) {
    if (uint64_t(v) > uint64_t(hi))
      throw Error(a.what + ": value " + str(index) + " (" + str(uint64_t(v)) + ") is out of range [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int64_t(v);
  } else {
    if (int64_t(v) < lo || int64_t(v) > hi)
      throw Error(a.what + ": value " + str(index) + " (" + std::to_string(int64_t(v)) + ") is out of range [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int64_t(v);
  }
}

// Interleaved xyz straight into the three coordinate vectors.
void read_points(const XmlFile& f, pugi::xml_node points, uint64_t npoints, const std::string& where, CellMesh& m) {
  const pugi::xml_node da = points.child("DataArray");
  if (!da) f.fail(where + ": <Points> has no DataArray");
  const ArrayRef a = structural_array(f, da, "DataArray " + in_quotes(da.attribute("Name").as_string("Points")) + " of " + where, 3);
  // Chunks need not end on a whole point: a begun point waits in `part`.
  double part[3];
  int have = 0;
  decode_into(
      f, a, 3 * npoints,
      [&] {
        memory::charge(a.what, 24 * npoints, std::to_string(npoints) + " points");
        for (std::vector<double>* v : {&m.x, &m.y, &m.z}) memory::reserve_huge(*v, npoints);
      },
      [&](uint64_t, const auto* v, size_t n) {
        size_t k = 0;
        for (; have != 0 && k < n; ++k) {
          part[have++] = double(v[k]);
          if (have == 3) m.add_point(part[0], part[1], part[2]), have = 0;
        }
        const size_t whole = (n - k) / 3;
        const auto* p = v + k;
        append_converted(m.x, whole, [&](size_t i) { return double(p[3 * i]); });
        append_converted(m.y, whole, [&](size_t i) { return double(p[3 * i + 1]); });
        append_converted(m.z, whole, [&](size_t i) { return double(p[3 * i + 2]); });
        for (k += 3 * whole; k < n; ++k) part[have++] = double(v[k]);
      });
}

// Every DataArray of a PointData or CellData element, as doubles.
void read_data_arrays(const XmlFile& f, pugi::xml_node data, uint64_t tuples, const std::string& where,
                      std::vector<DataArray>& out, CellMesh& m) {
  if (!data) return;
  int index = 0;
  for (pugi::xml_node da : data.children()) {
    // String arrays are <Array> elements; numeric ones <DataArray>.
    const bool string_array = std::strcmp(da.name(), "Array") == 0;
    if (!string_array && std::strcmp(da.name(), "DataArray") != 0) continue;
    const std::string name = da.attribute("Name").as_string(("array " + std::to_string(index)).c_str());
    ++index;
    const std::string what = "DataArray " + in_quotes(name) + " of " + where;
    const std::string type = da.attribute("type").as_string();
    const auto t = io::vtkxml::parse_scalar_type(type);
    if (!t || string_array) {
      m.warnings.push_back(f.path + ": " + what + " has type " + in_quotes(type) + " (not numbers); skipped");
      continue;
    }
    const int64_t nc = da.attribute("NumberOfComponents").as_llong(1);
    if (nc < 1 || nc > 1 << 16) f.fail(what + ": NumberOfComponents=" + std::to_string(nc) + " is not a component count");
    if (tuples > (uint64_t(1) << 48) / uint64_t(nc)) f.fail(what + ": too many values");
    DataArray arr;
    arr.name = name;
    arr.components = int(nc);
    const ArrayRef a = array_ref(f, da, what, *t);
    try {
      decode_into(f, a, tuples * uint64_t(nc), [&] {
                    memory::charge(a.what, tuples * uint64_t(nc) * sizeof(double),
                                   std::to_string(tuples) + " tuples of " + std::to_string(nc) + " components");
                    memory::reserve_huge(arr.values, tuples * uint64_t(nc));
                  },
                  [&](uint64_t, const auto* v, size_t n) {
                    append_converted(arr.values, n, [&](size_t k) { return double(v[k]); });
                  });
    } catch (const io::vtkxml::NonNumericText& e) {
      m.warnings.push_back(std::string(e.what()) + "; the array is skipped");
      continue;
    }
    out.push_back(std::move(arr));
  }
}

// The Scalars= attribute names the active scalars; VTK's own bookkeeping
// arrays (vtkGhostType, vtkOriginalIds, ...) are never made the default.
void take_active_scalars(pugi::xml_node data, const std::vector<DataArray>& arrays, CellMesh& m) {
  if (!m.active_scalars.empty() || !data) return;
  const std::string name = data.attribute("Scalars").as_string();
  if (name.empty() || name.starts_with("vtk")) return;
  for (const DataArray& a : arrays)
    if (a.name == name) m.active_scalars = name;
}

// What a PointData or CellData element's numeric arrays take as doubles,
// by their declared component counts (saturating: counts are the file's).
uint64_t declared_bytes(pugi::xml_node data, uint64_t tuples) {
  uint64_t total = 0;
  for (pugi::xml_node da : data.children("DataArray")) {
    if (!io::vtkxml::parse_scalar_type(da.attribute("type").as_string())) continue;
    const uint64_t nc = uint64_t(std::clamp<long long>(da.attribute("NumberOfComponents").as_llong(1), 1, 1 << 16));
    const uint64_t bytes = tuples > (UINT64_MAX / 8) / nc ? UINT64_MAX : tuples * nc * 8;
    total = bytes > UINT64_MAX - total ? UINT64_MAX : total + bytes;
  }
  return total;
}

void read_piece_data(const XmlFile& f, pugi::xml_node piece, uint64_t npoints, uint64_t ncells,
                     const std::string& where, CellMesh& m) {
  // All arrays together first, from their declarations, so that a file whose
  // arrays do not fit is refused before any of them is decoded. (Each is
  // counted again as it is allocated.)
  const pugi::xml_node pd = piece.child("PointData"), cd = piece.child("CellData");
  const uint64_t declared = declared_bytes(pd, npoints);
  const uint64_t all = declared > UINT64_MAX - declared_bytes(cd, ncells) ? UINT64_MAX : declared + declared_bytes(cd, ncells);
  memory::check_room(f.path + ": " + where, all, "its point and cell arrays as declared");
  read_data_arrays(f, piece.child("PointData"), npoints, where, m.point_data, m);
  read_data_arrays(f, piece.child("CellData"), ncells, where, m.cell_data, m);
  take_active_scalars(piece.child("PointData"), m.point_data, m);
  take_active_scalars(piece.child("CellData"), m.cell_data, m);
}

pugi::xml_node named_array(pugi::xml_node parent, const char* name) {
  return parent.find_child_by_attribute("DataArray", "Name", name);
}

// ---------------------------------------------------------------- unstructured

// VTK's polyhedra: faceoffsets[c] is the end of cell c's entry in faces
// (-1 for other cells); an entry is nfaces, then per face its point count
// and ids. CellMesh keeps the same per-face layout without the nfaces.
void read_polyhedra(const XmlFile& f, pugi::xml_node cells, uint64_t npoints, const std::string& where, CellMesh& m) {
  const pugi::xml_node fo_node = named_array(cells, "faceoffsets");
  const pugi::xml_node faces_node = named_array(cells, "faces");
  if (!fo_node && !faces_node) return;
  if (!fo_node || !faces_node) f.fail(where + ": <Cells> has " + (fo_node ? "faceoffsets but no faces" : "faces but no faceoffsets"));
  const size_t ncells = m.types.size();
  const ArrayRef fa = structural_array(f, fo_node, "DataArray \"faceoffsets\" of " + where, 1);
  std::vector<int64_t> ends;
  decode_into(f, fa, ncells, [&] { memory::charge(fa.what, 8 * ncells, "the face offsets"); ends.resize(ncells); }, [&](uint64_t first, const auto* v, size_t n) {
    for (size_t k = 0; k < n; ++k) ends[first + k] = checked_integer(fa, v[k], first + k, -1, int64_t(1) << 48);
  });
  int64_t total = 0;
  for (size_t c = 0; c < ncells; ++c) {
    if (ends[c] < 0) continue;
    if (ends[c] < total) f.fail(where + ": faceoffsets decrease at cell " + str(c));
    total = ends[c];
  }
  const ArrayRef aa = structural_array(f, faces_node, "DataArray \"faces\" of " + where, 1);
  std::vector<int64_t> stream;
  decode_into(f, aa, uint64_t(total), [&] { memory::charge(aa.what, 8 * uint64_t(total), "the face stream"); stream.resize(size_t(total)); }, [&](uint64_t first, const auto* v, size_t n) {
    for (size_t k = 0; k < n; ++k) stream[first + k] = checked_integer(aa, v[k], first + k, 0, int64_t(UINT32_MAX));
  });
  m.face_offsets.assign(1, 0);
  int64_t begin = 0;
  for (size_t c = 0; c < ncells; ++c) {
    if (ends[c] >= 0) {
      if (m.types[c] != kPolyhedron) f.fail(where + ": cell " + str(c) + " has faces but is not a polyhedron (type " + str(m.types[c]) + ")");
      const int64_t end = ends[c];
      int64_t k = begin;
      if (k >= end) f.fail(where + ": polyhedron " + str(c) + " has an empty faces entry");
      const int64_t nfaces = stream[size_t(k++)];
      for (int64_t face = 0; face < nfaces; ++face) {
        if (k >= end) f.fail(where + ": polyhedron " + str(c) + " claims " + str(uint64_t(nfaces)) + " faces; its faces entry ends after " + str(uint64_t(face)));
        const int64_t count = stream[size_t(k)];
        if (count > end - k - 1) f.fail(where + ": polyhedron " + str(c) + ", face " + str(uint64_t(face)) + " claims " + str(uint64_t(count)) + " points, more than its entry holds");
        m.face_stream.push_back(uint32_t(count));
        for (int64_t i = 1; i <= count; ++i) {
          const int64_t id = stream[size_t(k + i)];
          if (uint64_t(id) >= npoints) f.fail(where + ": polyhedron " + str(c) + " has face point id " + str(uint64_t(id)) + " but there are " + str(npoints) + " points (out of range)");
          m.face_stream.push_back(uint32_t(id));
        }
        k += count + 1;
      }
      if (k != end) f.fail(where + ": polyhedron " + str(c) + "'s faces entry has " + str(uint64_t(end - k)) + " values more than its faces");
      begin = end;
    } else if (m.types[c] == kPolyhedron) {
      f.fail(where + ": polyhedron " + str(c) + " has no faces (faceoffsets is -1)");
    }
    m.face_offsets.push_back(m.face_stream.size());
  }
}

void read_cells_element(const XmlFile& f, pugi::xml_node cells, uint64_t npoints, uint64_t ncells,
                        const std::string& where, CellMesh& m) {
  if (!cells) {
    if (ncells > 0) f.fail(where + " has NumberOfCells=" + str(ncells) + " but no <Cells>");
    return;
  }
  const pugi::xml_node off_node = named_array(cells, "offsets");
  const pugi::xml_node conn_node = named_array(cells, "connectivity");
  const pugi::xml_node types_node = named_array(cells, "types");
  if (!off_node || !conn_node || !types_node)
    f.fail(where + ": <Cells> needs DataArrays named connectivity, offsets and types");

  const ArrayRef oa = structural_array(f, off_node, "DataArray \"offsets\" of " + where, 1);
  decode_into(f, oa, ncells, [&] { reserve_counted(oa.what, m.offsets, ncells + 1); }, [&](uint64_t first, const auto* v, size_t n) {
    append_converted(m.offsets, n, [&](size_t k) {
      return uint64_t(checked_integer(oa, v[k], first + k, 0, int64_t(1) << 48));
    });
  });
  for (size_t c = 0; c < ncells; ++c)
    if (m.offsets[c + 1] < m.offsets[c]) f.fail(where + ": offsets decrease at cell " + str(c));

  const ArrayRef ta = structural_array(f, types_node, "DataArray \"types\" of " + where, 1);
  decode_into(f, ta, ncells, [&] { reserve_counted(ta.what, m.types, ncells); }, [&](uint64_t first, const auto* v, size_t n) {
    append_converted(m.types, n, [&](size_t k) {
      const int64_t t = checked_integer(ta, v[k], first + k, 0, 255);
      if (cell_dimension(int(t)) < 0)
        f.fail(where + ": cell " + str(first + k) + " has unknown cell type " + std::to_string(t));
      return uint8_t(t);
    });
  });

  const ArrayRef ca = structural_array(f, conn_node, "DataArray \"connectivity\" of " + where, 1);
  const uint64_t nconn = m.offsets.back();
  if (npoints == 0 && nconn > 0) f.fail(where + ": the cells name points, but there are none");
  const int64_t max_id = int64_t(npoints) - 1;
  decode_into(f, ca, nconn, [&] { reserve_counted(ca.what, m.connectivity, nconn); }, [&](uint64_t first, const auto* v, size_t n) {
    using T = std::decay_t<decltype(v[0])>;
    if constexpr (std::is_floating_point_v<T>) {
      append_converted(m.connectivity, n, [&](size_t k) { return uint32_t(checked_integer(ca, v[k], first + k, 0, max_id)); });
    } else {
      // Checked for the whole chunk at once (negative ids wrap to huge
      // unsigned values), so the loops stay free of branches.
      bool bad = false;
      for (size_t k = 0; k < n; ++k) bad |= uint64_t(v[k]) > uint64_t(max_id);
      if (bad)
        for (size_t k = 0; k < n; ++k)
          if (uint64_t(v[k]) > uint64_t(max_id))
            f.fail(ca.what.substr(f.path.size() + 2) + ": point id " +
                   (std::is_signed_v<T> ? std::to_string(int64_t(v[k])) : str(uint64_t(v[k]))) + " at " + str(first + k) +
                   " is out of range (there are " + str(npoints) + " points)");
      append_converted(m.connectivity, n, [&](size_t k) { return uint32_t(v[k]); });
    }
  });
  read_polyhedra(f, cells, npoints, where, m);
}

CellMesh read_unstructured_piece(const XmlFile& f, pugi::xml_node piece, const std::string& where) {
  CellMesh m;
  m.source = f.path;
  const uint64_t npoints = count_attribute(f, piece, "NumberOfPoints", where);
  const uint64_t ncells = count_attribute(f, piece, "NumberOfCells", where);
  if (npoints > std::numeric_limits<uint32_t>::max()) f.fail(where + ": NumberOfPoints=" + str(npoints) + " is more than 2^32-1");
  memory::check_file(f.path, npoints, ncells, 0);
  prefetch(f);
  if (npoints > 0) {
    const pugi::xml_node points = piece.child("Points");
    if (!points) f.fail(where + " has NumberOfPoints=" + str(npoints) + " but no <Points>");
    read_points(f, points, npoints, where, m);
  }
  read_cells_element(f, piece.child("Cells"), npoints, ncells, where, m);
  read_piece_data(f, piece, npoints, ncells, where, m);
  return m;
}

// ---------------------------------------------------------------- structured

struct Extent {
  std::array<int64_t, 6> e;
  int64_t dim(int a) const { return e[2 * a + 1] - e[2 * a] + 1; }
  bool inside(const Extent& whole) const {
    for (int a = 0; a < 3; ++a)
      if (e[2 * a] < whole.e[2 * a] || e[2 * a + 1] > whole.e[2 * a + 1]) return false;
    return true;
  }
  std::string text() const {
    std::string s;
    for (int i = 0; i < 6; ++i) s += (i ? " " : "") + std::to_string(e[i]);
    return s;
  }
};

Extent read_extent(const XmlFile& f, pugi::xml_node node, const char* name, const std::string& where) {
  if (!node.attribute(name)) f.fail(where + " has no " + name);
  const auto v = numbers_attribute<int64_t>(f, node, name, 6, where);
  Extent x;
  std::copy(v.begin(), v.end(), x.e.begin());
  for (int a = 0; a < 3; ++a)
    if (x.dim(a) < 1 || x.dim(a) > (int64_t(1) << 31) - 1)
      f.fail(where + ": " + name + "=\"" + x.text() + "\" is not a valid extent");
  return x;
}

uint64_t extent_points(const XmlFile& f, const Extent& x, const std::string& where) {
  const uint64_t n = uint64_t(x.dim(0)) * uint64_t(x.dim(1)) * uint64_t(x.dim(2));
  if (n > std::numeric_limits<uint32_t>::max()) f.fail(where + ": the extent " + x.text() + " has more than 2^32-1 points");
  return n;
}

// VTK's cell count of a structured block: dimensions of one point have no cells along them.
uint64_t extent_cells(const Extent& x) {
  uint64_t n = 1;
  for (int a = 0; a < 3; ++a) n *= uint64_t(std::max<int64_t>(x.dim(a) - 1, 1));
  return n;
}

void read_rectilinear_points(const XmlFile& f, pugi::xml_node piece, const Extent& x, const std::string& where, CellMesh& m) {
  const pugi::xml_node coords = piece.child("Coordinates");
  if (!coords) f.fail(where + " has no <Coordinates>");
  std::vector<double> axis[3];
  int a = 0;
  for (pugi::xml_node da : coords.children("DataArray")) {
    if (a == 3) break;
    const ArrayRef r = structural_array(f, da, "DataArray " + in_quotes(da.attribute("Name").as_string("coordinates")) + " of " + where, 1);
    const uint64_t n = uint64_t(x.dim(a));
    std::vector<double>& out = axis[a];
    decode_into(f, r, n, [&] { memory::charge(r.what, 8 * n, "the coordinates"); memory::resize_huge(out, n); }, [&](uint64_t first, const auto* v, size_t k) {
      for (size_t i = 0; i < k; ++i) out[first + i] = double(v[i]);
    });
    ++a;
  }
  if (a != 3) f.fail(where + ": <Coordinates> needs 3 DataArrays, it has " + std::to_string(a));
  const size_t ni = axis[0].size(), nj = axis[1].size(), nk = axis[2].size();
  memory::charge(f.path + ": " + where, 24 * uint64_t(ni * nj * nk), "the points of the grid");
  for (std::vector<double>* v : {&m.x, &m.y, &m.z}) memory::resize_huge(*v, ni * nj * nk);
  size_t p = 0;
  for (size_t k = 0; k < nk; ++k)
    for (size_t j = 0; j < nj; ++j)
      for (size_t i = 0; i < ni; ++i, ++p) m.x[p] = axis[0][i], m.y[p] = axis[1][j], m.z[p] = axis[2][k];
}

void image_points(const XmlFile& f, pugi::xml_node grid, const Extent& x, const std::string& where, CellMesh& m) {
  std::vector<double> origin{0, 0, 0}, spacing{1, 1, 1}, dir{1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (grid.attribute("Origin")) origin = numbers_attribute<double>(f, grid, "Origin", 3, where);
  if (grid.attribute("Spacing")) spacing = numbers_attribute<double>(f, grid, "Spacing", 3, where);
  if (grid.attribute("Direction")) dir = numbers_attribute<double>(f, grid, "Direction", 9, where);
  const size_t n = size_t(x.dim(0)) * size_t(x.dim(1)) * size_t(x.dim(2));
  memory::charge(f.path + ": " + where, 24 * uint64_t(n), "the points of the image");
  for (std::vector<double>* v : {&m.x, &m.y, &m.z}) memory::resize_huge(*v, n);
  size_t p = 0;
  for (int64_t k = x.e[4]; k <= x.e[5]; ++k)
    for (int64_t j = x.e[2]; j <= x.e[3]; ++j)
      for (int64_t i = x.e[0]; i <= x.e[1]; ++i, ++p) {
        // Direction is row-major: world = origin + D * (index * spacing).
        const double u = double(i) * spacing[0], v = double(j) * spacing[1], w = double(k) * spacing[2];
        m.x[p] = origin[0] + dir[0] * u + dir[1] * v + dir[2] * w;
        m.y[p] = origin[1] + dir[3] * u + dir[4] * v + dir[5] * w;
        m.z[p] = origin[2] + dir[6] * u + dir[7] * v + dir[8] * w;
      }
}

CellMesh read_structured_piece(const XmlFile& f, pugi::xml_node grid, pugi::xml_node piece, const std::string& where) {
  CellMesh m;
  m.source = f.path;
  const Extent x = read_extent(f, piece, "Extent", where);
  const uint64_t npoints = extent_points(f, x, where);
  memory::check_grid(f.path, npoints, extent_cells(x));
  prefetch(f);
  // The arrays first: their sizes are checked against the file's bytes, so
  // they vouch for an extent that image and rectilinear points (made here,
  // not read) would otherwise take on trust.
  read_piece_data(f, piece, npoints, extent_cells(x), where, m);
  if (f.type == "StructuredGrid") {
    const pugi::xml_node points = piece.child("Points");
    if (!points) f.fail(where + " has no <Points>");
    read_points(f, points, npoints, where, m);
  } else {
    constexpr uint64_t kUnbackedPoints = uint64_t(1) << 24;
    if (npoints > kUnbackedPoints && m.point_data.empty() && m.cell_data.empty())
      f.fail(where + ": the extent " + x.text() + " has " + str(npoints) + " points but the piece has no arrays (refused: more than " +
             str(kUnbackedPoints) + " points with no data)");
    if (f.type == "RectilinearGrid") read_rectilinear_points(f, piece, x, where, m);
    else image_points(f, grid, x, where, m);
  }
  m.structured_dims = {int(x.dim(0)), int(x.dim(1)), int(x.dim(2))};
  if (m.cell_count() != extent_cells(x)) {
    // A flat grid (one layer of points) has quads, not hexahedra.
    m.warnings.push_back(f.path + ": " + where + " is a flat grid (extent " + x.text() + ") with no 3D cells; its cell data is dropped");
    m.cell_data.clear();
  }
  return m;
}

// ---------------------------------------------------------------- whole files

const char* kind_extension(const std::string& type) {
  if (type == "UnstructuredGrid") return ".vtu";
  if (type == "StructuredGrid") return ".vts";
  if (type == "RectilinearGrid") return ".vtr";
  if (type == "ImageData") return ".vti";
  if (type == "PUnstructuredGrid") return ".pvtu";
  if (type == "PStructuredGrid") return ".pvts";
  if (type == "PRectilinearGrid") return ".pvtr";
  if (type == "PImageData") return ".pvti";
  if (type == "vtkMultiBlockDataSet") return ".vtm";
  return nullptr;
}

// Pieces must be plain files: a device or a pipe named by a piece could
// block or never end.
void check_regular_file(const std::string& path) { require_regular_file(path); }

bool is_serial_grid(const std::string& t) {
  return t == "UnstructuredGrid" || t == "StructuredGrid" || t == "RectilinearGrid" || t == "ImageData";
}

// Several pieces become one mesh: appended, then welded where they share
// points (by bit-identical coordinates).
CellMesh merge_pieces(std::vector<CellMesh>&& pieces, const std::string& path) {
  if (pieces.size() == 1) return std::move(pieces[0]);
  CellMesh m;
  m.source = path;
  for (CellMesh& p : pieces) append_piece(m, std::move(p));
  weld_points(m);
  return m;
}

CellMesh read_any(const std::string& path, Ancestors& ancestors, progress::Meter* meter = nullptr);

// The <DataArray>s below `node`: what a serial file's progress counts.
uint64_t count_data_arrays(pugi::xml_node node) {
  uint64_t n = 0;
  for (pugi::xml_node child : node.children()) n += std::strcmp(child.name(), "DataArray") == 0 ? 1 : count_data_arrays(child);
  return n;
}

CellMesh read_serial(XmlFile& f) {
  const pugi::xml_node grid = f.root.child(f.type.c_str());
  if (!grid) f.fail("<VTKFile type=\"" + f.type + "\"> has no <" + f.type + "> element");
  std::vector<CellMesh> pieces;
  int index = 0;
  if (f.meter) f.meter->phase(0, 1, count_data_arrays(grid));
  for (pugi::xml_node piece : grid.children("Piece")) {
    const std::string where = "Piece " + std::to_string(index++);
    if (f.type == "UnstructuredGrid") pieces.push_back(read_unstructured_piece(f, piece, where));
    else pieces.push_back(read_structured_piece(f, grid, piece, where));
  }
  if (pieces.empty()) f.fail("<" + f.type + "> has no <Piece>");
  return merge_pieces(std::move(pieces), f.path);
}

std::filesystem::path beside(const std::string& path, const std::string& relative) {
  const std::filesystem::path rel(relative);
  if (rel.is_absolute()) return rel;
  return std::filesystem::path(path).parent_path() / rel;
}

// A piece file of a parallel or multiblock file; errors name both files.
CellMesh read_piece_file(const XmlFile& f, const std::string& where, const std::string& file, Ancestors& ancestors) {
  const std::string piece_path = beside(f.path, file).string();
  try {
    return read_any(piece_path, ancestors);
  } catch (const Error& e) {
    throw Error(f.path + ": " + where + " (" + file + "): " + e.what());
  }
}

CellMesh read_parallel(XmlFile& f) {
  const std::string serial = f.type.substr(1);
  const pugi::xml_node grid = f.root.child(f.type.c_str());
  if (!grid) f.fail("<VTKFile type=\"" + f.type + "\"> has no <" + f.type + "> element");
  const bool structured = serial != "UnstructuredGrid";
  Extent whole{};
  if (structured) whole = read_extent(f, grid, "WholeExtent", "<" + f.type + ">");
  std::vector<CellMesh> pieces;
  int index = 0;
  if (f.meter) f.meter->phase(0, 1, uint64_t(std::distance(grid.children("Piece").begin(), grid.children("Piece").end())));
  for (pugi::xml_node piece : grid.children("Piece")) {
    const std::string where = "Piece " + std::to_string(index++);
    const std::string source = piece.attribute("Source").as_string();
    if (source.empty()) f.fail(where + " has no Source");
    const std::string piece_path = beside(f.path, source).string();
    std::unique_ptr<XmlFile> pf;
    try {
      check_regular_file(piece_path);
      pf = std::make_unique<XmlFile>(piece_path);
      parse_xml(*pf);
    } catch (const Error& e) {
      f.fail(where + " (Source=" + in_quotes(source) + ") cannot be read: " + e.what());
    }
    if (pf->type != serial)
      f.fail(where + " (" + source + ") is a VTK XML " + pf->type + ", not the " + serial + " this " + f.type + " needs (the piece does not fit)");
    if (structured) {
      const Extent declared = read_extent(f, piece, "Extent", where);
      if (!declared.inside(whole))
        f.fail(where + " (" + source + "): its extent " + declared.text() + " is outside the WholeExtent " + whole.text() + " (the piece does not fit)");
      const pugi::xml_node pg = pf->root.child(serial.c_str());
      const pugi::xml_node pp = pg.child("Piece");
      if (pp) {
        const Extent actual = read_extent(*pf, pp, "Extent", "Piece 0");
        if (actual.e != declared.e)
          f.fail(where + " (" + source + "): the file's extent " + actual.text() + " is not the " + declared.text() + " declared here (the piece does not fit)");
      }
    }
    try {
      pieces.push_back(read_serial(*pf));
    } catch (const Error& e) {
      throw Error(f.path + ": " + where + ": " + e.what());
    }
    if (f.meter) f.meter->add(1);
  }
  if (pieces.empty()) f.fail("<" + f.type + "> has no <Piece>");
  CellMesh m;
  m.source = f.path;
  for (CellMesh& p : pieces) append_piece(m, std::move(p));
  weld_points(m);
  if (structured && m.x.size() != extent_points(f, whole, "WholeExtent"))
    m.warnings.push_back(f.path + ": the pieces have " + str(m.x.size()) + " points after welding; the WholeExtent " +
                         whole.text() + " has " + str(extent_points(f, whole, "WholeExtent")) + " (pieces missing or overlapping)");
  return m;
}

// Every DataSet with a file in a multiblock tree (nested Blocks, Pieces).
void collect_datasets(const XmlFile& f, pugi::xml_node node, std::vector<std::string>& files, int level = 0) {
  if (level > 64) f.fail("blocks nested more than 64 deep");
  for (pugi::xml_node child : node.children()) {
    if (std::strcmp(child.name(), "DataSet") == 0) {
      const std::string file = child.attribute("file").as_string();
      if (!file.empty()) files.push_back(file);
    } else {
      collect_datasets(f, child, files, level + 1);
    }
  }
}

CellMesh read_multiblock(XmlFile& f, Ancestors& ancestors) {
  std::vector<std::string> files;
  collect_datasets(f, f.root, files);
  CellMesh m;
  m.source = f.path;
  if (f.meter) f.meter->phase(0, 1, files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string where = "DataSet " + str(i);
    if (f.meter && i) f.meter->add(1);
    CellMesh piece;
    try {
      piece = read_piece_file(f, where, files[i], ancestors);
    } catch (const Error& e) {
      // Surface-only datasets have nothing to render; they are left out.
      if (std::string_view(e.what()).find("has no 3D cells") == std::string_view::npos) throw;
      m.warnings.push_back(e.what() + std::string("; left out"));
      continue;
    }
    append_piece(m, std::move(piece));
  }
  weld_points(m);
  return m;
}

CellMesh read_any(const std::string& path, Ancestors& ancestors, progress::Meter* meter) {
  std::error_code ec;
  std::string key = std::filesystem::weakly_canonical(path, ec).string();
  if (ec) key = path;
  if (std::find(ancestors.begin(), ancestors.end(), key) != ancestors.end())
    throw Error(path + ": the file names itself (directly or through other files)");
  if (ancestors.size() >= kMaxNesting)
    throw Error(path + ": parallel or multiblock files nested more than " + std::to_string(kMaxNesting) + " deep");
  if (!ancestors.empty()) check_regular_file(path);
  ancestors.push_back(key);
  struct Pop {
    Ancestors& a;
    ~Pop() { a.pop_back(); }
  } pop{ancestors};
  XmlFile f(path);
  f.meter = meter;
  parse_xml(f);
  CellMesh m;
  if (is_serial_grid(f.type)) m = read_serial(f);
  else if (f.type.size() > 1 && f.type[0] == 'P' && is_serial_grid(f.type.substr(1))) m = read_parallel(f);
  else if (f.type == "vtkMultiBlockDataSet" || f.type == "vtkMultiPieceDataSet" ||
           f.type == "vtkPartitionedDataSet" || f.type == "vtkPartitionedDataSetCollection")
    m = read_multiblock(f, ancestors);
  else if (f.type == "PolyData" || f.type == "PPolyData")
    f.fail("VTK XML " + f.type + " has no 3D cells (it holds surfaces, lines and points); tetcast renders volumes");
  else
    f.fail("VTK XML " + f.type + " is not a mesh kind tetcast reads (UnstructuredGrid, StructuredGrid, "
           "RectilinearGrid, ImageData, their parallel forms, multiblock)");
  m.source = path;
  const char* ext = kind_extension(f.type);
  m.format = "VTK XML " + f.type + (ext ? std::string(" (") + ext + ")" : std::string());
  return m;
}

io::Match match_vtk_xml(const io::FileProbe& probe) {
  static constexpr std::string_view kExtensions[] = {".vtu", ".vts", ".vtr", ".vti", ".pvtu", ".pvts",
                                                     ".pvtr", ".pvti", ".vtm", ".vtp", ".pvtp", ".vtpc", ".vtpd"};
  const bool ext = std::find(std::begin(kExtensions), std::end(kExtensions), probe.extension) != std::end(kExtensions);
  // The root element comes after an optional declaration and comments.
  size_t start = 0;
  const std::string_view h = probe.head;
  if (h.starts_with("\xEF\xBB\xBF")) start = 3;
  while (start < h.size() && std::isspace(static_cast<unsigned char>(h[start]))) ++start;
  const bool content = h.substr(start, 1) == "<" && h.find("<VTKFile", start) != std::string_view::npos;
  if (content) return ext ? io::kContentAndExtensionMatch : io::kContentMatch;
  return ext ? io::kExtensionMatch : io::kNoMatch;
}

CellMesh read_vtk_xml(const std::string& path, const LoadOptions&, progress::Meter& meter) {
  Ancestors ancestors;
  return read_any(path, ancestors, &meter);
}

}  // namespace

const io::ReaderEntry io::kVtkXmlReader = {"VTK XML", &match_vtk_xml, &read_vtk_xml};

}  // namespace tetcast
