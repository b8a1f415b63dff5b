// tetcast_vtk_compare: the same frame rendered by VTK's implementation of
// the algorithm (vtkUnstructuredGridVolumeRayCastMapper with
// vtkUnstructuredGridBunykRayCastFunction and the linear ray integrator)
// and by tetcast, one thread each, on the same legacy VTK file (write one
// with `tetcast convert`), view, size and transfer function. Prints the
// frame times and their ratio. Built only when VTK is found; VTK needs a
// display, so run it under xvfb-run (scripts/vtk_compare.sh does).
//
//   tetcast_vtk_compare MESH.vtk [--size N] [--view-dir X,Y,Z] [--frames K]
//                       [--unit-distance U] [--vtk-image OUT.png]
// (K rounds, each with two frames of every renderer, the second timed.)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkDataArray.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridBunykRayCastFunction.h>
#include <vtkUnstructuredGridLinearRayIntegrator.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkUnstructuredGridVolumeRayCastMapper.h>
#include <vtkVersion.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include "tetcast/tetcast.hpp"
#include "view/view_transform.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Args {
  std::string mesh, vtk_image;
  int size = 512, frames = 5;
  double view[3] = {-1, -1, -1};
  double unit_distance = 1;
};

// The arguments by CLI11 (as tetcast's own command line); std::nullopt
// after --help, or where they are wrong (CLI11 has said why).
std::optional<Args> parse(int argc, char** argv, int& exit_code) {
  Args a;
  std::vector<double> view(a.view, a.view + 3);
  CLI::App app{"tetcast beside VTK's Bunyk ray caster, one thread each"};
  app.add_option("mesh", a.mesh, "Legacy VTK file (tetcast convert writes one)")->required();
  app.add_option("--size", a.size, "Image size")->check(CLI::Range(1, 16384))->capture_default_str();
  app.add_option("--frames", a.frames, "Rounds, each with two frames of every renderer, the second timed")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--unit-distance", a.unit_distance, "Attenuation is per this distance (> 0)")
      ->capture_default_str();
  app.add_option("--view-dir", view, "Direction the rays travel, X,Y,Z")->delimiter(',')->expected(3);
  app.add_option("--vtk-image", a.vtk_image, "Write VTK's image here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e);
    return std::nullopt;
  }
  if (!(a.unit_distance > 0)) {
    std::fprintf(stderr, "--unit-distance: %g is not above 0\n", a.unit_distance);
    exit_code = 1;
    return std::nullopt;
  }
  std::copy(view.begin(), view.end(), a.view);
  return a;
}

// VTK's renderer for the frame, set up once; each frame() renders it again.
class VtkFrames {
 public:
  VtkFrames(const Args& a, const tetcast::ViewFrame& f, const tetcast::TransferFunction& tf, double lo,
            double hi);
  // Renders the frame, returns its seconds.
  double frame() {
    // Move the camera a hair so that VTK redoes its per-frame set-up.
    camera_->Azimuth(frames_++ % 2 ? 1e-6 : -1e-6);
    auto t0 = Clock::now();
    window_->Render();
    return seconds_since(t0);
  }
  tetcast::Image image() const;

 private:
  vtkSmartPointer<vtkRenderWindow> window_;
  vtkCamera* camera_ = nullptr;
  int width_ = 0, height_ = 0, frames_ = 0;
};

VtkFrames::VtkFrames(const Args& a, const tetcast::ViewFrame& f, const tetcast::TransferFunction& tf, double lo,
                     double hi) {
  auto reader = vtkSmartPointer<vtkUnstructuredGridReader>::New();
  reader->SetFileName(a.mesh.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (!grid || grid->GetNumberOfCells() == 0 || !grid->GetPointData()->GetScalars())
    throw tetcast::Error(a.mesh + ": VTK read no cells or no point scalars");

  // The same transfer function: control points at the same scalar values,
  // attenuation per unit distance.
  auto color = vtkSmartPointer<vtkColorTransferFunction>::New();
  auto opacity = vtkSmartPointer<vtkPiecewiseFunction>::New();
  for (const tetcast::TransferPoint& p : tf.points()) {
    const double value = lo + p.s / 255 * (hi - lo);
    color->AddRGBPoint(value, p.r, p.g, p.b);
    opacity->AddPoint(value, p.a);
  }
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(a.unit_distance);
  property->SetInterpolationTypeToLinear();

  auto mapper = vtkSmartPointer<vtkUnstructuredGridVolumeRayCastMapper>::New();
  mapper->SetInputData(grid);
  mapper->SetRayCastFunction(vtkSmartPointer<vtkUnstructuredGridBunykRayCastFunction>::New());
  mapper->SetRayIntegrator(vtkSmartPointer<vtkUnstructuredGridLinearRayIntegrator>::New());
  mapper->SetNumberOfThreads(1);
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetImageSampleDistance(1.0);

  auto volume = vtkSmartPointer<vtkVolume>::New();
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  renderer->AddVolume(volume);
  renderer->SetBackground(0, 0, 0);
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetOffScreenRendering(1);
  window->SetSize(f.width, f.height);
  window->AddRenderer(renderer);

  // tetcast's camera (docs/formats.md): orthographic, centred on the
  // bounding box, image height 2r / zoom.
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  const double r = 0.5 * f.height * f.pixel_size;
  camera->SetFocalPoint(f.centre.x, f.centre.y, f.centre.z);
  camera->SetPosition(f.centre.x - 4 * r * f.view.x, f.centre.y - 4 * r * f.view.y,
                      f.centre.z - 4 * r * f.view.z);
  camera->SetViewUp(f.up.x, f.up.y, f.up.z);
  camera->SetParallelScale(r);
  renderer->ResetCameraClippingRange();

  window_ = window;
  camera_ = camera;
  width_ = f.width;
  height_ = f.height;
}

tetcast::Image VtkFrames::image() const {
  tetcast::Image image;
  auto* rgba = window_->GetRGBACharPixelData(0, 0, width_ - 1, height_ - 1, 0);
  image.width = width_;
  image.height = height_;
  image.rgba.resize(size_t(width_) * height_ * 4);
  for (int j = 0; j < height_; ++j)  // VTK's rows start at the bottom
    for (int i = 0; i < width_; ++i)
      for (int c = 0; c < 4; ++c)
        image.rgba[4 * (size_t(j) * width_ + i) + c] = rgba[4 * (size_t(height_ - 1 - j) * width_ + i) + c] / 255.0f;
  delete[] rgba;
  return image;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  try {
    int exit_code = 0;
    const std::optional<Args> parsed = parse(argc, argv, exit_code);
    if (!parsed) return exit_code;
    const Args& a = *parsed;
    tetcast::TetMesh mesh = tetcast::load_mesh(a.mesh);
    auto pm = tetcast::prepare(std::move(mesh), 1);
    const tetcast::MeshInfo info = tetcast::mesh_info(*pm);
    tetcast::RenderOptions opt;
    opt.camera.view_dir = {a.view[0], a.view[1], a.view[2]};
    opt.camera.width = opt.camera.height = a.size;
    opt.unit_distance = a.unit_distance;
    opt.max_alpha = 1;  // VTK's ray caster has no early termination
    opt.threads = 1;
    const tetcast::ViewFrame frame = tetcast::make_view_frame(opt.camera, info.bounds);

    VtkFrames vtk(a, frame, opt.transfer, info.scalar_min, info.scalar_max);

#ifdef TETCAST_VTK_FROM_PARAVIEW
    const char* vtk_build = " (ParaView's bundled build, a Debug build about 3x slower than a Release VTK "
                            "such as Debian's libvtk9-dev: the ratios below overstate those against a Release VTK)";
#else
    const char* vtk_build = "";
#endif
    std::printf("VTK %s%s\n", vtkVersion::GetVTKVersion(), vtk_build);
    std::printf("mesh %s: %llu tets, %dx%d, view %g,%g,%g, one thread each, %d rounds of 2 frames each\n", a.mesh.c_str(),
                (unsigned long long)info.tets, a.size, a.size, a.view[0], a.view[1], a.view[2], a.frames);

    // Round by round, each renderer in turn, so that a machine whose speed
    // drifts (another tenant on the host) slows all alike; each round's
    // ratio is VTK's frame over tetcast's in that round. In a round each
    // renders a frame untimed and then the timed one, so the timed frame
    // follows one of its own, as when rendering frame after frame (right
    // after VTK's second-long frame, tetcast's 30 ms frame found its mesh
    // out of the caches and took 5-10% longer).
    const tetcast::Isa isas[2] = {tetcast::Isa::scalar, tetcast::Isa::automatic};
    std::string names[2];
    std::vector<double> vtk_seconds, seconds[2], ratios[2];
    tetcast::FrameBuffers buffers[2];  // as the mapper keeps them, and VTK its own
    for (int k = 0; k < a.frames; ++k) {
      vtk.frame();
      vtk_seconds.push_back(vtk.frame());
      for (int n = 0; n < 2; ++n) {
        opt.isa = isas[n];
        tetcast::render(*pm, opt, buffers[n]);
        tetcast::RenderResult r = tetcast::render(*pm, opt, buffers[n]);
        seconds[n].push_back(r.stats.prep2_s + r.stats.visibility_s + r.stats.raycast_s);
        ratios[n].push_back(vtk_seconds.back() / seconds[n].back());
        names[n] = r.stats.isa;
      }
    }
    if (!a.vtk_image.empty()) tetcast::write_image(vtk.image(), a.vtk_image);

    auto slowest = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    std::printf("%-34s %12s %12s\n", "renderer", "median s", "slowest s");
    std::printf("%-34s %12.4f %12.4f\n", "VTK Bunyk ray cast (linear)", median(vtk_seconds), slowest(vtk_seconds));
    for (int n = 0; n < 2; ++n)
      std::printf("%-34s %12.4f %12.4f   VTK / tetcast = %.1f (rounds %.1f .. %.1f)\n", ("tetcast " + names[n]).c_str(),
                  median(seconds[n]), slowest(seconds[n]), median(ratios[n]),
                  *std::min_element(ratios[n].begin(), ratios[n].end()),
                  *std::max_element(ratios[n].begin(), ratios[n].end()));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tetcast_vtk_compare: %s\n", e.what());
    return 1;
  }
}
