#pragma once
// What Prep.I leaves for every frame: the mesh (tets oriented, flat tets
// removed), its connectivity, and view-independent facts about it.
#include "connectivity/connectivity.hpp"
#include "tetcast/mesh.hpp"

namespace tetcast {

class PreparedMesh {
 public:
  TetMesh mesh;
  Connectivity connectivity;
  Bounds bounds;
  double scalar_min = 0, scalar_max = 0;
  double prep1_seconds = 0;
};

}  // namespace tetcast
