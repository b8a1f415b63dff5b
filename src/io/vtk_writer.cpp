// Binary legacy VTK writer: the points, the tets and the rendered array
// (point data, or cell data when it is rendered exactly), all as written in
// memory (doubles, so they read back bit for bit). The file is written
// through OutputFile, so readers never see half a file.
#include <cctype>
#include <cstring>
#include <limits>
#include <string_view>

#include "io/output_file.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// Buffered big-endian output to an OutputFile (which throws on a failed
// write).
class BigEndianWriter {
 public:
  explicit BigEndianWriter(OutputFile& file) : file_(file) {}

  void text(std::string_view s) { append(s.data(), s.size()); }

  void int32(int32_t v) { put(static_cast<uint32_t>(v), 4); }

  void float64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    put(bits, 8);
  }

  void finish() { flush(); }

 private:
  void put(uint64_t v, int bytes) {
    char b[8];
    for (int i = 0; i < bytes; ++i) b[i] = static_cast<char>(v >> (8 * (bytes - 1 - i)));
    append(b, static_cast<size_t>(bytes));
  }

  void append(const char* p, size_t n) {
    if (buffer_.size() + n > kChunk) flush();
    buffer_.append(p, n);
  }

  void flush() {
    file_.write(buffer_);
    buffer_.clear();
  }

  static constexpr size_t kChunk = 1 << 20;
  OutputFile& file_;
  std::string buffer_;
};

// A scalar name is one word in the file format.
std::string format_name(const std::string& name) {
  if (name.empty()) return "scalar";
  std::string out = name;
  for (char& c : out)
    if (std::isspace(static_cast<unsigned char>(c)) || !std::isprint(static_cast<unsigned char>(c))) c = '_';
  return out;
}

void write_body(const TetMesh& mesh, BigEndianWriter& out) {
  const size_t n = mesh.point_count();
  const size_t cells = mesh.tet_count();
  out.text("# vtk DataFile Version 3.0\ntetcast mesh (" + format_name(mesh.scalar_name) +
           ")\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  out.text("POINTS " + std::to_string(n) + " double\n");
  for (size_t i = 0; i < n; ++i) {
    out.float64(mesh.x[i]);
    out.float64(mesh.y[i]);
    out.float64(mesh.z[i]);
  }
  out.text("\nCELLS " + std::to_string(cells) + " " + std::to_string(5 * cells) + "\n");
  for (size_t t = 0; t < cells; ++t) {
    out.int32(4);
    for (int c = 0; c < 4; ++c) out.int32(static_cast<int32_t>(mesh.tets[4 * t + c]));
  }
  out.text("\nCELL_TYPES " + std::to_string(cells) + "\n");
  for (size_t t = 0; t < cells; ++t) out.int32(10);
  if (!mesh.cell_scalar.empty()) {
    // Cell data rendered exactly: the value of every tet, as cell data, so
    // that the file reads back to the same per-tet values. The point values
    // (their average, unused by an exact render) are not written: a point
    // array beside it would be chosen first when the file is read back.
    out.text("\nCELL_DATA " + std::to_string(cells) + "\nSCALARS " + format_name(mesh.scalar_name) +
             " double 1\nLOOKUP_TABLE default\n");
    for (size_t t = 0; t < cells; ++t) out.float64(mesh.cell_scalar[t]);
  } else {
    out.text("\nPOINT_DATA " + std::to_string(n) + "\nSCALARS " + format_name(mesh.scalar_name) +
             " double 1\nLOOKUP_TABLE default\n");
    for (size_t i = 0; i < n; ++i) out.float64(mesh.scalar[i]);
  }
  out.text("\n");
}

}  // namespace

void write_vtk(const TetMesh& mesh, const std::string& path) {
  validate_mesh(mesh);
  // The legacy format stores indices and the cell list size as int32.
  if (5 * mesh.tet_count() > size_t(std::numeric_limits<int32_t>::max()) ||
      mesh.point_count() > size_t(std::numeric_limits<int32_t>::max()))
    throw Error(path + ": cannot write: the mesh is too large for the legacy VTK format");
  OutputFile file(path);
  BigEndianWriter out(file);
  write_body(mesh, out);
  out.finish();
  file.commit();
}

}  // namespace tetcast
