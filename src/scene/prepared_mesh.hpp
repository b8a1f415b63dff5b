#pragma once
// What Prep.I leaves for every frame: the mesh (tets oriented, flat tets
// removed), its connectivity, and view-independent facts about it.
//
// The geometry (points, tets, links, boundary) sits in one object that
// meshes made by with_scalars() share: only the scalars differ between
// them, so a time step or another array costs no Prep.I and no copy of the
// geometry. A copy of a PreparedMesh is a deep copy (tests and benchmarks
// change a copy's tets); sharing is with_scalars()'s alone.
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "connectivity/connectivity.hpp"
#include "integration/shading.hpp"
#include "tetcast/mesh.hpp"

namespace tetcast {

class PreparedMesh {
  struct Geometry {
    TetMesh mesh;
    Connectivity connectivity;
    // Prepared point -> the point given to prepare(), where the curve
    // order renumbered them; empty when the numbering is the input's.
    std::vector<uint32_t> point_source;
  };

 public:
  // Scalars that replace the prepared mesh's own (with_scalars), numbered
  // as the prepared points and tets.
  struct Scalars {
    std::vector<double> scalar;       // one per point
    std::vector<double> cell_scalar;  // one per tet for cell data rendered exactly, else empty
    std::string name;
  };

  PreparedMesh() : PreparedMesh(std::make_shared<Geometry>()) {}
  PreparedMesh(const PreparedMesh& o) : PreparedMesh(std::make_shared<Geometry>(*o.geometry_)) { copy_facts(o); }
  PreparedMesh& operator=(const PreparedMesh& o) {
    if (this != &o) *geometry_ = *o.geometry_, copy_facts(o), kept_ = std::make_unique<Kept>();
    return *this;
  }
  // A mesh sharing `o`'s geometry with other scalars.
  PreparedMesh(const PreparedMesh& o, std::shared_ptr<const Scalars> scalars)
      : PreparedMesh(o.geometry_) {
    copy_facts(o);
    scalars_ = std::move(scalars);
  }

  TetMesh& mesh;  // its scalar and cell_scalar are the prepare()'s; read point_scalars()
  Connectivity& connectivity;
  std::vector<uint32_t>& point_source;
  Bounds bounds;
  double scalar_min = 0, scalar_max = 0;
  double prep1_seconds = 0;

  // The scalars rendered: with_scalars()'s, else the mesh's.
  const std::vector<double>& point_scalars() const { return scalars_ ? scalars_->scalar : mesh.scalar; }
  const std::vector<double>& cell_scalars() const { return scalars_ ? scalars_->cell_scalar : mesh.cell_scalar; }
  const std::string& scalar_name() const { return scalars_ ? scalars_->name : mesh.scalar_name; }
  const Scalars* replaced_scalars() const { return scalars_.get(); }
  // Whether `o` shares this mesh's geometry.
  bool shares_geometry(const PreparedMesh& o) const { return geometry_ == o.geometry_; }
  // Smooth shading's gradients of the rendered scalars at the points
  // (smooth_point_gradients, 24 bytes a point), made by the first frame
  // that needs them and kept for the next ones: they do not depend on the
  // view. Thread-safe; not copied with the mesh (a copy may be changed).
  std::span<const double> kept_point_gradients() const {
    std::call_once(kept_->once, [&] { kept_->point_gradients = smooth_point_gradients(mesh, point_scalars()); });
    return kept_->point_gradients;
  }

 private:
  explicit PreparedMesh(std::shared_ptr<Geometry> g)
      : mesh(g->mesh), connectivity(g->connectivity), point_source(g->point_source), geometry_(std::move(g)) {}
  void copy_facts(const PreparedMesh& o) {
    bounds = o.bounds;
    scalar_min = o.scalar_min, scalar_max = o.scalar_max;
    prep1_seconds = o.prep1_seconds;
    scalars_ = o.scalars_;
  }

  std::shared_ptr<Geometry> geometry_;
  std::shared_ptr<const Scalars> scalars_;  // null: the mesh's own
  struct Kept {
    std::once_flag once;
    std::vector<double> point_gradients;
  };
  std::unique_ptr<Kept> kept_ = std::make_unique<Kept>();
};

}  // namespace tetcast
