// Time series: which steps a path has, and one step's arrays read without
// the geometry where the format allows it.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <new>
#include <optional>
#include <vector>

#include <tbb/parallel_for.h>

#include "io/pvd_collection.hpp"
#include "io/reader_registry.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

// A file name split around the number before its extension:
// "flow_0012.vtu" -> {"flow_", "0012", ".vtu"}.
struct NumberedName {
  std::string prefix, digits, suffix;
};

std::optional<NumberedName> numbered(const std::string& name) {
  size_t dot = name.find('.', 1);  // ".vtu", ".vtk", ".e-s"; the first dot ends the number
  if (dot == std::string::npos) dot = name.size();
  size_t begin = dot;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(name[begin - 1]))) --begin;
  if (begin == dot) return std::nullopt;
  return NumberedName{name.substr(0, begin), name.substr(begin, dot - begin), name.substr(dot)};
}

// The reader's read of one step (LoadOptions::time_step), arrays only where
// the reader can: checked as read_cells checks, or, without points and
// cells, the arrays' lengths.
CellMesh read_step_file(const std::string& path, const LoadOptions& options) {
  if (!options.arrays_only) return read_cells(path, options);
  const io::ReaderEntry& reader = io::choose_reader(path, options);
  if (std::strcmp(reader.format, io::kExodusReader.format) != 0) {
    LoadOptions whole = options;
    whole.arrays_only = false;
    return read_cells(path, whole);
  }
  const memory::ReadLimitScope limit(options.max_memory);
  CellMesh mesh;
  progress::Meter meter(&options.progress, "read");
  try {
    mesh = reader.read(path, options, meter);
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory while reading a time step's arrays (the limit is " +
                memory::format_bytes(memory::effective_limit(options.max_memory)) + ")");
  }
  mesh.source = path;
  if (mesh.format.empty()) mesh.format = reader.format;
  meter.finish();
  for (const std::vector<DataArray>* arrays : {&mesh.point_data, &mesh.cell_data})
    for (const DataArray& a : *arrays)
      if (a.components < 1 || a.values.size() % size_t(a.components) != 0 ||
          (!arrays->empty() && a.tuples() != arrays->front().tuples()))
        throw Error(path + ": array \"" + a.name + "\" has a length that does not fit the others");
  return mesh;
}

}  // namespace

std::vector<std::string> file_series(const std::string& path) {
  const fs::path p(path);
  const auto mine = numbered(p.filename().string());
  if (!mine) return {path};
  std::vector<std::pair<uint64_t, std::string>> found;
  std::error_code ec;
  const fs::path folder = p.has_parent_path() ? p.parent_path() : fs::path(".");
  for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    const auto other = numbered(name);
    if (!other || other->prefix != mine->prefix || other->suffix != mine->suffix || !e.is_regular_file(ec)) continue;
    uint64_t n = 0;
    for (char c : other->digits) n = n * 10 + uint64_t(c - '0');
    found.emplace_back(n, (p.has_parent_path() ? (p.parent_path() / name) : fs::path(name)).string());
  }
  if (found.size() < 2) return {path};
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

TimeSeries open_time_series(const std::string& path, const LoadOptions& options) {
  TimeSeries s;
  s.path = path;
  const io::ReaderEntry& reader = io::choose_reader(path, options);
  if (&reader == &io::kPvdReader) {
    s.kind = "pvd";
    for (const io::PvdStep& step : io::read_pvd_collection(path)) {
      s.times.push_back(step.time);
      // (A step of several parts is read through the .pvd itself.)
      s.files.push_back(step.files.size() == 1 ? step.files.front() : std::string());
    }
    return s;
  }
  if (std::vector<std::string> files = file_series(path); files.size() > 1) {
    s.kind = "file series";
    for (const std::string& f : files) {
      const auto n = numbered(fs::path(f).filename().string());
      double t = 0;
      for (char c : n->digits) t = t * 10 + double(c - '0');
      s.times.push_back(t);
    }
    s.files = std::move(files);
    return s;
  }
  // A file with steps of its own: its times, from one step's read.
  LoadOptions probe = options;
  probe.arrays_only = true;
  probe.time_step = -1;
  const CellMesh last = read_step_file(path, probe);
  if (last.times.size() > 1) {
    s.kind = "file";
    s.times = last.times;
  } else {
    s.kind = "single";
    s.times = {last.times.empty() ? 0.0 : last.times.front()};
  }
  return s;
}

CellMesh read_time_step(const TimeSeries& series, size_t step, const LoadOptions& options) {
  if (step >= series.size())
    throw Error(series.path + ": time step " + std::to_string(step) + " is out of range: there are " +
                std::to_string(series.size()));
  LoadOptions o = options;
  CellMesh mesh;
  if (series.kind == "pvd" || series.kind == "file series") {
    const std::string& file = series.files[step];
    o.time_step = int(step);
    if (series.kind == "pvd" && file.empty()) {
      mesh = read_cells(series.path, o);
    } else {
      o.time_step = -1;
      mesh = read_cells(file, o);
    }
    mesh.times = series.times;
    mesh.time_step = int(step);
    return mesh;
  }
  o.time_step = series.kind == "file" ? int(step) : -1;
  return read_step_file(series.path, o);
}

namespace {

constexpr uint64_t kFnvBasis = 1469598103934665603ull, kFnvPrime = 1099511628211ull;

// FNV-1a over the 8-byte words of [p, p + bytes) (and the tail's bytes).
uint64_t fnv_words(const unsigned char* p, size_t bytes) {
  uint64_t h = kFnvBasis;
  size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * kFnvPrime;
  }
  for (; i < bytes; ++i) h = (h ^ p[i]) * kFnvPrime;
  return h;
}

}  // namespace

uint64_t geometry_fingerprint(const CellMesh& m) {
  // FNV-1a of 1 MiB blocks in parallel, the blocks' hashes then mixed in
  // order: order-sensitive, the same on any number of threads, and cheap
  // next to reading (one chain of multiplies over a 5 M-tet step's 150 MB
  // took a third of the step's update).
  uint64_t h = kFnvBasis;
  auto mix = [&](const void* data, size_t bytes) {
    constexpr size_t kBlock = size_t(1) << 20;
    const unsigned char* p = static_cast<const unsigned char*>(data);
    std::vector<uint64_t> blocks((bytes + kBlock - 1) / kBlock);
    tbb::parallel_for(size_t(0), blocks.size(), [&](size_t b) {
      blocks[b] = fnv_words(p + b * kBlock, std::min(kBlock, bytes - b * kBlock));
    });
    for (uint64_t b : blocks) h = (h ^ b) * kFnvPrime;
    h = (h ^ bytes) * kFnvPrime;
  };
  mix(m.x.data(), m.x.size() * sizeof(double));
  mix(m.y.data(), m.y.size() * sizeof(double));
  mix(m.z.data(), m.z.size() * sizeof(double));
  mix(m.types.data(), m.types.size());
  mix(m.offsets.data(), m.offsets.size() * sizeof(uint64_t));
  mix(m.connectivity.data(), m.connectivity.size() * sizeof(uint32_t));
  mix(m.face_stream.data(), m.face_stream.size() * sizeof(uint32_t));
  mix(m.structured_dims.data(), sizeof(m.structured_dims));
  return h;
}

}  // namespace tetcast
