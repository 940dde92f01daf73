// Scene placement: front detection of y-up scans and the transform to the seat (rig frame).
#include "facebooth/simulator/placement.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <unordered_map>
#include <utility>
#include <vector>

namespace facebooth::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kAzimuths = 360;
constexpr double kSnapDeg = 3.0;  // a detection this close to ±x/±z is taken as that axis

Eigen::Vector3d azimuth(double deg) { return {std::sin(deg * kDeg), 0.0, std::cos(deg * kDeg)}; }

// Points hashed into cubic cells of a given size: the squared distance to the nearest point within one cell's reach
// (the 27 cells around a query), capped at the cell size squared.
class PointGrid {
 public:
  explicit PointGrid(double cell) : cell_(cell) {}
  void add(const Eigen::Vector3d& p) { cells_[key(p, 0, 0, 0)].push_back(p); }
  double nearestSquared(const Eigen::Vector3d& p) const {
    double best = cell_ * cell_;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(p, dx, dy, dz));
          if (it == cells_.end()) continue;
          for (const auto& q : it->second) best = std::min(best, (q - p).squaredNorm());
        }
    return best;
  }

 private:
  std::uint64_t key(const Eigen::Vector3d& p, int dx, int dy, int dz) const {
    const auto c = [&](double x, int d) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / cell_)) + d + (1 << 20)) & 0x1FFFFF;
    };
    return (c(p.x(), dx) << 42) | (c(p.y(), dy) << 21) | c(p.z(), dz);
  }
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3d>> cells_;
};

// Vertices in the height band where a nose can be (the upper-middle part of the scan), at least
// 10 mm away from the mesh's open boundary (a mask's rim, a cut neck, a seam).
std::vector<Eigen::Vector3d> bandVertices(const Mesh& mesh) {
  const Aabb box = bounds(mesh);
  const double h = box.extent().y();
  const double lo = box.min.y() + 0.25 * h, hi = box.max.y() - 0.1 * h;
  // Boundary vertices: on an edge used by exactly one triangle.
  std::unordered_map<std::uint64_t, int> edgeUse;
  edgeUse.reserve(static_cast<std::size_t>(mesh.F.rows()) * 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::uint32_t>(mesh.F(f, k)), j = static_cast<std::uint32_t>(mesh.F(f, (k + 1) % 3));
      ++edgeUse[(static_cast<std::uint64_t>(std::min(i, j)) << 32) | std::max(i, j)];
    }
  constexpr double kCell = 10.0;
  PointGrid boundary(kCell);
  for (const auto& [edge, uses] : edgeUse) {
    if (uses != 1) continue;
    for (const std::uint32_t vi :
         {static_cast<std::uint32_t>(edge >> 32), static_cast<std::uint32_t>(edge & 0xFFFFFFFFu)})
      boundary.add(mesh.V.row(vi).transpose());
  }
  auto nearBoundary = [&](const Eigen::Vector3d& p) { return boundary.nearestSquared(p) < kCell * kCell; };
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(mesh.V.rows()));
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Eigen::Vector3d p = mesh.V.row(i).transpose();
    if (p.y() >= lo && p.y() <= hi && !nearBoundary(p)) out.push_back(p);
  }
  return out;
}

}  // namespace

namespace {

// The CLI's names of the axes, in the order the error messages list them.
constexpr std::array<std::pair<FrontAxis, std::string_view>, 7> kFrontNames{{{FrontAxis::Auto, "auto"},
                                                                             {FrontAxis::PlusZ, "+z"},
                                                                             {FrontAxis::MinusZ, "-z"},
                                                                             {FrontAxis::PlusX, "+x"},
                                                                             {FrontAxis::MinusX, "-x"},
                                                                             {FrontAxis::PlusY, "+y"},
                                                                             {FrontAxis::MinusY, "-y"}}};
constexpr std::array<std::pair<UpAxis, std::string_view>, 7> kUpNames{{{UpAxis::Auto, "auto"},
                                                                       {UpAxis::PlusY, "+y"},
                                                                       {UpAxis::MinusY, "-y"},
                                                                       {UpAxis::PlusZ, "+z"},
                                                                       {UpAxis::MinusZ, "-z"},
                                                                       {UpAxis::PlusX, "+x"},
                                                                       {UpAxis::MinusX, "-x"}}};

template <class Axis, std::size_t N>
Axis parseIn(const std::array<std::pair<Axis, std::string_view>, N>& names, std::string_view text, const char* what) {
  for (const auto& [axis, name] : names)
    if (name == text) return axis;
  std::string expected;
  for (std::size_t k = 0; k < N; ++k)
    expected += std::string(k == 0 ? "" : k + 1 == N ? " or " : ", ") + std::string(names[k].second);
  throw InvalidInputError(std::string(what) + " '" + std::string(text) + "': expected " + expected);
}

template <class Axis, std::size_t N>
std::string_view nameIn(const std::array<std::pair<Axis, std::string_view>, N>& names, Axis axis) {
  for (const auto& [a, name] : names)
    if (a == axis) return name;
  return "?";
}

}  // namespace

FrontAxis parseFrontAxis(std::string_view text) { return parseIn(kFrontNames, text, "front axis"); }
std::string_view frontAxisName(FrontAxis axis) { return nameIn(kFrontNames, axis); }
UpAxis parseUpAxis(std::string_view text) { return parseIn(kUpNames, text, "up axis"); }
std::string_view upAxisName(UpAxis axis) { return nameIn(kUpNames, axis); }

Eigen::Vector3d frontVector(FrontAxis axis) {
  switch (axis) {
    case FrontAxis::PlusZ:
      return Eigen::Vector3d::UnitZ();
    case FrontAxis::MinusZ:
      return -Eigen::Vector3d::UnitZ();
    case FrontAxis::PlusX:
      return Eigen::Vector3d::UnitX();
    case FrontAxis::MinusX:
      return -Eigen::Vector3d::UnitX();
    case FrontAxis::PlusY:
      return Eigen::Vector3d::UnitY();
    case FrontAxis::MinusY:
      return -Eigen::Vector3d::UnitY();
    case FrontAxis::Auto:
      break;
  }
  throw InvalidInputError("frontVector: 'auto' is not an axis");
}

FrontAxis frontAxisOf(const Eigen::Vector3d& v) {
  for (const FrontAxis a :
       {FrontAxis::PlusZ, FrontAxis::MinusZ, FrontAxis::PlusX, FrontAxis::MinusX, FrontAxis::PlusY, FrontAxis::MinusY})
    if ((frontVector(a) - v).norm() < 1e-9) return a;
  return FrontAxis::Auto;
}

Eigen::Matrix3d rotationToYUp(UpAxis up) {
  Eigen::Matrix3d R;
  switch (up) {
    case UpAxis::PlusY:
      return Eigen::Matrix3d::Identity();
    case UpAxis::MinusY:  // (x, y, z) -> (x, -y, -z)
      R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      return R;
    case UpAxis::PlusZ:  // (x, y, z) -> (x, z, -y)
      R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
      return R;
    case UpAxis::MinusZ:  // (x, y, z) -> (x, -z, y)
      R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      return R;
    case UpAxis::PlusX:  // (x, y, z) -> (-y, x, z)
      R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
      return R;
    case UpAxis::MinusX:  // (x, y, z) -> (y, -x, z)
      R << 0, 1, 0, -1, 0, 0, 0, 0, 1;
      return R;
    case UpAxis::Auto:
      break;
  }
  throw InvalidInputError("rotationToYUp: 'auto' is not an axis (choose one with chooseUpAxis)");
}

namespace {

// Mirror asymmetry of pts about the vertical plane through their centroid with normal
// (horizontal) side: mean distance (truncated at 8 mm) of each mirrored point to its nearest point.
double asymmetry(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& side) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double sum = 0.0;
  for (const auto& p : pts) {
    const Eigen::Vector3d m = p - 2.0 * (p - c).dot(side) * side;
    double best = 64.0;
    for (const auto& q : pts) best = std::min(best, (q - m).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(pts.size());
}

}  // namespace

double mirrorAsymmetryMm(const Mesh& meshYUp, const Eigen::Vector3d& front) {
  if (meshYUp.V.rows() == 0) throw InvalidInputError("mirrorAsymmetryMm: empty mesh");
  const Eigen::Vector3d side = Eigen::Vector3d::UnitY().cross(front).normalized();
  const Eigen::Vector3d tip = noseTip(meshYUp, front);
  constexpr double kRadius = 120.0;  // mm: the head, not the shoulders a bust goes on to
  // Every vertex in a hash of 8 mm cells; the mirrored samples look up the nearest within 8 mm.
  PointGrid grid(8.0);
  std::vector<Eigen::Vector3d> near;
  for (Eigen::Index i = 0; i < meshYUp.V.rows(); ++i) {
    const Eigen::Vector3d p = meshYUp.V.row(i).transpose();
    if ((p - tip).norm() > kRadius) continue;
    grid.add(p);
    near.push_back(p);
  }
  const std::size_t count = std::min<std::size_t>(near.size(), 2000);
  double sum = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const Eigen::Vector3d& p = near[k * near.size() / count];
    const double best = grid.nearestSquared(p - 2.0 * (p - tip).dot(side) * side);
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(count);
}

double uprightAsymmetryMm(const Mesh& meshYUp) {
  Eigen::Vector3d front;
  try {
    front = detectFront(meshYUp);
  } catch (const InvalidInputError&) {
    return std::numeric_limits<double>::infinity();  // no nose-like protrusion this way up
  }
  return mirrorAsymmetryMm(meshYUp, front);
}

Eigen::Vector3d detectFront(const Mesh& mesh, double* confidence) {
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw InvalidInputError("detectFront: empty mesh");
  const std::vector<Eigen::Vector3d> band = bandVertices(mesh);
  if (band.size() < 10) throw InvalidInputError("detectFront: too few vertices in the face's height band");
  // For each azimuth d: the most forward band vertex (the tip candidate) and how far the surface
  // around it falls back: the drop of the most forward vertex in windows 25..35 mm to the left,
  // right, above and below the tip (10 mm wide). A nose tip falls back on all four sides (cheeks,
  // dorsum, upper lip); shoulders, ears and the rim of an open mask seen from behind do not (an
  // empty window counts as no drop). Score = the smallest of the four drops.
  std::vector<double> score(kAzimuths, 0.0);
  std::vector<double> a(band.size()), b(band.size()), h(band.size());
  for (int az = 0; az < kAzimuths; ++az) {
    const Eigen::Vector3d d = azimuth(az);
    const Eigen::Vector3d side = Eigen::Vector3d::UnitY().cross(d);
    std::size_t tip = 0;
    for (std::size_t i = 0; i < band.size(); ++i) {
      a[i] = band[i].dot(side);
      b[i] = band[i].y();
      h[i] = band[i].dot(d);
      if (h[i] > h[tip]) tip = i;
    }
    std::array<double, 4> front{-1e300, -1e300, -1e300, -1e300};  // left, right, above, below
    for (std::size_t i = 0; i < band.size(); ++i) {
      const double da = a[i] - a[tip], db = b[i] - b[tip];
      if (std::abs(db) < 5.0 && da <= -25.0 && da >= -35.0) front[0] = std::max(front[0], h[i]);
      if (std::abs(db) < 5.0 && da >= 25.0 && da <= 35.0) front[1] = std::max(front[1], h[i]);
      if (std::abs(da) < 5.0 && db >= 25.0 && db <= 35.0) front[2] = std::max(front[2], h[i]);
      if (std::abs(da) < 5.0 && db <= -25.0 && db >= -35.0) front[3] = std::max(front[3], h[i]);
    }
    double drop = 1e300;
    for (double f : front) drop = std::min(drop, f < -1e299 ? 0.0 : h[tip] - f);
    score[static_cast<std::size_t>(az)] = drop;
  }
  int best = 0;
  for (int az = 0; az < kAzimuths; ++az)
    if (score[static_cast<std::size_t>(az)] > score[static_cast<std::size_t>(best)]) best = az;
  if (!(score[static_cast<std::size_t>(best)] > 0.0))
    throw InvalidInputError(
        "detectFront: no nose-like protrusion found (is the scan y-up, in mm?); use --up and --front");
  double runnerUp = 0.5;  // mm: a clear detection with no rival is not infinitely confident
  for (int az = 0; az < kAzimuths; ++az) {
    const int diff = std::abs(((az - best) % kAzimuths + kAzimuths + 180) % kAzimuths - 180);
    if (diff > 60) runnerUp = std::max(runnerUp, score[static_cast<std::size_t>(az)]);
  }
  const double bestScore = score[static_cast<std::size_t>(best)];
  // Refine by bilateral symmetry: the face region (within 90 mm of the nose tip, ≤ 1500 points)
  // mirrored about the vertical plane through its centroid fits itself best when the plane's
  // normal is perpendicular to the true face direction. ±15° in 0.5° steps.
  const Eigen::Vector3d tip = noseTip(mesh, azimuth(best));
  std::vector<Eigen::Vector3d> face;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    if ((mesh.V.row(i).transpose() - tip).norm() < 90.0) face.emplace_back(mesh.V.row(i).transpose());
  if (face.size() > 1500) {
    std::vector<Eigen::Vector3d> sub;
    const double step = static_cast<double>(face.size()) / 1500.0;
    for (int i = 0; i < 1500; ++i) sub.push_back(face[static_cast<std::size_t>(i * step)]);
    face.swap(sub);
  }
  double bestAngle = best, bestAsym = 1e300;
  if (face.size() >= 20) {
    for (double az = best - 15.0; az <= best + 15.0 + 1e-9; az += 0.5) {
      const Eigen::Vector3d side = Eigen::Vector3d::UnitY().cross(azimuth(az));
      const double asym = asymmetry(face, side);
      if (asym < bestAsym) {
        bestAsym = asym;
        bestAngle = az;
      }
    }
  }
  Eigen::Vector3d front = azimuth(bestAngle);
  // Snap to an axis when the scan is evidently axis-aligned.
  const std::array<Eigen::Vector3d, 4> axes{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0),
                                            Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)};
  for (const Eigen::Vector3d& axis : axes)
    if (front.dot(axis) > std::cos(kSnapDeg * kDeg)) front = axis;
  if (confidence) *confidence = bestScore / runnerUp;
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

UpChoice chooseUpAxis(UpAxis up, FrontAxis frontInScan, const std::function<Mesh(const Eigen::Matrix3d&)>& readTurned) {
  UpChoice choice;
  // The unit vector of an up axis in the scan's frame: the row of its rotation that maps onto +y.
  auto upVector = [](UpAxis a) -> Eigen::Vector3d { return rotationToYUp(a).row(1).transpose(); };
  const bool frontGiven = frontInScan != FrontAxis::Auto;
  if (up != UpAxis::Auto) {
    if (frontGiven && std::abs(frontVector(frontInScan).dot(upVector(up))) > 0.5)
      throw InvalidInputError("the face cannot look along the scan's up axis (--front " +
                              std::string(frontAxisName(frontInScan)) + " with --up " + std::string(upAxisName(up)) +
                              ")");
    choice.axis = up;
    choice.method = "override " + std::string(upAxisName(up));
    return choice;
  }
  double best = std::numeric_limits<double>::infinity();
  std::string tried;  // "+y 1.4 mm, +z 6.1 mm" or "+y 2.4 mm, +z no nose"
  for (const UpAxis candidate : {UpAxis::PlusY, UpAxis::PlusZ}) {
    if (frontGiven && std::abs(frontVector(frontInScan).dot(upVector(candidate))) > 0.5) continue;
    const double asym = uprightAsymmetryMm(readTurned(rotationToYUp(candidate)));
    (candidate == UpAxis::PlusY ? choice.asymmetryPlusYMm : choice.asymmetryPlusZMm) = asym;
    char figure[32] = "no nose";
    if (std::isfinite(asym)) std::snprintf(figure, sizeof figure, "%.1f mm", asym);
    tried += (tried.empty() ? "" : ", ") + std::string(upAxisName(candidate)) + " " + figure;
    if (asym < best) {
      best = asym;
      choice.axis = candidate;
    }
  }
  if (!std::isfinite(best))
    throw InvalidInputError(
        "no nose-like protrusion found with the scan read +y up or +z up: name its up axis and "
        "the direction the face looks with --up and --front");
  choice.method = "auto (mirror asymmetry: " + tried + ")";
  return choice;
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
      method = "auto (nose prominence + mirror symmetry)";
      break;
    case FrontAxis::PlusZ:
      front = Eigen::Vector3d::UnitZ();
      break;
    case FrontAxis::MinusZ:
      front = -Eigen::Vector3d::UnitZ();
      break;
    case FrontAxis::PlusX:
      front = Eigen::Vector3d::UnitX();
      break;
    case FrontAxis::MinusX:
      front = -Eigen::Vector3d::UnitX();
      break;
    case FrontAxis::PlusY:
    case FrontAxis::MinusY:
      throw InvalidInputError("placeAtSeat: the face cannot look along the scan's up axis (front " +
                              std::string(frontAxisName(seat.front)) + " on a y-up scan)");
  }
  if (method.empty()) method = "override " + std::string(frontAxisName(seat.front));
  const Eigen::Vector3d tip = noseTip(mesh, front);

  // Scan frame (y up, face along `front`) -> rig frame (y down, face toward -z).
  // Rows: images of the rig axes expressed in scan coordinates.
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d rigZ = -front;            // rig +z = away from the cameras = back of head
  const Eigen::Vector3d rigY = -up;               // rig +y = down
  const Eigen::Vector3d rigX = rigY.cross(rigZ);  // right-handed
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
  logger("sim")->info("placeAtSeat: front ({:.3f}, {:.3f}, {:.3f}) by {}, nose tip at {:.0f} mm", front.x(), front.y(),
                      front.z(), method, seat.seatDistanceMm);
  return mesh;
}

}  // namespace facebooth::sim
