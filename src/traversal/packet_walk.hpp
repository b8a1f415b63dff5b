#pragma once
// Ray casting with the packet kernels (simd/packet_kernels.hpp): what a
// kernel's walk needs for one frame, gathered in one place for the
// renderer and the benchmarks.
#include <limits>
#include <optional>
#include <vector>

#include "integration/integrator.hpp"
#include "scene/prepared_mesh.hpp"
#include "simd/packet_kernels.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {

// The rays of a frame as the packet walk takes them, beyond the mesh and
// its pixel lists (simd::WalkInputs): their projection, where each ends
// and which pixels are cast elsewhere. (Of the frame's types, ViewFrame is
// its view, ScreenLists its Prep.II and visibility arrays, FrameBuffers
// their room kept between frames, WalkRays this.)
struct WalkRays {
  const ViewFrame* frame = nullptr;  // null: orthographic
  const float* z_end = nullptr;      // per pixel, screen Z; null: nowhere
  const uint8_t* skip = nullptr;     // per pixel; null: none
  double z_far = std::numeric_limits<double>::infinity();  // where z_end is null
  // The opacity at which a ray's depth is recorded; none: depth not wanted.
  std::optional<double> depth_opacity;
};

class PacketWalk {
 public:
  // Keeps pointers to all its arguments: they must outlive the walk.
  PacketWalk(const PreparedMesh& mesh, const ScreenPointsF& screen, const PixelLists& lists,
             const RayParams& params, const WalkRays& frame = {});
  PacketWalk(const PacketWalk&) = delete;
  PacketWalk& operator=(const PacketWalk&) = delete;

  const simd::WalkInputs& inputs() const { return inputs_; }

 private:
  void set_isosurfaces(const RayParams& params);
  void set_light(const ShadingFrame& shading, const WalkRays& frame, const ScreenPointsF& screen);

  // The transfer function as segments, for the kernel's `paper` integrator.
  std::vector<float> lo_, value_[4], slope_[4];
  // erfcx and Dawson's D as cubic pieces, for the kernel's `exact` integrator.
  std::vector<float> special_[4];
  // The isosurfaces' values in ascending order and their colours.
  std::vector<float> iso_s_, iso_rgba_;
  // The light or the normal per tet, or the gradient per point (RayParams::shading).
  std::vector<float> shade_rows_;
  std::vector<float> gradient_magnitudes_, gradient_opacities_;
  simd::WalkInputs inputs_;
};

}  // namespace tetcast
