// A scan's landmarks: every point of the table (points.hpp) in the rig frame with its source, confidence and views,
// plus the face-aligned frame all region work is done in.
#pragma once

#include "facebooth/landmarks/points.hpp"

#include <Eigen/Core>

#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::landmarks {

// detected = a 2D detection lifted onto the mesh; estimated = found from geometry/texture (the extra points, or a
// detected point rebuilt by a local surface fit); manual = set by the operator; missing = not found (unusable).
enum class Source { Missing, Detected, Estimated, Manual };

struct Landmark {
  Eigen::Vector3d rigMm = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // rig frame, mm
  Source source = Source::Missing;
  double confidence = 0;            // 0 = unusable .. 1 = certain
  std::vector<std::string> views;   // camera names whose image gave the point (empty unless detected)
  std::vector<std::string> flags;   // what was unusual, e.g. "hole-fallback", "single-view", "views-disagree"
  bool usable() const { return source != Source::Missing && confidence > 0; }
  bool hasFlag(std::string_view flag) const {
    for (const auto& f : flags)
      if (f == flag) return true;
    return false;
  }
};

// THE FACE FRAME (mm, right-handed): x from the subject's right to the subject's left (image left -> right in the
// centre camera), y up, z out of the face toward the centre camera. face = R·rig + t. The fit (origin and how the
// axes are found) is documented with fitFaceFrame.
struct FaceFrame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // rotation rig -> face
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // translation rig -> face (mm)
  Eigen::Vector3d toFace(const Eigen::Vector3d& rigMm) const { return R * rigMm + t; }
  Eigen::Vector3d toRig(const Eigen::Vector3d& faceMm) const { return R.transpose() * (faceMm - t); }
  Eigen::Vector3d directionToFace(const Eigen::Vector3d& rigDir) const { return R * rigDir; }
};

struct LandmarkWarning {
  std::string code;     // e.g. "two-faces", "face-small", "eyes-closed", "point-on-hole", "views-disagree"
  std::string message;  // for the operator
};

struct LandmarkSet {
  std::array<Landmark, kPointCount> points;  // indexed by points.hpp's indices (pt::k...)
  FaceFrame frame;
  bool hasFrame = false;                     // false until a frame has been fitted
  std::vector<LandmarkWarning> warnings;
  const Landmark& operator[](int index) const { return points.at(static_cast<std::size_t>(index)); }
  Landmark& operator[](int index) { return points.at(static_cast<std::size_t>(index)); }
  // The point in the face frame (mm).
  Eigen::Vector3d faceMm(int index) const { return frame.toFace((*this)[index].rigMm); }
};

}  // namespace facebooth::landmarks
