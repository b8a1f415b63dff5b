#pragma once
// An independent visibility reference: the boundary triangles of a
// prepared mesh, in screen space, as an Embree 3 scene, and every hit of a
// pixel's ray with them.
//
// Embree works in single precision, so its depths agree with the library's
// only within a tolerance, and rays within rounding of a triangle edge may
// miss both triangles or hit both; callers must judge those pixels apart.
#include <cstdint>
#include <vector>

#include <embree3/rtcore.h>

#include "view/view_transform.hpp"

namespace tetcast {
class PreparedMesh;
}

namespace tetcast::verify {

struct EmbreeHit {
  uint32_t prim;   // index into EmbreeScene::faces()
  double depth;    // screen Z of the hit (origin Z + t)
  bool front;      // Embree's geometric normal Ng has Ng.z < 0: the ray enters here
};

class EmbreeScene {
 public:
  EmbreeScene(const PreparedMesh& mesh, const ScreenPoints& screen);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // All hits of the ray X = px, Y = py from Z_min - 1 towards +Z, sorted by
  // depth (then primitive), each primitive at most once.
  std::vector<EmbreeHit> hits(double px, double py) const;

  // Face handle (4 * tet + face) of every primitive, in primitive order.
  const std::vector<uint32_t>& faces() const { return faces_; }
  // Outward vertex order of primitive `prim` (indices into ScreenPoints).
  const uint32_t* vertices(uint32_t prim) const { return &indices_[3 * prim]; }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  double origin_z_ = 0;
  std::vector<uint32_t> faces_;
  std::vector<uint32_t> indices_;
};

}  // namespace tetcast::verify
