// The Embree 3 adapter: one static triangle geometry, robust intersection.
#include "ray_caster.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <embree3/rtcore.h>

#include <limits>
#include <string>

namespace facebooth::sim {
namespace {

void embreeError(void* /*user*/, RTCError code, const char* message) {
  logger("sim")->error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

}  // namespace

RayCaster::RayCaster(const Mesh& mesh) {
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw InvalidInputError("simulator: the scene mesh has no triangles");
  RTCDevice device = rtcNewDevice("verbose=0");
  if (!device)
    throw SolverError("simulator: cannot create the Embree device (error " +
                      std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(device, embreeError, nullptr);
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), static_cast<size_t>(mesh.V.rows())));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), static_cast<size_t>(mesh.F.rows())));
  if (!vb || !ib) {
    rtcReleaseGeometry(geom);
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    throw SolverError("simulator: Embree could not allocate the scene buffers");
  }
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(mesh.V(i, k));
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh.F(i, k));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  device_ = device;
  scene_ = scene;
}

RayCaster::~RayCaster() {
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

RayCaster::Hit RayCaster::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear,
                                    double tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(o.x());
  rh.ray.org_y = static_cast<float>(o.y());
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = static_cast<float>(tnear);
  rh.ray.tfar = static_cast<float>(std::min(tfar, static_cast<double>(std::numeric_limits<float>::max())));
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(scene_), &ctx, &rh);
  Hit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.hit = true;
  hit.t = rh.ray.tfar;
  hit.face = static_cast<int>(rh.hit.primID);
  hit.u = rh.hit.u;
  hit.v = rh.hit.v;
  hit.geometricNormal = Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
  return hit;
}

bool RayCaster::occluded(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear, double tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  ray.org_x = static_cast<float>(o.x());
  ray.org_y = static_cast<float>(o.y());
  ray.org_z = static_cast<float>(o.z());
  ray.dir_x = static_cast<float>(d.x());
  ray.dir_y = static_cast<float>(d.y());
  ray.dir_z = static_cast<float>(d.z());
  ray.tnear = static_cast<float>(tnear);
  ray.tfar = static_cast<float>(tfar);
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(static_cast<RTCScene>(scene_), &ctx, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf on occlusion
}

}  // namespace facebooth::sim
