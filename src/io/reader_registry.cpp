// The table of readers, and choosing one for a file.
#include "io/reader_registry.hpp"
#include "io/file_contents.hpp"

#include <algorithm>
#include <cctype>
#include <new>

#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"

namespace tetcast::io {

std::span<const ReaderEntry* const> reader_registry() {
  static constexpr const ReaderEntry* kReaders[] = {
      &kLegacyVtkReader,
      &kPlot3dReader,
      &kGmshReader,
      &kTetgenReader,
      &kPvdReader,  // before VTK XML: a .pvd is XML too, and wins the tie
      &kVtkXmlReader,
      &kExodusReader,
  };
  return kReaders;
}

namespace {

std::string lower_extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

const ReaderEntry& choose_reader(const std::string& path, const LoadOptions& options) {
  const FileContents file(path, 64 * 1024);
  const std::string ext = lower_extension(path);
  const FileProbe probe{path, ext, file.bytes(), file.file_size()};
  const ReaderEntry* best = nullptr;
  Match best_match = kNoMatch;
  for (const ReaderEntry* r : reader_registry()) {
    const Match m = r->match(probe);
    if (m > best_match) {
      best_match = m;
      best = r;
    }
  }
  // A PLOT3D solution file given with --q makes the grid a PLOT3D grid.
  if (!options.q_file.empty() && best_match < kContentMatch) best = &kPlot3dReader;
  if (!best) {
    std::string known;
    for (const ReaderEntry* r : reader_registry()) known += std::string(known.empty() ? "" : ", ") + r->format;
    throw Error(path + ": not a mesh file tetcast can read (the formats it reads: " + known + ")");
  }
  return *best;
}

}  // namespace tetcast::io

namespace tetcast {

CellMesh read_cells(const std::string& path, const LoadOptions& options) {
  const io::ReaderEntry& reader = io::choose_reader(path, options);
  // The readers check their headers' counts against this limit.
  const memory::ReadLimitScope limit(options.max_memory);
  CellMesh mesh;
  progress::Meter meter(&options.progress, "read");
  try {
    // (Arrays alone are read_time_step's: a mesh needs its points.)
    LoadOptions whole = options;
    whole.arrays_only = false;
    mesh = reader.read(path, whole, meter);
  } catch (const std::bad_alloc&) {
    // What the estimate could not foresee (e.g. arrays per cell).
    throw Error(path + ": out of memory while reading (the limit is " +
                memory::format_bytes(memory::effective_limit(options.max_memory)) + ")");
  }
  if (mesh.format.empty()) mesh.format = reader.format;
  mesh.source = path;
  validate_cells(mesh);
  meter.finish();
  return mesh;
}

}  // namespace tetcast
