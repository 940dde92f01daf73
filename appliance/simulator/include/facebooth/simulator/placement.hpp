// Placing a face scan at the booth's seat: find where the face looks, turn it toward the rig,
// move its nose tip to the seat point.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <string>
#include <string_view>

namespace facebooth::sim {

// The direction the face looks in the scan's OWN frame. Auto detects it on the y-up scan (see detectFront); the
// others are overrides for the CLI's --front (±y only for a scan that is not y-up: see UpAxis).
enum class FrontAxis { Auto, PlusZ, MinusZ, PlusX, MinusX, PlusY, MinusY };

// "auto", "+z", "-z", "+x", "-x", "+y", "-y". \throw InvalidInputError otherwise.
FrontAxis parseFrontAxis(std::string_view text);
std::string_view frontAxisName(FrontAxis axis);
// The unit vector of an axis (Auto has none: \throw InvalidInputError).
Eigen::Vector3d frontVector(FrontAxis axis);
// The axis along a unit vector that is one (exactly ±x, ±y or ±z); Auto otherwise.
FrontAxis frontAxisOf(const Eigen::Vector3d& v);

// Which axis of the scan's OWN frame points to the top of the head. Everything below works on y-up scans (every
// shared scan is, as OBJ, PLY and glTF files usually are); a z-up scan (many scanner and CAD exports) is turned y-up
// first. Auto chooses between +y and +z by chooseUpAxis; the others are overrides for the CLI's --up.
enum class UpAxis { Auto, PlusY, MinusY, PlusZ, MinusZ, PlusX, MinusX };

// "auto", "+y", "-y", "+z", "-z", "+x", "-x". \throw InvalidInputError otherwise.
UpAxis parseUpAxis(std::string_view text);
std::string_view upAxisName(UpAxis axis);
// The rotation (determinant +1) that turns a scan whose top is `up` y-up: identity for +y, a quarter turn about x for
// ±z, about z for ±x, a half turn about x for -y. \throw InvalidInputError for Auto.
Eigen::Matrix3d rotationToYUp(UpAxis up);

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

// How far the head is from its own mirror image across the vertical plane through its nose tip (noseTip along
// `front`) that contains `front`: the mean distance (mm, truncated at 8) from each of at most 2,000 vertices within
// 120 mm of the tip, mirrored, to the nearest vertex. An upright face is its own mirror image to within 0.0-2.4 mm on
// the shared scans; the same scans read a quarter turn off (lying face-down or face-up) give 5.9-6.8 mm.
double mirrorAsymmetryMm(const Mesh& meshYUp, const Eigen::Vector3d& front);

// mirrorAsymmetryMm along detectFront's front; +infinity where detectFront finds no nose. The rule by which
// UpAxis::Auto chooses: a nose-like tip is found on a scan lying on its side too (the crown, an ear or the chin, which
// stand out further than the nose on three of the four shared heads), but only an upright face mirrors itself.
double uprightAsymmetryMm(const Mesh& meshYUp);

// The nose tip of a y-up scan given its face direction: the most forward vertex along front
// among detectFront's candidates (height band, away from the boundary) (mm, scan frame).
Eigen::Vector3d noseTip(const Mesh& meshYUp, const Eigen::Vector3d& front);

struct UpChoice {
  UpAxis axis = UpAxis::PlusY;
  // Auto: each candidate's uprightAsymmetryMm (NaN where not tried); explicit: NaN.
  double asymmetryPlusYMm = std::numeric_limits<double>::quiet_NaN();
  double asymmetryPlusZMm = std::numeric_limits<double>::quiet_NaN();
  std::string method;  // "auto (mirror asymmetry: +y 1.9 mm, +z 6.4 mm)" or "override +z"
};

// The scan's up axis. An explicit axis is taken as it is. Auto tries +y and +z: `readTurned(R)` returns the scan in
// mm turned by R (rotationToYUp of the candidate), and the candidate whose face mirrors itself best wins. A front
// given in the scan's frame (not Auto) leaves only the candidates it is horizontal to.
// \throw InvalidInputError when the front lies along an explicit up axis, or when no candidate shows a nose (the
// message names --up and --front).
UpChoice chooseUpAxis(UpAxis up, FrontAxis frontInScan, const std::function<Mesh(const Eigen::Matrix3d&)>& readTurned);

// Returns the mesh in the rig frame (calib::kRigFrameName): y-up scan -> y down; the face looks
// toward -z (toward the cameras); nose tip at the seat point. Normals are rotated; texture kept.
// \throw InvalidInputError on an empty/invalid mesh.
Mesh placeAtSeat(Mesh meshInMm, const SeatParams& seat, PlacementReport* report = nullptr);

}  // namespace facebooth::sim
