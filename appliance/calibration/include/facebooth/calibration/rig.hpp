// The booth's rig model: one projector and the cameras, each a pinhole with OpenCV's lens
// distortion, posed in the rig frame; plus its rig.json file.
#pragma once

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::calib {

// THE RIG FRAME (used by every function below and by the simulator/reconstruction):
//   origin = optical centre of the CENTRE camera (cameras[1]); axes = that camera's optical frame
//   in OpenCV's convention: x to the right of the image, y down the image, z forward (out of the
//   lens, toward the seat). Right-handed. Units: millimetres.
inline constexpr std::string_view kRigFrameName =
    "centre camera optical frame (OpenCV: x right, y down, z forward toward the seat), mm";

// One projector or camera. Pixel coordinates: OpenCV's (the centre of the top-left pixel is
// (0,0), u to the right, v down). Lens: OpenCV's 5-parameter model (k1 k2 p1 p2 k3) applied to
// normalised coordinates (x/z, y/z) of the device frame.
struct DeviceModel {
  std::string name;                                 // "projector", "left", "centre", "right"
  int width = 0;                                    // image width (pixels)
  int height = 0;                                   // image height (pixels)
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // intrinsics [fx 0 cx; 0 fy cy; 0 0 1] (pixels)
  std::array<double, 5> dist{};                     // k1 k2 p1 p2 k3 (OpenCV order)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // rotation rig -> device: x_dev = R·x_rig + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // translation rig -> device (mm)
};

// The whole booth. cameras is ordered left, centre, right (left = at negative rig x); the centre
// camera (index kCentreCamera) defines the rig frame, so its R = I and t = 0. A single-camera rig
// (one camera + the projector, e.g. a bench setup calibrated by `facebooth calibrate` from one
// camera's captures) is also valid: its only camera, cameras[0], defines the rig frame.
struct Rig {
  DeviceModel projector;
  std::vector<DeviceModel> cameras;
};

inline constexpr int kLeftCamera = 0;
inline constexpr int kCentreCamera = 1;
inline constexpr int kRightCamera = 2;

// A ray in the rig frame: points origin + s·direction, s ≥ 0 (mm); direction has unit length.
struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
};

// Applies the lens distortion to normalised (undistorted) coordinates (x/z, y/z) of the device
// frame; returns distorted normalised coordinates. OpenCV's formula:
//   r² = x²+y², radial = 1 + k1 r² + k2 r⁴ + k3 r⁶,
//   x' = x·radial + 2 p1 x y + p2 (r² + 2x²),  y' = y·radial + p1 (r² + 2y²) + 2 p2 x y.
Eigen::Vector2d distortNormalized(const DeviceModel& device, const Eigen::Vector2d& undistorted);

// Inverse of distortNormalized: Newton iterations on the 2x2 Jacobian until the residual is below
// 1e-14 (normalised units, i.e. ~1e-11 px). \throw SolverError if it does not converge (the point
// lies outside the region where the lens model is invertible).
Eigen::Vector2d undistortNormalized(const DeviceModel& device, const Eigen::Vector2d& distorted);
// The same from a starting guess (e.g. the solution at a neighbouring pixel, shifted by the pixel step):
// one or two iterations instead of five when the guess is close. Same result and errors.
Eigen::Vector2d undistortNormalized(const DeviceModel& device, const Eigen::Vector2d& distorted,
                                    const Eigen::Vector2d& start);

// A point given in the DEVICE frame (mm) -> pixel (with distortion). The point must lie in front
// of the device (z > 0). \throw InvalidInputError if z <= 0.
Eigen::Vector2d projectDevicePoint(const DeviceModel& device, const Eigen::Vector3d& pointDevice);

// A point in the RIG frame (mm) -> device frame (mm): R·p + t.
Eigen::Vector3d toDevice(const DeviceModel& device, const Eigen::Vector3d& pointRig);

// A point in the RIG frame (mm) -> pixel of the device (with distortion). The pixel may lie
// outside the image; the caller checks bounds. \throw InvalidInputError if the point is not in
// front of the device.
Eigen::Vector2d project(const DeviceModel& device, const Eigen::Vector3d& pointRig);

// The ray through a pixel (u, v) (undistorted, accurate to 1e-6 px), in the RIG frame: origin =
// the device's optical centre, unit direction. \throw SolverError as undistortNormalized.
Ray pixelRay(const DeviceModel& device, const Eigen::Vector2d& pixel);

// The device's optical centre in the rig frame (mm): -Rᵀ·t.
Eigen::Vector3d deviceCentre(const DeviceModel& device);

// The device's optical axis (unit z of the device frame) in the rig frame.
Eigen::Vector3d opticalAxis(const DeviceModel& device);

// Checks one device: positive size, finite K with fx, fy > 0, finite distortion, R orthonormal
// with det +1 (tolerance 1e-6), finite t. \throw InvalidInputError naming the device and problem.
void validate(const DeviceModel& device);

// Checks a rig: every device valid, three cameras (left, centre, right) or one, the centre (or
// only) camera at the identity pose (it defines the rig frame, tolerance 1e-6).
// \throw InvalidInputError.
void validate(const Rig& rig);

// rig.json. Schema:
//   {"units":"mm", "frame":"<kRigFrameName>", "projector":{device}, "cameras":[{device}, ...]}
//   device = {"name":str, "width":int, "height":int, "K":[9 row-major], "dist":[5 k1 k2 p1 p2 k3],
//             "R":[9 row-major, rig->device], "t":[3 mm, rig->device]}
// Parsing checks every key, type and size, units == "mm", and the rig (validate above).
// \throw FileError(sourceName, "<json path>: <problem>") e.g. "rig.json: cameras[1].R: not
// orthonormal (|RᵀR - I| = 0.02)".
Rig parseRig(std::string_view jsonText, const std::filesystem::path& sourceName);
std::string formatRig(const Rig& rig);  // pretty JSON text of the schema above (full precision)

// Reads / writes a rig.json file. \throw FileError (cannot open, malformed, invalid rig).
Rig readRig(const std::filesystem::path& file);
void writeRig(const Rig& rig, const std::filesystem::path& file);

}  // namespace facebooth::calib
