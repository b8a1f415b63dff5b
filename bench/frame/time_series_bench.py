"""Per-step cost of `tetcast animate` (a step's arrays read, put on the
prepared mesh, one frame) against preparing every step afresh (`tetcast
render` of the step: read whole, split, Prep.I, one frame), on a generated
series: an N^3-point grid split into 5 tets per hex by VTK's
vtkDataSetTriangleFilter (ParaView's Tetrahedralize), with a point array "f"
and a cell array "g" that change every step, written
  DIR/grid.pvd + DIR/grid/grid_K.vtu  by VTK's XML writer (raw appended, as ParaView saves), and
  DIR/grid.exo                         by VTK's Exodus II writer (all steps in one file).
Usage: python3 time_series_bench.py TETCAST DIR [--points N] [--steps S] [--size W] [--threads T]
Prints per step: read, update and frame seconds (animate) and the whole
re-prepared render; then the medians and the target's ratio
(read + update + frame) / (read + 1.2 frame)."""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.util.vtkAlgorithm import VTKPythonAlgorithmBase
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkUnstructuredGrid
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as SDDP
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkIOExodus import vtkExodusIIWriter
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter


def grid(n):
    image = vtkImageData()
    image.SetDimensions(n, n, n)
    image.SetSpacing(1.0 / (n - 1), 1.0 / (n - 1), 1.0 / (n - 1))
    split = vtkDataSetTriangleFilter()
    split.SetInputData(image)
    split.Update()
    out = vtkUnstructuredGrid()
    out.DeepCopy(split.GetOutput())
    return out


def set_arrays(ug, pts, centres, t):
    f = np.sin(6 * pts[:, 0] + t) * np.cos(4 * pts[:, 1]) + pts[:, 2] * (1 + t)
    g = np.cos(9 * centres[:, 0] + 3 * t) * centres[:, 1]
    for data, name, values in ((ug.GetPointData(), "f", f), (ug.GetCellData(), "g", g)):
        a = numpy_to_vtk(np.ascontiguousarray(values), deep=1)
        a.SetName(name)
        data.RemoveArray(name)
        data.AddArray(a)


class Series(VTKPythonAlgorithmBase):
    def __init__(self, ug, pts, centres, times):
        super().__init__(nInputPorts=0, nOutputPorts=1, outputType="vtkUnstructuredGrid")
        self.ug, self.pts, self.centres, self.times = ug, pts, centres, times

    def RequestInformation(self, request, inInfo, outInfo):
        info = outInfo.GetInformationObject(0)
        info.Set(SDDP.TIME_STEPS(), self.times, len(self.times))
        info.Set(SDDP.TIME_RANGE(), [self.times[0], self.times[-1]], 2)
        return 1

    def RequestData(self, request, inInfo, outInfo):
        info = outInfo.GetInformationObject(0)
        t = info.Get(SDDP.UPDATE_TIME_STEP()) if info.Has(SDDP.UPDATE_TIME_STEP()) else self.times[0]
        out = vtkUnstructuredGrid.GetData(outInfo)
        set_arrays(self.ug, self.pts, self.centres, t)
        out.ShallowCopy(self.ug)
        out.GetInformation().Set(out.DATA_TIME_STEP(), t)
        return 1


def generate(folder, n, steps):
    os.makedirs(os.path.join(folder, "grid"), exist_ok=True)
    ug = grid(n)
    from vtkmodules.util.numpy_support import vtk_to_numpy
    pts = vtk_to_numpy(ug.GetPoints().GetData()).astype(np.float64)
    conn = vtk_to_numpy(ug.GetCells().GetConnectivityArray()).reshape(-1, 4)
    centres = pts[conn].mean(axis=1)
    times = [0.1 * k for k in range(steps)]
    lines = ['<VTKFile type="Collection" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
             "  <Collection>"]
    for k, t in enumerate(times):
        set_arrays(ug, pts, centres, t)
        w = vtkXMLUnstructuredGridWriter()
        w.SetFileName(os.path.join(folder, "grid", "grid_%d.vtu" % k))
        w.SetInputData(ug)
        w.SetDataModeToAppended()
        w.EncodeAppendedDataOff()
        w.SetHeaderTypeToUInt64()
        w.Write()
        lines.append('    <DataSet timestep="%r" part="0" file="grid/grid_%d.vtu"/>' % (t, k))
    lines += ["  </Collection>", "</VTKFile>", ""]
    with open(os.path.join(folder, "grid.pvd"), "w") as f:
        f.write("\n".join(lines))
    writer = vtkExodusIIWriter()
    writer.SetFileName(os.path.join(folder, "grid.exo"))
    source = Series(ug, pts, centres, times)  # held: the pipeline does not keep the Python object alive
    writer.SetInputConnection(source.GetOutputPort())
    writer.WriteAllTimeStepsOn()
    writer.Write()
    return ug.GetNumberOfCells()


def main():
    p = argparse.ArgumentParser()
    p.add_argument("tetcast")
    p.add_argument("dir")
    p.add_argument("--points", type=int, default=59)
    p.add_argument("--steps", type=int, default=5)
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--scalar", default="f")
    a = p.parse_args()
    if not os.path.exists(os.path.join(a.dir, "grid.exo")):
        t = time.time()
        tets = generate(a.dir, a.points, a.steps)
        print("generated %d tets x %d steps in %.1f s" % (tets, a.steps, time.time() - t))
    view = ["--size", str(a.size), "--threads", str(a.threads), "--scalar", a.scalar,
            "--scalar-range", "-3,3"]
    for name in ("grid.pvd", "grid.exo"):
        path = os.path.join(a.dir, name)
        stats = os.path.join(a.dir, name + ".json")
        subprocess.run([a.tetcast, "animate", path, "-o", os.path.join(a.dir, "frames_" + name),
                        "--stats-json", stats] + view, check=True, stderr=subprocess.DEVNULL)
        steps = json.load(open(stats))
        print("\n%s: per step, seconds (animate's stats; reprepare: the whole `tetcast render` process)" % name)
        print("%4s %8s %8s %8s %8s %10s %10s" % ("step", "read", "update", "frame", "sum", "target", "reprepare"))
        ratios, sums, again = [], [], []
        for s in steps:
            k = s["step"]
            t = time.time()
            subprocess.run([a.tetcast, "render", path, "--time-step", str(k), "-o",
                            os.path.join(a.dir, "again.png")] + view, check=True, stderr=subprocess.DEVNULL)
            whole = time.time() - t
            total = s["read_s"] + s["update_s"] + s["frame_s"]
            target = s["read_s"] + 1.2 * s["frame_s"]
            print("%4d %8.3f %8.3f %8.3f %8.3f %10.3f %10.3f%s" % (k, s["read_s"], s["update_s"], s["frame_s"], total,
                                                            target, whole, "  (prepared)" if s["prepared_again"] else ""))
            if not s["prepared_again"]:
                ratios.append(total / target)
                sums.append(total)
                again.append(whole)
        if ratios:
            print("median over the kept steps: step %.3f s, re-prepared render %.3f s (process), "
                  "(read+update+frame)/(read+1.2 frame) = %.3f (target <= 1)" %
                  (statistics.median(sums), statistics.median(again), statistics.median(ratios)))


if __name__ == "__main__":
    sys.exit(main())
