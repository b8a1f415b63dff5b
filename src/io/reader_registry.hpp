#pragma once
// The registry of mesh readers. A reader is one file in src/io/ that
// defines a ReaderEntry: how sure it is that a file is its format (by the
// file's content first; the extension only breaks ties) and how to read it
// into a CellMesh. read_cells() asks every entry and uses the surest.
// Adding a format is one new reader file and one line in
// reader_registry.cpp.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "tetcast/cells.hpp"
#include "progress/meter.hpp"
#include "tetcast/io.hpp"

namespace tetcast::io {

// What a reader may look at to recognise a file, without reading it all.
struct FileProbe {
  std::string_view path;
  std::string_view extension;  // lower case with the dot (".vtu"), or empty
  std::string_view head;       // the first bytes of the file (up to 64 KiB)
  uint64_t size = 0;           // the whole file's size in bytes
};

// How sure a reader is. Content beats extension: a .vtk file whose bytes
// are XML goes to the XML reader.
enum Match : int {
  kNoMatch = 0,
  kExtensionMatch = 1,          // the extension is the reader's, the content says nothing
  kContentMatch = 2,            // the content is the reader's format
  kContentAndExtensionMatch = 3,
};

struct ReaderEntry {
  const char* format;  // for messages and `info`, e.g. "VTK XML"
  Match (*match)(const FileProbe& probe);
  // Reads the whole file. Throws Error "PATH: what is wrong [where]".
  // Readers that can tell how far they are count it on `meter` (the
  // "read" stage: per block or array); read_cells finishes it.
  CellMesh (*read)(const std::string& path, const LoadOptions& options, progress::Meter& meter);
};

// Every reader, in the order that breaks equal matches.
std::span<const ReaderEntry* const> reader_registry();

// The surest reader for a file (a PLOT3D grid when options.q_file is set
// and no reader recognises the content). Throws Error when none does.
const ReaderEntry& choose_reader(const std::string& path, const LoadOptions& options);

// The reader entries, one per reader file.
extern const ReaderEntry kLegacyVtkReader;
extern const ReaderEntry kPlot3dReader;
extern const ReaderEntry kGmshReader;
extern const ReaderEntry kTetgenReader;
extern const ReaderEntry kVtkXmlReader;
extern const ReaderEntry kExodusReader;
extern const ReaderEntry kPvdReader;

}  // namespace tetcast::io
