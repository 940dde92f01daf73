// Placing a face scan at the booth's seat: find where the face looks, turn it toward the rig,
// move its nose tip to the seat point.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

#include <string>
#include <string_view>

namespace facebooth::sim {

// The direction the face looks in the scan's OWN frame (all shared scans are y-up). Auto detects
// it (see detectFront); the others are overrides for the CLI's --front.
enum class FrontAxis { Auto, PlusZ, MinusZ, PlusX, MinusX };

// "auto", "+z", "-z", "+x", "-x". \throw InvalidInputError otherwise.
FrontAxis parseFrontAxis(std::string_view text);
std::string_view frontAxisName(FrontAxis axis);

struct SeatParams {
  double seatDistanceMm = 500.0;       // mm, the nose tip goes to (offset.x, offset.y, seatDistance)
                                       // in the rig frame (on the centre camera's axis)
  Eigen::Vector2d offsetMm{0.0, 0.0};  // mm, nose-tip offset from the axis (rig x right, y down)
  FrontAxis front = FrontAxis::Auto;
  // Extra head pose applied after facing the rig, about the nose tip (degrees):
  double yawDeg = 0.0;    // about the vertical; + turns the face toward the rig's +x (right camera)
  double pitchDeg = 0.0;  // about the horizontal; + tilts the chin up
  double rollDeg = 0.0;   // about the viewing axis; + moves the top of the head toward the centre
                          // image's right (clockwise in that image)
};

struct PlacementReport {
  Eigen::Vector3d frontInMesh;    // unit face direction found/used, scan frame
  Eigen::Vector3d noseTipInMesh;  // mm, scan frame
  Eigen::Matrix3d R;              // the applied transform: x_rig = R·x_scan + t
  Eigen::Vector3d t;
  std::string method;       // "auto (nose prominence + mirror symmetry)" or "override +z"
  double confidence = 0.0;  // auto only: see detectFront (> 1.5 is a clear detection)
};

// The face direction of a y-up head/face scan (mm), a unit vector in the horizontal (x-z) plane.
// Rule (works on all shared scans: fran's 360° head, lee's bust, ict's head, mediapipe's mask):
// 1. candidates: vertices in the upper-middle height band (25 %..90 %) at least 10 mm from the
//    mesh's open boundary (mask rims, cut necks, seams);
// 2. for each azimuth φ (1° steps) the most forward candidate along d(φ) is the tip; its score is
//    the smallest of the four "drops" — how far the surface 25..35 mm left, right, above and below
//    it lies behind it. A nose falls back on all four sides; shoulders, ears and a mask seen from
//    behind do not. The best φ wins;
// 3. refinement: the vertical mirror plane (±15°, 0.5° steps) that best maps the face region
//    (90 mm around the tip) onto itself; a result within 3° of ±x/±z snaps to that axis.
// *confidence = best score / best score more than 60° away (> 1.5: clear).
// \throw InvalidInputError on an empty mesh or when no nose-like protrusion exists (use an
// explicit FrontAxis then).
Eigen::Vector3d detectFront(const Mesh& meshYUp, double* confidence = nullptr);

// The nose tip of a y-up scan given its face direction: the most forward vertex along front
// among detectFront's candidates (height band, away from the boundary) (mm, scan frame).
Eigen::Vector3d noseTip(const Mesh& meshYUp, const Eigen::Vector3d& front);

// Returns the mesh in the rig frame (calib::kRigFrameName): y-up scan -> y down; the face looks
// toward -z (toward the cameras); nose tip at the seat point. Normals are rotated; texture kept.
// \throw InvalidInputError on an empty/invalid mesh.
Mesh placeAtSeat(Mesh meshInMm, const SeatParams& seat, PlacementReport* report = nullptr);

}  // namespace facebooth::sim
