#include "vtkTetcastVolumeRepresentation.h"

#include <vtkAlgorithm.h>
#include <vtkCommand.h>
#include <vtkContourValues.h>
#include <vtkInformation.h>
#include <vtkObjectFactory.h>
#include <vtkTetcastVolumeMapper.h>
#include <vtkVolumeProperty.h>

namespace {
const char* kMapperName = "tetcast";
}

vtkStandardNewMacro(vtkTetcastVolumeRepresentation);

vtkTetcastVolumeRepresentation::vtkTetcastVolumeRepresentation()
  : TetcastMapper(vtkTetcastVolumeMapper::New())
{
  // ParaView's unstructured-grid mappers (Projected tetra, its default)
  // take the scalar opacity as an attenuation per unit distance: so does
  // this representation by default (the XML's default says the same).
  this->TetcastMapper->SetOpacityPerUnitLength(0);
  this->TetcastMapper->AddObserver(
    vtkCommand::ProgressEvent, this, &vtkTetcastVolumeRepresentation::ForwardProgress);
  this->AddVolumeMapper(kMapperName, this->TetcastMapper);
  this->Superclass::SetActiveVolumeMapper(kMapperName);
}

vtkTetcastVolumeRepresentation::~vtkTetcastVolumeRepresentation()
{
  this->TetcastMapper->Delete();
}

void vtkTetcastVolumeRepresentation::ForwardProgress(vtkObject*, unsigned long, void* amount)
{
  this->SetProgressText(this->TetcastMapper->GetProgressText());
  this->UpdateProgress(*static_cast<double*>(amount));
}

void vtkTetcastVolumeRepresentation::SetActiveVolumeMapper(const char*)
{
  this->Superclass::SetActiveVolumeMapper(kMapperName);
}

void vtkTetcastVolumeRepresentation::SetOpacityPerUnitLength(int on)
{
  this->TetcastMapper->SetOpacityPerUnitLength(on);
  this->MarkModified();
}

int vtkTetcastVolumeRepresentation::GetOpacityPerUnitLength()
{
  return this->TetcastMapper->GetOpacityPerUnitLength();
}

void vtkTetcastVolumeRepresentation::SetBlendMode(int mode)
{
  this->TetcastMapper->SetBlendMode(mode);
  this->MarkModified();
}

int vtkTetcastVolumeRepresentation::GetBlendMode()
{
  return this->TetcastMapper->GetBlendMode();
}

void vtkTetcastVolumeRepresentation::SetIsosurfaceValue(int i, double value)
{
  this->Property->GetIsoSurfaceValues()->SetValue(i, value);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetNumberOfIsosurfaces(int number)
{
  this->Property->GetIsoSurfaceValues()->SetNumberOfContours(number);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetNumberOfThreads(int threads)
{
  this->TetcastMapper->SetNumberOfThreads(threads);
  this->MarkModified();
}

int vtkTetcastVolumeRepresentation::GetNumberOfThreads()
{
  return this->TetcastMapper->GetNumberOfThreads();
}

void vtkTetcastVolumeRepresentation::SetShade(bool on)
{
  this->Property->SetShade(on ? 1 : 0);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetAmbient(double value)
{
  this->Property->SetAmbient(value);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetDiffuse(double value)
{
  this->Property->SetDiffuse(value);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetSpecular(double value)
{
  this->Property->SetSpecular(value);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetSpecularPower(double value)
{
  this->Property->SetSpecularPower(value);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetSmoothNormals(bool on)
{
  this->TetcastMapper->SetSmoothNormals(on ? 1 : 0);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetIsosurfacesWithVolume(bool on)
{
  this->TetcastMapper->SetIsosurfacesWithVolume(on ? 1 : 0);
  this->MarkModified();
}

void vtkTetcastVolumeRepresentation::SetIsosurfaceOpacity(double opacity)
{
  this->TetcastMapper->SetIsosurfaceOpacity(opacity);
  this->MarkModified();
}

int vtkTetcastVolumeRepresentation::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkCompositeDataSet");
  info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  return 1;
}

void vtkTetcastVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "OpacityPerUnitLength: " << this->GetOpacityPerUnitLength() << "\n";
  os << indent << "NumberOfThreads: " << this->GetNumberOfThreads() << "\n";
}
