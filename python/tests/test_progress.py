"""progress=: called with each stage's fractions, from 0 to 1 without going
back, on the calling thread; an exception it raises ends the work and is
raised by the call, and a mesh whose render it ended renders the same image
afterwards."""
import threading

import numpy as np
import pytest

import tetcast


class Calls:
    """Every call, by stage, and the threads they came from."""

    def __init__(self):
        self.by_stage = {}
        self.threads = set()

    def __call__(self, stage, fraction):
        self.threads.add(threading.get_ident())
        self.by_stage.setdefault(stage, []).append(fraction)

    def check(self, stage, at_least):
        fractions = self.by_stage[stage]
        assert len(fractions) >= at_least, (stage, fractions)
        assert len(fractions) <= 102, (stage, len(fractions))
        assert fractions[0] == 0 and fractions[-1] == 1, (stage, fractions)
        assert all(a < b for a, b in zip(fractions, fractions[1:])), (stage, fractions)
        assert self.threads == {threading.get_ident()}


def test_every_stage_is_reported_on_the_calling_thread(box):
    points, hexes, scalar = box
    calls = Calls()
    mesh = tetcast.Mesh(points, hexes, scalar, cell_types=12, progress=calls)
    calls.check("split", 2)
    calls.check("prepare", 3)
    # (one thread: every tile is seen by the thread that reports, so the
    # count does not depend on how the tiles were shared)
    tetcast.render(mesh, size=96, threads=1, progress=calls)
    calls.check("frame", 10)


def test_load_reports_reading_too(tmp_path, box):
    points, hexes, scalar = box
    path = tmp_path / "box.vtk"
    lines = ["# vtk DataFile Version 3.0", "box", "ASCII", "DATASET UNSTRUCTURED_GRID",
             f"POINTS {len(points)} double"]
    lines += [" ".join(repr(float(v)) for v in p) for p in points]
    lines += [f"CELLS {len(hexes)} {9 * len(hexes)}"] + ["8 " + " ".join(str(int(i)) for i in h) for h in hexes]
    lines += [f"CELL_TYPES {len(hexes)}"] + ["12"] * len(hexes)
    lines += [f"POINT_DATA {len(points)}", "SCALARS s double 1", "LOOKUP_TABLE default"]
    lines += [repr(float(v)) for v in scalar]
    path.write_text("\n".join(lines) + "\n")
    calls = Calls()
    tetcast.load(path, progress=calls)
    for stage in ("read", "split", "prepare"):
        calls.check(stage, 2)


class Stop(Exception):
    pass


def test_raising_in_progress_cancels_the_render_and_the_mesh_stays_usable(box):
    points, hexes, scalar = box
    mesh = tetcast.Mesh(points, hexes, scalar, cell_types=12)
    before = np.array(tetcast.render(mesh, size=128))

    def stop_at_half(stage, fraction):
        if fraction >= 0.5:
            raise Stop(f"{stage} at {fraction}")

    with pytest.raises(Stop):
        tetcast.render(mesh, size=128, progress=stop_at_half)
    assert np.array_equal(np.array(tetcast.render(mesh, size=128)), before)


def test_raising_in_progress_ends_loading_and_preparing(box):
    points, hexes, scalar = box

    def stop_in(wanted):
        def callback(stage, fraction):
            if stage == wanted and fraction > 0:
                raise Stop(stage)
        return callback

    for stage in ("split", "prepare"):
        with pytest.raises(Stop, match=stage):
            tetcast.Mesh(points, hexes, scalar, cell_types=12, progress=stop_in(stage))
    # (and nothing is left half-made: the next mesh is whole)
    assert tetcast.Mesh(points, hexes, scalar, cell_types=12).info()["tets"] > 0


def test_progress_must_be_callable(box):
    points, hexes, scalar = box
    with pytest.raises(TypeError, match="progress"):
        tetcast.Mesh(points, hexes, scalar, cell_types=12, progress=3)
