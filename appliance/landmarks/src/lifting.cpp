// Lifting 2D landmark detections onto the mesh: ray casts, visibility in the side views, robust multi-view
// combination and the local surface fit for rays that fall into a hole.
#include "facebooth/landmarks/lifting.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

namespace facebooth::landmarks {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Confidence of a jaw-contour point placed on its ray at its contour neighbours' depth (step 5 of liftDetections):
// below a hole fit's 0.4, above the regions' 0.1 threshold.
constexpr double kInterpolatedConfidence = 0.2;

struct ViewHit {
  bool valid = false;    // facing the camera within the allowed angle
  bool grazing = false;  // a front-facing hit beyond the allowed angle (a silhouette): used only when no view has a
                         // valid one
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double t = kNaN;  // mm along the ray
  int face = -1;
  double cosAngle = 0;  // surface normal · direction to the camera
  bool silhouette = false;
};

double cosOf(double deg) { return std::cos(deg * std::numbers::pi / 180.0); }

// The first hit of the ray if the surface there faces the ray's origin within the allowed angle. Both triangle
// sides count in firstHit, so a ray through a hole meeting the inside of the head is rejected here (back-facing).
ViewHit castFacing(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double cosMax) {
  const auto h = tree.firstHit(ray.origin, ray.direction);
  if (h.face < 0) return {};
  const double c = tree.faceNormal(h.face).dot(-ray.direction);
  if (c <= 0) return {};  // back-facing: through a hole onto the inside
  ViewHit v{c >= cosMax, c < cosMax, h.point, h.t, h.face, c, false};
  return v;
}

bool rayOf(const calib::DeviceModel& cam, const Eigen::Vector2d& px, calib::Ray& ray) {
  if (!px.allFinite()) return false;
  try {
    ray = calib::pixelRay(cam, px);
    return true;
  } catch (const SolverError&) {
    return false;  // outside the region where the lens model inverts: no ray
  }
}

// A depth edge around pixel px: a neighbour ray misses or lands far from t.
bool nearDepthEdge(const measure::ClosestPointQuery& tree, const calib::DeviceModel& cam, const Eigen::Vector2d& px,
                   double t, const LiftParams& p) {
  const Eigen::Vector2d offsets[] = {
      {p.silhouetteStepPx, 0}, {-p.silhouetteStepPx, 0}, {0, p.silhouetteStepPx}, {0, -p.silhouetteStepPx}};
  for (const auto& o : offsets) {
    calib::Ray ray;
    if (!rayOf(cam, px + o, ray)) return true;
    const auto h = tree.firstHit(ray.origin, ray.direction);
    if (h.face < 0 || std::abs(h.t - t) > p.silhouetteJumpMm) return true;
  }
  return false;
}

int cameraIndex(const calib::Rig& rig, const std::string& name) {
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    if (rig.cameras[i].name == name) return static_cast<int>(i);
  }
  throw InvalidInputError("landmark lifting: no camera named '" + name + "' in the rig");
}

// The plane through the mesh vertices near the ray (within radius of the line, near the expected depth) meets the
// ray there. False when too few vertices or the plane is parallel to the ray.
// 3x² - 2x³ of x clamped to 0..1: 0 to 1 with zero slope at both ends.
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// A near miss (LiftParams::nearMissMm): the first stretch of the ray, from holeFitDepthMm in front of the depth hint
// to as far behind it, that passes within nearMissMm of the surface; its closest surface point, and how close the
// ray came as a fraction of nearMissMm (0 = touching .. 1). On a rim the ray grazes (a nostril's), the scan's surface
// reaches the ray on one noise seed and stops a fraction of a millimetre short of it on the next; a hole fit there
// spans the opening at the neighbours' depth: 4.9 mm off the rim on fran360's alar base (point 31) on two seeds of
// five.
bool nearMiss(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHint, const LiftParams& p,
              Eigen::Vector3d& out, double& closeness) {
  if (!(p.nearMissMm > 0) || !std::isfinite(depthHint)) return false;
  const Eigen::Vector3d d = ray.direction.normalized();
  const double step = 0.25 * p.nearMissMm;
  double best = kInf;
  for (double s = std::max(0.0, depthHint - p.holeFitDepthMm); s <= depthHint + p.holeFitDepthMm; s += step) {
    const auto h = tree.closest(ray.origin + s * d, p.nearMissMm);
    const double dist = h.face >= 0 ? (h.point - ray.origin - s * d).norm() : kInf;
    if (dist < best) {
      best = dist;
      out = h.point;
    } else if (std::isfinite(best)) {
      break;  // past the first approach's closest point
    }
  }
  closeness = best / p.nearMissMm;
  return std::isfinite(best);
}

// The plane through the surface points within `radius` of the ray (and within holeFitDepthMm of the hint), cut with
// the ray; `count` = the points it used (< kHoleFitMinPoints: no fit).
constexpr std::size_t kHoleFitMinPoints = 8;
bool holeFitAt(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHint, const LiftParams& p,
               double radius, Eigen::Vector3d& out, std::size_t& count) {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d d = ray.direction.normalized();
  // Any unit vector perpendicular to the ray, and a second one: the disc of sample points around the ray.
  const Eigen::Vector3d u = d.unitOrthogonal(), w = d.cross(u);
  count = 0;
  std::vector<Eigen::Vector3d> near;
  std::vector<double> depth;
  if (std::isfinite(depthHint)) {
    // Surface points near sample points of a cylinder around the ray over the expected depth (AABB-tree queries:
    // ~1000 of them, not a pass over every vertex).
    const double step = std::max(1.0, radius / 3.0);
    for (double s = std::max(0.0, depthHint - p.holeFitDepthMm); s <= depthHint + p.holeFitDepthMm; s += step) {
      for (int k = 0; k < 12; ++k) {
        const double a = 2.0 * std::numbers::pi * k / 12.0;
        for (double rho : {0.5 * radius, radius}) {
          const Eigen::Vector3d q0 = o + s * d + rho * (std::cos(a) * u + std::sin(a) * w);
          const auto h = tree.closest(q0, step);
          if (h.face < 0) continue;
          const double sq = (h.point - o).dot(d);
          if (sq > 0 && (h.point - o - sq * d).squaredNorm() < radius * radius) {
            near.push_back(h.point);
            depth.push_back(sq);
          }
        }
      }
    }
  }
  for (int f = 0; f < tree.faceCount() && !std::isfinite(depthHint); ++f) {
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d q = tree.faceVertex(f, c);
      const double s = (q - o).dot(d);
      if (s <= 0) continue;
      if ((q - o - s * d).squaredNorm() < radius * radius) {
        near.push_back(q);
        depth.push_back(s);
      }
    }
  }
  if (near.empty()) return false;
  // Without a hint the surface in front is the one meant (the far side of the head lies behind a hole too).
  const double centre = std::isfinite(depthHint) ? depthHint : *std::min_element(depth.begin(), depth.end());
  const double lo = std::isfinite(depthHint) ? centre - p.holeFitDepthMm : centre - 1e-9;
  const double hi = centre + p.holeFitDepthMm;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> used;
  for (std::size_t k = 0; k < near.size(); ++k) {
    if (depth[k] >= lo && depth[k] <= hi) used.push_back(near[k]);
  }
  count = used.size();
  if (used.size() < kHoleFitMinPoints) return false;
  for (const auto& q : used) mean += q;
  mean /= static_cast<double>(used.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : used) cov += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (!(eig.eigenvalues()(1) > 1e-6)) return false;  // collinear vertices: no plane
  const Eigen::Vector3d n = eig.eigenvectors().col(0);
  const double dn = d.dot(n);
  if (std::abs(dn) < 0.2) return false;  // the plane is nearly parallel to the ray
  const double s = (mean - o).dot(n) / dn;
  const Eigen::Vector3d hit = o + s * d;
  if (s <= 0 || (hit - mean).norm() > 2.0 * radius) return false;
  out = hit;
  return true;
}

// The hole fit over radii holeFitRadiusMm, twice and four times that: the smallest radius with enough points, blended
// into the next radius's fit while it has fewer than four times the minimum (a smoothstep from all its own at 32
// points to all the next's at 8), so that the point does not jump when a noise seed's rim has a few points fewer
// within the radius. fran360's unlit jaw point 2, beyond the scan's edge, had 13-16 points within 10 mm on four
// seeds of five and fewer than 8 on the fifth, whose fit at 20 mm lay 4.3 mm further along the ray (SD 1.91 mm, now
// 0.47).
bool holeFitFrom(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHint, const LiftParams& p,
                 double radius, Eigen::Vector3d& out) {
  if (radius > 4.0 * p.holeFitRadiusMm + 1e-9) return false;
  std::size_t count = 0;
  Eigen::Vector3d fit;
  if (!holeFitAt(tree, ray, depthHint, p, radius, fit, count))
    return holeFitFrom(tree, ray, depthHint, p, 2.0 * radius, out);
  Eigen::Vector3d wider;
  const double own = smoothstep(static_cast<double>(count - kHoleFitMinPoints) / (3.0 * kHoleFitMinPoints));
  out = own < 1.0 && holeFitFrom(tree, ray, depthHint, p, 2.0 * radius, wider) ? own * fit + (1.0 - own) * wider : fit;
  return true;
}

bool holeFit(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHint, const LiftParams& p,
             Eigen::Vector3d& out) {
  return holeFitFrom(tree, ray, depthHint, p, p.holeFitRadiusMm, out);
}

std::string oneDecimal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// A hole fit's confidence by its distance from the scan's surface: 0.4 within holeFitNearMm (a plane across an
// opening lies that close to its rim: 0.2-2.2 mm at Fran's eyes and mouth), smoothly down to 0.2 (a jaw point
// interpolated past the scan's edge) at holeFitFarMm and beyond. Past the scan's edge the plane only extends the
// surface it saw: fran360's unlit jaw fits lie 6-15 mm from the scan and 13-30 mm from the truth's points, and with
// confidence 0.4 they would weigh in the measurements' ± as a contour point does. *beyond: from half-way.
double holeFitConfidence(const measure::ClosestPointQuery& tree, const Eigen::Vector3d& fit, const LiftParams& p,
                         bool* beyond) {
  const auto h = tree.closest(fit, p.holeFitFarMm);
  const double gap = h.face >= 0 ? (h.point - fit).norm() : p.holeFitFarMm;
  if (beyond) *beyond = gap > 0.5 * (p.holeFitNearMm + p.holeFitFarMm);
  return 0.4 - 0.2 * smoothstep((gap - p.holeFitNearMm) / std::max(1e-9, p.holeFitFarMm - p.holeFitNearMm));
}

// Weiszfeld's weighted geometric median.
Eigen::Vector3d geometricMedian(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& w) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  double ws = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    m += w[k] * p[k];
    ws += w[k];
  }
  m /= ws;
  for (int it = 0; it < 30; ++it) {
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    double den = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double dist = std::max((p[k] - m).norm(), 1e-6);
      num += w[k] / dist * p[k];
      den += w[k] / dist;
    }
    m = num / den;
  }
  return m;
}

void addFlag(Landmark& lm, const std::string& flag) {
  if (!lm.hasFlag(flag)) lm.flags.push_back(flag);
}

std::string mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string joinIndices(const std::vector<int>& ids) {
  std::string s;
  for (int i : ids) s += (s.empty() ? "" : ", ") + std::to_string(i);
  return s;
}

// Step 5 of liftDetections: a jaw-contour point nothing else placed (its primary ray passes the scan's edge too far
// for a contour point, and no surface lies within the widest hole-fit disc: fran_cut seated chin-down, point 4) goes
// on that ray at the depth of its nearest placed neighbours along the contour, interpolated by index (the outline is
// a smooth curve), so that a region needing it (the masseter needs 4) can still be built and says what it used.
// Returns the points placed; `missing` keeps the others.
std::vector<int> interpolateJawGaps(LandmarkSet& set, const std::array<calib::Ray, kDetectedCount>& rays,
                                    const std::array<bool, kDetectedCount>& hasRay, const std::string& view,
                                    std::vector<int>& missing) {
  std::array<bool, pt::kJawLeftEnd + 1> placed{};
  for (int j = pt::kJawRightEnd; j <= pt::kJawLeftEnd; ++j) placed[static_cast<std::size_t>(j)] = set[j].usable();
  std::vector<int> interpolated, still;
  for (const int i : missing) {
    const auto k = static_cast<std::size_t>(i);
    if (i > pt::kJawLeftEnd || !hasRay[k]) {
      still.push_back(i);
      continue;
    }
    int a = i - 1, b = i + 1;
    while (a >= pt::kJawRightEnd && !placed[static_cast<std::size_t>(a)]) --a;
    while (b <= pt::kJawLeftEnd && !placed[static_cast<std::size_t>(b)]) ++b;
    if (a < pt::kJawRightEnd && b > pt::kJawLeftEnd) {
      still.push_back(i);
      continue;
    }
    const Eigen::Vector3d d = rays[k].direction.normalized();
    auto depthOf = [&](int j) { return (set[j].rigMm - rays[k].origin).dot(d); };
    const double t = a < pt::kJawRightEnd ? depthOf(b)
                     : b > pt::kJawLeftEnd
                         ? depthOf(a)
                         : depthOf(a) + (depthOf(b) - depthOf(a)) * (i - a) / static_cast<double>(b - a);
    if (!(t > 0)) {
      still.push_back(i);
      continue;
    }
    Landmark& lm = set[i];
    lm = Landmark{};
    lm.rigMm = rays[k].origin + t * d;
    lm.source = Source::Estimated;
    lm.confidence = kInterpolatedConfidence;
    lm.views = {view};
    lm.flags = {"jaw-interpolated", "single-view"};
    interpolated.push_back(i);
  }
  missing = std::move(still);
  return interpolated;
}

// How far a jaw-contour ray's primary hit lies past the jaw's outline, 0..1: 1 for a ray that meets no front-facing
// surface; for a hit, a smoothstep over contourBehindMm ± contourBlendMm behind the nearby inner points' depth
// (contourGrazingBehindMm ± contourBlendMm for a grazing hit, whichever is larger); a hard step at those depths when
// contourBlendMm is 0.
double pastOutline(const ViewHit& prim, double hint, const LiftParams& p) {
  if (!(prim.valid || prim.grazing)) return 1.0;
  auto step = [&](double behindMm) {
    const double x = prim.t - hint - behindMm;
    if (!(p.contourBlendMm > 0)) return x > 0 ? 1.0 : 0.0;
    return smoothstep(0.5 + 0.5 * x / p.contourBlendMm);
  };
  return prim.grazing ? std::max(step(p.contourBehindMm), step(p.contourGrazingBehindMm)) : step(p.contourBehindMm);
}

// The occluding-contour point of a silhouette ray (the jaw contour in 2D): the first surface point along the ray,
// over the depth window [hint - 20, hint + 70] mm, that comes within 4 mm of it, refined to the nearest approach over
// the next 8 mm. Continuous in the surface (no first-hit switch between the cheek and the ear behind it).
bool contourPoint(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double hint, Eigen::Vector3d& out) {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d d = ray.direction.normalized();
  auto lineDistance = [&](const Eigen::Vector3d& q) {
    const double sq = (q - o).dot(d);
    return (q - o - sq * d).norm();
  };
  double start = std::numeric_limits<double>::quiet_NaN();
  for (double s = std::max(0.0, hint - 20.0); s <= hint + 70.0; s += 1.0) {
    const auto h = tree.closest(o + s * d, 6.0);
    if (h.face >= 0 && lineDistance(h.point) < 4.0) {
      start = s;
      break;
    }
  }
  if (!std::isfinite(start)) return false;
  // Where the ray comes within 4 mm, between the 1 mm samples (10 halvings): the refinement's window starts there, so
  // a whole-millimetre start moved the point along the ray by a millimetre at a time with the noise.
  if (start > std::max(0.0, hint - 20.0)) {
    double lo = start - 1.0, hi = start;  // not yet within 4 mm .. within
    for (int k = 0; k < 10; ++k) {
      const double mid = 0.5 * (lo + hi);
      const auto h = tree.closest(o + mid * d, 6.0);
      (h.face >= 0 && lineDistance(h.point) < 4.0 ? hi : lo) = mid;
    }
    start = hi;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 16; ++k) {
    const double s = start + 0.5 * k;
    const auto h = tree.closest(o + s * d, 6.0);
    if (h.face < 0) continue;
    const double dist = lineDistance(h.point);
    if (dist < best) {
      best = dist;
      out = h.point;
    }
  }
  return std::isfinite(best);
}
}  // namespace

Landmark castOntoMesh(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHintMm,
                      const LiftParams& params) {
  Landmark lm;
  if (!ray.origin.allFinite() || !ray.direction.allFinite() || ray.direction.norm() < 1e-12) {
    throw InvalidInputError("castOntoMesh: the ray is not finite or has no direction");
  }
  const calib::Ray unit{ray.origin, ray.direction.normalized()};
  const ViewHit h = castFacing(tree, unit, cosOf(params.maxViewAngleDeg));
  if (h.valid) {
    lm.rigMm = h.point;
    lm.source = Source::Detected;
    lm.confidence = 1.0;
    return lm;
  }
  Eigen::Vector3d fit;
  if (holeFit(tree, unit, depthHintMm, params, fit)) {
    lm.rigMm = fit;
    lm.source = Source::Estimated;
    bool beyond = false;
    lm.confidence = holeFitConfidence(tree, fit, params, &beyond);
    lm.flags.push_back("hole-fallback");
    if (beyond) lm.flags.push_back("beyond-scan");
    return lm;
  }
  lm.flags.push_back("not-found");
  return lm;
}

LandmarkSet liftDetections(const measure::ClosestPointQuery& tree, const calib::Rig& rig,
                           const std::vector<ViewDetection>& detections, const LiftParams& params) {
  if (detections.empty()) throw InvalidInputError("landmark lifting: no detections");
  int primary = -1;
  std::vector<int> cams;
  for (std::size_t v = 0; v < detections.size(); ++v) {
    cams.push_back(cameraIndex(rig, detections[v].camera));
    if (detections[v].primary) {
      if (primary >= 0) throw InvalidInputError("landmark lifting: two primary views");
      primary = static_cast<int>(v);
    }
    for (const auto& px : detections[v].face.points) {
      if (!px.allFinite()) {
        throw InvalidInputError("landmark lifting: a non-finite 2D point in the " + detections[v].camera + " view");
      }
    }
  }
  if (primary < 0) throw InvalidInputError("landmark lifting: no primary view among the detections");
  const double cosMax = cosOf(params.maxViewAngleDeg);
  const std::size_t nv = detections.size();

  // 1. every view's ray per point.
  std::vector<std::array<ViewHit, kDetectedCount>> hits(nv);
  std::vector<std::array<calib::Ray, kDetectedCount>> rays(nv);
  std::vector<std::array<bool, kDetectedCount>> hasRay(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const calib::DeviceModel& cam = rig.cameras[static_cast<std::size_t>(cams[v])];
    for (int i = 0; i < kDetectedCount; ++i) {
      const Eigen::Vector2d& px = detections[v].face.points[static_cast<std::size_t>(i)];
      hasRay[v][i] = rayOf(cam, px, rays[v][i]);
      if (!hasRay[v][i]) continue;
      ViewHit h = castFacing(tree, rays[v][i], cosMax);
      if (h.valid) h.silhouette = nearDepthEdge(tree, cam, px, h.t, params);
      hits[v][i] = h;
    }
  }

  LandmarkSet set;
  std::vector<int> onHole, beyondScan, disagree, missing;
  const std::string& primaryName = detections[static_cast<std::size_t>(primary)].camera;
  const auto& ph = hits[static_cast<std::size_t>(primary)];
  // The median ray depth, in view v, of the 6 points nearest to point i in that image that the view hit (inner
  // points 17..67 only when innerOnly); NaN when none.
  auto depthHint = [&](std::size_t v, int i, bool innerOnly) {
    std::vector<std::pair<double, double>> byDist;  // (2D distance, t)
    const auto& pts2 = detections[v].face.points;
    for (int j = innerOnly ? 17 : 0; j < kDetectedCount; ++j) {
      if (j == i || !hits[v][j].valid) continue;
      byDist.emplace_back((pts2[static_cast<std::size_t>(j)] - pts2[static_cast<std::size_t>(i)]).norm(), hits[v][j].t);
    }
    if (byDist.empty()) return kNaN;
    std::sort(byDist.begin(), byDist.end());
    std::vector<double> ts;
    for (std::size_t k = 0; k < std::min<std::size_t>(6, byDist.size()); ++k) ts.push_back(byDist[k].second);
    std::nth_element(ts.begin(), ts.begin() + static_cast<long>(ts.size() / 2), ts.end());
    return ts[ts.size() / 2];
  };

  for (int i = 0; i < kDetectedCount; ++i) {
    Landmark& lm = set[i];
    const bool jaw = i <= 16;
    const ViewHit& prim = ph[i];
    // The jaw contour is the face's outline in the image: a ray that misses the face or passes the cheek onto the
    // ear or neck far behind (> contourBehindMm behind the nearby inner points, or > contourGrazingBehindMm when it
    // only grazes that surface) takes the occluding-contour point. A hit within contourBlendMm of those depths is
    // blended with it (towardContour of the way there), so that the point does not jump between the two when the
    // nearby points' depth moves by a few millimetres: fran360's point 10 hit the jaw 25.3 mm behind them on one
    // noise seed of five and 22.4 mm on the others, the contour point 1.6 mm from the hit (SD 0.77 mm, now 0.38).
    double towardContour = 0;
    Eigen::Vector3d contour = Eigen::Vector3d::Zero();
    if (jaw && hasRay[static_cast<std::size_t>(primary)][i]) {
      const double hint = depthHint(static_cast<std::size_t>(primary), i, true);
      const calib::Ray& ray = rays[static_cast<std::size_t>(primary)][i];
      const double past = std::isfinite(hint) ? pastOutline(prim, hint, params) : 0.0;
      if (past > 0 && contourPoint(tree, ray, hint, contour)) {
        if (past >= 0.5) {
          lm.rigMm = past * contour + (1.0 - past) * prim.point;  // a miss: past = 1 (prim.point is unset)
          lm.source = Source::Detected;
          lm.confidence = 0.4;
          lm.views = {primaryName};
          lm.flags = {"contour", "single-view"};
          continue;
        }
        towardContour = past;
      }
    }
    // 2. candidates from the views where the point is visible.
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> w;
    std::vector<std::string> names;
    std::vector<bool> silhouette;
    // The primary view is authoritative wherever its ray meets a front-facing surface (squarely or grazing: only
    // its weight changes, so a slightly different mesh cannot switch the point to other views); the other views
    // refine it where they see the point, and replace it only where the primary ray meets no surface.
    const bool primHit = prim.valid || prim.grazing;
    if (primHit) {
      pts.push_back(prim.point);
      w.push_back(prim.cosAngle * prim.cosAngle);
      names.push_back(primaryName);
      silhouette.push_back(prim.silhouette);
    }
    // The primary ray meets no surface (a hole: a nostril, an unlit fold): the local surface fit across the hole on
    // the primary ray is the point (since session 18 alone: below, useOthers). A side view's point of the same name
    // is the detector's answer in another picture, often millimetres away at the nose base and the mouth's corners
    // (on Fran's scan up to 12 mm between noise seeds when it replaced the primary).
    bool primFit = false, primNear = false, fitBeyond = false;
    double fitConfidence = 0.4;
    if (!primHit && params.holeFallback && !jaw && hasRay[static_cast<std::size_t>(primary)][i]) {
      const double hint = depthHint(static_cast<std::size_t>(primary), i, true);
      const calib::Ray& ray = rays[static_cast<std::size_t>(primary)][i];
      Eigen::Vector3d near = Eigen::Vector3d::Zero(), plane = Eigen::Vector3d::Zero();
      double closeness = 1;
      const bool nearFound = nearMiss(tree, ray, hint, params, near, closeness);
      const bool planeFit = std::isfinite(hint) && holeFit(tree, ray, hint, params, plane);
      // The near miss's share of the point. It blends with the hole fit by how close the ray came (all near miss
      // where it touches, all hole fit at nearMissMm), so the point does not jump when a noise seed's surface ends
      // a little sooner; and only a surface behind the fit's plane counts (the ray enters an opening and passes its
      // inner wall, which the truth's ray meets: 4.7-5.0 mm behind at fran360's nostrils), fully from
      // nearMissBehindMm behind it: beside a gap whose edge lies at the plane (a lid's, a lip's seen from the
      // front) the plane across it is the better continuation (fran360's inner mouth corner 64: 0.24 mm SD with
      // it, 0.76 with the near point).
      // The inner lip points 60..67 mark where the lips meet: behind the plane across the mouth's opening lies the
      // inside of the mouth (the lips' inner wall, the teeth), which they never mark, so a near miss behind the plane
      // counts for them only where the ray touches it (within innerLipTouchMm: the lip's own edge, seen grazing;
      // ICT's 63 on one noise seed of five, 0.02 mm off the ray). fran360's inner corner 60 passed 0.8 mm from the
      // mouth's inner wall 2.6-3.0 mm behind the plane on two seeds of five and took 33-46 % of it (SD 0.65 mm); on
      // the other three it passed the lip's rim as far in front.
      const bool innerLip = i >= 60 && i <= 67;
      double nearWeight = 0;
      if (nearFound && planeFit) {
        const double behind = (near - plane).dot(ray.direction.normalized()) / params.nearMissBehindMm;
        const double reach = innerLip ? closeness * params.nearMissMm / params.innerLipTouchMm : closeness;
        nearWeight = (1.0 - smoothstep(reach)) * smoothstep(behind);
      } else if (nearFound) {
        nearWeight = 1;
      }
      if (nearFound || planeFit) {
        // Flagged by what carries the point: the near miss ("near-miss", a silhouette) or the hole fit.
        primNear = nearWeight >= 0.5;
        primFit = !primNear;
        if (primFit) fitConfidence = holeFitConfidence(tree, plane, params, &fitBeyond);
        pts.push_back(nearWeight * near + (1.0 - nearWeight) * plane);
        w.push_back(0.5);
        names.push_back(primaryName);
        silhouette.push_back(primNear);
      }
    }
    // A jaw point is the face's outline in the primary picture: another view's outline is another 3D point (on
    // fran360, whose scan lacks the right jaw's outline, the right camera's point 2 lay 46 mm from the truth's
    // contour point), so the jaw never takes another view's hit: a primary ray that misses takes the hole fit.
    // So are the mouth's corners, where the lips' outline ends in the picture: seen 35 degrees from the side, the far
    // corner lies around the lip's curve and the near one out on the cheek's fold (on fran360 1-2 mm from the centre
    // camera's, weighing 32-61 % with σ = 1 mm and coming and going with the visibility test between noise seeds:
    // mouth width SD 0.235 mm over seeds 7-11, 0.166 with the primary view alone).
    // And so is a point whose primary ray falls on a hole and takes its hole fit or near miss: the other views' hits
    // there lie on the hole's rim (a lid's, the inner mouth's), each view's on another, and come and go with the
    // visibility test between noise seeds (fran360's 37 and 64: SD 0.65 / 0.54 mm with them, under 0.5 without; the
    // lifting error of the inner points 0.163 -> 0.150 mm).
    const bool mouthCorner = i == pt::kCheilionRight || i == pt::kCheilionLeft;
    const bool useOthers = !jaw && !mouthCorner && !primFit && !primNear;
    for (std::size_t v = 0; v < nv && useOthers; ++v) {
      if (static_cast<int>(v) == primary || !hits[v][i].valid) continue;
      const calib::DeviceModel& cam = rig.cameras[static_cast<std::size_t>(cams[v])];
      if (primHit) {
        // Visible in this view: nothing between the camera and the primary hit, and the surface faces it.
        // (After a primary hole fit there is no primary surface to test: the robust combination below decides.)
        const Eigen::Vector3d c = calib::deviceCentre(cam);
        const Eigen::Vector3d toHit = prim.point - c;
        const double dist = toHit.norm();
        const auto blocker = tree.firstHit(c, toHit / dist, 0, dist - params.visibilityTolMm);
        if (blocker.face >= 0) continue;
        if (tree.faceNormal(prim.face).dot(-toHit / dist) < cosMax) continue;
      }
      const ViewHit& h = hits[v][i];
      pts.push_back(h.point);
      w.push_back(h.cosAngle * h.cosAngle);
      names.push_back(detections[v].camera);
      silhouette.push_back(h.silhouette);
    }

    bool grazingOnly = false;
    if (pts.empty() && useOthers) {
      // Only silhouette (grazing) hits: the primary view's, else the most squarely seen one. (A grazing primary hit
      // is already in pts, so this is about the other views: never for the jaw.)
      int best = -1;
      for (std::size_t v = 0; v < nv; ++v) {
        if (!hits[v][i].grazing) continue;
        if (static_cast<int>(v) == primary) {
          best = primary;
          break;
        }
        if (best < 0 || hits[v][i].cosAngle > hits[static_cast<std::size_t>(best)][i].cosAngle)
          best = static_cast<int>(v);
      }
      if (best >= 0) {
        const ViewHit& h = hits[static_cast<std::size_t>(best)][i];
        pts.push_back(h.point);
        w.push_back(h.cosAngle * h.cosAngle);
        names.push_back(detections[static_cast<std::size_t>(best)].camera);
        silhouette.push_back(true);
        grazingOnly = true;
      }
    }

    if (pts.empty() && !params.holeFallback) {
      lm = Landmark{};
      lm.flags = {"not-found"};
      continue;
    }
    if (pts.empty()) {
      // 4. no view reaches the surface: local surface fit around the primary ray (or any view's ray).
      std::size_t rv = static_cast<std::size_t>(primary);
      if (!hasRay[rv][i]) {
        for (std::size_t v = 0; v < nv; ++v) {
          if (hasRay[v][i]) rv = v;
        }
      }
      if (hasRay[rv][i]) {
        // Depth hint: the median ray depth of the nearest (in the image) points this view did hit.
        const double hint = depthHint(rv, i, false);
        Landmark fit = castOntoMesh(tree, rays[rv][i], hint, params);
        if (fit.source == Source::Detected) fit.source = Source::Estimated;  // cannot happen: no facing hit above
        lm = fit;
        if (lm.source != Source::Missing) {
          lm.views = {detections[rv].camera};
          lm.confidence = std::min(lm.confidence, 0.4);
          addFlag(lm, "hole-fallback");
          onHole.push_back(i);
          if (lm.hasFlag("beyond-scan")) beyondScan.push_back(i);
          continue;
        }
      }
      lm = Landmark{};
      lm.flags = {"not-found"};
      missing.push_back(i);
      continue;
    }

    // 3. robust combination.
    // Soft robust weights around a robust centre (continuous in the inputs, so a slightly different mesh gives a
    // slightly different point, not a jump): w·exp(-½(d/σ)²), σ = outlierMm/3; views beyond outlierMm are listed
    // as dropped. Two views: the centre is the better-weighted one's hit.
    std::vector<bool> keep(pts.size(), true);
    bool dropped = false;
    Eigen::Vector3d ref = pts[0];
    if (primHit || primFit || primNear) {
      ref = pts[0];
    } else if (pts.size() == 2) {
      ref = w[0] >= w[1] ? pts[0] : pts[1];
    } else if (pts.size() > 2) {
      ref = geometricMedian(pts, w);
    }
    // σ = outlierMm/3: a view at the drop threshold weighs exp(-4.5) ≈ 1 % of one at the centre, so a view that
    // enters or leaves (its visibility test, the threshold) moves the point by ~1 % of its distance, not a jump. (With
    // σ = outlierMm/2 a side view's mouth corner 2.4-3.2 mm from the centre camera's weighed 15 %: Fran's right mouth
    // corner jumped 0.6 mm between noise seeds with the right camera's occlusion test, mouth width SD 0.32 mm; now
    // 0.14 mm.)
    const double sigma = params.outlierMm / 3.0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double ws = 0;
    int used = 0;
    bool anySilhouette = false;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const double dk = (pts[k] - ref).norm();
      if (dk > params.outlierMm) {
        keep[k] = false;
        dropped = true;
      }
      const double wk = w[k] * std::exp(-0.5 * (dk / sigma) * (dk / sigma));
      sum += wk * pts[k];
      ws += wk;
      if (!keep[k]) continue;
      ++used;
      lm.views.push_back(names[k]);
      anySilhouette = anySilhouette || silhouette[k];
    }
    const Eigen::Vector3d centre = ws > 0 ? Eigen::Vector3d(sum / ws) : ref;
    lm.rigMm = used > 1 ? tree.closest(centre).point : centre;
    lm.source = Source::Detected;
    double conf = used >= 2 ? 0.9 : 0.75;
    if (prim.grazing) {
      addFlag(lm, "grazing");
      conf *= 0.6;
    }
    if (!primHit) {
      addFlag(lm, "missed-in-" + primaryName);
      conf *= 0.8;
    }
    if (primNear) addFlag(lm, "near-miss");
    if (primFit) {
      addFlag(lm, "hole-fallback");
      conf = std::min(conf, fitConfidence);
      if (fitBeyond) {
        addFlag(lm, "beyond-scan");
        beyondScan.push_back(i);
      }
      if (used == 1) lm.source = Source::Estimated;  // the surface fit alone, no view's surface point
      onHole.push_back(i);
    }
    if (dropped) {
      addFlag(lm, "views-disagree");
      conf *= 0.8;
      if (!jaw) disagree.push_back(i);
    }
    if (anySilhouette) {
      addFlag(lm, "silhouette");
      conf *= 0.6;
    }
    if (jaw) conf *= 0.7;
    if (grazingOnly) {
      addFlag(lm, "grazing");
      conf = std::min(conf, 0.3);
    }
    if (used == 1) addFlag(lm, "single-view");
    lm.confidence = conf;
    if (towardContour > 0) lm.rigMm = (1.0 - towardContour) * lm.rigMm + towardContour * contour;
  }

  // 5. the jaw-contour points nothing above placed: on their rays at their contour neighbours' depth.
  const std::vector<int> interpolated = interpolateJawGaps(
      set, rays[static_cast<std::size_t>(primary)], hasRay[static_cast<std::size_t>(primary)], primaryName, missing);
  if (!interpolated.empty()) {
    set.warnings.push_back({"jaw-interpolated", "landmarks " + joinIndices(interpolated) +
                                                    ": no surface near their rays (past the scan's edge); placed on "
                                                    "the ray at the depth of their neighbours on the jaw contour "
                                                    "(low confidence)"});
  }

  if (!beyondScan.empty()) {
    std::sort(beyondScan.begin(), beyondScan.end());
    set.warnings.push_back({"beyond-scan", "landmarks " + joinIndices(beyondScan) +
                                               ": their surface fit lies more than " +
                                               oneDecimal(0.5 * (params.holeFitNearMm + params.holeFitFarMm)) +
                                               " mm from the scan's surface (the scan does not reach there): "
                                               "confidence 0.3 or less"});
  }
  if (!onHole.empty()) {
    set.warnings.push_back({"point-on-hole", "landmarks " + joinIndices(onHole) +
                                                 ": no camera ray met the surface squarely (a hole in the mesh, or "
                                                 "a grazing silhouette): placed by a local surface fit (low "
                                                 "confidence)"});
  }
  // Some disagreement is normal (dlib places brows and closed lids a few mm apart from 35° apart); most of the inner
  // points disagreeing means a calibration or detection problem.
  if (disagree.size() * 2 > static_cast<std::size_t>(kDetectedCount - 17)) {
    set.warnings.push_back({"views-disagree", "landmarks " + joinIndices(disagree) +
                                                  ": a camera view disagreed by more than " + mm(params.outlierMm) +
                                                  " mm and was dropped"});
  }
  if (!missing.empty()) {
    set.warnings.push_back({"points-missing", "landmarks " + joinIndices(missing) + " were not found on the mesh"});
  }
  return set;
}

}  // namespace facebooth::landmarks
