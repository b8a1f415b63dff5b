#!/usr/bin/env python3
"""What the Python layer costs: a Blunt Fin 512^2 frame through
tetcast.render() against the library's render() call inside it, and a
Mesh built from numpy arrays of about 5 M tets beyond Prep.I.

Run: PYTHONPATH=build/python /usr/bin/python3 bench/frame/python_bench.py [--frames N]
Data: TETCAST_DATA or ../shared/data (bluntfin/).
"""
import argparse
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np

import tetcast

ROOT = pathlib.Path(__file__).resolve().parents[1]


def machine():
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} hardware threads, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()} ({sys.executable}), numpy {np.__version__}, "
            f"kernels {tetcast.best_isa()}, load average {os.getloadavg()[0]:.2f}")


def frame_overhead(frames, threads):
    data = pathlib.Path(os.environ.get("TETCAST_DATA") or ROOT.parent / "shared" / "data") / "bluntfin"
    mesh = tetcast.load(data / "bluntfinxyz.bin", q_file=data / "bluntfinq.bin")
    for _ in range(3):
        tetcast.render(mesh, size=(512, 512), threads=threads)
    walls, calls = [], []
    for _ in range(frames):
        t0 = time.perf_counter()
        image = tetcast.render(mesh, size=(512, 512), threads=threads)
        walls.append(time.perf_counter() - t0)
        calls.append(image.call_seconds)
    extra = [w - c for w, c in zip(walls, calls)]
    call, over = statistics.median(calls), statistics.median(extra)
    print(f"Blunt Fin 512x512, view -1,-1,-1, exact, threads={threads or 'all'}, {frames} frames after 3 warm-up:")
    print(f"  library render() call  median {call * 1e3:8.3f} ms  (min {min(calls) * 1e3:.3f}, max {max(calls) * 1e3:.3f})")
    print(f"  tetcast.render() wall  median {statistics.median(walls) * 1e3:8.3f} ms")
    print(f"  Python layer           median {over * 1e3:8.3f} ms  (min {min(extra) * 1e3:.3f}, max {max(extra) * 1e3:.3f})"
          f"  = {100 * over / call:.2f}% of the call (target <= 2%)")


def structured_tets(ni, nj, nk):
    """Points, tets (checkerboard 5-tet split of every hex) and a scalar of
    an ni x nj x nk grid, made with numpy alone."""
    axes = [np.linspace(0, 1, n) for n in (ni, nj, nk)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    k, j, i = np.meshgrid(np.arange(nk - 1), np.arange(nj - 1), np.arange(ni - 1), indexing="ij")
    base = (i + ni * (j + nj * k)).ravel()
    sx, sy, sz = 1, ni, ni * nj
    corner = np.stack([base, base + sx, base + sx + sy, base + sy,
                       base + sz, base + sz + sx, base + sz + sx + sy, base + sz + sy], axis=1)
    even = np.array([[0, 1, 3, 4], [1, 2, 3, 6], [1, 4, 5, 6], [3, 4, 6, 7], [1, 3, 4, 6]])
    odd = np.array([[0, 1, 2, 5], [0, 2, 3, 7], [0, 4, 5, 7], [2, 5, 6, 7], [0, 2, 5, 7]])
    parity = ((i + j + k).ravel() & 1).astype(bool)
    tets = np.where(parity[:, None, None], corner[:, odd], corner[:, even]).reshape(-1, 4)
    scalar = np.sin(4 * points[:, 0]) + points[:, 1] * points[:, 2]
    return points, tets.astype(np.int32), scalar


def mesh_construction(repeats, dims):
    points, tets, scalar = structured_tets(*dims)
    print(f"Mesh from numpy: {len(points)} points (float64), {len(tets)} tets (int32), one float64 scalar, "
          f"{repeats} runs:")
    rows = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        mesh = tetcast.Mesh(points, tets, point_data=scalar)
        wall = time.perf_counter() - t0
        info = mesh.info()
        rows.append((wall, info["build_seconds"], info["prepare_seconds"]))
        del mesh
    for wall, build, prep in rows:
        print(f"  Mesh(...) {wall * 1e3:8.1f} ms = arrays to mesh {build * 1e3:7.1f} ms"
              f" + Prep.I {prep * 1e3:7.1f} ms; beyond Prep.I {(wall - prep) * 1e3:7.1f} ms (target < 50 ms)")
    print(f"  median beyond Prep.I {statistics.median(r[0] - r[2] for r in rows) * 1e3:.1f} ms")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dims", type=int, nargs=3, default=(110, 110, 85),
                        help="grid points; 110 110 85 gives 4.99 M tets")
    args = parser.parse_args()
    print("machine:", machine())
    print("command:", " ".join([sys.executable] + sys.argv))
    for threads in (0, 1):
        frame_overhead(args.frames, threads)
    mesh_construction(args.repeats, args.dims)


if __name__ == "__main__":
    main()
