/**
 * @class vtkTetcastVolumeRepresentation
 * @brief ParaView's unstructured-grid volume representation drawn by
 * vtkTetcastVolumeMapper.
 *
 * Everything but the mapper is vtkUnstructuredGridVolumeRepresentation's:
 * it asks the view for ordered compositing, lets it redistribute the data
 * over a k-d tree when it runs on several ranks, and hands each rank's
 * piece to the mapper; IceT then blends the ranks' premultiplied images in
 * visibility order. The mapper renders its rank's piece only and makes no
 * MPI calls. Any vtkDataSet is accepted (ParaView's preprocessing splits
 * it into tetrahedra, as for its own volume mappers).
 */
#ifndef vtkTetcastVolumeRepresentation_h
#define vtkTetcastVolumeRepresentation_h

#include "vtkTetcastParaViewModule.h"  // for the export macro
#include "vtkUnstructuredGridVolumeRepresentation.h"

class vtkTetcastVolumeMapper;

class VTKTETCASTPARAVIEW_EXPORT vtkTetcastVolumeRepresentation
  : public vtkUnstructuredGridVolumeRepresentation
{
public:
  static vtkTetcastVolumeRepresentation* New();
  vtkTypeMacro(vtkTetcastVolumeRepresentation, vtkUnstructuredGridVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The mapper is always tetcast's, whatever the shared SelectMapper says.
   */
  void SetActiveVolumeMapper(const char*) override;

  ///@{
  /**
   * Read the scalar opacity as an attenuation per unit distance (0, the
   * default), as ParaView's unstructured-grid volume mappers do (Projected
   * tetra, Bunyk ray cast), or as the opacity reached over one unit
   * distance (1), as its GPU ray caster of image data does.
   */
  void SetOpacityPerUnitLength(int on);
  int GetOpacityPerUnitLength();
  ///@}

  ///@{
  /**
   * The mapper's blend mode, in vtkVolumeMapper's numbering (composite,
   * maximum, minimum, average, additive, isosurface: vtkTetcastVolumeMapper).
   */
  void SetBlendMode(int mode);
  int GetBlendMode();
  ///@}

  ///@{
  /**
   * The isosurface blend's values (the volume property's isosurface
   * values), as ParaView's image volume representation takes them.
   */
  void SetIsosurfaceValue(int i, double value);
  void SetNumberOfIsosurfaces(int number);
  ///@}

  ///@{
  /**
   * The isosurfaces inside the composite volume, and their opacity
   * (vtkTetcastVolumeMapper's IsosurfacesWithVolume, IsosurfaceOpacity).
   */
  void SetIsosurfacesWithVolume(bool on);
  void SetIsosurfaceOpacity(double opacity);
  ///@}

  ///@{
  /**
   * Threads of the ray caster on each rank; 0 (the default) uses all cores.
   */
  void SetNumberOfThreads(int threads);
  int GetNumberOfThreads();
  ///@}

  ///@{
  /**
   * Lighting, as ParaView's image Volume representation offers it: forwarded
   * to the volume property (Shade, Ambient, Diffuse, Specular,
   * SpecularPower), which vtkTetcastVolumeMapper honours; and the mapper's
   * normals, flat (0, the default) or smooth (1).
   */
  void SetShade(bool on);
  void SetAmbient(double value);
  void SetDiffuse(double value);
  void SetSpecular(double value);
  void SetSpecularPower(double value);
  void SetSmoothNormals(bool on);
  ///@}

protected:
  vtkTetcastVolumeRepresentation();
  ~vtkTetcastVolumeRepresentation() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;

private:
  vtkTetcastVolumeRepresentation(const vtkTetcastVolumeRepresentation&) = delete;
  void operator=(const vtkTetcastVolumeRepresentation&) = delete;

  // The mapper's progress events (split, Prep.I, frame) as this
  // representation's, the algorithm ParaView knows.
  void ForwardProgress(vtkObject* mapper, unsigned long event, void* amount);

  vtkTetcastVolumeMapper* TetcastMapper;
};

#endif
