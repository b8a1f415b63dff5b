/**
 * @class vtkTetcastVolumeMapper
 * @brief Volume rendering of any vtkDataSet with tetcast's ray caster.
 *
 * A drop-in replacement for vtkUnstructuredGridVolumeRayCastMapper. The
 * input's 3D cells are split into tetrahedra once and kept until the input
 * or the scalar selection changes. Each frame reads the volume property
 * (colour, scalar opacity, unit distance), the mapper's scalar mode and
 * array selection, the renderer's active camera (perspective, parallel or
 * an explicit projection such as IceT sets) and the depth buffer of what
 * has been drawn so far, which ends the rays so opaque props occlude the
 * volume. The image is rendered on all cores and blended, premultiplied,
 * over the renderer's viewport.
 *
 * Opacity follows vtkUnstructuredGridLinearRayIntegrator by default: the
 * scalar opacity is an attenuation per unit distance. With
 * OpacityPerUnitLength on it is instead the opacity reached over one unit
 * distance (the convention of the projected-tetrahedra and GPU mappers):
 * the attenuation is then -ln(1 - opacity).
 *
 * SetBlendMode takes vtkVolumeMapper's blend modes: COMPOSITE_BLEND,
 * MAXIMUM_INTENSITY_BLEND, MINIMUM_INTENSITY_BLEND, AVERAGE_INTENSITY_BLEND
 * ADDITIVE_BLEND and ISOSURFACE_BLEND (tetcast's --blend modes,
 * docs/design.md; the isosurfaces are the volume property's isosurface
 * values, opaque, in the colour function's colours); any other is refused
 * with a message in the view.
 *
 * The volume property's shading is honoured (ShadeOn, Ambient, Diffuse,
 * Specular, SpecularPower, and its gradient opacity function when one is
 * set and not disabled): tetcast's Blinn-Phong with white light of
 * intensity 1 from the renderer's first switched-on light when that is a
 * scene light (its direction from the focal point to the position), else
 * a headlight; normals flat (each tet's gradient, the default) or smooth
 * (SmoothNormalsOn), both shaded by the packet kernels. Cell
 * data has no gradient:
 * it is drawn unshaded, with a warning. Multi-component arrays
 * are rendered as VTK maps them through the colour transfer function: by
 * its VectorMode (magnitude or component) and VectorComponent, which is
 * what ParaView's colour map sets; SetVectorMode overrides it.
 */
#ifndef vtkTetcastVolumeMapper_h
#define vtkTetcastVolumeMapper_h

#include "vtkTetcastModule.h"  // for the export macro
#include "vtkUnstructuredGridVolumeMapper.h"

#include <string>  // for Refuse

class VTKTETCAST_EXPORT vtkTetcastVolumeMapper : public vtkUnstructuredGridVolumeMapper
{
public:
  static vtkTetcastVolumeMapper* New();
  vtkTypeMacro(vtkTetcastVolumeMapper, vtkUnstructuredGridVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Threads of the ray caster; 0 (the default) uses all cores.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * End the rays at the depth buffer of the opaque geometry drawn before
   * the volume (default on).
   */
  vtkSetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkGetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkBooleanMacro(IntermixIntersectingGeometry, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Read the scalar opacity as the opacity over one unit distance instead
   * of an attenuation (default off, as VTK's unstructured ray caster).
   */
  vtkSetMacro(OpacityPerUnitLength, vtkTypeBool);
  vtkGetMacro(OpacityPerUnitLength, vtkTypeBool);
  vtkBooleanMacro(OpacityPerUnitLength, vtkTypeBool);
  ///@}

  /**
   * What of a multi-component scalar array is rendered.
   */
  enum VectorModeType
  {
    /** As the volume property's colour transfer function maps vectors (its
     * vtkScalarsToColors VectorMode and VectorComponent); the default. With
     * a grey transfer function: VectorComponent. */
    COLOR_FUNCTION = -1,
    MAGNITUDE = 0, /**< the Euclidean norm of the components */
    COMPONENT = 1  /**< the component VectorComponent */
  };

  ///@{
  /**
   * What of a multi-component scalar array is rendered (VectorModeType).
   */
  vtkSetClampMacro(VectorMode, int, COLOR_FUNCTION, COMPONENT);
  vtkGetMacro(VectorMode, int);
  void SetVectorModeToColorFunction() { this->SetVectorMode(COLOR_FUNCTION); }
  void SetVectorModeToMagnitude() { this->SetVectorMode(MAGNITUDE); }
  void SetVectorModeToComponent() { this->SetVectorMode(COMPONENT); }
  ///@}

  ///@{
  /**
   * The component rendered in COMPONENT mode (and with a grey transfer
   * function). Setting it also sets the mode to COMPONENT, so that code
   * written before VectorMode existed keeps its component.
   */
  void SetVectorComponent(int component);
  vtkGetMacro(VectorComponent, int);
  ///@}

  ///@{
  /**
   * How closely the piecewise-linear transfer function tetcast renders
   * follows the volume property where VTK's is not linear in RGB and
   * attenuation (Diverging, Lab or HSV colour spaces, midpoints and
   * sharpness, opacity per unit length): the largest error in a colour
   * component, and relative to the largest attenuation. Default 2/255.
   * Every extra control point costs time in each sample, so a tighter
   * tolerance renders more slowly.
   */
  vtkSetClampMacro(TransferFunctionTolerance, double, 1e-4, 1.0);
  vtkGetMacro(TransferFunctionTolerance, double);
  ///@}

  ///@{
  /**
   * Interactive frames at reduced resolution (default on): when the time
   * the renderer allocates to the volume (from the render window's desired
   * update rate: high while the user drags the camera, tiny for a still
   * frame) is shorter than a full-resolution frame took, the rays are cast
   * on every k-th pixel in x and y (k up to MaximumImageSampleDistance,
   * default 4) and the image is drawn magnified. The still frame that
   * follows is at full resolution.
   */
  vtkSetMacro(AutoAdjustImageSampleDistance, vtkTypeBool);
  vtkGetMacro(AutoAdjustImageSampleDistance, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustImageSampleDistance, vtkTypeBool);
  vtkSetClampMacro(MaximumImageSampleDistance, int, 1, 64);
  vtkGetMacro(MaximumImageSampleDistance, int);
  ///@}

  /**
   * The k of the last frame: 1 at full resolution.
   */
  vtkGetMacro(LastImageSampleDistance, int);

  ///@{
  /**
   * Timings of the last frame, in seconds: the ray casting alone, the whole
   * of Render() (depth read-back, ray casting, drawing the image) and the
   * last preparation of the mesh (conversion, split, connectivity).
   */
  vtkGetMacro(LastRayCastSeconds, double);
  vtkGetMacro(LastFrameSeconds, double);
  vtkGetMacro(LastPrepareSeconds, double);
  ///@}

  /**
   * Pixels of the last frame whose rays entered the mesh.
   */
  vtkGetMacro(LastActivePixels, vtkIdType);

  /**
   * Number of tetrahedra rendered (after the split), 0 before the first frame.
   */
  vtkIdType GetNumberOfTetrahedra();

  ///@{
  /**
   * Any vtkDataSet: its 3D cells are rendered.
   */
  void SetInputData(vtkDataSet* input) override;
  void SetInputData(vtkUnstructuredGridBase* input) override;
  ///@}

  ///@{
  /**
   * Normals of the shading (the volume property's ShadeOn): flat, each
   * tet's own gradient (0, the default: as close to VTK's GPU ray caster
   * as smooth ones, docs/vtk-paraview.md), or smooth, the points'
   * volume-weighted mean gradients interpolated in each tet (1).
   */
  vtkSetMacro(SmoothNormals, vtkTypeBool);
  vtkGetMacro(SmoothNormals, vtkTypeBool);
  vtkBooleanMacro(SmoothNormals, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Isosurfaces inside the composite volume (tetcast's --iso with the
   * composite blend): with COMPOSITE_BLEND and this on, every crossing of
   * the volume property's isosurface values is composited in depth order
   * with the volume, in the colour function's colours at
   * IsosurfaceOpacity (lit when shading is on). Off by default, as VTK's
   * mappers, which draw isosurfaces only in ISOSURFACE_BLEND.
   */
  vtkSetMacro(IsosurfacesWithVolume, vtkTypeBool);
  vtkGetMacro(IsosurfacesWithVolume, vtkTypeBool);
  vtkBooleanMacro(IsosurfacesWithVolume, vtkTypeBool);
  ///@}

  ///@{
  /**
   * The isosurfaces' opacity, in [0, 1] (1, the default: opaque), in both
   * the isosurface blend and IsosurfacesWithVolume.
   */
  vtkSetClampMacro(IsosurfaceOpacity, double, 0.0, 1.0);
  vtkGetMacro(IsosurfaceOpacity, double);
  ///@}

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow* window) override;

protected:
  vtkTetcastVolumeMapper();
  ~vtkTetcastVolumeMapper() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;

  // Reports why nothing is drawn: once in the log, and at every frame in
  // the viewport (an empty view would pass for an invisible volume).
  void Refuse(vtkRenderer* ren, const std::string& why);

  // The k of a frame given allocated_seconds (see AutoAdjustImageSampleDistance).
  int ImageSampleDistanceFor(double allocated_seconds) const;

  int NumberOfThreads = 0;
  vtkTypeBool IntermixIntersectingGeometry = 1;
  vtkTypeBool OpacityPerUnitLength = 0;
  vtkTypeBool SmoothNormals = 0;
  vtkTypeBool IsosurfacesWithVolume = 0;
  double IsosurfaceOpacity = 1;
  int VectorMode = COLOR_FUNCTION;
  int VectorComponent = 0;
  double TransferFunctionTolerance = 2.0 / 255;
  vtkTypeBool AutoAdjustImageSampleDistance = 1;
  int MaximumImageSampleDistance = 4;
  int LastImageSampleDistance = 1;
  double LastRayCastSeconds = 0;
  double LastFrameSeconds = 0;
  double LastPrepareSeconds = 0;
  vtkIdType LastActivePixels = 0;

private:
  vtkTetcastVolumeMapper(const vtkTetcastVolumeMapper&) = delete;
  void operator=(const vtkTetcastVolumeMapper&) = delete;

  class vtkInternals;
  vtkInternals* Internals;
};

#endif
