#include "traversal/packet_walk.hpp"

#include "integration/integrator.hpp"

namespace tetcast {

PacketWalk::PacketWalk(const PreparedMesh& pm, const ScreenPointsF& sp, const PixelLists& lists,
                       const RenderOptions& opt)
    : transfer_(&opt.transfer), inv_unit_(1 / opt.unit_distance) {
  const auto& p = opt.transfer.points();
  for (const TransferPoint& q : p) lo_.push_back(float(q.s));
  for (size_t k = 0; k + 1 < p.size(); ++k) {
    const double f[4] = {p[k].r, p[k].g, p[k].b, p[k].a * inv_unit_};
    const double b[4] = {p[k + 1].r, p[k + 1].g, p[k + 1].b, p[k + 1].a * inv_unit_};
    const double ds = p[k + 1].s - p[k].s;
    for (int c = 0; c < 4; ++c) {
      value_[c].push_back(float(f[c]));
      slope_[c].push_back(ds > 0 ? float((b[c] - f[c]) / ds) : 0.0f);
    }
  }
  const bool paper = opt.integrator == Integrator::paper;
  inputs_ = {{sp.x.data(), sp.y.data(), sp.z.data(), sp.s.data()},
             pm.mesh.tets.data(),
             pm.connectivity.neighbor.data(),
             lists.offset.data(),
             lists.entries.data(),
             lists.width,
             {int(lo_.size()), lo_.data(), value_[0].data(), value_[1].data(), value_[2].data(),
              value_[3].data(), slope_[0].data(), slope_[1].data(), slope_[2].data(), slope_[3].data()},
             paper ? nullptr : &PacketWalk::integrate_exact_segment,
             this,
             float(opt.max_alpha),
             uint32_t(pm.mesh.tet_count() + 16)};
}

void PacketWalk::integrate_exact_segment(const void* context, float s_front, float s_back,
                                         float length, float rgba[4]) {
  const auto* self = static_cast<const PacketWalk*>(context);
  RayColor c{rgba[0], rgba[1], rgba[2], rgba[3]};
  integrate_exact(*self->transfer_, s_front, s_back, length, self->inv_unit_, c);
  rgba[0] = float(c.r);
  rgba[1] = float(c.g);
  rgba[2] = float(c.b);
  rgba[3] = float(c.a);
}

}  // namespace tetcast
