// Binary legacy VTK writer: the points, the tets and the rendered array
// (point data, or cell data when it is rendered exactly), all as written in
// memory (doubles, so they read back bit for bit). The file is written under
// a temporary name beside the target and renamed, so readers never see half
// a file.
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>

#include <unistd.h>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// Buffered big-endian output to a FILE; remembers the first failure so the
// caller can check once at the end.
class BigEndianWriter {
 public:
  explicit BigEndianWriter(std::FILE* file) : file_(file) {}

  void text(std::string_view s) { append(s.data(), s.size()); }

  void int32(int32_t v) { put(static_cast<uint32_t>(v), 4); }

  void float64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    put(bits, 8);
  }

  // Flushes everything; false if any write failed.
  bool finish() {
    flush();
    return ok_ && std::fflush(file_) == 0;
  }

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
    if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) ok_ = false;
    buffer_.clear();
  }

  static constexpr size_t kChunk = 1 << 20;
  std::FILE* file_;
  std::string buffer_;
  bool ok_ = true;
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
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (!file) throw Error(path + ": cannot write: " + std::strerror(errno));
  bool written = false;
  int write_errno = 0;
  try {
    BigEndianWriter out(file);
    write_body(mesh, out);
    written = out.finish();
    write_errno = errno;
  } catch (...) {
    std::fclose(file);
    std::remove(temp.c_str());
    throw;
  }
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) {
    std::remove(temp.c_str());
    throw Error(path + ": cannot write: " + std::strerror(written ? errno : write_errno));
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int rename_errno = errno;
    std::remove(temp.c_str());
    throw Error(path + ": cannot write: " + std::strerror(rename_errno));
  }
}

}  // namespace tetcast
