#pragma once
// An independent reference renderer: every pixel's ray is clipped against
// every tet (no connectivity, no walk, no edge functions), in double
// precision, and the segments are integrated front to back with the
// library's integrators (tested on their own elsewhere), so a difference
// from render() points at visibility or the walk.
#include <cstdint>
#include <vector>

#include "tetcast/render.hpp"
#include "view/view_transform.hpp"

namespace tetcast {
class PreparedMesh;
}

namespace tetcast::verify {

// The part of one ray inside one tet: depths and normalised scalars.
struct RaySegment {
  double z_in, z_out, s_in, s_out;
  uint32_t tet;
};

class BruteForce {
 public:
  // The fitted orthographic camera: screen space of `frame` (computed here,
  // not by transform_points). Any other camera (perspective, clipping
  // planes): every pixel's world-space ray from frame.ray(), clipped to the
  // near and far planes, against every tet's world-space planes. Scalars
  // normalised over [lo, hi] like render.
  BruteForce(const PreparedMesh& mesh, const ViewFrame& frame, double lo, double hi);

  // The ray X = px, Y = py inside the mesh, as consecutive segments of
  // positive length sorted by depth, each taken from one tet; together
  // they cover the union of the ray's intersections with all tets once.
  // Depths are the walk's t (ViewFrame::ray_t): world units along the ray.
  std::vector<RaySegment> segments(double px, double py) const;
  const ViewFrame& frame() const { return frame_; }
  double scalar_lo() const { return lo_; }
  double scalar_hi() const { return hi_; }

 private:
  // A face plane, computed from its vertices in ascending global order so
  // the two tets sharing the face decide from bit-identical numbers (no
  // gap can open between them). `outward` orients it for this tet.
  struct Plane {
    double nx, ny, nz;
    double slack;   // the inclusion tolerance times |n|
    uint32_t base;  // the lowest vertex: the plane passes through it
    double outward; // +1 or -1
  };
  struct Tet {
    double xmin, xmax, ymin, ymax;
    Plane face[4];
    uint32_t v0;
    double grad[3];  // gradient of the normalised scalar
    double base;     // the normalised scalar at v0 (the constant, for cell data)
  };
  Tet make_tet(const uint32_t* v) const;
  bool clip(const Tet& t, double px, double py, double& z_in, double& z_out) const;
  double scalar_at(const Tet& t, double px, double py, double z) const;

  // Points in isotropic pixel units (z too, so plane normals and the
  // tolerance are true distances); depths are scaled back on output.
  std::vector<double> x_, y_, z_, s_;
  std::vector<Tet> tets_;
  double pixel_size_ = 1, tolerance_ = 0;

  // The world-space version, for every camera but the fitted one.
  struct WorldTet {
    double xmin, xmax, ymin, ymax;  // screen box; infinite when a point is behind the eye
    double normal[4][3], base[4][3];  // outward planes
    double slack[4];
    double p0[3], grad[3], s0;
  };
  bool world_ = false;
  ViewFrame frame_;
  double lo_ = 0, hi_ = 0;
  std::vector<WorldTet> world_tets_;
  WorldTet make_world_tet(const PreparedMesh& pm, const uint32_t* v, double tolerance) const;
  std::vector<RaySegment> world_segments(double px, double py) const;
};

struct ReferenceImage {
  Image image;                  // like render(): premultiplied, background composited
  std::vector<double> coverage; // total segment length per pixel (row major)
  std::vector<float> depth;     // window depth, as RenderResult::depth (when asked)
};

// Renders like tetcast::render with the same options (camera, transfer
// function, blend mode, integrator, scalar range, unit distance, early termination,
// background, depth limit and output depth).
ReferenceImage reference_render(const PreparedMesh& mesh, const RenderOptions& options);

// One pixel of that image: the ray X = px, Y = py of `bf`'s frame.
void reference_pixel(const BruteForce& bf, const RenderOptions& options, double px, double py, float* rgba);

}  // namespace tetcast::verify
