#include "vtkTetcastVolumeMapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <vtkAlgorithm.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkContourValues.h>
#include <vtkDataArray.h>
#include <vtkDataSet.h>
#include <vtkInformation.h>
#include <vtkLight.h>
#include <vtkLightCollection.h>
#include <vtkMath.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLQuadHelper.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLShaderCache.h>
#include <vtkOpenGLState.h>
#include <vtkPiecewiseFunction.h>
#include <vtkProp.h>
#include <vtkPropCollection.h>
#include <vtkRenderer.h>
#include <vtkShaderProgram.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTextureObject.h>
#include <vtkCellArray.h>
#include <vtkIdTypeArray.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridBase.h>
#include <vtkVolume.h>
#include <vtkVolumeMapper.h>
#include <vtkVolumeProperty.h>
#include <vtk_glew.h>

#include <glm/geometric.hpp>
#include <vtkAutoInit.h>

// The text of Refuse() needs a font renderer, whoever links the module.
VTK_MODULE_INIT(vtkRenderingFreeType);

#include "tetcast/error.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "vtk_to_cells.hpp"

namespace {

// The volume property's gradient opacity, when it has one that is not
// disabled: its nodes (vtkPiecewiseFunction's midpoint and sharpness are
// taken as linear).
std::vector<tetcast::GradientOpacityPoint> gradient_opacity(vtkVolumeProperty* property)
{
  std::vector<tetcast::GradientOpacityPoint> points;
  if (!property->HasGradientOpacity(0) || property->GetDisableGradientOpacity(0))
  {
    return points;
  }
  vtkPiecewiseFunction* f = property->GetGradientOpacity(0);
  for (int k = 0; k < f->GetSize(); ++k)
  {
    double node[4];
    f->GetNodeValue(k, node);
    points.push_back({ node[0], node[1] });
  }
  return points;
}

// The direction towards the renderer's first switched-on light when it is
// a scene light, in the volume's data coordinates (what tetcast calls the
// world: the volume's matrix is part of the view); a headlight or camera
// light follows the view: the headlight, none.
std::optional<glm::dvec3> scene_light_direction(vtkRenderer* ren, vtkVolume* vol)
{
  vtkLightCollection* lights = ren->GetLights();
  lights->InitTraversal();
  for (vtkLight* light = lights->GetNextItem(); light; light = lights->GetNextItem())
  {
    if (!light->GetSwitch())
    {
      continue;
    }
    if (!light->LightTypeIsSceneLight())
    {
      return std::nullopt;
    }
    double p[3], f[3];
    light->GetPosition(p);
    light->GetFocalPoint(f);
    vtkNew<vtkMatrix4x4> to_data;
    vtkMatrix4x4::Invert(vol->GetMatrix(), to_data);
    double world[4] = { p[0] - f[0], p[1] - f[1], p[2] - f[2], 0 }, data[4];
    to_data->MultiplyPoint(world, data);
    const glm::dvec3 d(data[0], data[1], data[2]);
    if (glm::length(d) > 0)
    {
      return d;
    }
    return std::nullopt;
  }
  return std::nullopt;
}

// The blend mode for vtkVolumeMapper's numbering of BlendMode (a superset
// of vtkUnstructuredGridVolumeMapper's COMPOSITE_BLEND and
// MAXIMUM_INTENSITY_BLEND); none for the modes tetcast does not have.
std::optional<tetcast::BlendMode> blend_mode(int mode)
{
  switch (mode)
  {
    case vtkVolumeMapper::COMPOSITE_BLEND: return tetcast::BlendMode::composite;
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND: return tetcast::BlendMode::maximum;
    case vtkVolumeMapper::MINIMUM_INTENSITY_BLEND: return tetcast::BlendMode::minimum;
    case vtkVolumeMapper::AVERAGE_INTENSITY_BLEND: return tetcast::BlendMode::average;
    case vtkVolumeMapper::ADDITIVE_BLEND: return tetcast::BlendMode::additive;
    case vtkVolumeMapper::ISOSURFACE_BLEND: return tetcast::BlendMode::isosurface;
    default: return std::nullopt;
  }
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// vtkMatrix4x4 is row-major (Element[row][column]); glm is column-major.
glm::dmat4 to_glm(const vtkMatrix4x4* m) {
  glm::dmat4 g;
  for (int row = 0; row < 4; ++row)
    for (int column = 0; column < 4; ++column) g[column][row] = m->GetElement(row, column);
  return g;
}

// What the prepared geometry was made from: the points and the cells,
// each by its own modification time. A change of the point or cell data
// alone (a new time step, another array) keeps the preparation.
struct GeometryKey {
  vtkDataSet* input = nullptr;
  vtkObject* points = nullptr;  // the vtkPoints (point sets), else the data set
  vtkMTimeType points_time = 0;
  vtkObject* cells = nullptr;  // the vtkCellArray (unstructured grids), else the data set
  vtkMTimeType cells_time = 0;
  vtkObject* types = nullptr;
  vtkMTimeType types_time = 0;
  vtkIdType point_count = 0, cell_count = 0;
  bool operator==(const GeometryKey&) const = default;
};

// The time of `o` itself, without its data arrays (vtkDataSet::GetMTime
// adds those of its point and cell data).
vtkMTimeType own_time(vtkObject* o) { return o ? o->vtkObject::GetMTime() : 0; }

GeometryKey geometry_key(vtkDataSet* input) {
  GeometryKey k;
  k.input = input;
  k.point_count = input->GetNumberOfPoints();
  k.cell_count = input->GetNumberOfCells();
  vtkPointSet* points = vtkPointSet::SafeDownCast(input);
  k.points = points && points->GetPoints() ? static_cast<vtkObject*>(points->GetPoints()) : input;
  k.points_time = k.points == input ? own_time(input) : k.points->GetMTime();
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(input);
  if (grid && grid->GetCells() && grid->GetCellTypesArray())
  {
    k.cells = grid->GetCells();
    k.cells_time = k.cells->GetMTime();
    k.types = grid->GetCellTypesArray();
    k.types_time = k.types->GetMTime();
  }
  else
  {
    // Structured data: the dimensions, origin and spacing are the set's own.
    k.cells = input;
    k.cells_time = own_time(input);
  }
  return k;
}

// A readers' new step often brings new point and cell arrays with the same
// content (a .pvd's next file, an Exodus reader's output): a hash of their
// bytes tells such a step from a moving mesh without preparing again.
uint64_t hash_bytes(uint64_t h, const void* data, size_t bytes)
{
  const unsigned char* p = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= bytes; i += 8)
  {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 1099511628211ull;
  }
  for (; i < bytes; ++i)
  {
    h = (h ^ p[i]) * 1099511628211ull;
  }
  return (h ^ bytes) * 1099511628211ull;
}

uint64_t hash_array(uint64_t h, vtkDataArray* a)
{
  if (!a)
  {
    return h;
  }
  const size_t bytes = size_t(a->GetNumberOfValues()) * size_t(a->GetDataTypeSize());
  if (void* p = a->GetVoidPointer(0); p && bytes)
  {
    return hash_bytes(h, p, bytes);
  }
  return h;
}

// 0 when the geometry cannot be hashed (structured data: its key is exact).
uint64_t geometry_hash(vtkDataSet* input)
{
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(input);
  if (!grid || !grid->GetPoints() || !grid->GetCells())
  {
    return 0;
  }
  uint64_t h = 1469598103934665603ull;
  h = hash_array(h, grid->GetPoints()->GetData());
  h = hash_array(h, grid->GetCells()->GetOffsetsArray());
  h = hash_array(h, grid->GetCells()->GetConnectivityArray());
  h = hash_array(h, grid->GetCellTypesArray());
  if (vtkIdTypeArray* faces = grid->GetFaces())
  {
    h = hash_array(h, faces);
  }
  return h | 1;
}

// The values rendered.
struct ScalarsKey {
  vtkDataArray* scalars = nullptr;
  vtkMTimeType scalars_time = 0;
  bool cell = false;
  int component = 0;
  bool operator==(const ScalarsKey&) const = default;
};

// What could not be prepared (not retried until it changes).
struct MeshKey {
  GeometryKey geometry;
  ScalarsKey scalars;
  bool operator==(const MeshKey&) const = default;
};

}  // namespace

class vtkTetcastVolumeMapper::vtkInternals
{
public:
  MeshKey Key;
  MeshKey FailedKey;  // an input that could not be prepared: not retried
  std::string FailedReason;
  uint64_t GeometryHash = 0;
  uint64_t AddedPoints = 0;  // by the split, inside polyhedra
  // The mesh as prepared, and as rendered (its geometry with the current
  // scalars, tetcast::with_scalars).
  std::shared_ptr<const tetcast::PreparedMesh> Prepared;
  std::shared_ptr<const tetcast::PreparedMesh> Mesh;
  tetcast::FrameBuffers Frame;  // one frame's arrays, kept for the next
  double ScalarRange[2] = {0, 1};
  vtkIdType Tetrahedra = 0;

  std::vector<float> Depth;  // rows from the top
  vtkNew<vtkTextActor> Message;  // why nothing is drawn, shown in the viewport
  std::string LastRefusal;       // logged once, not at every frame
  bool WarnedCellShading = false;  // cell data with ShadeOn: warned once
  vtkTextureObject* Texture = nullptr;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;

  // Blends the premultiplied image over the viewport at (x0, y0).
  // Blends the premultiplied image over the w x h viewport at (x0, y0),
  // magnified when it is smaller.
  void Draw(vtkOpenGLRenderWindow* window, const tetcast::Image& image, int x0, int y0, int w, int h);
  double FullResolutionSeconds = 0;  // ray casting, estimated from the last frame
  std::vector<unsigned char> Staging;  // the drawn rectangle in 8 bits

  void ReleaseGraphics(vtkWindow* window)
  {
    this->Message->ReleaseGraphicsResources(window);
    if (this->Texture)
    {
      this->Texture->ReleaseGraphicsResources(window);
      this->Texture->Delete();
      this->Texture = nullptr;
    }
    if (this->Quad)
    {
      this->Quad->ReleaseGraphicsResources(window);
      this->Quad.reset();
    }
  }
};

vtkStandardNewMacro(vtkTetcastVolumeMapper);

vtkTetcastVolumeMapper::vtkTetcastVolumeMapper()
  : Internals(new vtkInternals)
{
}

vtkTetcastVolumeMapper::~vtkTetcastVolumeMapper()
{
  // The graphics resources are released by ReleaseGraphicsResources while
  // the context lives; what is left here has no context to go back to.
  if (this->Internals->Texture)
  {
    this->Internals->Texture->Delete();
  }
  delete this->Internals;
}

int vtkTetcastVolumeMapper::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
  return 1;
}

void vtkTetcastVolumeMapper::SetInputData(vtkDataSet* input)
{
  this->SetInputDataInternal(0, input);
}

void vtkTetcastVolumeMapper::SetInputData(vtkUnstructuredGridBase* input)
{
  this->SetInputDataInternal(0, input);
}

void vtkTetcastVolumeMapper::SetVectorComponent(int component)
{
  component = std::max(component, 0);
  if (component != this->VectorComponent || this->VectorMode != COMPONENT)
  {
    this->VectorComponent = component;
    this->VectorMode = COMPONENT;
    this->Modified();
  }
}

int vtkTetcastVolumeMapper::ImageSampleDistanceFor(double allocated_seconds) const
{
  const double full = this->Internals->FullResolutionSeconds;
  if (!this->AutoAdjustImageSampleDistance || !(allocated_seconds > 0) || !(full > allocated_seconds))
  {
    return 1;
  }
  // Ray casting scales with the pixels: k x k fewer for a k-th of the time.
  const int k = int(std::ceil(std::sqrt(full / allocated_seconds)));
  return std::clamp(k, 1, this->MaximumImageSampleDistance);
}

vtkIdType vtkTetcastVolumeMapper::GetNumberOfTetrahedra()
{
  return this->Internals->Tetrahedra;
}

void vtkTetcastVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Internals->ReleaseGraphics(window);
}

void vtkTetcastVolumeMapper::Refuse(vtkRenderer* ren, const std::string& why)
{
  vtkInternals& in = *this->Internals;
  if (why != in.LastRefusal)
  {
    vtkErrorMacro(<< why);
    in.LastRefusal = why;
  }
  // An empty view would look like a transfer function that shows nothing:
  // the reason is written over the viewport, where the volume would be.
  in.Message->SetInput(("tetcast: " + why).c_str());
  vtkTextProperty* text = in.Message->GetTextProperty();
  text->SetFontSize(14);
  text->SetColor(1.0, 0.75, 0.2);
  text->SetBackgroundColor(0, 0, 0);
  text->SetBackgroundOpacity(0.6);
  in.Message->SetPosition(6, 6);
  in.Message->RenderOpaqueGeometry(ren);  // lays the text out into its texture
  in.Message->RenderOverlay(ren);
}

namespace {

// The volume property's colour and attenuation at scalar values.
class PropertySampler
{
public:
  PropertySampler(vtkVolumeProperty* property, bool opacity_per_unit_length)
    : Color(property->GetColorChannels(0) == 3 ? property->GetRGBTransferFunction(0) : nullptr)
    , Gray(this->Color ? nullptr : property->GetGrayTransferFunction(0))
    , Opacity(property->GetScalarOpacity(0))
    , PerUnitLength(opacity_per_unit_length)
  {
  }

  tetcast::ColorAttenuation At(double x) const
  {
    double rgb[3] = { 1, 1, 1 };
    if (this->Color)
    {
      this->Color->GetColor(x, rgb);
    }
    else if (this->Gray)
    {
      rgb[0] = rgb[1] = rgb[2] = this->Gray->GetValue(x);
    }
    double a = std::max(0.0, this->Opacity ? this->Opacity->GetValue(x) : 1.0);
    if (this->PerUnitLength)
    {
      a = -std::log(1 - std::min(a, 0.999));
    }
    return { rgb[0], rgb[1], rgb[2], a };
  }

  // The x of every control point of the functions.
  std::vector<double> Nodes() const
  {
    std::vector<double> xs;
    double node[6];
    if (this->Color)
    {
      for (int i = 0; i < this->Color->GetSize(); ++i)
      {
        this->Color->GetNodeValue(i, node);
        xs.push_back(node[0]);
      }
    }
    for (vtkPiecewiseFunction* f : { this->Gray, this->Opacity })
    {
      for (int i = 0; f && i < f->GetSize(); ++i)
      {
        f->GetNodeValue(i, node);
        xs.push_back(node[0]);
      }
    }
    return xs;
  }

private:
  vtkColorTransferFunction* Color;
  vtkPiecewiseFunction* Gray;
  vtkPiecewiseFunction* Opacity;
  bool PerUnitLength;
};

struct Sample
{
  double x;
  tetcast::ColorAttenuation value;
};

// Adds points strictly between a and b (ascending) until the straight line
// between neighbours is within the tolerances of the property at the
// quarter points: tetcast's transfer function is linear in RGB and in
// attenuation between its points, VTK's colour spaces (Diverging, Lab, HSV),
// midpoints, sharpness and the opacity-to-attenuation curve are not. Few
// points matter: the exact integrator splits a segment at every point.
void refine(const PropertySampler& property, const Sample& a, const Sample& b, double color_tolerance,
  double attenuation_tolerance, int depth, std::vector<Sample>& out)
{
  if (depth == 0)
  {
    return;
  }
  bool straight = true;
  for (double t : { 0.25, 0.5, 0.75 })
  {
    const tetcast::ColorAttenuation v = property.At(a.x + t * (b.x - a.x));
    auto off = [&](double va, double vb, double vt) { return std::abs(va + t * (vb - va) - vt); };
    straight &= off(a.value.r, b.value.r, v.r) <= color_tolerance &&
      off(a.value.g, b.value.g, v.g) <= color_tolerance && off(a.value.b, b.value.b, v.b) <= color_tolerance &&
      off(a.value.a, b.value.a, v.a) <= attenuation_tolerance;
  }
  if (straight)
  {
    return;
  }
  const double x = 0.5 * (a.x + b.x);
  const Sample middle{ x, property.At(x) };
  refine(property, a, middle, color_tolerance, attenuation_tolerance, depth - 1, out);
  out.push_back(middle);
  refine(property, middle, b, color_tolerance, attenuation_tolerance, depth - 1, out);
}

// The tetcast transfer function over [lo, hi] (mapped to tetcast's
// normalised [0, 255]) that the volume property gives; values beyond the
// range clamp to its ends, as VTK's functions do by default.
tetcast::TransferFunction transfer_function(vtkVolumeProperty* property, double lo, double hi,
                                            bool opacity_per_unit_length, double tolerance) {
  const PropertySampler sampler(property, opacity_per_unit_length);
  std::vector<double> xs = sampler.Nodes();
  xs.push_back(lo);
  xs.push_back(hi);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::remove_if(xs.begin(), xs.end(), [&](double x) { return !(x >= lo && x <= hi); }), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());

  std::vector<Sample> nodes;
  double max_attenuation = 0;
  for (double x : xs)
  {
    nodes.push_back({ x, sampler.At(x) });
    max_attenuation = std::max(max_attenuation, nodes.back().value.a);
  }
  const double color_tolerance = tolerance;
  const double attenuation_tolerance = std::max(1e-6, tolerance * max_attenuation);
  std::vector<Sample> samples{ nodes.front() };
  for (size_t i = 1; i < nodes.size(); ++i)
  {
    refine(sampler, nodes[i - 1], nodes[i], color_tolerance, attenuation_tolerance, 6, samples);
    samples.push_back(nodes[i]);
  }

  // 255 * (x - lo) / (hi - lo) rounds: at x = hi it can come out as
  // 255.00000000000003, which tetcast's function refuses. Clamped, as the
  // colours are (VTK's colour spaces can overshoot [0, 1] by a rounding).
  auto unit = [](double v) { return std::clamp(v, 0.0, 1.0); };
  std::vector<tetcast::TransferPoint> points;
  for (const Sample& p : samples)
  {
    points.push_back({ std::clamp(255 * (p.x - lo) / (hi - lo), 0.0, 255.0), unit(p.value.r),
      unit(p.value.g), unit(p.value.b), p.value.a });
  }
  return tetcast::TransferFunction(std::move(points), "vtkVolumeProperty");
}

// The range the transfer functions cover: what VTK maps its colours over.
void transfer_range(vtkVolumeProperty* property, const double data_range[2], double range[2])
{
  range[0] = VTK_DOUBLE_MAX;
  range[1] = -VTK_DOUBLE_MAX;
  auto widen = [&](const double* r) {
    if (r && r[0] <= r[1])
    {
      range[0] = std::min(range[0], r[0]);
      range[1] = std::max(range[1], r[1]);
    }
  };
  if (property->GetColorChannels(0) == 3)
  {
    widen(property->GetRGBTransferFunction(0)->GetRange());
  }
  else
  {
    widen(property->GetGrayTransferFunction(0)->GetRange());
  }
  widen(property->GetScalarOpacity(0)->GetRange());
  if (range[0] > range[1])
  {
    range[0] = data_range[0];
    range[1] = data_range[1];
  }
  if (!(range[1] > range[0]))
  {
    range[1] = range[0] + 1;
  }
}

// The component of `scalars` rendered, -1 for the magnitude, as `mode`
// (vtkTetcastVolumeMapper::VectorModeType) says.
int rendered_component(int mode, int mapper_component, vtkVolumeProperty* property, vtkDataArray* scalars)
{
  const int components = scalars->GetNumberOfComponents();
  if (components == 1)
  {
    return 0;
  }
  int component = mapper_component;
  if (mode == vtkTetcastVolumeMapper::COLOR_FUNCTION && property->GetColorChannels(0) == 3)
  {
    // What VTK's scalar mapping (vtkScalarsToColors::MapScalars) and
    // ParaView's colour map editor (X, Y, Z, Magnitude) go by.
    vtkColorTransferFunction* color = property->GetRGBTransferFunction(0);
    if (color->GetVectorMode() == vtkScalarsToColors::MAGNITUDE)
    {
      return -1;
    }
    component = color->GetVectorComponent();
  }
  else if (mode == vtkTetcastVolumeMapper::MAGNITUDE)
  {
    return -1;
  }
  return std::clamp(component, 0, components - 1);
}

// Whether the renderer shows anything opaque a ray could end at: a visible
// 3D prop with bounds other than a volume (2D actors are drawn over
// everything).
bool has_opaque_geometry(vtkRenderer* ren)
{
  vtkPropCollection* props = ren->GetViewProps();
  vtkCollectionSimpleIterator it;
  props->InitTraversal(it);
  while (vtkProp* prop = props->GetNextProp(it))
  {
    if (!prop->GetVisibility() || prop->IsA("vtkVolume") || prop->IsA("vtkActor2D") || !prop->HasOpaqueGeometry())
    {
      continue;
    }
    // An actor of empty data (ParaView's selection, say) has no bounds.
    const double* bounds = prop->GetBounds();
    if (bounds && vtkMath::AreBoundsInitialized(bounds))
    {
      return true;
    }
  }
  return false;
}

// The window depth of the renderer's viewport, rows from the top, from the
// framebuffer being drawn into. False when it cannot be read (a
// multisampled buffer): then the volume is not intermixed.
bool read_depth(vtkOpenGLRenderWindow* window, int x0, int y0, int w, int h, std::vector<float>& depth)
{
  vtkOpenGLState* state = window->GetState();
  GLint draw_buffer = 0, samples = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw_buffer);
  glGetIntegerv(GL_SAMPLES, &samples);
  if (samples > 0)
  {
    return false;
  }
  std::vector<float> rows(size_t(w) * size_t(h));
  state->PushReadFramebufferBinding();
  state->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(draw_buffer));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x0, y0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, rows.data());
  state->PopReadFramebufferBinding();
  depth.resize(rows.size());
  for (int j = 0; j < h; ++j)  // OpenGL's rows start at the bottom
  {
    std::copy_n(&rows[size_t(h - 1 - j) * size_t(w)], w, &depth[size_t(j) * size_t(w)]);
  }
  return true;
}

// A rectangle of pixels, [x0, x1) x [y0, y1), rows from the top.
struct Rect
{
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// The smallest rectangle holding every pixel of `image` that is not fully
// transparent (premultiplied: then all four channels are 0).
Rect covered(const tetcast::Image& image)
{
  Rect box{ image.width, image.height, 0, 0 };
  for (int j = 0; j < image.height; ++j)
  {
    const float* row = image.pixel(0, j);
    int first = 0, last = image.width - 1;
    while (first < image.width && row[4 * first + 3] <= 0 && row[4 * first] <= 0 && row[4 * first + 1] <= 0 &&
      row[4 * first + 2] <= 0)
    {
      ++first;
    }
    if (first == image.width)
    {
      continue;
    }
    while (last > first && row[4 * last + 3] <= 0 && row[4 * last] <= 0 && row[4 * last + 1] <= 0 &&
      row[4 * last + 2] <= 0)
    {
      --last;
    }
    box.x0 = std::min(box.x0, first);
    box.x1 = std::max(box.x1, last + 1);
    box.y0 = std::min(box.y0, j);
    box.y1 = j + 1;
  }
  return box;
}

const char* kFragmentShader = R"(//VTK::System::Dec
in vec2 texCoord;
uniform sampler2D volumeImage;
//VTK::Output::Dec
void main()
{
  // The image's rows start at the top.
  gl_FragData[0] = texture(volumeImage, vec2(texCoord.x, 1.0 - texCoord.y));
}
)";

}  // namespace

namespace
{
// The library's progress as the mapper's progress events (a mapper is a
// vtkAlgorithm: UpdateProgress fires ProgressEvent), so ParaView's progress
// bar moves during a long Render(): each stage from `from` to `to` of the
// Render's progress. The library calls it on the thread that called it,
// the rendering thread, where VTK's observers expect their events.
tetcast::Progress progress_events(vtkAlgorithm* algorithm, double from, double to, const char* text)
{
  return [=](std::string_view, double fraction)
  {
    algorithm->SetProgressText(text);
    algorithm->UpdateProgress(from + (to - from) * fraction);
  };
}

// The shares of a Render() that prepares a new mesh: the split and Prep.I
// take longer than a frame on large meshes.
constexpr double kSplitEnd = 0.15, kPrepareEnd = 0.6;
}

void vtkTetcastVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  const auto frame_start = Clock::now();
  if (this->GetNumberOfInputConnections(0) > 0)
  {
    this->GetInputAlgorithm()->Update();
  }
  vtkDataSet* input = this->GetDataSetInput();
  vtkOpenGLRenderWindow* window = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
  if (!input || input->GetNumberOfCells() == 0 || !window)
  {
    return;
  }
  int cell = 0;
  vtkDataArray* scalars = vtkArrayDownCast<vtkDataArray>(this->GetScalars(
    input, this->ScalarMode, this->ArrayAccessMode, this->ArrayId, this->ArrayName, cell));
  if (!scalars)
  {
    this->Refuse(ren, "the input has no scalars to render (select an array)");
    return;
  }

  vtkInternals& in = *this->Internals;
  const int component = rendered_component(this->VectorMode, this->VectorComponent, vol->GetProperty(), scalars);
  const MeshKey key{ geometry_key(input), ScalarsKey{ scalars, scalars->GetMTime(), cell != 0, component } };
  if (key == in.FailedKey)
  {
    this->Refuse(ren, in.FailedReason);
    return;
  }
  bool prepared_now = false;  // (then the frame is the last part of the progress)
  if (!in.Mesh || !(key == in.Key))
  {
    const auto start = Clock::now();
    const bool log = std::getenv("TETCAST_VTK_LOG") != nullptr;
    try
    {
      // New values on the same geometry: no split, no Prep.I. The points
      // and cells are the same when their times are, or (new arrays of a
      // new step) when their bytes are.
      bool same_geometry = in.Prepared && key.geometry == in.Key.geometry;
      if (in.Prepared && !same_geometry)
      {
        const uint64_t h = geometry_hash(input);
        same_geometry = h != 0 && h == in.GeometryHash &&
          key.geometry.point_count == in.Key.geometry.point_count &&
          key.geometry.cell_count == in.Key.geometry.cell_count;
      }
      const std::vector<double> values = [&] {
        std::vector<double> v(size_t(scalars->GetNumberOfTuples()));
        const int n = scalars->GetNumberOfComponents();
        for (vtkIdType t = 0; t < scalars->GetNumberOfTuples(); ++t)
        {
          if (component >= 0)
          {
            v[size_t(t)] = scalars->GetComponent(t, component);
            continue;
          }
          double sum = 0;  // the magnitude (component -1)
          for (int c = 0; c < n; ++c)
          {
            const double x = scalars->GetComponent(t, c);
            sum += x * x;
          }
          v[size_t(t)] = std::sqrt(sum);
        }
        return v;
      }();
      // (Points the split added inside polyhedra take means of their
      // cells' values: those need the split again.)
      if (same_geometry && in.AddedPoints == 0)
      {
        in.Mesh = tetcast::with_scalars(in.Prepared, values,
          cell ? tetcast::ScalarAssociation::cell : tetcast::ScalarAssociation::point);
        if (log)
        {
          std::fprintf(stderr, "vtkTetcastVolumeMapper: new scalars on the prepared mesh in %.3f s\n",
            seconds_since(start));
        }
      }
      else
      {
        in.Frame.release();  // the old mesh's frame: not held while the new one is prepared
        in.Mesh.reset();
        in.Prepared.reset();
        const std::string name = scalars->GetName() ? scalars->GetName() : "scalars";
        tetcast::TetMesh tets = tetcast::TetMesh::from_cells(
          tetcast_vtk::to_cell_mesh(input, scalars, cell != 0, component, name),
          tetcast::ScalarSelection{ name }, progress_events(this, 0, kSplitEnd, "tetcast: splitting cells"));
        in.Tetrahedra = vtkIdType(tets.tet_count());
        in.AddedPoints = tets.origin.added_points;
        in.Prepared = tetcast::prepare(std::move(tets),
          tetcast::PrepareOptions{ this->NumberOfThreads,
            progress_events(this, kSplitEnd, kPrepareEnd, "tetcast: preparing") });
        prepared_now = true;
        in.Mesh = in.Prepared;
        in.GeometryHash = geometry_hash(input);
        this->LastPrepareSeconds = seconds_since(start);
        // For tests and diagnosis (e.g. which piece each MPI rank renders).
        if (log)
        {
          std::fprintf(stderr, "vtkTetcastVolumeMapper: prepared %lld tets from %lld cells in %.3f s\n",
            static_cast<long long>(in.Tetrahedra), static_cast<long long>(input->GetNumberOfCells()),
            this->LastPrepareSeconds);
        }
      }
    }
    catch (const std::exception& e)
    {
      in.Mesh.reset();
      in.Prepared.reset();
      in.Key = {};
      in.FailedKey = key;
      in.FailedReason = std::string("cannot render the input: ") + e.what();
      this->Refuse(ren, in.FailedReason);
      return;
    }
    scalars->GetRange(in.ScalarRange, component);
    in.Key = key;
  }

  int w = 0, h = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&w, &h, &x0, &y0);
  if (w <= 0 || h <= 0)
  {
    return;
  }

  // An interactive frame (a render window asking for more frames a second
  // than a full one takes) is ray cast on every k-th pixel in x and y and
  // drawn magnified, as ParaView's LOD and VTK's ray casters do; a still
  // frame (the window's still update rate) at full resolution.
  const int k = this->ImageSampleDistanceFor(vol->GetAllocatedRenderTime());
  const int lw = (w + k - 1) / k, lh = (h + k - 1) / k;
  tetcast::RenderOptions options;
  options.camera.width = lw;
  options.camera.height = lh;
  vtkCamera* camera = ren->GetActiveCamera();
  vtkNew<vtkMatrix4x4> view;
  vtkMatrix4x4::Multiply4x4(camera->GetModelViewTransformMatrix(), vol->GetMatrix(), view);
  // Depth in [-1, 1] (OpenGL's clip space), as CameraMatrices expects; an
  // explicit projection (IceT's) is returned as it is.
  options.camera.matrices = tetcast::CameraMatrices{ to_glm(view),
    to_glm(camera->GetProjectionTransformMatrix(ren->GetTiledAspectRatio(), -1, 1)) };

  vtkVolumeProperty* property = vol->GetProperty();
  double range[2];
  const auto tf_start = Clock::now();
  transfer_range(property, in.ScalarRange, range);
  try
  {
    options.transfer = transfer_function(
      property, range[0], range[1], this->OpacityPerUnitLength, this->TransferFunctionTolerance);
  }
  catch (const std::exception& e)
  {
    this->Refuse(ren, std::string("unusable transfer function: ") + e.what());
    return;
  }
  const double tf_seconds = seconds_since(tf_start);
  options.scalar_range = std::make_pair(range[0], range[1]);
  options.unit_distance = property->GetScalarOpacityUnitDistance(0);
  options.threads = this->NumberOfThreads;
  options.background = { 0, 0, 0, 0 };
  const std::optional<tetcast::BlendMode> blend = blend_mode(this->BlendMode);
  if (!blend)
  {
    this->Refuse(ren, "blend mode " + std::to_string(this->BlendMode) +
        " is not supported (composite, maximum, minimum, average, additive or isosurface)");
    return;
  }
  options.blend = *blend;
  const bool surfaces_alone = options.blend == tetcast::BlendMode::isosurface;
  if (surfaces_alone ||
    (options.blend == tetcast::BlendMode::composite && this->IsosurfacesWithVolume))
  {
    // vtkVolumeProperty's isosurface values, in the colour function's
    // colours (the composite blend may have none: the volume alone).
    vtkContourValues* values = property->GetIsoSurfaceValues();
    const int n = values->GetNumberOfContours();
    if ((surfaces_alone && n == 0) || n > int(tetcast::kMaxIsoValues))
    {
      this->Refuse(ren, std::string(surfaces_alone ? "the isosurface blend" : "IsosurfacesWithVolume") +
          " takes " + (surfaces_alone ? "1" : "0") + " to " + std::to_string(tetcast::kMaxIsoValues) +
          " isosurface values in the volume property, got " + std::to_string(n));
      return;
    }
    for (int k = 0; k < n; ++k)
      options.iso_values.push_back(values->GetValue(k));
    options.iso_opacity = this->IsosurfaceOpacity;
  }

  if (property->GetShade(0) && (options.blend == tetcast::BlendMode::composite ||
                                  options.blend == tetcast::BlendMode::isosurface))
  {
    if (in.Key.scalars.cell)
    {
      if (!in.WarnedCellShading)
      {
        vtkWarningMacro("shading needs point data: cell data, constant in each cell, has no gradient; drawn unshaded");
        in.WarnedCellShading = true;
      }
    }
    else
    {
      tetcast::Shading& s = options.shading;
      s.shade = true;
      s.ambient = property->GetAmbient(0);
      s.diffuse = property->GetDiffuse(0);
      s.specular = property->GetSpecular(0);
      s.specular_power = property->GetSpecularPower(0);
      s.light_dir = scene_light_direction(ren, vol);
      s.normals = this->SmoothNormals ? tetcast::Normals::smooth : tetcast::Normals::flat;
    }
  }
  if (!in.Key.scalars.cell && options.blend == tetcast::BlendMode::composite)
  {
    options.shading.gradient_opacity = gradient_opacity(property);
  }

  // Reading the depth buffer waits for the drawing before it to finish
  // (0.15 s a frame in pvbatch on a software OpenGL): done only when the
  // renderer has opaque geometry to intermix.
  const auto depth_start = Clock::now();
  if (this->IntermixIntersectingGeometry && has_opaque_geometry(ren) && read_depth(window, x0, y0, w, h, in.Depth) &&
    std::any_of(in.Depth.begin(), in.Depth.end(), [](float d) { return d < 1; }))
  {
    if (k > 1)
    {
      // The depth under the centre of each reduced pixel: pixel i of lw
      // spans [i, i + 1) * w / lw of the viewport, as Draw magnifies it.
      std::vector<float> reduced(size_t(lw) * size_t(lh));
      for (int j = 0; j < lh; ++j)
      {
        const int fj = std::min(h - 1, int((j + 0.5) * h / lh));
        for (int i = 0; i < lw; ++i)
        {
          const int fi = std::min(w - 1, int((i + 0.5) * w / lw));
          reduced[size_t(j) * size_t(lw) + size_t(i)] = in.Depth[size_t(fj) * size_t(w) + size_t(fi)];
        }
      }
      in.Depth.swap(reduced);
    }
    options.depth_limit = in.Depth;
  }

  const double depth_seconds = seconds_since(depth_start);
  tetcast::RenderResult result;
  const auto cast_start = Clock::now();
  options.progress = progress_events(this, prepared_now ? kPrepareEnd : 0, 1, "tetcast: rendering");
  try
  {
    result = tetcast::render(*in.Mesh, options, in.Frame);
  }
  catch (const std::exception& e)
  {
    this->Refuse(ren, std::string("could not render: ") + e.what());
    return;
  }
  this->LastRayCastSeconds = seconds_since(cast_start);
  this->LastImageSampleDistance = k;
  // What a full-resolution frame would take, for the next frame's choice:
  // ray casting scales with the pixels cast.
  in.FullResolutionSeconds = this->LastRayCastSeconds * double(w) * double(h) / (double(lw) * double(lh));
  in.LastRefusal.clear();

  this->LastActivePixels = vtkIdType(result.stats.active_pixels);

  const auto draw_start = Clock::now();
  in.Draw(window, result.image, x0, y0, w, h);
  const double draw_seconds = seconds_since(draw_start);
  this->TimeToDraw = this->LastFrameSeconds = seconds_since(frame_start);
  if (std::getenv("TETCAST_VTK_LOG"))
  {
    std::fprintf(stderr,
      "vtkTetcastVolumeMapper: %dx%d, %lld pixels in the mesh, %llu samples, %s x%d (lane use %.2f), "
      "%llu pixels redone, %llu by the fallback, %zu transfer function points, every %d pixel(s); transfer function %.4f s, "
      "depth %.4f s, ray casting %.4f s, drawing %.4f s, Render() %.4f s\n",
      w, h, static_cast<long long>(this->LastActivePixels),
      static_cast<unsigned long long>(result.stats.samples), result.stats.isa.c_str(), result.stats.lanes,
      result.stats.lane_use, static_cast<unsigned long long>(result.stats.redone_pixels),
      static_cast<unsigned long long>(result.stats.fallback_pixels), options.transfer.points().size(), k,
      tf_seconds, depth_seconds, this->LastRayCastSeconds, draw_seconds, this->LastFrameSeconds);
  }
}

void vtkTetcastVolumeMapper::vtkInternals::Draw(
  vtkOpenGLRenderWindow* window, const tetcast::Image& image, int x0, int y0, int w, int h)
{
  if (!this->Texture)
  {
    this->Texture = vtkTextureObject::New();
  }
  // Only the rectangle the volume covers is uploaded and blended, in 8
  // bits (what the framebuffer holds): a whole float image made the
  // OpenGL work of a frame several times larger (in pvbatch on a software
  // OpenGL, up to a quarter of a second a frame at 1024x1024).
  const Rect box = covered(image);
  if (box.empty())
  {
    return;
  }
  const int bw = box.x1 - box.x0, bh = box.y1 - box.y0;
  this->Staging.resize(size_t(bw) * size_t(bh) * 4);
  for (int j = 0; j < bh; ++j)
  {
    const float* in = image.pixel(box.x0, box.y0 + j);
    unsigned char* out = &this->Staging[size_t(j) * size_t(bw) * 4];
    for (int c = 0; c < 4 * bw; ++c)
    {
      out[c] = static_cast<unsigned char>(std::clamp(in[c], 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
  this->Texture->SetContext(window);
  const bool magnified = image.width != w || image.height != h;
  this->Texture->SetMinificationFilter(vtkTextureObject::Nearest);
  this->Texture->SetMagnificationFilter(magnified ? vtkTextureObject::Linear : vtkTextureObject::Nearest);
  this->Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  this->Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  this->Texture->Create2DFromRaw(unsigned(bw), unsigned(bh), 4, VTK_UNSIGNED_CHAR, this->Staging.data());

  if (!this->Quad)
  {
    this->Quad = std::make_unique<vtkOpenGLQuadHelper>(window, nullptr, kFragmentShader, "");
  }
  else
  {
    window->GetShaderCache()->ReadyShaderProgram(this->Quad->Program);
  }
  if (!this->Quad->Program)
  {
    return;
  }

  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
  vtkOpenGLState::ScopedglEnableDisable depth_test(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglBlendFuncSeparate blend_function(state);
  vtkOpenGLState::ScopedglDepthMask depth_mask(state);
  vtkOpenGLState::ScopedglViewport viewport(state);
  state->vtkglEnable(GL_BLEND);
  state->vtkglDisable(GL_DEPTH_TEST);
  state->vtkglDepthMask(GL_FALSE);
  // Premultiplied over: what is there shows through by 1 - alpha.
  state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  // The image's rows start at the top, OpenGL's at the bottom; a reduced
  // image's pixel i covers [i, i + 1) * w / width of the viewport.
  const double sx = double(w) / image.width, sy = double(h) / image.height;
  const int vx0 = int(std::floor(box.x0 * sx)), vx1 = std::min(w, int(std::ceil(box.x1 * sx)));
  const int vy0 = int(std::floor((image.height - box.y1) * sy)), vy1 = std::min(h, int(std::ceil((image.height - box.y0) * sy)));
  state->vtkglViewport(x0 + vx0, y0 + vy0, vx1 - vx0, vy1 - vy0);

  this->Texture->Activate();
  this->Quad->Program->SetUniformi("volumeImage", this->Texture->GetTextureUnit());
  this->Quad->Render();
  this->Texture->Deactivate();
}

void vtkTetcastVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "IntermixIntersectingGeometry: " << this->IntermixIntersectingGeometry << "\n";
  os << indent << "OpacityPerUnitLength: " << this->OpacityPerUnitLength << "\n";
  os << indent << "SmoothNormals: " << this->SmoothNormals << "\n";
  os << indent << "IsosurfacesWithVolume: " << this->IsosurfacesWithVolume << "\n";
  os << indent << "IsosurfaceOpacity: " << this->IsosurfaceOpacity << "\n";
  os << indent << "VectorMode: " << this->VectorMode << "\n";
  os << indent << "VectorComponent: " << this->VectorComponent << "\n";
  os << indent << "AutoAdjustImageSampleDistance: " << this->AutoAdjustImageSampleDistance << "\n";
  os << indent << "MaximumImageSampleDistance: " << this->MaximumImageSampleDistance << "\n";
  os << indent << "TransferFunctionTolerance: " << this->TransferFunctionTolerance << "\n";
  os << indent << "Tetrahedra: " << this->Internals->Tetrahedra << "\n";
}
