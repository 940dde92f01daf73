// Camera-projector triangulation of a decoded view: each valid camera pixel's ray against the projector's
// (lens-distorted) column surface -> an organised point cloud in the rig frame with confidence and normals.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/structured_light/decode.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace facebooth::sl {

struct TriangulateParams {
  double minDepthMm = 100.0;   // points nearer to the camera than this (camera z, mm) are dropped
  double maxDepthMm = 2000.0;  // ... and farther than this
  // Rays crossing at less than this angle (degrees) give a depth too sensitive to the decoded column: dropped.
  double minAngleDeg = 3.0;
  // Confidence = modulation term · angle term, each in [0, 1]:
  //   modulation term = min(1, modulation / fullModulation), fullModulation in grey levels on the 8-bit scale
  //   (scaled by 2^(bitDepth-8) like DecodeParams); angle term = min(1, sin(angle) / sin(fullAngleDeg)).
  double fullModulation = 40.0;
  int bitDepth = 0;  // of the decoded frames: 0 = 8 (use 10 for the booth's CV_16UC1 frames)
  double fullAngleDeg = 15.0;
  // Normals: central differences of the organised grid over ±normalRadiusPx pixels (a wider stencil averages the
  // depth noise); a neighbour farther than this (mm) from the point (per pixel of stencil
  // radius) is a depth edge and not used. Points without a usable neighbour in both grid directions
  // (isolated pixels) get no normal and are dropped: a lone valid pixel is not trusted.
  double maxNeighbourJumpMm = 3.0;
  int normalRadiusPx = 2;
};

// Points of one camera view, in the RIG frame (mm); all vectors have size(), index i = one camera pixel.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;               // mm, rig frame
  std::vector<Eigen::Vector3f> normals;              // unit, rig frame, oriented toward the camera
  std::vector<float> confidence;                     // 0..1 (see TriangulateParams)
  std::vector<Eigen::Vector2f> pixel;                // camera pixel (u, v) of the point (OpenCV convention)
  std::vector<Eigen::Matrix<uint8_t, 3, 1>> colour;  // optional RGB, empty unless the caller fills it
  std::size_t size() const { return points.size(); }
};

// Precompute/solve split for repeated scans with one calibration: the constructor builds the table of undistorted
// camera rays (one per pixel, the expensive part: a Newton undistortion each); operator() triangulates a view.
// Thread-safe after construction. \throw InvalidInputError (invalid device model) from the constructor.
class Triangulator {
 public:
  Triangulator(const calib::DeviceModel& camera, const calib::DeviceModel& projector, TriangulateParams params = {});
  // As triangulate() below.
  PointCloud operator()(const DecodedView& view) const;

 private:
  calib::DeviceModel camera_, projector_;
  TriangulateParams params_;
  cv::Mat rays_;  // CV_32FC3 unit ray directions in the rig frame per camera pixel; NaN where undistortion fails
};

// Intersects the undistorted camera ray of every Valid pixel of `view` with the projector's column surface
// {X : u_projector(X) = col}: u_projector includes the projector's lens distortion, so the surface is curved; the
// point is found by secant iterations along the ray (start: the undistorted column plane), to 1e-5 projector px.
// Pixels whose ray misses the column (no root in front of both devices), with depth outside the params' range, or
// with a triangulation angle below minAngleDeg are dropped. camera and projector: calibrated models (rig frame).
// Complexity O(pixels), parallel over rows. Same as Triangulator(camera, projector, params)(view).
// \throw InvalidInputError when the view has no col map, its size differs from the camera's, or the projector's
// size differs from the view's projector size.
PointCloud triangulate(const DecodedView& view, const calib::DeviceModel& camera, const calib::DeviceModel& projector,
                       const TriangulateParams& params = {});

}  // namespace facebooth::sl
