// tetcast beside VTK's own Bunyk ray caster (vtkUnstructuredGridVolumeRay-
// CastMapper with vtkUnstructuredGridBunykRayCastFunction) on hexahedral,
// mixed and structured meshes written by VTK: VTK renders its own
// tetrahedralisation (vtkDataSetTriangleFilter), tetcast its own split of
// the same file, through the same orthographic camera and transfer
// function. The images must agree within 30 dB PSNR. Skipped where
// Debian's python3 has no VTK modules or there is no xvfb-run.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "scene/prepared_mesh.hpp"
#include "tetcast/io.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"
#include "view/view_transform.hpp"

namespace tetcast {
namespace {

const char* kPython = "/usr/bin/python3";

bool have_vtk_python() {
  static const bool ok = std::system((std::string(kPython) +
                                      " -c 'import vtkmodules.vtkRenderingVolume' >/dev/null 2>&1 && "
                                      "command -v xvfb-run >/dev/null 2>&1").c_str()) == 0;
  return ok;
}

std::string script() { return std::string(TETCAST_SOURCE_DIR) + "/tests/vtk_reference/bunyk_render.py"; }

std::string triple(const glm::dvec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << v.x << "," << v.y << "," << v.z;
  return s.str();
}

double psnr_rgb(const Image& a, const std::vector<float>& b) {
  double sum = 0;
  size_t n = 0;
  for (size_t p = 0; p < size_t(a.width) * a.height; ++p)
    for (int c = 0; c < 3; ++c, ++n) {
      const double d = double(a.rgba[4 * p + c]) - double(b[4 * p + c]);
      sum += d * d;
    }
  const double mse = sum / double(n);
  return mse > 0 ? 10 * std::log10(1 / mse) : 99;
}

void compare_with_vtk(const std::string& kind, const glm::dvec3& view_dir) {
  if (!have_vtk_python()) GTEST_SKIP() << "no VTK in " << kPython << " or no xvfb-run";
  const auto dir = test::temp_dir("bunyk_" + kind);
  const std::string mesh_file = (dir / (kind + ".vtk")).string(), image_file = (dir / (kind + ".raw")).string();
  ASSERT_EQ(std::system((std::string(kPython) + " '" + script() + "' make " + kind + " '" + mesh_file + "'").c_str()), 0);

  auto pm = prepare(load_mesh(mesh_file));
  RenderOptions o;
  o.camera.view_dir = view_dir;
  o.camera.width = 160;
  o.camera.height = 128;
  o.unit_distance = 1;
  o.transfer = TransferFunction({{0, 0.1, 0.2, 0.9, 0.05}, {120, 0.2, 0.9, 0.3, 0.2}, {255, 0.9, 0.2, 0.1, 0.6}});
  o.background = {0, 0, 0, 1};
  o.threads = 1;
  const RenderResult ours = render(*pm, o);
  const ViewFrame f = make_view_frame(o.camera, pm->bounds);

  std::ostringstream tf;
  for (const TransferPoint& p : o.transfer.points())
    tf << (tf.tellp() ? ";" : "") << pm->scalar_min + p.s / 255 * (pm->scalar_max - pm->scalar_min) << " " << p.r
       << " " << p.g << " " << p.b << " " << p.a;
  std::ostringstream command;
  command << "xvfb-run -a " << kPython << " '" << script() << "' render '" << mesh_file << "' '" << image_file << "' "
          << f.width << " " << f.height << " " << triple(f.centre) << " " << triple(f.view) << " " << triple(f.up)
          << " " << 0.5 * f.height * f.pixel_size << " " << o.unit_distance << " '" << tf.str() << "' 2>/dev/null";
  ASSERT_EQ(std::system(command.str().c_str()), 0) << command.str();
  std::vector<float> vtk(size_t(f.width) * f.height * 4);
  std::ifstream in(image_file, std::ios::binary);
  in.read(reinterpret_cast<char*>(vtk.data()), std::streamsize(vtk.size() * sizeof(float)));
  ASSERT_TRUE(in) << "VTK wrote no image";

  double vtk_mean = 0, our_mean = 0;
  for (size_t p = 0; p < vtk.size() / 4; ++p) {
    vtk_mean += vtk[4 * p] + vtk[4 * p + 1] + vtk[4 * p + 2];
    our_mean += ours.image.rgba[4 * p] + ours.image.rgba[4 * p + 1] + ours.image.rgba[4 * p + 2];
  }
  EXPECT_GT(vtk_mean, 0.05 * double(vtk.size() / 4)) << "VTK's image is (nearly) black: the comparison would be empty";
  const double psnr = psnr_rgb(ours.image, vtk);
  std::cout << "[vtk] " << kind << ": PSNR " << psnr << " dB against VTK's Bunyk ray caster, mean RGB ours "
            << our_mean / double(vtk.size() / 4) << " VTK " << vtk_mean / double(vtk.size() / 4) << "\n";
  EXPECT_GE(psnr, 30.0) << kind;
}

TEST(VtkBunyk, SameTetsMatchVtk) { compare_with_vtk("tets", {-1, -0.6, -0.8}); }
TEST(VtkBunyk, HexahedraMatchVtk) { compare_with_vtk("hex", {-1, -0.6, -0.8}); }
TEST(VtkBunyk, MixedCellsMatchVtk) { compare_with_vtk("mixed", {0.7, -1, -0.5}); }
TEST(VtkBunyk, StructuredGridMatchesVtk) { compare_with_vtk("structured", {-0.3, 1, 0.6}); }

}  // namespace
}  // namespace tetcast
