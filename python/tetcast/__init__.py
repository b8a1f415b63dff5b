"""tetcast: ray casting of scalar fields on unstructured meshes, from Python.

    import tetcast
    mesh = tetcast.load("bluntfinxyz.bin", q_file="bluntfinq.bin")
    image = tetcast.render(mesh, view_dir=(-1, -1, -1), size=(512, 512))
    tetcast.save(image, "bluntfin.png")

A :class:`Mesh` is prepared (Prep.I: orientation, connectivity) when it is
made and keeps that preparation for every render, so the cost of a frame is
only that of the view (Prep.II, visibility, ray casting). Renders release
the GIL and may run from several threads at once on the same mesh.

Images are numpy arrays of shape (H, W, 4), float32, premultiplied RGBA,
rows from the top, with the frame's statistics in ``image.stats``; for
matplotlib's ``imshow`` take ``image.straight()`` (or
``tetcast.composite(image, background)`` for opaque RGB). Ctrl-C stops a
render within a fraction of a second (KeyboardInterrupt).
"""
from __future__ import annotations

import math
import numbers
import os
from typing import Any, Callable, Dict, Iterable, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _tetcast as _core

Error = _core.Error
Error.__doc__ = "An error reported by the tetcast library (bad file, bad mesh, ...), with its message."
Error.__module__ = "tetcast"

__all__ = ["Error", "Image", "Mesh", "composite", "demo", "load", "orbit", "render", "save", "best_isa",
           "isa_supported", "__version__"]


#: the version of tetcast the module was built from (CMake's project version)
__version__: str = _core.version()

# meshio's cell block names -> VTK cell type numbers (the ones tetcast
# renders, and the lower-dimensional ones it skips).
MESHIO_CELL_TYPES: Dict[str, int] = {
    "vertex": 1, "line": 3, "triangle": 5, "polygon": 7, "quad": 9,
    "tetra": 10, "hexahedron": 12, "wedge": 13, "pyramid": 14,
    "line3": 21, "triangle6": 22, "quad8": 23, "tetra10": 24, "hexahedron20": 25,
    "wedge15": 26, "pyramid13": 27, "quad9": 28, "hexahedron27": 29, "wedge18": 32,
    "hexahedron24": 33, "triangle7": 34, "line4": 35, "pyramid14": 37,
}


def _vector3(value: Sequence[float], what: str) -> Tuple[float, float, float]:
    try:
        v = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise TypeError(f"{what}: expected 3 numbers, got {value!r}") from None
    if len(v) != 3 or not all(math.isfinite(c) for c in v):
        raise ValueError(f"{what}: expected 3 finite numbers, got {value!r}")
    return v  # type: ignore[return-value]


def _positive(value: float, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{what}: expected a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{what}: expected a positive number, got {value!r}")
    return v


def _integer(value: Any, what: str) -> int:
    """An integer given as one (int, numpy integer), not a float or a bool."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{what}: expected an integer, got {value!r}")
    return int(value)


def _size(size: Union[int, str, Sequence[int]]) -> Tuple[int, int]:
    if isinstance(size, str):  # as the command line's --size: "W" or "WxH"
        parts = size.lower().split("x")
        if len(parts) > 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"size: expected W, (W, H) or a string 'W' or 'WxH', got {size!r}")
        w, h = (int(parts[0]), int(parts[-1]))
    elif isinstance(size, numbers.Integral) and not isinstance(size, bool):
        w = h = int(size)
    else:
        try:
            items = list(size)
        except TypeError:
            raise TypeError(f"size: expected W or (W, H), got {size!r}") from None
        if len(items) != 2:
            raise TypeError(f"size: expected W or (W, H), got {size!r}")
        w, h = (_integer(s, "size") for s in items)
    if w <= 0 or h <= 0 or w > 65536 or h > 65536:
        raise ValueError(f"size: width and height must be in 1..65536, got {size!r}")
    return w, h


# The largest thread count the library takes (a C int; more threads than
# this are never useful).
_MAX_THREADS = 1 << 16


def _threads(threads: Any) -> int:
    n = _integer(threads, "threads")
    if not 0 <= n <= _MAX_THREADS:
        raise ValueError(f"threads: expected 0 (all cores) to {_MAX_THREADS}, got {threads!r}")
    return n


def _progress(progress: Any) -> Any:
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable (stage, fraction), got {type(progress).__name__}")
    return progress


def _path(path: Any, what: str) -> str:
    """A file name as the library takes it: str or os.PathLike, no NUL (which
    would cut the name short)."""
    try:
        p = os.fspath(path)
    except TypeError:
        raise TypeError(f"{what}: expected a path (str or os.PathLike), got {type(path).__name__}") from None
    if isinstance(p, bytes):
        p = os.fsdecode(p)
    if "\0" in p:
        raise ValueError(f"{what}: the path contains a NUL character: {p!r}")
    return p


class Mesh:
    """A tetrahedral mesh, prepared for rendering.

    ``Mesh(points, cells, point_data=None, *, cell_types=None, cell_data=None, scalar=None, ...)``

    As the library's ``TetMesh::from_arrays(xyz, tets, scalars)``, the third
    argument is the point data (a (N,) array of point scalars, or a dict);
    every other argument is given by keyword.

    points
        (N, 3) float32 or float64 coordinates. They are always copied: the
        library keeps coordinates as three float64 arrays (x, y, z), so no
        numpy layout can be shared with it.
    cells
        * (M, 4) point ids of tetrahedra (``cell_types`` None), or
        * (M, k) point ids with ``cell_types`` (one VTK type number for all
          cells, or an (M,) array), e.g. (M, 8) with ``cell_types=12`` for
          hexahedra, or
        * a flat connectivity array with ``offsets`` (VTK 9's layout: M+1
          offsets from 0, or M start offsets) and ``cell_types``, or
        * a flat count-prefixed stream (n, id_1 .. id_n, n, ...), as legacy
          VTK files hold it, with ``cell_types``.
        int32 or int64 ids (any integer type). Polyhedra (type 42) also need
        ``faces`` (per face: its point count, then its ids) and
        ``face_offsets`` (M+1 offsets into ``faces``).
    point_data, cell_data
        dicts of name -> (N,) or (N, k) arrays (one row per point or cell);
        a bare array for ``point_data`` is named "scalar".
    scalar
        the array to render: NAME, or NAME:x|y|z|N|magnitude for a component
        of a vector; None picks the first point array, else the first cell
        array. ``cell_data_mode`` "exact" renders cell data constant per cell,
        "average" averages it to the points first.

    Every 3D cell type VTK defines is split into tetrahedra that conform
    across shared faces (the library's tetrahedralisation stage); lower-
    dimensional cells are skipped. Bad shapes, dtypes, out-of-range ids or
    non-finite coordinates raise ValueError or TypeError; problems the
    library finds in the mesh raise :class:`tetcast.Error`.

    The mesh is prepared (Prep.I) when it is made; renders reuse it.
    ``progress``: a callable ``progress(stage, fraction)`` called as the
    cells are split ("split") and the mesh prepared ("prepare"), on this
    thread with the GIL held (see :func:`render`); an exception it raises
    ends the work and is raised here.
    ``mesh.tets`` and ``mesh.scalars`` are read-only views of the prepared
    mesh (its tets are oriented and degenerate ones dropped, so they may
    differ from the cells given).
    """

    _handle: Any

    def __init__(self, points: Any, cells: Any, point_data: Any = None, *, cell_types: Any = None,
                 cell_data: Any = None, scalar: Optional[str] = None, offsets: Any = None,
                 faces: Any = None, face_offsets: Any = None, cell_data_mode: str = "exact",
                 threads: int = 0, progress: Optional[Callable[[str, float], Any]] = None) -> None:
        points = np.asarray(points)
        cells = np.asarray(cells)
        if point_data is not None and not isinstance(point_data, dict):
            if np.ndim(point_data) == 0:
                raise TypeError("Mesh: the third argument is the point data (one value per point, or a "
                                f"dict of arrays), got {point_data!r}; give cell types as cell_types=...")
            point_data = {"scalar": point_data}
        self._handle = _core.from_arrays(points, cells, offsets, cell_types, faces, face_offsets,
                                         point_data, cell_data, scalar or "", cell_data_mode,
                                         _threads(threads), _progress(progress))

    @classmethod
    def _wrap(cls, handle: Any) -> "Mesh":
        mesh = cls.__new__(cls)
        mesh._handle = handle
        return mesh

    @classmethod
    def from_vtk(cls, dataset: Any, scalar: Optional[str] = None, cell_data_mode: str = "exact") -> "Mesh":
        """A Mesh from a VTK data set (vtkUnstructuredGrid, or any vtkDataSet,
        e.g. a vtkStructuredGrid or vtkImageData, whose cells are taken as
        an unstructured grid), with its point and cell arrays. Needs VTK's
        Python modules (vtkmodules)."""
        from ._vtk import arrays_from_vtk
        a = arrays_from_vtk(dataset)
        return cls(a["points"], a["connectivity"], a["point_data"], cell_types=a["types"],
                   cell_data=a["cell_data"], scalar=scalar, offsets=a["offsets"], faces=a.get("faces"), face_offsets=a.get("face_offsets"),
                   cell_data_mode=cell_data_mode)

    @classmethod
    def from_meshio(cls, mesh: Any, scalar: Optional[str] = None, cell_data_mode: str = "exact") -> "Mesh":
        """A Mesh from a meshio.Mesh: its cell blocks (names mapped to VTK
        cell types), point_data and cell_data (one array per block,
        concatenated). Needs only the meshio.Mesh object."""
        types: List[np.ndarray] = []
        connectivity: List[np.ndarray] = []
        offsets: List[np.ndarray] = [np.zeros(1, dtype=np.int64)]
        count = 0
        for block in mesh.cells:
            if block.type not in MESHIO_CELL_TYPES:
                raise ValueError(f"from_meshio: cell type {block.type!r} has no VTK equivalent tetcast knows")
            data = np.asarray(block.data)
            if data.ndim != 2:
                raise ValueError(f"from_meshio: cell block {block.type!r} is not a 2-D array of ids "
                                 "(polyhedra are not supported)")
            m, k = data.shape
            types.append(np.full(m, MESHIO_CELL_TYPES[block.type], dtype=np.uint8))
            connectivity.append(data.reshape(-1))
            offsets.append(count + k * np.arange(1, m + 1, dtype=np.int64))
            count += m * k
        if not types:
            raise ValueError("from_meshio: the mesh has no cells")
        cell_data = {name: np.concatenate([np.asarray(b) for b in blocks])
                     for name, blocks in mesh.cell_data.items()}
        return cls(np.asarray(mesh.points, dtype=np.float64)[:, :3], np.concatenate(connectivity),
                   dict(mesh.point_data), cell_types=np.concatenate(types), cell_data=cell_data,
                   scalar=scalar, offsets=np.concatenate(offsets), cell_data_mode=cell_data_mode)

    def info(self) -> Dict[str, Any]:
        """Facts about the mesh: the document of ``tetcast info`` (points,
        tets, triangles, boundary_triangles, render_tets, bbox, scalar_range,
        memory_bytes, format, cell_types, arrays, scalar, time_steps,
        warnings, ...; docs/formats.md), the same keys and values, and
        source, build_seconds and prepare_seconds."""
        return self._handle.info()

    @property
    def frame_bytes_held(self) -> int:
        """Bytes of working arrays (projected points, pixel lists) the mesh
        keeps from its last render for its next one."""
        return self._handle.frame_bytes_held

    def release_frame(self) -> bool:
        """Frees the working arrays kept from the last render (False while a
        render of this mesh is running: then nothing is freed)."""
        return self._handle.release_frame()

    @property
    def arrays(self) -> List[str]:
        """The names of the point and cell arrays the mesh was made from
        (any of them can be given as ``scalar`` to load() or Mesh())."""
        names = list(self._handle.array_names)
        # Meshes made without arrays of their own (the demo) have the one.
        return names or ([self.scalar_name] if self.scalar_name else [])

    @property
    def scalar_name(self) -> str:
        """The name of the rendered array."""
        return self._handle.scalar_name

    @property
    def points(self) -> np.ndarray:
        """(N, 3) float64 coordinates of the prepared mesh (a copy)."""
        return self._handle.points()

    @property
    def tets(self) -> np.ndarray:
        """(T, 4) uint32 point ids of the prepared tets (a read-only view)."""
        return self._handle.tets()

    @property
    def scalars(self) -> np.ndarray:
        """(N,) float64 rendered scalar per point (a read-only view)."""
        return self._handle.scalars()

    @property
    def cell_scalars(self) -> np.ndarray:
        """(T,) float64 scalar per tet for cell data rendered exactly, else empty (a read-only view)."""
        return self._handle.cell_scalars()

    def set_scalars(self, values: Any, association: str = "point") -> None:
        """Renders ``values`` from now on, without preparing the mesh again:
        the points, tets and their links are shared with the mesh as it was
        (a render running on another thread keeps the old values).

        association "point": one value per point given when the mesh was made
        (in that order); "cell": one per cell given (cells of any dimension,
        as numbered in the input), rendered constant within each cell.
        Raises tetcast.Error for a wrong count or a value that is not finite."""
        self._handle = _core.with_scalars(self._handle, np.asarray(values, dtype=np.float64), str(association))

    @property
    def time_steps(self) -> List[float]:
        """The time values of the file the mesh was loaded from: a .pvd's
        timesteps, a numbered file series' numbers (name_0000.vtu, ...), or
        the file's own steps (Exodus II, Gmsh); [0.0] for a file without
        steps, [] for a mesh made from arrays."""
        return list(self._handle.time_steps)

    @property
    def time_step(self) -> int:
        """The index in time_steps of the step shown."""
        return int(self._handle.time_step)

    def set_time_step(self, step: int, threads: int = 0) -> None:
        """Shows time step ``step`` (an index into time_steps): its arrays are
        read (Exodus II: only them) and put on the prepared mesh. A step whose
        points or cells differ (a moving mesh) is prepared again."""
        self._handle = _core.with_time_step(self._handle, int(step), int(threads))

    @property
    def n_points(self) -> int:
        return self._handle.point_count

    @property
    def n_tets(self) -> int:
        return self._handle.tet_count

    def __repr__(self) -> str:
        return (f"<tetcast.Mesh {self.n_points} points, {self.n_tets} tets, "
                f"scalar {self.scalar_name!r}, from {self._handle.source}>")


class Image(np.ndarray):
    """A rendered frame: an (H, W, 4) float32 numpy array of premultiplied
    RGBA (rows from the top) with the frame's statistics in ``stats`` (the
    keys of ``tetcast render --stats-json``). Shown inline by notebooks."""

    stats: Dict[str, Any]
    #: seconds the library's render() call took, without the Python layer
    call_seconds: float
    #: with render(depth_opacity=...): an (H, W) float32 array of window
    #: depths in [0, 1] where the opacity reached it (1: never); else None
    depth: Optional[np.ndarray]

    def __new__(cls, array: Any, stats: Optional[Dict[str, Any]] = None, call_seconds: float = 0.0,
                depth: Optional[np.ndarray] = None) -> "Image":
        obj = np.asarray(array, dtype=np.float32).view(cls)
        obj.stats = dict(stats or {})
        obj.call_seconds = call_seconds
        obj.depth = depth
        return obj

    def __array_finalize__(self, obj: Any) -> None:
        self.stats = getattr(obj, "stats", {})
        self.call_seconds = getattr(obj, "call_seconds", 0.0)
        self.depth = getattr(obj, "depth", None)

    def _repr_png_(self) -> bytes:
        return png(self)

    def straight(self) -> np.ndarray:
        """The image with straight (unassociated) colour: RGB divided by
        alpha where alpha > 0, black where it is 0; alpha as it is. This is
        what matplotlib's ``imshow`` expects of an RGBA array (shown as it
        is, the premultiplied image looks too dark where it is thin)."""
        return _straight(np.asarray(self))


def _straight(rgba: np.ndarray) -> np.ndarray:
    rgba = np.asarray(rgba, dtype=np.float32)
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"image: expected an array of shape (H, W, 4), got {rgba.shape}")
    alpha = np.clip(rgba[..., 3:4], 0.0, 1.0)
    out = np.zeros_like(rgba)
    np.divide(rgba[..., :3], alpha, out=out[..., :3], where=alpha > 0)
    np.clip(out[..., :3], 0.0, 1.0, out=out[..., :3])
    out[..., 3:4] = alpha
    return out


def composite(image: Any, background: Sequence[float] = (1.0, 1.0, 1.0)) -> np.ndarray:
    """The premultiplied (H, W, 4) ``image`` over an opaque ``background``
    colour (r, g, b in [0, 1], white by default): an (H, W, 3) float32 RGB
    image, colour + (1 - alpha) * background, ready for ``plt.imshow``."""
    rgba = np.asarray(image, dtype=np.float32)
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"image: expected an array of shape (H, W, 4), got {rgba.shape}")
    bg = np.asarray(background, dtype=np.float32).reshape(-1)
    if bg.shape != (3,) or not np.all((bg >= 0) & (bg <= 1)):
        raise ValueError(f"background: expected 3 numbers in [0, 1], got {background!r}")
    alpha = np.clip(rgba[..., 3:4], 0.0, 1.0)
    return np.clip(rgba[..., :3] + (1 - alpha) * bg, 0.0, 1.0)


def png(image: Any) -> bytes:
    """PNG bytes (straight 8-bit RGBA) of an (H, W, 4) premultiplied image."""
    return _core.png_bytes(np.asarray(image))


def load(path: Union[str, "os.PathLike[str]"], scalar: Optional[str] = None, cell_data: str = "exact",
         time_step: int = -1, q_file: Optional[Union[str, "os.PathLike[str]"]] = None,
         threads: int = 0, *, progress: Optional[Callable[[str, float], Any]] = None) -> Mesh:
    """Reads any mesh file tetcast knows (legacy and XML VTK, PLOT3D, the
    others of ``tetcast info``), chosen by its content, and prepares it.

    scalar: NAME or NAME:x|y|z|N|magnitude (or a PLOT3D quantity); None:
    the file's active scalars, else its first array. cell_data: "exact"
    (constant per cell) or "average" (to the points). time_step: -1 for the
    last. q_file: the PLOT3D solution file. progress: called as
    ``progress(stage, fraction)`` while the file is read ("read"), its cells
    split ("split") and the mesh prepared ("prepare"), see
    :func:`render`. Raises tetcast.Error."""
    step = _integer(time_step, "time_step")
    if not -1 <= step < 1 << 31:
        raise ValueError(f"time_step: expected -1 (the last) or an index from 0, got {time_step!r}")
    return Mesh._wrap(_core.load(_path(path, "path"), scalar or "", cell_data, step,
                                 _path(q_file, "q_file") if q_file is not None else "", _threads(threads),
                                 _progress(progress)))


def demo(threads: int = 0) -> Mesh:
    """The built-in demo mesh (two linked hollow tori, about 211k tets)."""
    return Mesh._wrap(_core.demo_mesh(_threads(threads)))


def render(mesh: Mesh, view_dir: Sequence[float] = (-1, -1, -1), up: Optional[Sequence[float]] = None,
           zoom: float = 1, size: Union[int, Sequence[int]] = (512, 512), tf: Any = None,
           integrator: str = "exact", unit_distance: Optional[float] = None, threads: int = 0,
           isa: str = "auto", scalar_range: Optional[Sequence[float]] = None,
           background: Optional[Sequence[float]] = None, max_alpha: float = 0.995,
           colormap: Optional[str] = None, position: Optional[Sequence[float]] = None,
           focal_point: Optional[Sequence[float]] = None, view_up: Optional[Sequence[float]] = None,
           view_angle: float = 30, parallel_scale: Optional[float] = None,
           clipping_range: Optional[Sequence[float]] = None, view_matrix: Any = None,
           projection_matrix: Any = None, depth_limit: Any = None,
           depth_opacity: Optional[float] = None, blend: str = "composite",
           iso: Optional[Sequence[float]] = None, iso_colors: Optional[Sequence[float]] = None,
           iso_opacity: float = 1.0, *, progress: Optional[Callable[[str, float], Any]] = None,
           shade: bool = False, ambient: float = 0.0, diffuse: float = 1.0, specular: float = 0.0,
           specular_power: float = 10.0, light_dir: Optional[Sequence[float]] = None, normals: str = "flat",
           gradient_opacity: Optional[Sequence[Sequence[float]]] = None) -> Image:
    """Renders one view of ``mesh``; the GIL is released meanwhile.

    By default an orthographic view fitted to the mesh: view_dir, up, zoom.
    A camera placed in the scene instead, with vtkCamera's parameters:
    position (then view_dir and zoom are unused), focal_point (default the
    mesh centre), view_up (default +z or +y), view_angle (vertical,
    degrees; perspective), parallel_scale (orthographic, half the image
    height), clipping_range (near, far; default fitted to the mesh). Or
    explicit 4x4 view_matrix and projection_matrix (row-major, OpenGL
    conventions, e.g. from vtkCamera). The camera may be inside the mesh.
    depth_limit: an (H, W) array of window depths in [0, 1] (a z-buffer,
    rows from the top) where rays end. depth_opacity: also return in
    ``image.depth`` where each ray's opacity reached this.

    view_dir: the direction the rays travel. up: default +z or +y, the one
    least parallel to view_dir. zoom: the image height spans the bounding
    sphere's diameter / zoom. size: W or (W, H). tf: a transfer function,
    a list of (s, r, g, b, a) points (s in [0, 255] over scalar_range,
    colour in [0, 1], a the attenuation per unit_distance) or the path of a
    transfer-function file (text or ParaView JSON); None: the automatic
    opacity from the scalar's histogram, as ``tetcast render``, coloured by
    colormap ("cool-to-warm" by default; "viridis", "inferno", "rainbow",
    "blackbody", "jet", "gray" or ParaView's names). integrator: "exact"
    or "paper" (for the composite blend). blend: how a ray's segments make
    its pixel, "composite" (emission-absorption), "maximum" or "minimum"
    (the scalar's extreme along the ray, coloured and made opaque by tf),
    "average" (its length-weighted mean, likewise) or "additive" (emission
    and opacity summed without occlusion), as vtkVolumeMapper's blend
    modes, or "isosurface" (the isosurfaces alone). iso: up to 16 values
    (data units) whose isosurfaces are drawn exactly during the walk, with
    the volume (composite) or alone; coloured by tf at each value or all by
    iso_colors (R, G, B in [0, 1]), with opacity iso_opacity; the output
    depth is then the first surface's. shade (keyword only, as the
    shading keywords after it): light the volume and the isosurfaces,
    Blinn-Phong with white light, ambient + diffuse max(n.l, 0) times the
    colour plus specular max(n.h, 0)^specular_power (defaults
    vtkVolumeProperty's: 0, 1, 0, 10), the normal the scalar's gradient
    turned to face the viewer; light_dir: the world direction towards the
    light (None: a headlight); normals: "flat" (each tet's gradient) or
    "smooth" (the points' volume-weighted mean gradients, interpolated);
    gradient_opacity: (magnitude, opacity) pairs, magnitudes ascending in
    data units per world unit, a piecewise-linear function that multiplies
    the volume's attenuation (vtkVolumeProperty's gradient opacity), with
    or without shade. Composite and isosurface blends, point data only.
    unit_distance: attenuation is per this distance (None:
    ParaView's default for the mesh, the bounding-box diagonal over the
    cube root of the cell count).
    threads: 0 for all cores. isa: "auto", "scalar", "sse4", "avx2",
    "avx512" (x86-64) or "neon" (arm64). scalar_range: (lo, hi) mapped to [0, 255] (None: the data's).
    background: straight RGBA behind the volume (None: transparent).
    max_alpha: early ray termination opacity (1 disables it).
    progress: a callable, ``progress(stage, fraction)``, called as the frame's
    tiles are cast ("frame", fractions from 0 to 1, never going back, about
    100 calls at most), on this thread with the GIL held. An exception it
    raises cancels the render (as Ctrl-C does) and is raised here; the mesh
    stays usable. ``load`` and ``Mesh`` take it too (stages "read", "split",
    "prepare").
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"render: expected a tetcast.Mesh, got {type(mesh).__name__}")
    w, h = _size(size)
    if isinstance(tf, (os.PathLike, str)):
        tf = _path(tf, "tf")
    if tf is not None and not isinstance(tf, str):
        tf = [tuple(p) for p in tf]
    rng = None
    if scalar_range is not None:
        lo, hi = (float(v) for v in scalar_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"scalar_range: expected finite lo < hi, got {scalar_range!r}")
        rng = (lo, hi)
    bg = (0.0, 0.0, 0.0, 0.0)
    if background is not None:
        bg = tuple(float(c) for c in background)  # type: ignore[assignment]
        if len(bg) != 4 or not all(0 <= c <= 1 for c in bg):
            raise ValueError(f"background: expected 4 numbers in [0, 1], got {background!r}")
    max_alpha = float(max_alpha)
    if not 0 < max_alpha <= 1:
        raise ValueError(f"max_alpha: expected a number in (0, 1], got {max_alpha!r}")
    threads = _threads(threads)
    camera = _scene_camera(position, focal_point, view_up, view_angle, parallel_scale, clipping_range,
                           view_matrix, projection_matrix)
    if depth_opacity is not None:
        depth_opacity = float(depth_opacity)
        if not 0 <= depth_opacity <= 1:
            raise ValueError(f"depth_opacity: expected a number in [0, 1], got {depth_opacity!r}")
    pixels, stats, call_seconds, depth = _core.render(
        mesh._handle, _vector3(view_dir, "view_dir"), None if up is None else _vector3(up, "up"),
        _positive(zoom, "zoom"), w, h, tf, integrator, rng,
        0.0 if unit_distance is None else _positive(unit_distance, "unit_distance"),
        max_alpha, bg, threads, isa, "" if colormap is None else str(colormap),
        camera, depth_limit, depth_opacity, str(blend), _iso_values(iso),
        None if iso_colors is None else _color3(iso_colors, "iso_colors"), _unit_interval(iso_opacity, "iso_opacity"),
        _shading(shade, ambient, diffuse, specular, specular_power, light_dir, normals, gradient_opacity),
        _progress(progress))
    return Image(pixels, stats, call_seconds, depth)


def _shading(shade: Any, ambient: Any, diffuse: Any, specular: Any, specular_power: Any, light_dir: Any,
             normals: Any, gradient_opacity: Any) -> Dict[str, Any]:
    """The shading keywords, checked, for _core.render (which checks the ranges)."""
    if not isinstance(shade, (bool, np.bool_)):
        raise TypeError(f"shade: expected True or False, got {shade!r}")
    pairs = []
    if gradient_opacity is not None:
        for p in gradient_opacity:
            pair = tuple(float(v) for v in p)
            if len(pair) != 2:
                raise ValueError(f"gradient_opacity: expected (magnitude, opacity) pairs, got {p!r}")
            pairs.append(pair)
        if not pairs:
            raise ValueError("gradient_opacity: expected at least one (magnitude, opacity) pair")
    return {"shade": bool(shade), "ambient": float(ambient), "diffuse": float(diffuse),
            "specular": float(specular), "specular_power": float(specular_power),
            "light_dir": None if light_dir is None else _vector3(light_dir, "light_dir"),
            "normals": str(normals), "gradient_opacity": pairs}


def _iso_values(iso: Any) -> list:
    """The iso values as finite floats (at most 16, checked by the core)."""
    if iso is None:
        return []
    values = [float(v) for v in np.atleast_1d(np.asarray(iso, dtype=float))]
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"iso: expected finite numbers, got {iso!r}")
    return values


def _color3(color: Any, what: str) -> tuple:
    c = tuple(float(v) for v in color)
    if len(c) != 3 or not all(0 <= v <= 1 for v in c):
        raise ValueError(f"{what}: expected 3 numbers in [0, 1], got {color!r}")
    return c


def _unit_interval(value: Any, what: str) -> float:
    v = float(value)
    if not 0 <= v <= 1:
        raise ValueError(f"{what}: expected a number in [0, 1], got {value!r}")
    return v


def _scene_camera(position: Any, focal_point: Any, view_up: Any, view_angle: float, parallel_scale: Any,
                  clipping_range: Any, view_matrix: Any, projection_matrix: Any) -> Dict[str, Any]:
    """The keywords of a camera placed in the scene, checked, for _core.render."""
    camera: Dict[str, Any] = {}
    if (view_matrix is None) != (projection_matrix is None):
        raise ValueError("view_matrix and projection_matrix go together")
    if view_matrix is not None:
        if position is not None:
            raise ValueError("give position or the matrices, not both")
        for name, m in (("view_matrix", view_matrix), ("projection_matrix", projection_matrix)):
            a = np.asarray(m, dtype=float)
            if a.shape != (4, 4) or not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: expected a finite 4x4 matrix, got shape {a.shape}")
            camera[name] = a.tolist()
        return camera
    if position is None:
        if any(v is not None for v in (focal_point, view_up, parallel_scale, clipping_range)):
            raise ValueError("focal_point, view_up, parallel_scale and clipping_range need position")
        return camera
    camera["position"] = _vector3(position, "position")
    if focal_point is not None:
        camera["focal_point"] = _vector3(focal_point, "focal_point")
    if view_up is not None:
        camera["view_up"] = _vector3(view_up, "view_up")
    camera["view_angle"] = _positive(view_angle, "view_angle")
    if parallel_scale is not None:
        camera["parallel_scale"] = _positive(parallel_scale, "parallel_scale")
    if clipping_range is not None:
        near, far = (float(v) for v in clipping_range)
        camera["clipping_range"] = (near, far)
    return camera


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of v about the unit vector axis."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1 - c)


def orbit(mesh: Mesh, frames: int = 36, view_dir: Sequence[float] = (-1, -1, -1),
          up: Optional[Sequence[float]] = None, **render_options: Any) -> Iterator[Image]:
    """Yields ``frames`` views around the up axis (as ``tetcast orbit``): the
    view direction turns by 360/frames degrees per frame about ``up``
    (default +z or +y, the one least parallel to view_dir), which stays the
    images' up. Other keywords are those of render()."""
    if int(frames) <= 0:
        raise ValueError(f"frames: expected a positive number, got {frames!r}")
    view = np.array(_vector3(view_dir, "view_dir"))
    if not np.any(view):
        raise ValueError("view_dir: must not be zero")
    view /= np.linalg.norm(view)
    if up is None:
        axis = np.array((0.0, 0.0, 1.0) if abs(view[2]) <= abs(view[1]) else (0.0, 1.0, 0.0))
    else:
        axis = np.array(_vector3(up, "up"))
        if not np.any(axis):
            raise ValueError("up: must not be zero")
    unit_axis = axis / np.linalg.norm(axis)
    for k in range(int(frames)):
        direction = _rotate(view, unit_axis, 2 * math.pi * k / int(frames))
        yield render(mesh, view_dir=tuple(direction), up=tuple(axis), **render_options)


def animate(mesh: Mesh, steps: Optional[Iterable[int]] = None, range_per_step: bool = False,
            **render_options: Any) -> Iterator[Image]:
    """Yields one image per time step of the file ``mesh`` was loaded from
    (``steps``: indices into mesh.time_steps, default all), as ``tetcast
    animate``: each step's arrays go onto the prepared mesh (see
    Mesh.set_time_step), which is left at the last step shown. The scalar
    range is the same for every frame, over all the steps yielded (read
    once before the first frame), unless ``scalar_range`` is given or
    ``range_per_step`` is true. Other keywords are those of render()."""
    chosen = list(range(len(mesh.time_steps))) if steps is None else [int(k) for k in steps]
    if not chosen:
        return
    options = dict(render_options)
    if "scalar_range" not in options and not range_per_step:
        lo, hi = math.inf, -math.inf
        for k in chosen:
            mesh.set_time_step(k)
            values = mesh.cell_scalars if mesh.cell_scalars.size else mesh.scalars
            lo, hi = min(lo, float(values.min())), max(hi, float(values.max()))
        options["scalar_range"] = (lo, hi)
    for k in chosen:
        mesh.set_time_step(k)
        yield render(mesh, **options)


def save(image: Any, path: Union[str, "os.PathLike[str]"]) -> None:
    """Writes an (H, W, 4) premultiplied float image as PNG (straight 8-bit
    RGBA) or EXR (premultiplied float), by the extension. Raises tetcast.Error."""
    _core.save(np.asarray(image), _path(path, "path"))


def best_isa() -> str:
    """The packet kernels isa="auto" picks on this CPU."""
    return _core.best_isa()


def isa_supported(isa: str) -> bool:
    """Whether this CPU runs the kernels named isa."""
    return _core.isa_supported(isa)
