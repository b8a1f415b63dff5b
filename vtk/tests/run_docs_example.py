"""Runs the VTK Python example of docs/vtk-paraview.md (its first python
block) in a temporary directory and checks the image it writes: there, of
the window's size, and neither empty nor blank."""
import pathlib
import re
import subprocess
import sys
import tempfile

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

docs = pathlib.Path(__file__).resolve().parents[2] / "docs" / "vtk-paraview.md"
blocks = re.findall(r"```python\n(.*?)```", docs.read_text(), re.S)
if not blocks:
    sys.exit("docs/vtk-paraview.md has no python example")
with tempfile.TemporaryDirectory() as work:
    (pathlib.Path(work) / "example.py").write_text(blocks[0])
    done = subprocess.run([sys.executable, "example.py"], cwd=work, capture_output=True, text=True)
    print(done.stdout + done.stderr)
    if done.returncode != 0:
        sys.exit("the example failed")
    reader = vtkPNGReader()
    reader.SetFileName(work + "/wavelet.png")
    reader.Update()
    dims = reader.GetOutput().GetDimensions()
    if dims[:2] != (512, 512):
        sys.exit("the example wrote no 512x512 image: %s" % (dims,))
    pixels = vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars())[:, :3] / 255.0
    print("mean RGB %.3f, std %.3f" % (pixels.mean(), pixels.std()))
    if pixels.mean() < 0.02 or pixels.std() < 0.02:
        sys.exit("the example's image is blank")
