#pragma once
// Readers and writers of mesh files, and the built-in demo mesh.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tetcast/cells.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/progress.hpp"

namespace tetcast {

struct LoadOptions {
  // The array to render: NAME, or NAME:x|y|z|N|magnitude for one component
  // of a vector (the magnitude by default), or a PLOT3D quantity. Empty:
  // the file's active scalars, else the first point array, else the first
  // cell array.
  std::string scalar;
  std::string q_file;  // PLOT3D solution file; empty = none
  // Cell data is rendered constant within each cell (exact), or averaged
  // to the points first (what ParaView's Cell Data to Point Data does).
  CellDataMode cell_data = CellDataMode::exact;
  int time_step = -1;  // files with time steps: which one; -1 = the last
  // Bytes reading and preparing the mesh may take; 0 = what the machine has
  // available. A file whose header declares more (by an estimate made before
  // allocating: cells, tetrahedra, neighbours, point arrays) is refused with
  // the estimate in the message.
  uint64_t max_memory = 0;
  // Only the chosen time step's data arrays, not the points and cells, where
  // the reader can (Exodus II); the others read the whole file. See
  // read_time_step.
  bool arrays_only = false;
  // Called as the reader goes ("read": per block or array) and, by
  // load_mesh, as the cells are split ("split"); see progress.hpp.
  Progress progress;
};

// Reads any mesh file tetcast knows, chosen by its content (the extension
// only breaks ties), as the file has it: points, cells, arrays. Throws
// Error naming the file and the problem.
CellMesh read_cells(const std::string& path, const LoadOptions& options = {});

// read_cells, then the tetrahedralisation (TetMesh::from_cells) with the
// array that options.scalar picks. Throws Error on bad input.
TetMesh load_mesh(const std::string& path, const LoadOptions& options = {});

// Throws Error unless `path` names a regular file (after symbolic links):
// "PATH: cannot open: <reason>" if it is missing or a directory, "PATH: not
// a regular file (a FIFO)" and the like for pipes, devices and sockets,
// which would block or never end. Checked before the file is opened, for
// every file tetcast reads (meshes, their pieces, transfer functions).
void require_regular_file(const std::string& path);

// The whole content of a file, for the readers: mapped read-only when
// possible (much cheaper than copying). Throws Error "PATH: cannot open:
// <reason>" if it is missing, unreadable or a directory, and refuses files
// that are not regular as require_regular_file does (opened without
// blocking, so a FIFO with no writer does not hang).
class FileContents {
 public:
  explicit FileContents(const std::string& path);
  // Only the first `max_bytes` bytes (for recognising a file's format).
  FileContents(const std::string& path, size_t max_bytes);
  // Lazily: mapped without reading the file in first, so that a reader can
  // check the counts its header declares before the data is read (a
  // mapped file's pages are read as they are touched); prefetch() then
  // reads the rest ahead in one go.
  struct Lazily {};
  FileContents(const std::string& path, Lazily);
  ~FileContents();
  FileContents(const FileContents&) = delete;
  FileContents& operator=(const FileContents&) = delete;

  std::string_view bytes() const { return {data_, size_}; }
  void prefetch() const;
  uint64_t file_size() const { return file_size_; }  // the whole file's

 private:
  void open(const std::string& path, size_t max_bytes, bool populate = true);
  void read_all(const std::string& path, int fd, size_t max_bytes);

  const char* data_ = "";
  size_t size_ = 0;
  uint64_t file_size_ = 0;
  void* mapping_ = nullptr;  // unmapped by the destructor
  std::string copy_;         // used when the file cannot be mapped (a pipe)
  mutable bool prefetched_ = false;  // (a file of many pieces reads ahead once)
};

// The time steps of a file or collection, for animations.
//  - A ParaView data collection (.pvd): its DataSets by `timestep`, each
//    step one file (or several `part`s, joined) beside the .pvd.
//  - A numbered file series (name_0000.vtu, name_0001.vtu, ...): the files
//    in the same folder whose names differ from `path`'s only in the number
//    before the extension, ordered by that number, as ParaView groups them.
//    `path` may be any one of them.
//  - A file with time steps of its own (Exodus II, Gmsh $NodeData steps,
//    legacy VTK or XML with TimeValue): its times.
//  - Else one step (time 0).
struct TimeSeries {
  std::string path;                // as given
  std::string kind;                // "pvd", "file series", "file" or "single"
  std::vector<double> times;       // one per step
  std::vector<std::string> files;  // per step, its file ("pvd" and "file series"), else empty
  size_t size() const { return times.size(); }
};
TimeSeries open_time_series(const std::string& path, const LoadOptions& options = {});

// The file names of the numbered series `path` belongs to, ordered by their
// number ({path} alone when no other file of the series exists).
std::vector<std::string> file_series(const std::string& path);

// Step `step` of `series`, its arrays at least: for steps inside one file
// whose reader reads them alone (Exodus II), a CellMesh with only the
// arrays (no points, no cells) and the times; else the whole step, as
// read_cells reads it (a .pvd's or a series' step file). Feed it to
// with_scalars(), or, when it has points and cells that differ from those
// prepared (geometry_fingerprint), prepare it again: the mesh moves.
CellMesh read_time_step(const TimeSeries& series, size_t step, const LoadOptions& options = {});

// A hash of the points' coordinates and the cells (types, offsets,
// connectivity, structured dims), to tell a moving mesh's steps apart.
uint64_t geometry_fingerprint(const CellMesh& mesh);

// A legacy VTK file (UNSTRUCTURED_GRID of any cells, STRUCTURED_GRID,
// RECTILINEAR_GRID, STRUCTURED_POINTS; ASCII or BINARY, versions 2.0 to
// 5.1) read and split into tets: the legacy reader's CellMesh through
// TetMesh::from_cells. `scalar` picks an array as LoadOptions::scalar does.
TetMesh read_vtk(const std::string& path, const std::string& scalar = "");

// PLOT3D whole-grid files (xyz and optional q), either byte order, with or
// without Fortran record markers. `quantity` is one of density, pressure,
// energy, velocity-magnitude, momentum-x, momentum-y, momentum-z (empty =
// density; without a q file the scalar is 0). Each hex becomes 5 tets.
TetMesh read_plot3d(const std::string& xyz_path, const std::string& q_path,
                    const std::string& quantity = "");

// Writes the mesh and its scalar as a binary legacy VTK file. The file is
// written to a temporary name and renamed, so it appears whole or not at all.
void write_vtk(const TetMesh& mesh, const std::string& path);

// Tetrahedra of a structured (curvilinear) grid of ni*nj*nk points with
// Fortran order (i fastest): every hex is split into 5 tets with the
// checkerboard parity that makes faces of neighbouring hexes match.
// `periodic_i` joins the last i layer of cells to the first (ni even).
std::vector<uint32_t> split_structured_grid(int ni, int nj, int nk,
                                            bool periodic_i = false);

// The built-in demo: two disconnected, non-convex parts (three quarters of
// a thick hollow torus, and a closed hollow torus linked through it like a
// chain), about 211k tets, with a smooth scalar field named "demo".
TetMesh make_demo_mesh();

}  // namespace tetcast
