"""The tetcast volume representation against what ParaView itself shows.

    pvbatch pvbatch_fidelity.py PLUGIN DATA_DIR OUT_DIR CHECK

(TETCAST_DATA, when set, replaces DATA_DIR.)

CHECK is one of:

* vectors: SPX with a vector V = (x, y, scalars) made by ParaView's
  Calculator, coloured by V's X, Y, Z and Magnitude in turn: each image must
  equal the image of a one-component array holding that component (or the
  magnitude), made by the Calculator (>= 40 dB PSNR), and the four must differ
  (< 30 dB).
* opacity: a real file shown at ParaView's defaults (its colour map and
  opacity ramp, its Scalar Opacity Unit Distance) as "Volume" (Projected
  tetra, ParaView's default unstructured-grid mapper) and as "tetcast
  volume": >= 30 dB PSNR. The tetcast panel shows the unit distance
  (TetcastScalarOpacityUnitDistance, the same value as the Volume's).
* shade: the representation's "Shade" checkbox (and its Ambient,
  TetcastAmbient) reaches the mapper: a curvilinear grid shaded differs
  from the unshaded view (< 30 dB) and is not blank, and unchecking it
  gives the unshaded image again.
* structured: hydrogen.vti (vtkImageData) and cth.vtr (vtkRectilinearGrid)
  offer "tetcast volume", and it renders them (not blank).
* isosurface: ParaView's Wavelet split into tets (Tetrahedralize), shown as
  "tetcast volume" with the Isosurface blend mode and two values in its
  Isosurfaces property, against ParaView's Contour of the same tets at the
  same values shown as an unlit white surface: the covered pixels must
  agree (>= 30 dB PSNR of the masks; both surfaces are the zero sets of the
  same field linear in each tet).

Exit 0 on success, 1 on a failed comparison, 77 when the data is missing.
"""
import math
import os
import sys

from paraview.simple import (Calculator, ColorBy, Contour, CreateView, Delete, GetColorTransferFunction,
                             GetOpacityTransferFunction, Hide, LoadPlugin, OpenDataFile, Render, SaveScreenshot,
                             Show, Tetrahedralize, Wavelet)
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

plugin, data_dir, out_dir, check = sys.argv[1:5]
data_dir = os.environ.get("TETCAST_DATA", data_dir)
LoadPlugin(plugin, remote=True, ns=globals())
os.makedirs(out_dir, exist_ok=True)
WIDTH, HEIGHT = 300, 240


def need(path):
    if not os.path.exists(path):
        print("skipped: no " + path)
        sys.exit(77)
    return path


# Each check deletes its views before pvbatch exits: two views left to the
# exit abort it there (GLXBadContext, exit status 1).
def new_view():
    view = CreateView("RenderView")
    view.ViewSize = [WIDTH, HEIGHT]
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [0, 0, 0]
    return view


def shot(view, name):
    path = os.path.join(out_dir, name + ".png")
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT], TransparentBackground=0)
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    return vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars())[:, :3].astype(float) / 255


def psnr(a, b):
    mse = ((a - b) ** 2).mean()
    return 99.0 if mse == 0 else 10 * math.log10(1 / mse)


def place_camera(view, source):
    bounds = source.GetDataInformation().GetBounds()
    centre = [(bounds[2 * a] + bounds[2 * a + 1]) / 2 for a in range(3)]
    size = max(bounds[2 * a + 1] - bounds[2 * a] for a in range(3))
    camera = view.GetActiveCamera()
    camera.SetFocalPoint(*centre)
    camera.SetPosition(centre[0] + 1.3 * size, centre[1] - 1.1 * size, centre[2] + 0.9 * size)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    view.CenterOfRotation = centre


def show_colored(view, source, array, component, lo, hi):
    display = Show(source, view)
    display.Representation = "tetcast volume"
    if component is None:
        ColorBy(display, ("POINTS", array))
    else:
        ColorBy(display, ("POINTS", array, component))
    lut = GetColorTransferFunction(array)
    lut.ApplyPreset("Cool to Warm", True)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(lo, hi)
    opacity = GetOpacityTransferFunction(array)
    opacity.Points = [lo, 0.0, 0.5, 0.0, hi, 0.5, 0.5, 0.0]
    opacity.RescaleTransferFunction(lo, hi)
    display.ScalarOpacityUnitDistance = 0.5
    return display


def check_vectors():
    reader = OpenDataFile(need(os.path.join(data_dir, "spx", "spx.vtk")))
    vector = Calculator(Input=reader, ResultArrayName="V", Function="coordsX*iHat + coordsY*jHat + scalars*kHat")
    vector.UpdatePipeline()
    formulas = {"X": "coordsX", "Y": "coordsY", "Z": "scalars", "Magnitude": "mag(V)"}
    view = new_view()
    images, failed = {}, False
    for index, (mode, formula) in enumerate(formulas.items()):
        lo, hi = vector.PointData["V"].GetRange(-1 if mode == "Magnitude" else index)
        display = show_colored(view, vector, "V", mode, lo, hi)
        place_camera(view, vector)
        images[mode] = shot(view, "vector_" + mode)
        Hide(vector, view)
        component = Calculator(Input=vector, ResultArrayName="V_" + mode, Function=formula)
        component.UpdatePipeline()
        reference = show_colored(view, component, "V_" + mode, None, lo, hi)
        expected = shot(view, "component_" + mode)
        Hide(component, view)
        p = psnr(expected, images[mode])
        ok = p >= 40 and expected.mean() > 0.01
        failed |= not ok
        print("V %-9s against the array %s: PSNR %.1f dB, mean RGB %.3f%s" % (
            mode, formula, p, expected.mean(), "" if ok else "  FAILED"))
        del display, reference
    modes = list(images)
    for a in range(len(modes)):
        for b in range(a + 1, len(modes)):
            p = psnr(images[modes[a]], images[modes[b]])
            failed |= p >= 30
            print("V %s against V %s: PSNR %.1f dB (must be < 30)%s" % (
                modes[a], modes[b], p, "" if p < 30 else "  FAILED"))
    Delete(view)
    return failed


def at_defaults(view, reader, array, association, representation):
    display = Show(reader, view)
    display.Representation = representation
    ColorBy(display, (association, array))
    display.RescaleTransferFunctionToDataRange(True, False)
    view.ResetCamera()
    return display


def check_opacity():
    failed = False
    # Two real files: FE output with quadratic cells, and a curvilinear
    # grid. (The Exodus samples are coarse, 40 hexahedra at most: there
    # Projected tetra's averaging of each tet's colours is far from the
    # integral that tetcast and Bunyk ray cast compute; see docs.)
    for name, array, association in (("samples/CylinderQuadratic.vtk", "pressure", "POINTS"),
                                     ("samples/StructuredGrid.vts", "Density", "POINTS")):
        reader = OpenDataFile(need(os.path.join(data_dir, name)))
        reader.UpdatePipeline()
        view = new_view()
        volume = at_defaults(view, reader, array, association, "Volume")
        mapper = volume.SelectMapper
        expected = shot(view, "projected_tetra_" + os.path.basename(name))
        Hide(reader, view)
        tetcast = at_defaults(view, reader, array, association, "tetcast volume")
        unit = tetcast.GetProperty("TetcastScalarOpacityUnitDistance")
        if unit is None:
            print("the tetcast representation has no TetcastScalarOpacityUnitDistance  FAILED")
            failed = True
        elif abs(unit.GetData() - volume.ScalarOpacityUnitDistance) > 1e-12 * abs(unit.GetData()):
            print("TetcastScalarOpacityUnitDistance %g is not the Volume's %g  FAILED" % (
                unit.GetData(), volume.ScalarOpacityUnitDistance))
            failed = True
        image = shot(view, "tetcast_" + os.path.basename(name))
        p = psnr(expected, image)
        ok = p >= 30 and expected.mean() > 0.01
        failed |= not ok
        print("%s at ParaView's defaults (unit distance %g): tetcast volume against Volume (%s): PSNR %.1f dB, "
              "mean RGB %.3f and %.3f%s" % (name, volume.ScalarOpacityUnitDistance, mapper, p, expected.mean(),
                                           image.mean(), "" if ok else "  FAILED"))
        Delete(view)
    return failed


def check_shade():
    reader = OpenDataFile(need(os.path.join(data_dir, "samples/StructuredGrid.vts")))
    reader.UpdatePipeline()
    view = new_view()
    display = at_defaults(view, reader, "Density", "POINTS", "tetcast volume")
    if display.GetProperty("Shade") is None:
        print("the tetcast representation has no Shade property  FAILED")
        Delete(view)
        return True
    plain = shot(view, "shade_off")
    display.Shade = 1
    display.TetcastAmbient = 0.2
    shaded = shot(view, "shade_on")
    display.Shade = 0
    again = shot(view, "shade_off_again")
    difference, same = psnr(plain, shaded), psnr(plain, again)
    ok = difference < 30 and shaded.mean() > 0.01 and same >= 60
    print("StructuredGrid.vts as tetcast volume, Shade on against off: PSNR %.1f dB (< 30), mean RGB %.3f and %.3f; "
          "off again: %.1f dB (>= 60)%s" % (difference, shaded.mean(), plain.mean(), same, "" if ok else "  FAILED"))
    Delete(view)
    return not ok


def check_structured():
    failed = False
    for name, array, association in (("hydrogen.vti", "probability_density", "POINTS"), ("cth.vtr", "Pressure", "CELLS")):
        reader = OpenDataFile(need(os.path.join(data_dir, "samples", name)))
        reader.UpdatePipeline()
        view = new_view()
        display = Show(reader, view)
        offered = "tetcast volume" in display.Representation.Available
        if not offered:
            print("%s (%s): 'tetcast volume' is not offered  FAILED" % (
                name, reader.GetDataInformation().GetDataSetTypeAsString()))
            failed = True
            Delete(view)
            continue
        display.Representation = "tetcast volume"
        ColorBy(display, (association, array))
        display.RescaleTransferFunctionToDataRange(True, False)
        view.ResetCamera()
        image = shot(view, "structured_" + name)
        ok = image.mean() > 0.01
        failed |= not ok
        print("%s (%s) as tetcast volume: mean RGB %.3f%s" % (
            name, reader.GetDataInformation().GetDataSetTypeAsString(), image.mean(), "" if ok else "  FAILED"))
        Delete(view)
    return failed


def check_isosurface():
    wavelet = Wavelet()
    wavelet.WholeExtent = [-10, 10, -10, 10, -10, 10]
    tets = Tetrahedralize(Input=wavelet)
    tets.UpdatePipeline()
    values = [130.0, 200.0]
    # One view for both, so both get the same camera.
    view = new_view()
    contour = Contour(Input=tets, ContourBy=["POINTS", "RTData"], Isosurfaces=values)
    surface = Show(contour, view)
    ColorBy(surface, None)
    surface.AmbientColor = surface.DiffuseColor = [1, 1, 1]
    surface.Ambient, surface.Diffuse = 1.0, 0.0
    Render(view)  # (the first render resets the camera: place it after)
    place_camera(view, tets)
    masks = [shot(view, "isosurface_contour").mean(axis=1) > 0.5]
    Hide(contour, view)
    volume = Show(tets, view)
    volume.Representation = "tetcast volume"
    ColorBy(volume, ("POINTS", "RTData"))
    GetColorTransferFunction("RTData").RGBPoints = [0.0, 1, 1, 1, 400.0, 1, 1, 1]
    volume.TetcastBlendMode = 5
    volume.TetcastIsosurfaceValues = values
    place_camera(view, tets)
    masks.append(shot(view, "isosurface_tetcast").mean(axis=1) > 0.5)
    # The same surfaces inside a transparent Composite volume.
    GetOpacityTransferFunction("RTData").Points = [0.0, 0.0, 0.5, 0.0, 400.0, 0.0, 0.5, 0.0]
    volume.TetcastBlendMode = 0
    volume.TetcastIsosurfacesWithVolume = 1
    place_camera(view, tets)
    masks.append(shot(view, "isosurface_in_volume").mean(axis=1) > 0.5)
    Delete(view)
    covered = int(masks[0].sum())
    agreement = psnr(masks[0].astype(float), masks[1].astype(float))
    in_volume = psnr(masks[0].astype(float), masks[2].astype(float))
    ok = agreement >= 30 and in_volume >= 30 and covered > 0.05 * WIDTH * HEIGHT
    print("isosurfaces %s: contour covers %d pixels, tetcast %d; masks %.1f dB; in the composite volume %d, "
          "%.1f dB%s" % (values, covered, int(masks[1].sum()), agreement, int(masks[2].sum()), in_volume,
                         "" if ok else "  FAILED"))
    return not ok


checks = {"vectors": check_vectors, "opacity": check_opacity, "shade": check_shade,
          "structured": check_structured, "isosurface": check_isosurface}
sys.exit(1 if checks[check]() else 0)
