// The compiled half of the Python module `tetcast` (imported as
// tetcast._tetcast): meshes from files or numpy arrays, prepared once and
// kept for every render, renders with the GIL released, images as numpy
// arrays. python/tetcast/__init__.py holds the Python-facing API and
// checks the simple arguments; this file converts arrays and calls the
// library.
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "tetcast/huge_pages.hpp"
#include "tetcast/report.hpp"
#include "tetcast/tetcast.hpp"

namespace py = pybind11;
using namespace tetcast;

namespace {

// The time steps of the file a mesh was loaded from, found on first use
// (a plain file would otherwise be read twice by every load).
class SeriesOfFile {
 public:
  SeriesOfFile(std::string path, LoadOptions options) : path_(std::move(path)), options_(std::move(options)) {}
  const TimeSeries& get() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!series_) series_ = open_time_series(path_, options_);
    return *series_;
  }
  const std::string& path() const { return path_; }
  const LoadOptions& options() const { return options_; }

 private:
  std::string path_;
  LoadOptions options_;
  std::mutex mutex_;
  std::optional<TimeSeries> series_;
};

// A prepared mesh (Prep.I done) plus what it took to build. Shared so a
// render running without the GIL keeps it alive even if Python drops the
// last reference meanwhile.
struct MeshHandle {
  std::shared_ptr<const PreparedMesh> prepared;
  // The last frame's arrays, reused by the next render of this mesh (two
  // Python threads rendering it at once: one of them makes its own).
  std::shared_ptr<FrameBuffers> frame = std::make_shared<FrameBuffers>();
  double build_seconds = 0;  // arrays or file -> TetMesh (before Prep.I)
  // A mesh loaded from a file: where its other time steps are.
  std::shared_ptr<SeriesOfFile> series;
  int time_step = -1;  // the step shown; -1: the one load() read

  // The index of the shown step in time_steps.
  int step_index() const {
    if (time_step >= 0 || !series) return std::max(time_step, 0);
    const TimeSeries& s = series->get();
    if (s.kind == "file series")
      return int(std::find(s.files.begin(), s.files.end(), series->path()) - s.files.begin());
    return s.kind == "file" || s.kind == "pvd" ? int(s.size()) - 1 : 0;
  }

  const TetMesh& mesh() const { return prepared_tets(*prepared); }
};

MeshHandle prepare_handle(TetMesh mesh, double build_seconds, int threads, const Progress& progress = {}) {
  MeshHandle h;
  h.build_seconds = build_seconds;
  h.prepared = prepare(std::move(mesh), PrepareOptions{threads, progress});
  return h;
}

// Runs `body` with the GIL released, given the library's callback for a
// progress= callable (None: an empty one); see run_with_progress below.
void run_with_progress(const py::object& progress, const std::function<void(const Progress&)>& body);

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

CellDataMode parse_cell_data(const std::string& mode) {
  if (mode == "exact") return CellDataMode::exact;
  if (mode == "average") return CellDataMode::average;
  throw py::value_error("cell_data: '" + mode + "' is not 'exact' or 'average'");
}

// ------------------------------------------------------------ arrays in
std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtype_text(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

// `a` as a C-contiguous array of T (copied only when its layout is not).
template <typename T>
py::array_t<T, py::array::c_style> contiguous(const py::array& a) {
  return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
}

void copy_points_from(const py::array& points, CellMesh& cells) {
  if (points.ndim() != 2 || points.shape(1) != 3)
    throw py::value_error("points: expected an array of shape (N, 3), got shape " + shape_text(points));
  const char kind = points.dtype().kind();
  const size_t item = points.dtype().itemsize();
  if (kind != 'f' || (item != 4 && item != 8))
    throw py::type_error("points: expected float32 or float64 coordinates, got " + dtype_text(points));
  const size_t n = points.shape(0);
  if (n > std::numeric_limits<uint32_t>::max())
    throw py::value_error("points: more than 2^32-1 points");
  // Filled by push_back, not resize: zeroing first would touch every page
  // twice, and fresh pages are what large meshes cost most (hence also
  // huge pages for the large arrays).
  memory::reserve_huge(cells.x, n);
  memory::reserve_huge(cells.y, n);
  memory::reserve_huge(cells.z, n);
  auto copy = [&](auto tag) {
    using T = decltype(tag);
    auto c = contiguous<T>(points);
    const T* p = c.data();
    for (size_t i = 0; i < n; ++i) {
      const double x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        throw py::value_error("points[" + std::to_string(i) + "] is not finite (" + std::to_string(x) +
                              ", " + std::to_string(y) + ", " + std::to_string(z) + ")");
      cells.x.push_back(x);
      cells.y.push_back(y);
      cells.z.push_back(z);
    }
  };
  if (item == 8) copy(double{});
  else copy(float{});
}

// Integer arrays of any width and sign, flattened, every value checked to
// lie in [0, limit) before it is narrowed.
template <typename Out>
std::vector<Out> integers(const py::array& a, uint64_t limit, const std::string& what,
                          const std::string& range_text) {
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(what + ": expected integers (int32 or int64), got " + dtype_text(a));
  std::vector<Out> out;
  auto copy = [&](auto tag) {
    using T = decltype(tag);
    auto c = contiguous<T>(a);
    const T* p = c.data();
    const size_t n = c.size(), cols = a.ndim() == 2 ? size_t(a.shape(1)) : 0;
    // Checked in one pass, converted in another: constructing from the
    // range writes each entry once, without zeroing the vector first. The
    // check is the smallest and largest value, in parallel (a reduction
    // the compiler vectorises); only a bad array is searched entry by
    // entry, for the first bad one.
    using Range = std::pair<T, T>;
    const Range range = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n, size_t(1) << 16), n ? Range{p[0], p[0]} : Range{},
        [&](const tbb::blocked_range<size_t>& r, Range m) {
          T lo = m.first, hi = m.second;
          for (size_t i = r.begin(); i != r.end(); ++i) {
            lo = std::min(lo, p[i]);
            hi = std::max(hi, p[i]);
          }
          return Range{lo, hi};
        },
        [](Range a, Range b) { return Range{std::min(a.first, b.first), std::max(a.second, b.second)}; });
    if (n && (range.first < 0 || uint64_t(range.second) >= limit))
      for (size_t i = 0; i < n; ++i) {
        const T v = p[i];
        if (v < 0 || uint64_t(v) >= limit) {
          const std::string at = cols ? std::to_string(i / cols) + ", " + std::to_string(i % cols) : std::to_string(i);
          throw py::value_error(what + "[" + at + "] = " + std::to_string(v) + " is out of range (" + range_text + ")");
        }
      }
    memory::reserve_huge(out, n);
    out.assign(p, p + n);
  };
  switch (a.dtype().itemsize() * (a.dtype().kind() == 'u' ? -1 : 1)) {
    case 1: copy(int8_t{}); break;
    case 2: copy(int16_t{}); break;
    case 4: copy(int32_t{}); break;
    case 8: copy(int64_t{}); break;
    case -1: copy(uint8_t{}); break;
    case -2: copy(uint16_t{}); break;
    case -4: copy(uint32_t{}); break;
    case -8: copy(uint64_t{}); break;
    default: throw py::type_error(what + ": unsupported integer type " + dtype_text(a));
  }
  return out;
}

std::vector<uint32_t> point_ids(const py::array& a, size_t points, const std::string& what) {
  return integers<uint32_t>(a, points, what, "the mesh has " + std::to_string(points) + " points");
}

// Cell types: one number for all cells, or one per cell.
std::vector<uint8_t> cell_types_of(const py::object& types, size_t cells) {
  if (types.is_none()) return std::vector<uint8_t>(cells, kTetra);
  py::array a = py::array::ensure(types);
  if (!a) throw py::type_error("cell_types: expected an integer or an array of integers");
  if (a.ndim() == 0) {
    std::vector<uint8_t> one = integers<uint8_t>(a.reshape({1}), 256, "cell_types", "VTK cell type numbers");
    return std::vector<uint8_t>(cells, one[0]);
  }
  if (a.ndim() != 1 || size_t(a.shape(0)) != cells)
    throw py::value_error("cell_types: expected " + std::to_string(cells) + " types (one per cell), got shape " +
                          shape_text(a));
  std::vector<uint8_t> t = integers<uint8_t>(a, 256, "cell_types", "VTK cell type numbers");
  for (size_t c = 0; c < t.size(); ++c)
    if (!cell_type_name(t[c]))
      throw py::value_error("cell_types[" + std::to_string(c) + "] = " + std::to_string(t[c]) +
                            " is not a VTK cell type");
  return t;
}

// Cells as rows (M, k): every cell has k points.
void cells_from_rows(const py::array& cells, const py::object& types, CellMesh& m) {
  const size_t rows = cells.shape(0), k = cells.shape(1);
  if (types.is_none() && k != 4)
    throw py::value_error("cells: shape " + shape_text(cells) +
                          " is not (M, 4) tetrahedra; give cell_types for other cells");
  m.connectivity = point_ids(cells, m.point_count(), "cells");
  m.types = cell_types_of(types, rows);
  m.offsets.resize(rows + 1);
  for (size_t c = 0; c <= rows; ++c) m.offsets[c] = c * k;
}

// Flat connectivity with offsets (VTK 9's layout: M+1 offsets from 0, or
// M start offsets).
void cells_from_offsets(const py::array& cells, const py::array& offsets_in, const py::object& types,
                        CellMesh& m) {
  const size_t n = cells.size();
  if (offsets_in.ndim() != 1)
    throw py::value_error("offsets: expected a 1-D array, got shape " + shape_text(offsets_in));
  std::vector<uint64_t> offsets = integers<uint64_t>(offsets_in, uint64_t(n) + 1, "offsets",
                                                     "the connectivity has " + std::to_string(n) + " entries");
  if (offsets.empty() || offsets.back() != n) offsets.push_back(n);
  if (offsets[0] != 0) throw py::value_error("offsets[0] must be 0");
  for (size_t c = 1; c < offsets.size(); ++c)
    if (offsets[c] < offsets[c - 1])
      throw py::value_error("offsets[" + std::to_string(c) + "] is smaller than offsets[" + std::to_string(c - 1) + "]");
  m.connectivity = point_ids(cells, m.point_count(), "cells");
  m.offsets = std::move(offsets);
  m.types = cell_types_of(types, m.offsets.size() - 1);
}

// The count-prefixed stream of legacy VTK files: n, id_1 .. id_n, n, ...
void cells_from_stream(const py::array& cells, const py::object& types, CellMesh& m) {
  std::vector<uint64_t> stream = integers<uint64_t>(cells, std::numeric_limits<uint32_t>::max(), "cells",
                                                    "a count-prefixed cell stream");
  m.connectivity.clear();
  m.connectivity.reserve(stream.size());
  for (size_t i = 0; i < stream.size();) {
    const uint64_t count = stream[i];
    if (count > stream.size() - i - 1)
      throw py::value_error("cells[" + std::to_string(i) + "] = " + std::to_string(count) +
                            ": the cell needs more entries than the stream has left");
    for (uint64_t k = 0; k < count; ++k) {
      const uint64_t id = stream[i + 1 + k];
      if (id >= m.point_count())
        throw py::value_error("cells[" + std::to_string(i + 1 + k) + "] = " + std::to_string(id) +
                              " is out of range (the mesh has " + std::to_string(m.point_count()) + " points)");
      m.connectivity.push_back(uint32_t(id));
    }
    m.offsets.push_back(m.connectivity.size());
    i += 1 + count;
  }
  m.types = cell_types_of(types, m.offsets.size() - 1);
}

void polyhedra_from(const py::object& faces, const py::object& face_offsets, CellMesh& m) {
  if (faces.is_none() && face_offsets.is_none()) return;
  if (faces.is_none() || face_offsets.is_none())
    throw py::value_error("faces and face_offsets go together (polyhedra)");
  py::array f = py::array::ensure(faces), fo = py::array::ensure(face_offsets);
  if (!f || !fo) throw py::type_error("faces, face_offsets: expected integer arrays");
  m.face_stream = integers<uint32_t>(f, std::numeric_limits<uint32_t>::max(), "faces", "a face stream");
  m.face_offsets = integers<uint64_t>(fo, uint64_t(m.face_stream.size()) + 1, "face_offsets",
                                      "the face stream has " + std::to_string(m.face_stream.size()) + " entries");
  if (m.face_offsets.size() != m.types.size() + 1)
    throw py::value_error("face_offsets: expected " + std::to_string(m.types.size() + 1) +
                          " entries (cells + 1), got " + std::to_string(m.face_offsets.size()));
}

// point_data / cell_data: a dict of name -> (n,) or (n, k) numbers.
std::vector<DataArray> data_arrays(const py::object& arrays, size_t tuples, const std::string& what) {
  std::vector<DataArray> out;
  if (arrays.is_none()) return out;
  if (!py::isinstance<py::dict>(arrays))
    throw py::type_error(what + ": expected a dict of name -> array");
  for (auto [key, value] : py::cast<py::dict>(arrays)) {
    if (!py::isinstance<py::str>(key)) throw py::type_error(what + ": array names must be strings");
    const std::string name = key.cast<std::string>();
    const std::string label = what + "[\"" + name + "\"]";
    py::array raw = py::array::ensure(value);
    if (!raw || (raw.dtype().kind() != 'f' && raw.dtype().kind() != 'i' && raw.dtype().kind() != 'u' &&
                 raw.dtype().kind() != 'b'))
      throw py::type_error(label + ": expected an array of numbers");
    if (raw.ndim() != 1 && raw.ndim() != 2)
      throw py::value_error(label + ": expected shape (" + std::to_string(tuples) + ",) or (" +
                            std::to_string(tuples) + ", k), got " + shape_text(raw));
    if (size_t(raw.shape(0)) != tuples)
      throw py::value_error(label + ": has " + std::to_string(raw.shape(0)) + " values, the mesh has " +
                            std::to_string(tuples) + (what == "point_data" ? " points" : " cells"));
    if (raw.ndim() == 2 && raw.shape(1) < 1) throw py::value_error(label + ": has no components");
    auto values = contiguous<double>(raw);
    DataArray a;
    a.name = name;
    a.components = raw.ndim() == 2 ? int(raw.shape(1)) : 1;
    memory::reserve_huge(a.values, values.size());
    a.values.assign(values.data(), values.data() + values.size());
    out.push_back(std::move(a));
  }
  return out;
}

// Range of an array's values (of the magnitude for vectors), as the
// library's summaries have it.
ArraySummary summary_of(const DataArray& a, bool cell) {
  ArraySummary s{a.name, cell, a.components, 0, 0};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < a.tuples(); ++i) {
    double v = a.values[i * a.components];
    if (a.components > 1) {
      double sum = 0;
      for (int c = 0; c < a.components; ++c) sum += a.values[i * a.components + c] * a.values[i * a.components + c];
      v = std::sqrt(sum);
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (a.tuples()) s.lo = lo, s.hi = hi;
  return s;
}

// Cube root of the mean tet volume, as from_cells reports it.

// The common case, (M, 4) tets with a one-component point array, made into
// a TetMesh straight away: the tetrahedralisation stage would only copy
// the tets once more, and at millions of tets that copy and its checks
// cost more than everything else here. Returns nothing for any other case
// (cell data, vector components, no arrays, a constant array), which goes
// through TetMesh::from_cells; both give the same tets.
std::optional<TetMesh> tets_directly(const py::array& points, const py::array& cells, const py::object& point_data,
                                     const std::string& scalar) {
  CellMesh m;
  copy_points_from(points, m);
  std::vector<DataArray> arrays = data_arrays(point_data, m.point_count(), "point_data");
  const DataArray* pick = nullptr;
  for (const DataArray& a : arrays)
    if (scalar.empty() || a.name == scalar) {
      pick = &a;
      break;
    }
  if (!pick || pick->components != 1) return std::nullopt;
  TetMesh mesh;
  MeshOrigin& o = mesh.origin;
  for (const DataArray& a : arrays) o.arrays.push_back(summary_of(a, false));
  const ArraySummary& picked = o.arrays[size_t(pick - arrays.data())];
  if (!(picked.lo < picked.hi)) return std::nullopt;  // from_cells words the warning
  mesh.tets = point_ids(cells, m.point_count(), "cells");
  mesh.x = std::move(m.x);
  mesh.y = std::move(m.y);
  mesh.z = std::move(m.z);
  mesh.scalar_name = pick->name;
  mesh.scalar = std::move(arrays[size_t(pick - arrays.data())].values);
  o.format = "numpy arrays";
  o.cells = mesh.tet_count();
  o.cell_types = {{kTetra, o.cells}};
  // o.mean_cell_size: measured by Prep.I (prepare()).
  return mesh;
}

MeshHandle from_arrays(const py::array& points, const py::array& cells, const py::object& offsets,
                       const py::object& cell_types, const py::object& faces, const py::object& face_offsets,
                       const py::object& point_data, const py::object& cell_data, const std::string& scalar,
                       const std::string& cell_data_mode, int threads, const py::object& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool no_cell_data = cell_data.is_none() || (py::isinstance<py::dict>(cell_data) && py::len(cell_data) == 0);
  if (cells.ndim() == 2 && cells.shape(1) == 4 && cell_types.is_none() && offsets.is_none() && faces.is_none() &&
      face_offsets.is_none() && no_cell_data) {
    if (std::optional<TetMesh> mesh = tets_directly(points, cells, point_data, scalar)) {
      const double seconds = seconds_since(t0);
      MeshHandle h;
      run_with_progress(progress, [&](const Progress& report) {
        h = prepare_handle(std::move(*mesh), seconds, threads, report);
      });
      return h;
    }
  }
  CellMesh m;
  m.format = "numpy arrays";
  copy_points_from(points, m);
  if (cells.ndim() == 2) {
    if (!offsets.is_none()) throw py::value_error("offsets go with a flat (1-D) cells array, not with rows");
    cells_from_rows(cells, cell_types, m);
  } else if (cells.ndim() == 1) {
    if (cell_types.is_none() && offsets.is_none())
      throw py::value_error("cells: a flat array needs cell_types (and offsets, or a count-prefixed stream)");
    if (!offsets.is_none()) {
      py::array o = py::array::ensure(offsets);
      if (!o) throw py::type_error("offsets: expected an integer array");
      cells_from_offsets(cells, o, cell_types, m);
    } else {
      cells_from_stream(cells, cell_types, m);
    }
  } else {
    throw py::value_error("cells: expected (M, 4) tetrahedra, (M, k) rows with cell_types, or a flat "
                          "connectivity array; got shape " + shape_text(cells));
  }
  polyhedra_from(faces, face_offsets, m);
  m.point_data = data_arrays(point_data, m.point_count(), "point_data");
  m.cell_data = data_arrays(cell_data, m.cell_count(), "cell_data");
  const ScalarSelection selection{scalar, parse_cell_data(cell_data_mode)};
  MeshHandle h;
  run_with_progress(progress, [&](const Progress& report) {
    TetMesh mesh = TetMesh::from_cells(std::move(m), selection, report);
    h = prepare_handle(std::move(mesh), seconds_since(t0), threads, report);
  });
  return h;
}

MeshHandle load(const std::string& path, const std::string& scalar, const std::string& cell_data,
                int time_step, const std::string& q_file, int threads, const py::object& progress) {
  LoadOptions options;
  options.scalar = scalar;
  options.q_file = q_file;
  options.cell_data = parse_cell_data(cell_data);
  options.time_step = time_step;
  MeshHandle h;
  run_with_progress(progress, [&](const Progress& report) {
    const auto t0 = std::chrono::steady_clock::now();
    LoadOptions reported = options;
    reported.progress = report;
    TetMesh mesh = load_mesh(path, reported);
    const int step = mesh.origin.time_step;
    h = prepare_handle(std::move(mesh), seconds_since(t0), threads, report);
    LoadOptions all = options;  // (the other steps, read later, report nothing)
    all.time_step = -1;
    h.series = std::make_shared<SeriesOfFile>(path, all);
    h.time_step = step;
  });
  return h;
}

// The mesh with other scalars on the same geometry (no Prep.I).
MeshHandle with_scalars_of(const MeshHandle& h, const py::array& values, const std::string& association) {
  if (association != "point" && association != "cell")
    throw py::value_error("association: '" + association + "' is not 'point' or 'cell'");
  const py::array_t<double, py::array::c_style | py::array::forcecast> v(values);
  if (v.ndim() != 1) throw py::value_error("values: expected a 1-D array, got shape " + shape_text(v));
  MeshHandle out = h;
  out.frame = std::make_shared<FrameBuffers>();
  const std::span<const double> span(v.data(), size_t(v.size()));
  py::gil_scoped_release release;
  out.prepared = with_scalars(h.prepared, span,
                              association == "cell" ? ScalarAssociation::cell : ScalarAssociation::point);
  return out;
}

// Time step k of the file the mesh came from: its arrays on the prepared
// geometry, or, where the geometry changed (a moving mesh), prepared again.
MeshHandle with_time_step_of(const MeshHandle& h, int k, int threads) {
  if (!h.series) throw Error(h.mesh().source + ": the mesh was not loaded from a file: it has no time steps");
  py::gil_scoped_release release;
  const TimeSeries& series = h.series->get();
  if (k < 0 || size_t(k) >= series.size()) {
    py::gil_scoped_acquire acquire;
    throw py::index_error("time step " + std::to_string(k) + " is out of range: there are " +
                          std::to_string(series.size()));
  }
  MeshHandle out = h;
  out.frame = std::make_shared<FrameBuffers>();
  out.time_step = k;
  const LoadOptions& options = h.series->options();
  LoadOptions arrays = options;
  arrays.arrays_only = true;
  CellMesh step = read_time_step(series, size_t(k), arrays);
  const ScalarSelection selection{options.scalar, options.cell_data};
  if (scalars_need_prepare(*h.prepared, step, selection).empty()) {
    out.prepared = with_scalars(h.prepared, step, selection);
  } else {
    if (step.point_count() == 0) step = read_time_step(series, size_t(k), options);
    const auto t0 = std::chrono::steady_clock::now();
    TetMesh mesh = TetMesh::from_cells(std::move(step), selection);
    out.build_seconds = seconds_since(t0);
    out.prepared = prepare(std::move(mesh), threads);
  }
  return out;
}

MeshHandle demo_mesh(int threads) {
  py::gil_scoped_release release;
  const auto t0 = std::chrono::steady_clock::now();
  TetMesh mesh = make_demo_mesh();
  return prepare_handle(std::move(mesh), seconds_since(t0), threads);
}

// ------------------------------------------------------------ arrays out
// A read-only view of library memory owned by the handle `owner`.
template <typename T>
py::array view(const T* data, std::vector<py::ssize_t> shape, const py::object& owner) {
  py::array_t<T> a(shape, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array points_of(const MeshHandle& h) {
  const TetMesh& m = h.mesh();
  py::array_t<double> out({py::ssize_t(m.point_count()), py::ssize_t(3)});
  double* p = out.mutable_data();
  for (size_t i = 0; i < m.point_count(); ++i) {
    p[3 * i] = m.x[i];
    p[3 * i + 1] = m.y[i];
    p[3 * i + 2] = m.z[i];
  }
  return out;
}

py::list array_summaries(const std::vector<ArraySummary>& arrays) {
  py::list out;
  for (const ArraySummary& a : arrays) {
    py::dict d;
    d["name"] = a.name;
    d["association"] = a.cell ? "cell" : "point";
    d["components"] = a.components;
    d["range"] = py::make_tuple(a.lo, a.hi);
    out.append(d);
  }
  return out;
}

py::object parse_json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// `tetcast info`'s document (the library writes it for both), and what
// only a Python mesh has: where it came from and what it took to build.
py::dict info_of(const MeshHandle& h) {
  std::string text;
  {
    py::gil_scoped_release release;
    text = mesh_info_json(*h.prepared);
  }
  py::dict d = parse_json(text);
  d["source"] = h.mesh().source;
  d["build_seconds"] = h.build_seconds;
  d["prepare_seconds"] = prepare_seconds(*h.prepared);
  return d;
}

// ----------------------------------------------------------------- render
Isa parse_isa(const std::string& name) {
  if (const std::optional<Isa> isa = isa_from_name(name)) return *isa;
  std::string names;
  for (const std::string& n : isa_names()) names += (names.empty() ? "" : ", ") + n;
  throw py::value_error("isa: '" + name + "' is not one of " + names);
}

// The keys and values of the command line's --stats-json.
py::dict stats_of(const RenderStats& s, const MeshInfo& info, double unit_distance) {
  return parse_json(render_stats_json(s, info, unit_distance));
}

// A Python progress= callable fed from the library's thread: the library's
// callback (on a worker) queues each call, and the Python thread that
// waits for the worker calls the callable with the GIL held, in order.
// Once the callable raises, the relay stops: the library's next call
// throws, which ends the read, the split or Prep.I, and a render is also
// cancelled (RenderOptions::cancel), so the work ends cleanly either way.
class ProgressRelay {
 public:
  explicit ProgressRelay(py::object callable) : callable_(std::move(callable)) {}
  ProgressRelay(const ProgressRelay&) = delete;
  ProgressRelay& operator=(const ProgressRelay&) = delete;

  bool active() const { return !callable_.is_none(); }

  // For the library's options: empty without a callable.
  Progress callback() {
    if (!active()) return {};
    return [this](std::string_view stage, double fraction) {
      if (stopped_.load()) throw Stopped();
      std::lock_guard lock(m_);
      queue_.emplace_back(std::string(stage), fraction);
    };
  }

  // On the waiting thread, with the GIL: the calls queued so far. False,
  // with the callable's exception set as Python's error, when it raised.
  bool deliver() {
    std::vector<std::pair<std::string, double>> calls;
    {
      std::lock_guard lock(m_);
      calls.swap(queue_);
    }
    for (const auto& [stage, fraction] : calls) {
      try {
        callable_(stage, fraction);
      } catch (py::error_already_set& e) {
        stopped_ = true;
        e.restore();
        return false;
      }
    }
    return true;
  }

 private:
  // What the library's next progress call throws once the callable raised
  // (never seen by Python: the callable's own exception is raised).
  struct Stopped : std::runtime_error {
    Stopped() : std::runtime_error("stopped by the progress callable") {}
  };

  py::object callable_;
  std::mutex m_;
  std::vector<std::pair<std::string, double>> queue_;
  std::atomic<bool> stopped_{false};
};

// Renders run on a worker thread while the calling thread waits with the
// GIL released, taking it back every few hundredths of a second to let
// Python's signal handlers run: Ctrl-C then cancels the render between
// tiles (RenderOptions::cancel) and raises KeyboardInterrupt. Workers are
// kept and reused, not started per render: the library keeps its thread
// pools per calling thread.
class RenderWorkers {
 public:
  // Runs `job` on an idle worker (a new one when all are busy); returns
  // when it has finished, or throws error_already_set when a signal
  // handler or the progress callable of `relay` raised (after setting
  // `cancel` and waiting for the job). Between, `relay`'s calls are made.
  void run(const std::function<void()>& job, std::atomic<bool>& cancel, ProgressRelay* relay = nullptr) {
    Worker* w = acquire();
    w->start(job);
    bool raised = false;
    {
      py::gil_scoped_release release;
      while (!w->wait_for(std::chrono::milliseconds(20))) {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0 || (relay && !relay->deliver())) {
          raised = true;
          break;
        }
      }
      if (raised) {
        cancel = true;
        w->wait();
      }
    }
    give_back(w);
    // The calls queued at the end (each stage's 1).
    if (!raised && relay && !relay->deliver()) raised = true;
    if (raised) throw py::error_already_set();
  }

 private:
  struct Worker {
    std::mutex m;
    std::condition_variable cv;
    std::function<void()> job;
    bool done = true;
    Worker() {
      std::thread([this] {
        std::unique_lock lock(m);
        for (;;) {
          cv.wait(lock, [&] { return bool(job); });
          lock.unlock();
          job();  // (catches its own exceptions)
          lock.lock();
          job = nullptr;
          done = true;
          cv.notify_all();
        }
      }).detach();
    }
    void start(const std::function<void()>& j) {
      std::lock_guard lock(m);
      done = false;
      job = j;
      cv.notify_all();
    }
    bool wait_for(std::chrono::milliseconds t) {
      std::unique_lock lock(m);
      return cv.wait_for(lock, t, [&] { return done; });
    }
    void wait() {
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return done; });
    }
  };

  Worker* acquire() {
    std::lock_guard lock(m_);
    if (pid_ != ::getpid()) {  // a forked child: its parent's workers are not running here
      idle_.clear();
      pid_ = ::getpid();
    }
    if (idle_.empty()) return new Worker;  // kept for the process's lifetime
    Worker* w = idle_.back();
    idle_.pop_back();
    return w;
  }
  void give_back(Worker* w) {
    std::lock_guard lock(m_);
    if (pid_ == ::getpid()) idle_.push_back(w);
  }

  std::mutex m_;
  std::vector<Worker*> idle_;
  pid_t pid_ = ::getpid();
};

RenderWorkers& render_workers() {
  static RenderWorkers* workers = new RenderWorkers;  // never destroyed: its threads outlive the interpreter
  return *workers;
}

// With a progress= callable, `body` runs on a worker and this thread
// makes the callable's calls (and Ctrl-C works, as in renders); without
// one, here with the GIL released, as before.
void run_with_progress(const py::object& progress, const std::function<void(const Progress&)>& body) {
  ProgressRelay relay(progress);
  if (!relay.active()) {
    py::gil_scoped_release release;
    body({});
    return;
  }
  const Progress report = relay.callback();
  std::atomic<bool> cancel{false};
  std::exception_ptr error;
  render_workers().run(
      [&] {
        try {
          body(report);
        } catch (...) {
          error = std::current_exception();
        }
      },
      cancel, &relay);
  if (error) std::rethrow_exception(error);
}

// Moves the pixels into a numpy array (H, W, 4) that owns them.
py::array image_array(Image&& image) {
  auto* pixels = new std::vector<float>(std::move(image.rgba));
  py::capsule owner(pixels, [](void* p) { delete static_cast<std::vector<float>*>(p); });
  return py::array_t<float>({py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(4)},
                            pixels->data(), owner);
}

// Without tf, the first image's automatic opacity (as `tetcast render`),
// coloured by `colormap` (cool-to-warm by default).
TransferFunction transfer_of(const py::object& tf, const PreparedMesh& pm, const std::string& colormap,
                             std::optional<std::pair<double, double>> scalar_range) {
  if (tf.is_none())
    return mesh_transfer_function(pm, builtin_colormap(colormap.empty() ? "cool-to-warm" : colormap), scalar_range);
  if (py::isinstance<py::str>(tf)) return TransferFunction::load(tf.cast<std::string>());
  std::vector<TransferPoint> points;
  for (py::handle item : tf) {
    std::vector<double> v;
    try {
      v = item.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
      throw py::type_error("tf: every point must be 5 numbers (s, r, g, b, a)");
    }
    if (v.size() != 5) throw py::value_error("tf: every point must be 5 numbers (s, r, g, b, a), got " +
                                             std::to_string(v.size()));
    points.push_back({v[0], v[1], v[2], v[3], v[4]});
  }
  return TransferFunction(std::move(points), "tf");
}

glm::dvec3 vec3_of(const py::handle& v) {
  auto a = v.cast<std::array<double, 3>>();
  return {a[0], a[1], a[2]};
}

// A 4x4 matrix given row-major (numpy's and VTK's layout) to glm's columns.
glm::dmat4 matrix_of(const py::handle& v, const char* what) {
  auto rows = v.cast<std::vector<std::vector<double>>>();
  if (rows.size() != 4) throw py::value_error(std::string(what) + ": expected a 4x4 matrix");
  glm::dmat4 m;
  for (int r = 0; r < 4; ++r) {
    if (rows[r].size() != 4) throw py::value_error(std::string(what) + ": expected a 4x4 matrix");
    for (int c = 0; c < 4; ++c) m[c][r] = rows[r][c];
  }
  return m;
}

// The camera placed in the scene, from the keywords the Python layer
// checked: position (and focal_point, view_up, view_angle, parallel_scale,
// clipping_range), or view_matrix and projection_matrix.
void set_scene_camera(const py::dict& c, Camera& camera, const Bounds& b) {
  if (c.contains("view_matrix")) {
    camera.matrices = CameraMatrices{matrix_of(c["view_matrix"], "view_matrix"),
                                     matrix_of(c["projection_matrix"], "projection_matrix")};
    return;
  }
  SceneCamera s;
  s.position = vec3_of(c["position"]);
  s.focal_point = c.contains("focal_point") ? vec3_of(c["focal_point"])
                                            : glm::dvec3(0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]),
                                                         0.5 * (b.lo[2] + b.hi[2]));
  if (c.contains("view_up")) {
    s.view_up = vec3_of(c["view_up"]);
  } else {  // as `tetcast render`: +z, or +y when the view is closer to parallel to z
    const glm::dvec3 d = s.focal_point - s.position;
    s.view_up = std::abs(d.z) <= std::abs(d.y) ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  }
  if (c.contains("view_angle")) s.view_angle = c["view_angle"].cast<double>();
  if (c.contains("parallel_scale")) {
    s.parallel = true;
    s.parallel_scale = c["parallel_scale"].cast<double>();
  }
  if (c.contains("clipping_range")) s.clipping_range = c["clipping_range"].cast<std::pair<double, double>>();
  camera.scene = s;
}

// The shading keywords, checked by tetcast/__init__.py for their types:
// shade, ambient, diffuse, specular, specular_power, light_dir (or None),
// normals, gradient_opacity (a list of (magnitude, opacity) pairs).
Shading shading_of(const py::dict& d) {
  Shading s;
  s.shade = d["shade"].cast<bool>();
  s.ambient = d["ambient"].cast<double>();
  s.diffuse = d["diffuse"].cast<double>();
  s.specular = d["specular"].cast<double>();
  s.specular_power = d["specular_power"].cast<double>();
  if (!d["light_dir"].is_none()) {
    const auto l = d["light_dir"].cast<std::array<double, 3>>();
    s.light_dir = glm::dvec3(l[0], l[1], l[2]);
  }
  const std::string normals = d["normals"].cast<std::string>();
  const std::optional<Normals> n = parse_normals(normals);
  if (!n) throw py::value_error("normals: '" + normals + "' is not 'flat' or 'smooth'");
  s.normals = *n;
  for (const auto& p : d["gradient_opacity"].cast<std::vector<std::pair<double, double>>>())
    s.gradient_opacity.push_back({p.first, p.second});
  return s;
}

py::tuple render_mesh(const MeshHandle& h, std::array<double, 3> view_dir, std::optional<std::array<double, 3>> up,
                      double zoom, int width, int height, const py::object& tf, const std::string& integrator,
                      std::optional<std::pair<double, double>> scalar_range, double unit_distance, double max_alpha,
                      std::array<double, 4> background, int threads, const std::string& isa,
                      const std::string& colormap, const py::dict& camera, const py::object& depth_limit,
                      std::optional<double> depth_opacity, const std::string& blend,
                      const std::vector<double>& iso, std::optional<std::array<double, 3>> iso_color,
                      double iso_opacity, const py::dict& shading, const py::object& progress) {
  RenderOptions o;
  o.shading = shading_of(shading);
  if (!camera.empty()) set_scene_camera(camera, o.camera, mesh_info(*h.prepared).bounds);
  std::vector<float> limit;
  if (!depth_limit.is_none()) {
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(depth_limit);
    if (!a || a.ndim() != 2 || a.shape(0) != height || a.shape(1) != width)
      throw py::value_error("depth_limit: expected an array of shape (" + std::to_string(height) + ", " +
                            std::to_string(width) + ")");
    limit.assign(a.data(), a.data() + a.size());
    o.depth_limit = limit;
  }
  o.depth_opacity = depth_opacity;
  o.camera.view_dir = {view_dir[0], view_dir[1], view_dir[2]};
  if (up) o.camera.up = glm::dvec3((*up)[0], (*up)[1], (*up)[2]);
  o.camera.zoom = zoom;
  o.camera.width = width;
  o.camera.height = height;
  if (!tf.is_none() && !colormap.empty()) throw py::value_error("give either tf or colormap, not both");
  o.transfer = transfer_of(tf, *h.prepared, colormap, scalar_range);
  const std::optional<Integrator> chosen = parse_integrator(integrator);
  if (!chosen) throw py::value_error("integrator: '" + integrator + "' is not 'exact' or 'paper'");
  o.integrator = *chosen;
  const std::optional<BlendMode> mode = parse_blend(blend);
  if (!mode) {
    std::string names;
    for (const char* n : blend_names()) names += std::string(names.empty() ? "" : ", ") + n;
    throw py::value_error("blend: '" + blend + "' is not one of " + names);
  }
  o.blend = *mode;
  if (iso.size() > kMaxIsoValues)
    throw py::value_error("iso: at most " + std::to_string(kMaxIsoValues) + " values, got " +
                          std::to_string(iso.size()));
  o.iso_values = iso;
  if (iso_color) o.iso_color = glm::dvec3((*iso_color)[0], (*iso_color)[1], (*iso_color)[2]);
  o.iso_opacity = iso_opacity;
  o.scalar_range = scalar_range;
  // 0: ParaView's unit distance for this mesh, as `tetcast render`.
  o.unit_distance = unit_distance > 0 ? unit_distance : mesh_unit_distance(*h.prepared);
  o.max_alpha = max_alpha;
  o.background = {background[0], background[1], background[2], background[3]};
  o.threads = threads;
  o.isa = parse_isa(isa);
  if (!isa_supported(o.isa))
    throw Error(std::string("isa ") + isa + ": this CPU does not support it (best here: " + isa_name(best_isa()) + ")");
  std::shared_ptr<const PreparedMesh> keep = h.prepared;
  std::shared_ptr<FrameBuffers> frame = h.frame;
  RenderResult r;
  MeshInfo info;
  double call_seconds = 0;
  std::atomic<bool> cancel{false};
  o.cancel = &cancel;
  ProgressRelay relay(progress);
  o.progress = relay.callback();
  std::exception_ptr error;
  render_workers().run(
      [&] {
        try {
          const auto t0 = std::chrono::steady_clock::now();
          r = render(*keep, o, *frame);
          call_seconds = seconds_since(t0);  // the library call alone, for the overhead benchmark
          info = mesh_info(*keep);
        } catch (...) {
          error = std::current_exception();
        }
      },
      cancel, &relay);
  if (error) std::rethrow_exception(error);
  py::object depth = py::none();
  if (!r.depth.empty()) {
    py::array_t<float> d({py::ssize_t(height), py::ssize_t(width)});
    std::copy(r.depth.begin(), r.depth.end(), d.mutable_data());
    depth = d;
  }
  return py::make_tuple(image_array(std::move(r.image)), stats_of(r.stats, info, o.unit_distance), call_seconds,
                        depth);
}

Image image_from(const py::array& array) {
  if (array.ndim() != 3 || array.shape(2) != 4)
    throw py::value_error("image: expected an array of shape (H, W, 4), got " + shape_text(array));
  if (array.shape(0) < 1 || array.shape(1) < 1 || array.shape(0) > 65536 || array.shape(1) > 65536)
    throw py::value_error("image: width and height must be in 1..65536, got shape " + shape_text(array));
  if (array.dtype().kind() != 'f') throw py::type_error("image: expected float pixels, got " + dtype_text(array));
  auto c = contiguous<float>(array);
  Image image;
  image.height = int(array.shape(0));
  image.width = int(array.shape(1));
  image.rgba.assign(c.data(), c.data() + c.size());
  return image;
}

void save_image(const py::array& array, const std::string& path) {
  Image image = image_from(array);
  py::gil_scoped_release release;
  write_image(image, path);
}

// PNG bytes of an image (for notebooks), encoded in memory.
py::bytes png_bytes(const py::array& array) {
  Image image = image_from(array);
  std::string bytes;
  {
    py::gil_scoped_release release;
    bytes = encode_image(image, "image.png");
  }
  return py::bytes(bytes);
}

}  // namespace

PYBIND11_MODULE(_tetcast, m) {
  m.doc() = "The compiled core of tetcast; use the package `tetcast`.";
  py::register_exception<Error>(m, "Error", PyExc_RuntimeError);

  py::class_<MeshHandle>(m, "MeshHandle")
      .def_property_readonly("point_count", [](const MeshHandle& h) { return h.mesh().point_count(); })
      .def_property_readonly("tet_count", [](const MeshHandle& h) { return h.mesh().tet_count(); })
      .def_property_readonly("scalar_name", [](const MeshHandle& h) { return scalar_name(*h.prepared); })
      .def_property_readonly("time_steps",
                             [](const MeshHandle& h) {
                               return h.series ? h.series->get().times : std::vector<double>{};
                             })
      .def_property_readonly("time_step", &MeshHandle::step_index)
      .def_property_readonly("shares_geometry_with",
                             [](const MeshHandle& h) {
                               return py::cpp_function([p = h.prepared](const MeshHandle& o) {
                                 return share_geometry(*p, *o.prepared);
                               });
                             })
      .def_property_readonly("source", [](const MeshHandle& h) { return h.mesh().source; })
      .def_property_readonly("build_seconds", [](const MeshHandle& h) { return h.build_seconds; })
      .def_property_readonly("prepare_seconds", [](const MeshHandle& h) { return prepare_seconds(*h.prepared); })
      .def_property_readonly("array_names",
                             [](const MeshHandle& h) {
                               std::vector<std::string> names;
                               for (const ArraySummary& a : h.mesh().origin.arrays) names.push_back(a.name);
                               return names;
                             })
      .def("points", &points_of)
      .def("tets", [](py::object self) {
        const MeshHandle& h = self.cast<const MeshHandle&>();
        return view(h.mesh().tets.data(), {py::ssize_t(h.mesh().tet_count()), 4}, self);
      })
      .def("scalars", [](py::object self) {
        const MeshHandle& h = self.cast<const MeshHandle&>();
        const std::vector<double>& v = prepared_point_scalars(*h.prepared);
        return view(v.data(), {py::ssize_t(v.size())}, self);
      })
      .def("cell_scalars", [](py::object self) {
        const MeshHandle& h = self.cast<const MeshHandle&>();
        const std::vector<double>& v = prepared_cell_scalars(*h.prepared);
        return view(v.data(), {py::ssize_t(v.size())}, self);
      })
      .def("info", &info_of)
      .def_property_readonly("frame_bytes_held", [](const MeshHandle& h) { return h.frame->bytes(); })
      .def("release_frame", [](const MeshHandle& h) { return h.frame->release(); });

  m.def("from_arrays", &from_arrays, py::arg("points"), py::arg("cells"), py::arg("offsets"), py::arg("cell_types"),
        py::arg("faces"), py::arg("face_offsets"), py::arg("point_data"), py::arg("cell_data"), py::arg("scalar"),
        py::arg("cell_data_mode"), py::arg("threads"), py::arg("progress") = py::none());
  m.def("load", &load, py::arg("path"), py::arg("scalar"), py::arg("cell_data"), py::arg("time_step"),
        py::arg("q_file"), py::arg("threads"), py::arg("progress") = py::none());
  m.def("demo_mesh", &demo_mesh, py::arg("threads"));
  m.def("with_scalars", &with_scalars_of, py::arg("mesh"), py::arg("values"), py::arg("association"));
  m.def("with_time_step", &with_time_step_of, py::arg("mesh"), py::arg("step"), py::arg("threads"));
  m.def("render", &render_mesh, py::arg("mesh"), py::arg("view_dir"), py::arg("up"), py::arg("zoom"),
        py::arg("width"), py::arg("height"), py::arg("tf"), py::arg("integrator"), py::arg("scalar_range"),
        py::arg("unit_distance"), py::arg("max_alpha"), py::arg("background"), py::arg("threads"), py::arg("isa"),
        py::arg("colormap"), py::arg("camera"), py::arg("depth_limit"), py::arg("depth_opacity"),
        py::arg("blend"), py::arg("iso"), py::arg("iso_color"), py::arg("iso_opacity"), py::arg("shading"),
        py::arg("progress") = py::none());
  m.def("save", &save_image, py::arg("image"), py::arg("path"));
  m.def("png_bytes", &png_bytes, py::arg("image"));
  m.def("isa_supported", [](const std::string& name) { return isa_supported(parse_isa(name)); });
  m.def("version", [] { return std::string(TETCAST_VERSION); });
  m.def("best_isa", [] { return std::string(isa_name(best_isa())); });
  m.def("cell_type_name", [](int type) -> std::optional<std::string> {
    const char* n = cell_type_name(type);
    return n ? std::optional<std::string>(n) : std::nullopt;
  });
}
