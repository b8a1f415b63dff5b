// Reading speed of the VTK XML reader on a big unstructured grid: 172^3
// (5.09 M) hexahedra of a slightly warped block, VTK's default Int64 ids,
// Float32 points and one Float32 point array, written here as .vtu with
// appended raw data and with zlib blocks (32 KiB, VTK's block header),
// then read with read_cells (wall time: blocks decompress in parallel).
// Counters: MB/s of file, M cells/s, and the
// peak resident memory the read added next to the size of the mesh it made.
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "tetcast/io.hpp"

namespace tetcast::bench {
namespace {

constexpr int kCellsPerSide = 172;

std::vector<uint8_t> bytes_of(const void* p, size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  return {b, b + n};
}

// The arrays of the mesh as the file stores them, in file order.
struct Arrays {
  std::vector<std::vector<uint8_t>> data;
};

Arrays make_arrays() {
  const int n = kCellsPerSide, np = n + 1;
  const size_t points = size_t(np) * np * np, cells = size_t(n) * n * n;
  Arrays a;
  std::vector<float> value(points), xyz(3 * points);
  size_t p = 0;
  for (int k = 0; k < np; ++k)
    for (int j = 0; j < np; ++j)
      for (int i = 0; i < np; ++i, ++p) {
        const float x = float(i) / n, y = float(j) / n, z = float(k) / n;
        xyz[3 * p] = x + 0.01f * std::sin(6 * y);
        xyz[3 * p + 1] = y + 0.01f * std::sin(5 * z);
        xyz[3 * p + 2] = z;
        value[p] = x * x + y - z;
      }
  a.data.push_back(bytes_of(value.data(), value.size() * 4));
  value = {};
  a.data.push_back(bytes_of(xyz.data(), xyz.size() * 4));
  xyz = {};
  std::vector<int64_t> conn(8 * cells), offsets(cells);
  size_t c = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i, ++c) {
        auto id = [&](int di, int dj, int dk) { return int64_t(i + di) + int64_t(np) * (int64_t(j + dj) + int64_t(np) * (k + dk)); };
        const int64_t hex[8] = {id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0),
                                id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)};
        std::memcpy(&conn[8 * c], hex, sizeof hex);
        offsets[c] = int64_t(8 * (c + 1));
      }
  a.data.push_back(bytes_of(conn.data(), conn.size() * 8));
  conn = {};
  a.data.push_back(bytes_of(offsets.data(), offsets.size() * 8));
  offsets = {};
  a.data.push_back(std::vector<uint8_t>(cells, 12));  // VTK_HEXAHEDRON
  return a;
}

// One array's appended bytes: UInt64 byte count + data, or VTK's zlib
// blocks: nblocks, block size, last block size, compressed sizes, blocks.
std::vector<uint8_t> encode(const std::vector<uint8_t>& raw, bool zlib) {
  std::vector<uint8_t> out;
  auto put = [&](uint64_t v) {
    out.resize(out.size() + 8);
    std::memcpy(out.data() + out.size() - 8, &v, 8);
  };
  if (!zlib) {
    put(raw.size());
    out.insert(out.end(), raw.begin(), raw.end());
    return out;
  }
  constexpr size_t kBlock = 32768;
  const size_t nblocks = (raw.size() + kBlock - 1) / kBlock;
  std::vector<uint64_t> sizes(nblocks);
  std::vector<uint8_t> packed;
  std::vector<uint8_t> tmp(compressBound(kBlock));
  for (size_t b = 0; b < nblocks; ++b) {
    const size_t len = std::min(kBlock, raw.size() - b * kBlock);
    uLongf got = uLongf(tmp.size());
    compress2(tmp.data(), &got, raw.data() + b * kBlock, uLong(len), 1);
    sizes[b] = got;
    packed.insert(packed.end(), tmp.begin(), tmp.begin() + long(got));
  }
  put(nblocks);
  put(kBlock);
  put(raw.size() - (nblocks - 1) * kBlock);
  for (uint64_t s : sizes) put(s);
  out.insert(out.end(), packed.begin(), packed.end());
  return out;
}

std::string write_vtu(bool zlib) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp ? tmp : "/tmp") + "/tetcast_bench_" + std::to_string(::getpid()) +
                           (zlib ? "_zlib.vtu" : "_raw.vtu");
  const Arrays a = make_arrays();
  std::vector<std::vector<uint8_t>> encoded;
  for (const auto& raw : a.data) encoded.push_back(encode(raw, zlib));
  std::vector<uint64_t> offset{0};
  for (const auto& e : encoded) offset.push_back(offset.back() + e.size());
  const int n = kCellsPerSide;
  const uint64_t points = uint64_t(n + 1) * (n + 1) * (n + 1), cells = uint64_t(n) * n * n;
  std::string xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"";
  if (zlib) xml += " compressor=\"vtkZLibDataCompressor\"";
  xml += ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfCells=\"" + std::to_string(cells) + "\">\n";
  auto array = [&](const char* type, const char* name, int comps, int i) {
    xml += std::string("<DataArray type=\"") + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" + std::to_string(comps) +
           "\" format=\"appended\" offset=\"" + std::to_string(offset[size_t(i)]) + "\"/>\n";
  };
  xml += "<PointData Scalars=\"value\">\n";
  array("Float32", "value", 1, 0);
  xml += "</PointData>\n<Points>\n";
  array("Float32", "Points", 3, 1);
  xml += "</Points>\n<Cells>\n";
  array("Int64", "connectivity", 1, 2);
  array("Int64", "offsets", 1, 3);
  array("UInt8", "types", 1, 4);
  xml += "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_";
  std::ofstream out(path, std::ios::binary);
  out << xml;
  for (const auto& e : encoded) out.write(reinterpret_cast<const char*>(e.data()), std::streamsize(e.size()));
  out << "\n</AppendedData>\n</VTKFile>\n";
  return path;
}

// VmHWM and VmRSS in bytes; writing 5 to clear_refs resets the peak.
uint64_t status_kb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return std::stoull(line.substr(std::strlen(key))) * 1024;
  return 0;
}

uint64_t mesh_bytes(const CellMesh& m) {
  uint64_t b = 8 * (m.x.size() + m.y.size() + m.z.size()) + m.types.size() + 8 * m.offsets.size() + 4 * m.connectivity.size();
  for (const DataArray& a : m.point_data) b += 8 * a.values.size();
  return b;
}

void BM_read_vtu(benchmark::State& state, bool zlib) {
  const std::string path = write_vtu(zlib);
  const uint64_t file_bytes = std::filesystem::file_size(path);
  uint64_t cells = 0, peak_growth = 0, mesh = 0;
  for (auto _ : state) {
    state.PauseTiming();
    { std::ofstream("/proc/self/clear_refs") << "5"; }
    const uint64_t before = status_kb("VmRSS:");
    state.ResumeTiming();
    CellMesh m = read_cells(path);
    state.PauseTiming();
    peak_growth = status_kb("VmHWM:") - before;
    cells = m.cell_count();
    mesh = mesh_bytes(m);
    benchmark::DoNotOptimize(m.x.data());
    m = CellMesh{};
    state.ResumeTiming();
  }
  std::filesystem::remove(path);
  state.counters["MB/s"] = benchmark::Counter(double(file_bytes) / 1e6 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["Mcells/s"] = benchmark::Counter(double(cells) / 1e6 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["file_MB"] = double(file_bytes) / 1e6;
  state.counters["mesh_MB"] = double(mesh) / 1e6;
  state.counters["peak_rss_growth_MB"] = double(peak_growth) / 1e6;  // includes the mapped file's pages
}

BENCHMARK_CAPTURE(BM_read_vtu, appended_raw, false)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK_CAPTURE(BM_read_vtu, appended_zlib, true)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace
}  // namespace tetcast::bench
