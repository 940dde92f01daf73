// RayCaster: the Embree adapter (private to the simulator): first hit and occlusion of rays
// against one triangle mesh. Thread-safe after construction.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

namespace facebooth::sim {

class RayCaster {
 public:
  struct Hit {
    bool hit = false;
    double t = 0.0;                   // distance along the (unit) direction, mm
    int face = -1;                    // triangle index into the mesh's F
    double u = 0.0, v = 0.0;          // barycentrics: p = (1-u-v)·V0 + u·V1 + v·V2
    Eigen::Vector3d geometricNormal;  // unit, (V1-V0)×(V2-V0) orientation
  };

  // \throw SolverError if Embree cannot be initialised; InvalidInputError on an empty mesh.
  explicit RayCaster(const Mesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // First hit of origin + s·direction with s in [tnear, tfar] (direction unit length).
  Hit intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double tnear, double tfar) const;
  // Whether anything lies on origin + s·direction for s in [tnear, tfar].
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double tnear, double tfar) const;

 private:
  void* device_ = nullptr;  // RTCDevice (kept opaque: no Embree header outside this adapter)
  void* scene_ = nullptr;   // RTCScene
};

}  // namespace facebooth::sim
