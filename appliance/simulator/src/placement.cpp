// Scene placement: front detection of y-up scans and the transform to the seat (rig frame).
#include "facebooth/simulator/placement.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace facebooth::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kAzimuths = 360;
constexpr int kFlank = 30;          // degrees between the peak and its flanks
constexpr double kSnapDeg = 6.0;    // a detection this close to ±x/±z is taken as that axis

Eigen::Vector3d azimuth(double deg) { return {std::sin(deg * kDeg), 0.0, std::cos(deg * kDeg)}; }

// Vertices in the height band where a nose can be: the upper-middle part of the scan.
std::vector<Eigen::Vector3d> bandVertices(const Mesh& mesh) {
  const Aabb box = bounds(mesh);
  const double h = box.extent().y();
  const double lo = box.min.y() + 0.25 * h, hi = box.max.y() - 0.1 * h;
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(mesh.V.rows()));
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    if (mesh.V(i, 1) >= lo && mesh.V(i, 1) <= hi) out.emplace_back(mesh.V.row(i).transpose());
  return out;
}

}  // namespace

FrontAxis parseFrontAxis(std::string_view text) {
  if (text == "auto") return FrontAxis::Auto;
  if (text == "+z") return FrontAxis::PlusZ;
  if (text == "-z") return FrontAxis::MinusZ;
  if (text == "+x") return FrontAxis::PlusX;
  if (text == "-x") return FrontAxis::MinusX;
  throw InvalidInputError("front axis '" + std::string(text) + "': expected auto, +z, -z, +x or -x");
}

std::string_view frontAxisName(FrontAxis axis) {
  switch (axis) {
    case FrontAxis::Auto: return "auto";
    case FrontAxis::PlusZ: return "+z";
    case FrontAxis::MinusZ: return "-z";
    case FrontAxis::PlusX: return "+x";
    case FrontAxis::MinusX: return "-x";
  }
  return "?";
}

Eigen::Vector3d detectFront(const Mesh& mesh, double* confidence) {
  if (mesh.V.rows() == 0) throw InvalidInputError("detectFront: empty mesh");
  const std::vector<Eigen::Vector3d> band = bandVertices(mesh);
  if (band.size() < 10) throw InvalidInputError("detectFront: too few vertices in the face's height band");
  const Eigen::Vector3d c = bounds(mesh).center();
  std::vector<double> h(kAzimuths, -1e300);
  for (int a = 0; a < kAzimuths; ++a) {
    const Eigen::Vector3d d = azimuth(a);
    for (const Eigen::Vector3d& v : band) h[static_cast<std::size_t>(a)] = std::max(h[static_cast<std::size_t>(a)], (v - c).dot(d));
  }
  auto H = [&](int a) { return h[static_cast<std::size_t>(((a % kAzimuths) + kAzimuths) % kAzimuths)]; };
  std::vector<double> prom(kAzimuths);
  int best = 0;
  for (int a = 0; a < kAzimuths; ++a) {
    prom[static_cast<std::size_t>(a)] = H(a) - 0.5 * (H(a - kFlank) + H(a + kFlank));
    if (prom[static_cast<std::size_t>(a)] > prom[static_cast<std::size_t>(best)]) best = a;
  }
  double runnerUp = 1e-9;
  for (int a = 0; a < kAzimuths; ++a) {
    const int diff = std::abs(((a - best) % kAzimuths + kAzimuths + 180) % kAzimuths - 180);
    if (diff > 60) runnerUp = std::max(runnerUp, prom[static_cast<std::size_t>(a)]);
  }
  // Refine: the area-weighted normal of the surface around the nose (within 60 mm of it) points
  // along the face's symmetry direction; the peak azimuth alone is only good to ~10°.
  Eigen::Vector3d front = azimuth(best);
  Eigen::Vector3d tip = noseTip(mesh, front);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), cc = mesh.V.row(mesh.F(f, 2));
    if (((a + b + cc) / 3.0 - tip).norm() > 60.0) continue;
    Eigen::Vector3d n = (b - a).cross(cc - a);  // 2·area·unit normal
    // Orientation of an unknown scan: count this triangle toward the outside (the front side).
    if (n.dot(front) < 0) n = -n;
    sum += n;
  }
  sum.y() = 0.0;
  if (sum.norm() > 1e-9 && sum.normalized().dot(front) > std::cos(35 * kDeg)) front = sum.normalized();
  // Snap to an axis when the scan is evidently axis-aligned.
  const std::array<Eigen::Vector3d, 4> axes{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0),
                                            Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)};
  for (const Eigen::Vector3d& axis : axes)
    if (front.dot(axis) > std::cos(kSnapDeg * kDeg)) front = axis;
  if (confidence) *confidence = prom[static_cast<std::size_t>(best)] / runnerUp;
  return front;
}

Eigen::Vector3d noseTip(const Mesh& mesh, const Eigen::Vector3d& front) {
  const std::vector<Eigen::Vector3d> band = bandVertices(mesh);
  if (band.empty()) throw InvalidInputError("noseTip: empty mesh");
  const Eigen::Vector3d* best = &band.front();
  for (const Eigen::Vector3d& v : band)
    if (v.dot(front) > best->dot(front)) best = &v;
  return *best;
}

Mesh placeAtSeat(Mesh mesh, const SeatParams& seat, PlacementReport* report) {
  validate(mesh);
  if (mesh.V.rows() == 0) throw InvalidInputError("placeAtSeat: empty mesh");
  if (!(seat.seatDistanceMm > 0) || !seat.offsetMm.allFinite())
    throw InvalidInputError("placeAtSeat: seat distance must be positive and the offset finite");
  double confidence = 0.0;
  Eigen::Vector3d front;
  std::string method;
  switch (seat.front) {
    case FrontAxis::Auto:
      front = detectFront(mesh, &confidence);
      method = "auto (nose-tip prominence + local normal)";
      break;
    case FrontAxis::PlusZ: front = Eigen::Vector3d::UnitZ(); break;
    case FrontAxis::MinusZ: front = -Eigen::Vector3d::UnitZ(); break;
    case FrontAxis::PlusX: front = Eigen::Vector3d::UnitX(); break;
    case FrontAxis::MinusX: front = -Eigen::Vector3d::UnitX(); break;
  }
  if (method.empty()) method = "override " + std::string(frontAxisName(seat.front));
  const Eigen::Vector3d tip = noseTip(mesh, front);

  // Scan frame (y up, face along `front`) -> rig frame (y down, face toward -z).
  // Rows: images of the rig axes expressed in scan coordinates.
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d rigZ = -front;                  // rig +z = away from the cameras = back of head
  const Eigen::Vector3d rigY = -up;                     // rig +y = down
  const Eigen::Vector3d rigX = rigY.cross(rigZ);        // right-handed
  Eigen::Matrix3d R0;
  R0.row(0) = rigX.transpose();
  R0.row(1) = rigY.transpose();
  R0.row(2) = rigZ.transpose();
  // Extra pose about the nose tip, in the rig frame: yaw about rig y (up is -y), pitch about rig x,
  // roll about rig z. Signs as documented in SeatParams.
  const Eigen::Matrix3d Rpose = (Eigen::AngleAxisd(-seat.yawDeg * kDeg, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(-seat.pitchDeg * kDeg, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(seat.rollDeg * kDeg, Eigen::Vector3d::UnitZ()))
                                    .toRotationMatrix();
  const Eigen::Matrix3d R = Rpose * R0;
  const Eigen::Vector3d target(seat.offsetMm.x(), seat.offsetMm.y(), seat.seatDistanceMm);
  const Eigen::Vector3d t = target - R * tip;
  transform(mesh, R, t);
  if (report) {
    report->frontInMesh = front;
    report->noseTipInMesh = tip;
    report->R = R;
    report->t = t;
    report->method = method;
    report->confidence = confidence;
  }
  logger("sim")->info("placeAtSeat: front ({:.3f}, {:.3f}, {:.3f}) by {}, nose tip at {:.0f} mm", front.x(),
                      front.y(), front.z(), method, seat.seatDistanceMm);
  return mesh;
}

}  // namespace facebooth::sim
