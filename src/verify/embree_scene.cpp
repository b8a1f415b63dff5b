#include "verify/embree_scene.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "connectivity/connectivity.hpp"
#include "scene/prepared_mesh.hpp"

namespace tetcast::verify {
namespace {

// The intersection context with our hit list appended: Embree hands the
// context pointer to the filter, which casts it back.
struct CollectContext {
  RTCIntersectContext base;
  std::vector<EmbreeHit>* hits;
  double origin_z;
};

// Records every candidate hit and rejects it, so traversal goes on to the
// next one: the ray sees all triangles along it, not just the nearest.
void collect_filter(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<CollectContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    float t = RTCRayN_tfar(args->ray, args->N, i);
    float ng_z = RTCHitN_Ng_z(args->hit, args->N, i);
    ctx->hits->push_back({RTCHitN_primID(args->hit, args->N, i), ctx->origin_z + double(t), ng_z < 0});
    args->valid[i] = 0;
  }
}

void check_device(RTCDevice device, const char* what) {
  RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("Embree error in ") + what + ": " + std::to_string(int(e)));
}

}  // namespace

EmbreeScene::EmbreeScene(const PreparedMesh& pm, const ScreenPoints& sp) {
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw std::runtime_error("Embree: cannot create a device");
  scene_ = rtcNewScene(device_);
  // Robust mode: watertight triangle tests, so fewer rays slip between
  // triangles exactly on a shared edge.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);

  faces_ = pm.connectivity.boundary_faces;
  indices_.reserve(3 * faces_.size());
  for (uint32_t handle : faces_) {
    const uint32_t* t = &pm.mesh.tets[4 * handle_tet(handle)];
    for (int k = 0; k < 3; ++k) indices_.push_back(t[kFaceVertices[handle_face(handle)][k]]);
  }
  const size_t n = sp.x.size();
  // Kept exactly representable in float: depths are measured from it.
  origin_z_ = double(float((n ? *std::min_element(sp.z.begin(), sp.z.end()) : 0) - 1));

  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                         RTC_FORMAT_FLOAT3, 3 * sizeof(float), n));
  for (size_t p = 0; p < n; ++p) {
    vb[3 * p] = float(sp.x[p]);
    vb[3 * p + 1] = float(sp.y[p]);
    vb[3 * p + 2] = float(sp.z[p]);
  }
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), faces_.size()));
  std::copy(indices_.begin(), indices_.end(), ib);
  rtcSetGeometryIntersectFilterFunction(geom, collect_filter);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  check_device(device_, "scene build");
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

std::vector<EmbreeHit> EmbreeScene::hits(double px, double py) const {
  std::vector<EmbreeHit> out;
  CollectContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.hits = &out;
  ctx.origin_z = origin_z_;

  RTCRayHit rh{};
  rh.ray.org_x = float(px);
  rh.ray.org_y = float(py);
  rh.ray.org_z = float(origin_z_);
  rh.ray.dir_x = 0;
  rh.ray.dir_y = 0;
  rh.ray.dir_z = 1;
  rh.ray.tnear = 0;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &ctx.base, &rh);

  // Embree may report a primitive twice (e.g. when split across BVH leaves).
  std::sort(out.begin(), out.end(), [](const EmbreeHit& a, const EmbreeHit& b) {
    return a.prim != b.prim ? a.prim < b.prim : a.depth < b.depth;
  });
  out.erase(std::unique(out.begin(), out.end(),
                        [](const EmbreeHit& a, const EmbreeHit& b) { return a.prim == b.prim; }),
            out.end());
  std::sort(out.begin(), out.end(), [](const EmbreeHit& a, const EmbreeHit& b) {
    return a.depth != b.depth ? a.depth < b.depth : a.prim < b.prim;
  });
  return out;
}

}  // namespace tetcast::verify
