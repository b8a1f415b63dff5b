"""compare_images.py A.png B.png MIN_PSNR [MIN_MEAN]

Prints the PSNR of B against A (RGB, 8-bit, over the whole image) and exits
with 1 when it is below MIN_PSNR dB, or when A's mean RGB (in [0, 1]) is
below MIN_MEAN (default 0.01: an empty image would compare equal to another).
"""
import math
import sys

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader


def load(path):
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    image = reader.GetOutput()
    w, h, _ = image.GetDimensions()
    if w * h <= 1:
        sys.exit("cannot read " + path)
    pixels = vtk_to_numpy(image.GetPointData().GetScalars())
    return pixels.reshape(h, w, -1)[:, :, :3].astype(float) / 255


a, b = load(sys.argv[1]), load(sys.argv[2])
if a.shape != b.shape:
    sys.exit("the images differ in size: %s and %s" % (a.shape, b.shape))
minimum = float(sys.argv[3])
min_mean = float(sys.argv[4]) if len(sys.argv) > 4 else 0.01
mse = ((a - b) ** 2).mean()
psnr = 99.0 if mse == 0 else 10 * math.log10(1 / mse)
print("PSNR %.2f dB (needs >= %g); mean RGB %.4f and %.4f" % (psnr, minimum, a.mean(), b.mean()))
sys.exit(0 if psnr >= minimum and a.mean() >= min_mean else 1)
