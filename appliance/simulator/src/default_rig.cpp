// The default simulated booth: geometry and lenses of an IMX296 + DLP face booth.
#include "facebooth/simulator/default_rig.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace facebooth::sim {
namespace {

constexpr double kSeatMm = 500.0;       // seat point on the centre camera's axis
constexpr double kArcRadiusMm = 500.0;  // side cameras' distance to the seat point
constexpr double kSideAngleDeg = 35.0;  // side cameras' angle from the centre camera
constexpr double kCameraFocalMm = 8.0;
constexpr double kCameraPitchMm = 0.00345;

// A device at centre (rig frame) aimed at target, image y pointing down the rig's y (OpenCV).
void aim(calib::DeviceModel& d, const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  d.R.row(0) = x.transpose();
  d.R.row(1) = y.transpose();
  d.R.row(2) = z.transpose();
  d.t = -d.R * centre;
}

calib::DeviceModel camera(const char* name, double fxScale, double dcx, double dcy, std::array<double, 5> dist) {
  calib::DeviceModel d;
  d.name = name;
  d.width = 1456;
  d.height = 1088;
  const double f = kCameraFocalMm / kCameraPitchMm * fxScale;
  d.K << f, 0.0, 0.5 * (d.width - 1) + dcx, 0.0, f * 1.0004, 0.5 * (d.height - 1) + dcy, 0.0, 0.0, 1.0;
  d.dist = dist;
  return d;
}

}  // namespace

calib::Rig defaultRig() {
  calib::Rig rig;
  const Eigen::Vector3d seat(0.0, 0.0, kSeatMm);
  const double a = kSideAngleDeg * std::numbers::pi / 180.0;

  rig.cameras.push_back(camera("left", 1.0011, 3.1, -2.4, {-0.108, 0.091, 0.00021, -0.00017, -0.012}));
  rig.cameras.push_back(camera("centre", 1.0, -1.7, 2.2, {-0.101, 0.084, -0.00012, 0.00024, -0.009}));
  rig.cameras.push_back(camera("right", 0.9987, 2.3, 1.6, {-0.112, 0.097, 0.00016, 0.00011, -0.015}));
  aim(rig.cameras[0], seat + kArcRadiusMm * Eigen::Vector3d(-std::sin(a), 0.0, -std::cos(a)), seat);
  rig.cameras[1].R.setIdentity();
  rig.cameras[1].t.setZero();
  aim(rig.cameras[2], seat + kArcRadiusMm * Eigen::Vector3d(std::sin(a), 0.0, -std::cos(a)), seat);

  calib::DeviceModel& p = rig.projector;
  p.name = "projector";
  p.width = 1280;
  p.height = 800;
  p.K << 1750.0, 0.0, 641.3, 0.0, 1750.6, 397.8, 0.0, 0.0, 1.0;
  p.dist = {-0.035, 0.012, 0.00008, -0.00005, 0.0};
  // 100 mm right of the centre camera (the column baseline), 20 mm above it, aimed at the seat.
  aim(p, Eigen::Vector3d(100.0, -20.0, 0.0), seat);
  return rig;
}

}  // namespace facebooth::sim
