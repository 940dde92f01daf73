// The extra points 68-73 from the scan's geometry and colour (see extra_points.hpp and README "Extra points").
#include "facebooth/landmarks/extra_points.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace facebooth::landmarks {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// The midline points whose median x is the face's midline (hairline centre, submental).
constexpr std::array<int, 10> kMidline{27, 28, 29, 30, 33, 51, 57, 62, 66, 8};
// The cheek region's corners (right, left): lower lid, outer eye corner, mouth corner, alar base.
constexpr std::array<std::array<int, 5>, 2> kMalarPoints{{{40, 41, 36, 48, 31}, {47, 46, 45, 54, 35}}};

// The scan seen in the face frame: ray casts, closest points and colours, all in face coordinates (mm).
class FaceView {
 public:
  FaceView(const Mesh& mesh, const measure::ClosestPointQuery& tree, const FaceFrame& frame)
      : mesh_(mesh), tree_(tree), frame_(frame) {}

  struct Sample {
    bool hit = false;
    Vector3d p = Vector3d::Constant(kNaN);  // face frame (mm)
    int face = -1;
    Vector3d barycentric = Vector3d::Zero();
  };

  // First surface hit of origin + t·dir, 0 < t < tMax (face frame; dir unit length).
  Sample cast(const Vector3d& origin, const Vector3d& dir, double tMax) const {
    const auto h = tree_.firstHit(frame_.toRig(origin), frame_.R.transpose() * dir, 0.0, tMax);
    Sample s;
    if (h.face < 0) return s;
    s.hit = true;
    s.p = frame_.toFace(h.point);
    s.face = h.face;
    s.barycentric = h.barycentric;
    return s;
  }
  Sample closest(const Vector3d& pFace) const {
    const auto h = tree_.closest(frame_.toRig(pFace));
    Sample s;
    if (h.face < 0) return s;
    s.hit = true;
    s.p = frame_.toFace(h.point);
    s.face = h.face;
    s.barycentric = h.barycentric;
    return s;
  }

  bool hasColour() const { return (mesh_.hasUV() && mesh_.hasTexture()) || mesh_.hasColors(); }

  // RGB 0..255 at a surface sample (bilinear in the texture, else barycentric vertex colours).
  std::optional<Vector3d> colour(const Sample& s) const {
    if (!s.hit || s.face < 0 || s.face >= mesh_.F.rows()) return std::nullopt;
    if (mesh_.hasUV() && mesh_.hasTexture() && mesh_.texture.type() == CV_8UC3) {
      Vector2d uv = Vector2d::Zero();
      for (int k = 0; k < 3; ++k) uv += s.barycentric[k] * mesh_.TC.row(mesh_.FTC(s.face, k)).transpose();
      const cv::Mat& tex = mesh_.texture;
      const double x = std::clamp(uv.x() * tex.cols - 0.5, 0.0, tex.cols - 1.0);
      const double y = std::clamp((1.0 - uv.y()) * tex.rows - 0.5, 0.0, tex.rows - 1.0);
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      const int x1 = std::min(x0 + 1, tex.cols - 1), y1 = std::min(y0 + 1, tex.rows - 1);
      const double fx = x - x0, fy = y - y0;
      Vector3d c = Vector3d::Zero();
      const auto px = [&](int yy, int xx) {
        const auto& v = tex.at<cv::Vec3b>(yy, xx);
        return Vector3d(v[0], v[1], v[2]);
      };
      c = (1 - fy) * ((1 - fx) * px(y0, x0) + fx * px(y0, x1)) + fy * ((1 - fx) * px(y1, x0) + fx * px(y1, x1));
      return c;
    }
    if (mesh_.hasColors()) {
      Vector3d c = Vector3d::Zero();
      for (int k = 0; k < 3; ++k) c += s.barycentric[k] * mesh_.C.row(mesh_.F(s.face, k)).transpose().cast<double>();
      return c;
    }
    return std::nullopt;
  }

  // Unit direction from a face-frame point toward the centre camera (the rig origin), in the face frame: the booth
  // lights the face from beside its cameras, so this is the shading direction as well.
  Vector3d towardCamera(const Vector3d& pFace) const {
    const Vector3d pr = frame_.toRig(pFace);
    const double n = pr.norm();
    if (n <= 0) return Vector3d::UnitZ();
    return frame_.directionToFace(-pr / n);
  }

 private:
  const Mesh& mesh_;
  const measure::ClosestPointQuery& tree_;
  const FaceFrame& frame_;
};

// A surface profile in a plane: ray hits ordered along the sweep, with arc length and outward normals in the plane.
struct ProfilePoint {
  FaceView::Sample s;
  double arc = kNaN;                      // mm from the first hit along the chain of hits
  Vector3d normal = Vector3d::Constant(kNaN);  // outward (toward the air side), unit, in the profile plane
  bool breakBefore = false;  // this hit is on another surface than the hit before it (see sweepProfile)
  double theta = kNaN;       // the sample's ray angle in its sweep (sweepProfile)
};

// One ray of a sweep in the plane spanned by unit vectors a and b (orthogonal): direction cos θ·a + sin θ·b;
// fromOutside: cast from radius `reach` toward the centre (the first hit is the outermost surface, for a centre
// inside the head); else cast from the centre outward (a centre in the air).
FaceView::Sample castInPlane(const FaceView& view, const Vector3d& centre, const Vector3d& a, const Vector3d& b,
                             double theta, double reach, bool fromOutside) {
  const Vector3d dir = std::cos(theta) * a + std::sin(theta) * b;
  return fromOutside ? view.cast(centre + reach * dir, -dir, reach) : view.cast(centre, dir, reach);
}

// Where the surface ends between a sweep's hit at angle lo (point last) and its next ray, at angle hi, which missed:
// 10 halvings of the angle, each hit taken while it lies within two sample steps of the last one taken and below yMax
// (not a jump onto another surface). The last hit taken.
Vector3d sweepEnd(const FaceView& view, const Vector3d& centre, const Vector3d& a, const Vector3d& b, double lo,
                  double hi, Vector3d last, double reach, bool fromOutside,
                  double yMax = std::numeric_limits<double>::infinity()) {
  const double stepMm = (last - centre).norm() * (hi - lo);
  for (int k = 0; k < 10; ++k) {
    const double mid = 0.5 * (lo + hi);
    const auto q = castInPlane(view, centre, a, b, mid, reach, fromOutside);
    if (q.hit && (q.p - last).norm() < 2.0 * stepMm && q.p.y() < yMax) {
      lo = mid;
      last = q.p;
    } else {
      hi = mid;
    }
  }
  return last;
}

// Rays of castInPlane for θ in [theta0, theta1], at most dTheta apart.
std::vector<ProfilePoint> sweepProfile(const FaceView& view, const Vector3d& centre, const Vector3d& a,
                                       const Vector3d& b, double theta0, double theta1, double dTheta, double reach,
                                       bool fromOutside, double normalSpan) {
  std::vector<ProfilePoint> out;
  const int n = std::max(2, static_cast<int>(std::ceil((theta1 - theta0) / dTheta)) + 1);
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ProfilePoint pp;
    pp.theta = theta0 + (theta1 - theta0) * i / (n - 1);
    pp.s = castInPlane(view, centre, a, b, pp.theta, reach, fromOutside);
    out.push_back(pp);
  }
  // Arc length along consecutive hits (a gap adds the chord: a hole is still distance along the surface).
  double arc = 0;
  const ProfilePoint* prev = nullptr;
  for (auto& pp : out) {
    if (!pp.s.hit) continue;
    if (prev) arc += (pp.s.p - prev->s.p).norm();
    pp.arc = arc;
    prev = &pp;
  }
  // Breaks: a step to another surface — a fragment in front of the forehead where hair begins, a fold at the
  // scan's edge — is a chord more than 3× the profile's median one per ray step that turns more than 45° from the
  // step before it (a surface seen grazing has long chords too, but they continue its tangent). Per ray step: a
  // chord across a hole of the scan spans the hole's missed rays too, and a two-ray hole on the forehead's own
  // surface is no step to another (fran360's right hairline profile: a break or none with the noise seed).
  {
    std::vector<double> chords;
    std::ptrdiff_t i0 = -1;
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (!out[i].s.hit) continue;
      if (i0 >= 0)
        chords.push_back((out[i].s.p - out[static_cast<std::size_t>(i0)].s.p).norm() /
                         static_cast<double>(static_cast<std::ptrdiff_t>(i) - i0));
      i0 = static_cast<std::ptrdiff_t>(i);
    }
    if (chords.size() >= 3) {
      std::nth_element(chords.begin(), chords.begin() + static_cast<std::ptrdiff_t>(chords.size() / 2), chords.end());
      const double median = chords[chords.size() / 2];
      std::ptrdiff_t i1 = -1, i2 = -1;  // the last two hits
      for (std::size_t i = 0; i < out.size(); ++i) {
        if (!out[i].s.hit) continue;
        if (i1 >= 0 && i2 >= 0) {
          const ProfilePoint &p1 = out[static_cast<std::size_t>(i1)], &p2 = out[static_cast<std::size_t>(i2)];
          const Vector3d step = out[i].s.p - p1.s.p, before = p1.s.p - p2.s.p;
          const double rays = static_cast<double>(static_cast<std::ptrdiff_t>(i) - i1);
          if (step.norm() > 3.0 * median * rays && before.norm() > 0 &&
              step.dot(before) < std::cos(kPi / 4) * step.norm() * before.norm())
            out[i].breakBefore = true;
        }
        i2 = i1;
        i1 = static_cast<std::ptrdiff_t>(i);
      }
    }
  }
  // Normals from the chord over ±normalSpan of arc, not across a break, turned to the air side.
  const Vector3d planeNormal = a.cross(b).normalized();
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!out[i].s.hit) continue;
    std::size_t lo = i, hi = i;
    for (std::size_t j = i; j-- > 0;) {
      if (!out[j].s.hit) continue;
      if (out[lo].breakBefore || out[i].arc - out[j].arc > normalSpan) break;
      lo = j;
    }
    for (std::size_t j = i + 1; j < out.size(); ++j) {
      if (!out[j].s.hit) continue;
      if (out[j].breakBefore || out[j].arc - out[i].arc > normalSpan) break;
      hi = j;
    }
    if (lo == hi) continue;
    const Vector3d tangent = out[hi].s.p - out[lo].s.p;
    Vector3d nrm = planeNormal.cross(tangent);
    if (nrm.norm() <= 0) continue;
    nrm.normalize();
    const Vector3d toAir = fromOutside ? Vector3d(out[i].s.p - centre) : Vector3d(centre - out[i].s.p);
    if (nrm.dot(toAir) < 0) nrm = -nrm;
    out[i].normal = nrm;
  }
  return out;
}

// Robust skin colour statistics in (r, g, log brightness); brightness is divided by the shading cosine.
struct SkinModel {
  std::array<double, 3> centre{};
  std::array<double, 3> spread{};
  bool valid = false;

  static std::array<double, 3> feature(const Vector3d& rgb, double shading) {
    const double sum = rgb.sum() + 3.0;  // +1 per channel: black stays finite
    return {(rgb.x() + 1.0) / sum, (rgb.y() + 1.0) / sum, std::log(sum / 3.0) - std::log(std::max(shading, 0.3))};
  }
  double distance(const std::array<double, 3>& f) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) s += std::pow((f[k] - centre[k]) / spread[k], 2);
    return std::sqrt(s);
  }
};

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

SkinModel learnSkin(const std::vector<std::array<double, 3>>& samples) {
  SkinModel m;
  if (samples.size() < 20) return m;
  // Floors: camera noise and the texture's 8-bit steps (chromaticity); brightness: the shading the cosine does not
  // explain (light not exactly at the camera, a forehead turning away) — a factor of ~1.16 counts one spread.
  constexpr std::array<double, 3> kFloor{0.006, 0.006, 0.15};
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v;
    v.reserve(samples.size());
    for (const auto& s : samples) v.push_back(s[static_cast<std::size_t>(k)]);
    const double med = median(v);
    for (auto& x : v) x = std::abs(x - med);
    m.centre[static_cast<std::size_t>(k)] = med;
    m.spread[static_cast<std::size_t>(k)] = std::max(1.4826 * median(v), kFloor[static_cast<std::size_t>(k)]);
  }
  m.valid = true;
  return m;
}

struct Estimate {
  Vector3d p = Vector3d::Constant(kNaN);  // face frame, on the mesh
  double confidence = 0;
  std::vector<std::string> flags;
};

class Estimator {
 public:
  Estimator(const Mesh& mesh, const measure::ClosestPointQuery& tree, const LandmarkSet& set,
            const ExtraPointParams& params, const calib::Rig* rig)
      : view_(mesh, tree, set.frame), set_(set), params_(params), rig_(rig) {
    d_ = interOcularDistance(set);
    eyeMid_ = 0.5 * (eyeCentre(36) + eyeCentre(42));
    // Only usable points enter: a point missing here makes only the estimates that need it missing (NaN below).
    std::vector<double> xs;
    for (const int i : kMidline)
      if (usable(i)) xs.push_back(P(i).x());
    xMid_ = median(xs);
    browMid_ = 0.5 * (P(21) + P(22));
    double zMax = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < kDetectedCount; ++i)
      if (usable(i)) zMax = std::max(zMax, P(i).z());
    zFront_ = zMax + d_;
    step_ = params.profileStep * d_;
  }

  Vector3d P(int i) const { return set_.faceMm(i); }
  bool usable(int i) const { return set_[i].usable() && set_[i].rigMm.allFinite(); }
  double d() const { return d_; }
  bool hasMidline() const { return std::isfinite(xMid_); }

  // ---- hairline --------------------------------------------------------------------------------------------
  struct HairProfile {
    std::vector<ProfilePoint> pts;
    std::size_t start = 0;  // first sample at or above the brow point
    // Profiles in the parallel planes hairPatchHalfWidth/2 and hairPatchHalfWidth d to either side, with the same
    // rays' angles: sample i of each lies at about the height of pts[i] (the hairline's strand test).
    std::vector<std::vector<ProfilePoint>> beside;
    // The sweep of pts (castInPlane from outside; each sample keeps its angle), for rays between its samples.
    Vector3d centre = Vector3d::Zero(), a = Vector3d::UnitY(), b = Vector3d::UnitZ();
    double reach = 0;
  };

  HairProfile hairProfile(double x, const Vector3d& browPoint) const {
    // Centre ≈ the skull's centre seen in this vertical plane: 1.4 d behind and 0.3 d above the brows.
    const Vector3d c(x, browMid_.y() + 0.3 * d_, browMid_.z() - 1.4 * d_);
    Vector3d a = Vector3d(x, browPoint.y(), browPoint.z()) - c;
    a.x() = 0;
    a.normalize();
    Vector3d b = Vector3d::UnitX().cross(a);  // in the plane, pointing up
    if (b.y() < 0) b = -b;
    // From 0.3 d below the brow point up over the crown to 30° behind the vertical.
    const double radius = (Vector3d(x, browPoint.y(), browPoint.z()) - c).norm();
    const double theta0 = -0.3 * d_ / radius;
    const double elevA = std::atan2(a.y(), a.z());  // a's elevation above +z
    const double theta1 = kPi / 2 - elevA + 30.0 * kPi / 180;
    HairProfile hp;
    hp.centre = c;
    hp.a = a;
    hp.b = b;
    hp.reach = 4.0 * d_;
    const auto sweep = [&](double dx) {
      return sweepProfile(view_, c + dx * Vector3d::UnitX(), a, b, theta0, theta1, step_ / (radius * 1.2), hp.reach,
                          true, 0.06 * d_);
    };
    hp.pts = sweep(0.0);
    // Only the texture search reads them (the strand test), and it needs colour.
    const double w = params_.hairPatchHalfWidth * d_;
    if (w > 0 && view_.hasColour())
      for (const double dx : {-w, -0.5 * w, 0.5 * w, w}) hp.beside.push_back(sweep(dx));
    // The brow point's sample: the first at θ ≥ 0.
    hp.start = 0;
    while (hp.start + 1 < hp.pts.size() && hp.pts[hp.start].theta < 0) ++hp.start;
    return hp;
  }

  void addSkinSamples(const HairProfile& hp, std::vector<std::array<double, 3>>& out) const {
    // The lower forehead: 0.05..0.3 d of surface above the brow point (below any but the lowest hairlines).
    if (hp.start >= hp.pts.size()) return;
    double a0 = kNaN;
    for (std::size_t i = hp.start; i < hp.pts.size(); ++i) {
      const auto& pp = hp.pts[i];
      if (!pp.s.hit) continue;
      if (std::isnan(a0)) a0 = pp.arc;
      const double s = pp.arc - a0;
      if (s > 0.3 * d_) break;
      if (s < 0.05 * d_) continue;
      if (auto c = view_.colour(pp.s)) out.push_back(SkinModel::feature(*c, shading(pp)));
    }
  }

  void addCheekSamples(std::vector<std::array<double, 3>>& out) const {
    for (const int sx : {-1, 1}) {
      if (!std::all_of(kMalarPoints[sx < 0 ? 0 : 1].begin(), kMalarPoints[sx < 0 ? 0 : 1].end(),
                       [&](int i) { return usable(i); }))
        continue;  // that cheek's region is undefined: the skin is learnt from the other cheek and the forehead
      const Region r = malarRegion(sx);
      for (double y = r.y0; y <= r.y1; y += step_) {
        for (double u = r.u0; u <= r.u1; u += step_) {
          if (!r.contains(u, y)) continue;
          const auto s = view_.cast(Vector3d(sx * u, y, zFront_), -Vector3d::UnitZ(), 3.0 * d_);
          if (!s.hit) continue;
          ProfilePoint pp;
          pp.s = s;
          pp.normal = Vector3d::UnitZ();
          if (auto c = view_.colour(s)) out.push_back(SkinModel::feature(*c, shading(pp)));
        }
      }
    }
  }

  double shading(const ProfilePoint& pp) const {
    if (!pp.normal.allFinite()) return 1.0;
    return std::max(0.0, pp.normal.dot(view_.towardCamera(pp.s.p)));
  }

  // Elevation (degrees) of an outward normal above the face's forward direction, in its vertical plane.
  static double elevationDeg(const Vector3d& n) { return std::atan2(n.y(), n.z()) * 180.0 / kPi; }

  Estimate hairline(const HairProfile& hp, const SkinModel& skin, bool colourAvailable) const {
    Estimate e;
    const auto& pts = hp.pts;
    // The search starts hairSearchStart d of surface above the brow (the brow's own hair skipped).
    double arcStart = kNaN;
    std::size_t first = pts.size();
    for (std::size_t i = hp.start; i < pts.size(); ++i) {
      if (!pts[i].s.hit) continue;
      if (std::isnan(arcStart)) arcStart = pts[i].arc;
      if (pts[i].arc - arcStart >= params_.hairSearchStart * d_) {
        first = i;
        break;
      }
    }
    if (first == pts.size()) {
      e.flags = {"profile-truncated", "proportions"};
      return fallbackHairline(hp, e, 0.1);
    }
    // The texture search does not stop at the forehead's turn (the proportional fallback does): it goes on to the
    // crown (a receding hairline lies past the forehead's turn), but stops at the vertex (normal straight up) — the
    // profile's end.
    bool truncated = false;
    if (colourAvailable && skin.valid) {
      // 1 = not skin, 0 = skin, -1 = unknown (no hit / no colour / seen grazing by the centre camera).
      const auto classify = [&](const std::vector<ProfilePoint>& prof) {
        std::vector<int> out(prof.size(), -1);
        for (std::size_t i = first; i < prof.size(); ++i) {
          if (!prof[i].s.hit) continue;
          if (prof[i].normal.allFinite() && elevationDeg(prof[i].normal) > 90.0) break;
          if (shading(prof[i]) < params_.minColourViewCos) continue;
          if (auto c = view_.colour(prof[i].s))
            out[i] = skin.distance(SkinModel::feature(*c, shading(prof[i]))) > params_.skinThreshold ? 1 : 0;
        }
        return out;
      };
      const std::vector<int> cls = classify(pts);
      std::vector<std::vector<int>> clsBeside;
      for (const auto& prof : hp.beside) clsBeside.push_back(classify(prof));
      const double run = params_.hairRun * d_;
      for (std::size_t i = first; i < pts.size(); ++i) {
        if (cls[i] != 1) continue;
        int hair = 0, known = 0, hits = 0;
        double reach = pts[i].arc;
        std::size_t aboveEnd = i + 1;  // samples [i, aboveEnd) are the run above
        for (std::size_t j = i; j < pts.size(); ++j) {
          if (!pts[j].s.hit) continue;
          if (pts[j].arc - pts[i].arc > run) break;
          reach = pts[j].arc;
          aboveEnd = j + 1;
          ++hits;
          if (cls[j] < 0) continue;
          ++known;
          hair += cls[j];
        }
        int skinBelow = 0, knownBelow = 0;
        for (std::size_t j = i; j-- > first;) {
          if (!pts[j].s.hit) continue;
          if (pts[i].arc - pts[j].arc > run) break;
          if (cls[j] < 0) continue;
          ++knownBelow;
          skinBelow += 1 - cls[j];
        }
        // The run must be long enough and mostly judged (not seen grazing or without colour): a few dark samples
        // among unknown ones are no hair.
        const bool longEnough = reach - pts[i].arc >= 0.8 * run && known >= params_.hairFraction * hits;
        const double hairFrac = known > 0 ? static_cast<double>(hair) / known : 0;
        const double skinFrac = knownBelow > 0 ? static_cast<double>(skinBelow) / knownBelow : 1.0;
        // The strand test: hair hanging onto the forehead is a strand a few mm wide that passes the run test along
        // its own length on one profile. Beside a true hairline, the same samples (the same rays' angles) of the
        // profiles to one side at least are hair too; beside a slanting one, those on its lower side. So a
        // candidate is a strand when, on both sides, the two profiles' samples of the run above are known and less
        // than hairPatchFraction not skin. (A side with no known sample cannot tell: off the scan, seen grazing.)
        bool strand = false;
        if (hp.beside.size() == 4) {
          strand = true;
          for (const std::size_t side : {0u, 2u}) {
            int sHair = 0, sKnown = 0;
            for (std::size_t k = side; k < side + 2; ++k)
              for (std::size_t j = i; j < aboveEnd; ++j) {
                if (clsBeside[k][j] < 0) continue;
                ++sKnown;
                sHair += clsBeside[k][j];
              }
            if (sKnown == 0 || sHair >= params_.hairPatchFraction * sKnown) strand = false;
          }
        }
        if (longEnough && !strand && hairFrac >= params_.hairFraction && skinFrac >= params_.hairFraction) {
          e.p = pts[i].s.p;
          e.flags = {"texture-boundary"};
          // Confidence: how clean the boundary is, times how plausible its height is (upper third vs middle one).
          const double h = e.p.y() - browMid_.y(), hp3 = middleThird();
          const double q = hp3 > 0 ? h / hp3 : 1.0;
          double plaus = 1.0;
          if (q < 0.6) plaus = std::max(0.2, q / 0.6);
          if (q > 1.6) plaus = std::max(0.2, 1.6 / q);
          if (plaus < 1.0) e.flags.push_back("implausible-height");
          e.confidence = std::clamp(0.95 * hairFrac * skinFrac * plaus, 0.0, 1.0);
          return e;
        }
      }
      // Was the profile complete up to the crown? A gap of missing hits or an end of the surface means we cannot
      // tell a bald head from a scan cut off at the hair.
      double lastArc = kNaN;
      std::size_t lastHit = first;
      for (std::size_t i = first; i < pts.size(); ++i) {
        if (!pts[i].s.hit) continue;
        if (!std::isnan(lastArc) && pts[i].arc - lastArc > 0.15 * d_) truncated = true;
        lastArc = pts[i].arc;
        lastHit = i;
      }
      const bool gaps = truncated;
      const bool ends =
          lastHit + 3 < pts.size() && !(pts[lastHit].normal.allFinite() && elevationDeg(pts[lastHit].normal) > 80);
      truncated = truncated || ends;
      if (ends && !gaps) {
        // The surface ends above skin: dark hair returns too little pattern contrast to be measured, so a scan's
        // forehead often stops at the hairline. Taken when the edge lies at a plausible height and the 0.12 d of
        // surface below it is skin.
        const double q = middleThird() > 0 ? (pts[lastHit].s.p.y() - browMid_.y()) / middleThird() : 0;
        int skinBelow = 0, knownBelow = 0;
        for (std::size_t j = lastHit + 1; j-- > first;) {
          if (!pts[j].s.hit) continue;
          if (pts[lastHit].arc - pts[j].arc > params_.hairRun * d_) break;
          if (cls[j] < 0) continue;
          ++knownBelow;
          skinBelow += 1 - cls[j];
        }
        // ... and while the surface still faces the cameras: a bald scalp's scan ends where it turns away from them.
        const bool facing =
            pts[lastHit].normal.allFinite() && elevationDeg(pts[lastHit].normal) < params_.foreheadTurnDeg;
        // ... and where the scan could have gone on: the surface 0.1 d beyond the edge, along the profile's last
        // step, still inside the booth's field of view. A forehead cut by the cameras' or the projector's frame ends
        // above skin too (the ICT head's scan, 22 px below the centre camera's top edge).
        bool framed = false;
        std::size_t before = lastHit;  // the hit before the last one
        for (std::size_t j = first; j < lastHit; ++j)
          if (pts[j].s.hit) before = j;
        if (before != lastHit) {
          const Vector3d step = pts[lastHit].s.p - pts[before].s.p;
          if (step.norm() > 1e-9) framed = outsideFieldOfView(pts[lastHit].s.p + 0.1 * d_ * step.normalized());
        }
        if (facing && !framed && q >= 0.6 && q <= 1.4 && knownBelow > 0 &&
            static_cast<double>(skinBelow) / knownBelow >= params_.hairFraction) {
          const auto end = belowEdge(hp, lastHit, std::numeric_limits<double>::infinity());
          e.p = end ? *end : pts[lastHit].s.p;
          e.flags = {"scan-edge"};
          e.confidence = 0.45;
          return e;
        }
        if (framed) {
          e.flags = {"profile-truncated", "field-of-view", "proportions"};
          return fallbackHairline(hp, e, 0.6);
        }
      }
      e.flags = {truncated ? "profile-truncated" : "no-hair-found", "proportions"};
      return fallbackHairline(hp, e, truncated ? 0.6 : 1.0);
    }
    e.flags = {"no-colour", "proportions"};
    return fallbackHairline(hp, e, 0.8);
  }

  double middleThird() const { return browMid_.y() - P(33).y(); }

  // The height of the scan's edge where profile hp ends (its last hit ib, the end `last` that belowEdge found).
  // A tooth of a scan's ragged edge on this profile's plane is not the hairline (MediaPipe's seed 9: 0.5 mm above
  // the edge beside it over 4 mm of width). The side profiles (hp.beside: the same rays 0.05 and 0.1 d to either
  // side) are read where each ends (a hit followed by a miss within 0.1 d of this end's height, the one nearest in
  // the sweep), and a line fitted through their four ends in x: this end is a tooth when it stands above the line
  // by more than the side ends' own scatter about it (the range of their residuals: a ragged edge's teeth and
  // notches, or an arched edge's curvature, whose crest stays within it), and then the edge's height is the line's.
  // Returns last.y(), or the line's height where the end is such a tooth.
  double edgeHeight(const HairProfile& hp, std::size_t ib, const Vector3d& last, double yMax) const {
    const auto& pts = hp.pts;
    std::vector<Eigen::Vector2d> ends;  // (dx, y)
    for (const auto& side : hp.beside) {
      std::size_t end = side.size();
      const auto gap = [ib](std::size_t j) { return j > ib ? j - ib : ib - j; };
      for (std::size_t j = 0; j + 1 < side.size(); ++j)
        if (side[j].s.hit && !side[j + 1].s.hit && std::abs(side[j].s.p.y() - pts[ib].s.p.y()) <= 0.1 * d_ &&
            (end == side.size() || gap(j) < gap(end)))
          end = j;
      if (end == side.size()) continue;
      const double dx = side[end].s.p.x() - pts[ib].s.p.x();
      ends.emplace_back(dx, sweepEnd(view_, hp.centre + dx * Vector3d::UnitX(), hp.a, hp.b, side[end].theta,
                                     side[end + 1].theta, side[end].s.p, hp.reach, true, yMax)
                                .y());
    }
    const bool bothSides = std::any_of(ends.begin(), ends.end(), [](const auto& e) { return e.x() < 0; }) &&
                           std::any_of(ends.begin(), ends.end(), [](const auto& e) { return e.x() > 0; });
    if (ends.size() == 4 && bothSides) {
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (const auto& e : ends) {
        sx += e.x();
        sy += e.y();
        sxx += e.x() * e.x();
        sxy += e.x() * e.y();
      }
      const double n = static_cast<double>(ends.size());
      const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), at0 = (sy - slope * sx) / n;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& e : ends) {
        lo = std::min(lo, e.y() - at0 - slope * e.x());
        hi = std::max(hi, e.y() - at0 - slope * e.x());
      }
      if (last.y() - at0 > hi - lo) return at0;
    }
    return last.y();
  }

  // Where a hair profile's surface ends, for a last hit ib followed by a missing sample: the end is found between
  // them by halving the ray's angle 10 times (only the same surface continued: within 2 sweep steps of the hit
  // before and below yMax), not at the last sample, which moves in the sweep's ~1.2 mm steps as a noise seed's edge
  // lies a little higher or lower (fran_cut's 68: y 40.88 / 40.76 / 41.68 mm over seeds 7-9, its edge there within
  // 0.1 mm; the forehead's core, bounded by it, 0.1 ml larger on seed 9). The point lies 0.015 d (~1 mm) below that
  // end's height, on the chain of hits: the last millimetre of a scan's edge is its least certain surface (the
  // fringe curls in depth from one noise seed to the next: fran_cut's 70 z -12.3 / -12.8 / -11.6 mm at the end
  // itself). std::nullopt when sample ib + 1 is not a miss.
  std::optional<Vector3d> belowEdge(const HairProfile& hp, std::size_t ib, double yMax) const {
    const auto& pts = hp.pts;
    if (!(hp.reach > 0) || ib + 1 >= pts.size() || !pts[ib].s.hit || pts[ib + 1].s.hit) return std::nullopt;
    const Vector3d last =
        sweepEnd(view_, hp.centre, hp.a, hp.b, pts[ib].theta, pts[ib + 1].theta, pts[ib].s.p, hp.reach, true, yMax);
    const double yAt = edgeHeight(hp, ib, last, yMax) - 0.015 * d_;
    std::vector<Vector3d> chain;  // the hits up to the end; the first link that reaches yAt from below
    for (std::size_t i = hp.start; i <= ib; ++i)
      if (pts[i].s.hit) chain.push_back(pts[i].s.p);
    chain.push_back(last);
    for (std::size_t i = 1; i < chain.size(); ++i) {
      if (chain[i].y() < yAt) continue;
      if (chain[i - 1].y() >= yAt) break;
      const double t = (yAt - chain[i - 1].y()) / (chain[i].y() - chain[i - 1].y());
      return view_.closest(chain[i - 1] + t * (chain[i] - chain[i - 1])).p;
    }
    return last;
  }

  Estimate fallbackHairline(const HairProfile& hp, Estimate e, double confFactor) const {
    // Upper facial third = middle third (brow line to subnasale), but not above the forehead's turn.
    const double target = browMid_.y() + middleThird();
    const auto& pts = hp.pts;
    const ProfilePoint* best = nullptr;
    const ProfilePoint* below = nullptr;  // the hit before `best`
    const ProfilePoint* highest = nullptr;  // the highest hit so far
    std::optional<Vector3d> between;      // the point at the target height between `below` and `best`
    bool broken = false;  // past a step onto another surface: the normals no longer describe the forehead
    bool turned = false;  // stopped at the forehead's turn
    for (std::size_t i = hp.start; i < pts.size(); ++i) {
      if (!pts[i].s.hit) continue;
      broken = broken || pts[i].breakBefore;
      below = best;
      best = &pts[i];
      if (!highest || pts[i].s.p.y() > highest->s.p.y()) highest = &pts[i];
      if (pts[i].s.p.y() >= target) {
        // Between the two samples around the target height (onto the mesh): not the sample grid's ~1.3 mm steps,
        // which would move the point by a step with the brows' noise.
        if (below && below->s.p.y() < target) {
          const double t = (target - below->s.p.y()) / (pts[i].s.p.y() - below->s.p.y());
          between = view_.closest(below->s.p + t * (pts[i].s.p - below->s.p)).p;
        }
        break;
      }
      if (!broken && pts[i].normal.allFinite() && elevationDeg(pts[i].normal) >= params_.foreheadTurnDeg) {
        e.flags.push_back("forehead-turn");
        turned = true;
        break;
      }
    }
    // The profile ends below the target (a scan cut off under the hairline, e.g. fran_cut's forehead): the point is
    // where the surface ends in the profile's plane (belowEdge), not the last sample.
    if (best && !between && !broken && !turned && best->s.p.y() < target) {
      between = belowEdge(hp, static_cast<std::size_t>(best - pts.data()), target);
      if (between) e.flags.push_back("edge-refined");
    }
    if (!best) {
      // No profile at all: the proportional point projected onto the mesh.
      const Vector3d guess(hp.pts.empty() ? xMid_ : xMid_, target, browMid_.z() - 0.1 * d_);
      const auto s = view_.closest(guess);
      e.p = s.p;
      confFactor *= 0.4;
    } else if (between || turned || best->s.p.y() >= target) {
      e.p = between ? *between : best->s.p;
    } else {
      // The profile ends below the target and its end is not refined (past a step onto another surface: hair
      // standing off the forehead in layers): its highest hit, the nearest the scan comes to the target's height.
      // The last hit is whichever fragment the sweep met last (fran360's 68: 1.5 mm deeper on one seed of five).
      e.p = highest->s.p;
    }
    e.confidence = std::clamp(params_.proportionConfidence * confFactor, 0.0, 1.0);
    return e;
  }

  // ---- earlobes --------------------------------------------------------------------------------------------
  Estimate earlobe(int sx) const {
    Estimate e;
    // The window is anchored on the eye (outer corner K, eye centre E), not only on jaw point 0/16: lifted from the
    // 2D contour, the jaw point lies where the centre camera's silhouette ray meets the cheek, often well in front of
    // the ear (38 mm on the ICT scan). The ear's lobe lies 0.4..2.2 d behind the outer eye corner, 0.5..1.8 d below
    // the eye centre and at least 0.3 d lateral to the corner.
    const Vector3d J = P(sx < 0 ? 0 : 16);
    const Vector3d K = P(sx < 0 ? 36 : 45);
    const Vector3d E = sx < 0 ? eyeCentre(36) : eyeCentre(42);
    const double uJ = sx * J.x(), uK = sx * K.x();
    const double yTop = E.y() - 0.2 * d_, yBottom = E.y() - 1.8 * d_, yHighest = E.y() - 0.5 * d_;
    const double zBack = K.z() - 2.2 * d_, zFront = K.z() - 0.4 * d_;
    const double uMin = uK + 0.3 * d_;
    const int rows = static_cast<int>((yTop - yBottom) / step_) + 1;
    const int cols = static_cast<int>((zFront - zBack) / step_) + 1;
    std::vector<double> L(static_cast<std::size_t>(rows * cols), kNaN);  // lateral coordinate of the hit (mm)
    std::vector<Vector3d> hitP(L.size());
    const double uStart = std::max(uJ, uK + 0.5 * d_) + 1.5 * d_;
    const double x0 = sx * uStart;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const Vector3d o(x0, yTop - r * step_, zBack + c * step_);
        const auto s = view_.cast(o, Vector3d(-sx, 0, 0), uStart);
        if (!s.hit) continue;
        L[static_cast<std::size_t>(r * cols + c)] = sx * s.p.x();
        hitP[static_cast<std::size_t>(r * cols + c)] = s.p;
      }
    }
    // Per column: the lowest downward step of >= earJump with surface behind (a hit within earBackdrop below), on
    // a lobe about as lateral as the jaw point or more.
    const double jump = params_.earJump * d_;
    const int below = static_cast<int>(params_.earBackdrop * d_ / step_);
    std::vector<int> edgeRow(static_cast<std::size_t>(cols), -1);
    std::vector<double> edgeJump(static_cast<std::size_t>(cols), 0);
    for (int c = 0; c < cols; ++c) {
      for (int r = 0; r + 1 < rows; ++r) {
        const double l0 = L[static_cast<std::size_t>(r * cols + c)];
        if (std::isnan(l0) || l0 < uMin || yTop - r * step_ > yHighest) continue;
        double l1 = kNaN;
        for (int k = 1; k <= below && r + k < rows; ++k) {
          l1 = L[static_cast<std::size_t>((r + k) * cols + c)];
          if (!std::isnan(l1)) {
            if (k > 1 && l0 - l1 < jump) l1 = kNaN;  // a hole followed by more of the same surface: no edge
            break;
          }
        }
        if (std::isnan(l1) || l0 - l1 < jump) continue;
        edgeRow[static_cast<std::size_t>(c)] = r;  // keep the lowest
        edgeJump[static_cast<std::size_t>(c)] = l0 - l1;
      }
    }
    // The lowest edge supported by a neighbouring column's edge within 0.06 d of height.
    int bestC = -1, bestR = -1;
    const int tol = std::max(1, static_cast<int>(0.06 * d_ / step_));
    for (int c = 0; c < cols; ++c) {
      const int r = edgeRow[static_cast<std::size_t>(c)];
      if (r < 0) continue;
      int support = 0;
      for (const int nc : {c - 1, c + 1}) {
        if (nc < 0 || nc >= cols) continue;
        const int nr = edgeRow[static_cast<std::size_t>(nc)];
        if (nr >= 0 && std::abs(nr - r) <= tol) ++support;
      }
      if (support == 0) continue;
      if (r > bestR) {
        bestR = r;
        bestC = c;
      }
    }
    if (bestC >= 0) {
      int columns = 0;
      for (int c = 0; c < cols; ++c) {
        const int r = edgeRow[static_cast<std::size_t>(c)];
        if (r >= 0 && bestR - r <= 3 * tol && bestR - r >= 0) ++columns;
      }
      // The lobe's lowest point, continuous in the scan and in where the map's samples fall (not the middle of the
      // run of columns on the lowest row, used before session 19, which moved by whole columns with the noise and
      // the landmarks: Lee's left lobe 0.51 mm SD over five seeds, 1 mm in depth on one):
      //  - the lobe's lower outline y(z), walked from the lowest edge's column towards the front and the back (up to
      //    0.25 d) while the lobe ends within tol rows of its neighbour's end (its last hit followed by none or by
      //    one a jump lower; beside an edge with surface behind, the lobe's end needs none: the neck behind its front
      //    and back lies more than 0.3 d below on some seeds, and Lee's left lobe kept 3 of its 6 columns on one),
      //    not below the lowest edge's row + 1 nor more than 3 tol above it; each column's end found between its
      //    rows by halving the row step 8 times, and the walk's two ends between the last column with an end and
      //    the first without by halving the column step 6 times;
      //  - its depth the centroid of the outline over z weighted by w = (1 - (y - y_low) / 0.05 d)², integrated
      //    over the piecewise-linear outline (a flat bottom, the ICT head's, counts evenly out to its ends), its
      //    height the outline's lowest, and its lateral coordinate the lobe's surface 2 rows above the outline there
      //    (the edge's own hits lie on the free edge, which the side camera sees grazing).
      const auto lateralAt = [&](double y, double z) {
        const auto h = view_.cast(Vector3d(x0, y, z), Vector3d(-sx, 0, 0), uStart);
        return h.hit ? sx * h.p.x() : kNaN;
      };
      // The outline's height in the column at depth z near row `near`: NaN where the lobe does not end there.
      const auto outlineAt = [&](double z, int near, int& row) {
        const int r0 = std::max(0, near - tol), r1 = std::min({rows - 2, near + tol, bestR + 1});
        double prev = lateralAt(yTop - r0 * step_, z);
        row = -1;
        double l0 = kNaN;
        for (int r = r0; r <= r1; ++r) {
          const double next = lateralAt(yTop - (r + 1) * step_, z);
          if (!std::isnan(prev) && prev >= uMin && (std::isnan(next) || prev - next >= jump)) {
            row = r;
            l0 = prev;
          }
          prev = next;
        }
        if (row < 0 || bestR - row > 3 * tol) return kNaN;
        double yIn = yTop - row * step_, yOut = yIn - step_;  // on the lobe .. past its edge
        for (int k = 0; k < 8; ++k) {
          const double y = 0.5 * (yIn + yOut);
          const double l = lateralAt(y, z);
          (!std::isnan(l) && l > l0 - 0.5 * jump ? yIn : yOut) = y;
        }
        return 0.5 * (yIn + yOut);
      };
      std::vector<Vector2d> outline;  // (z, y)
      int bestRow = bestR;
      const double yBest = outlineAt(zBack + bestC * step_, bestR, bestRow);
      if (!std::isnan(yBest)) outline.emplace_back(zBack + bestC * step_, yBest);
      const int reach = static_cast<int>(0.25 * d_ / step_);
      for (const int dir : {-1, 1}) {
        if (outline.empty()) break;
        int prevRow = bestRow;
        double zIn = zBack + bestC * step_, zOut = kNaN;
        for (int c = bestC + dir; c >= 0 && c < cols && std::abs(c - bestC) <= reach; c += dir) {
          int row = -1;
          const double y = outlineAt(zBack + c * step_, prevRow, row);
          if (std::isnan(y)) {
            zOut = zBack + c * step_;
            break;
          }
          outline.emplace_back(zBack + c * step_, y);
          zIn = zBack + c * step_;
          prevRow = row;
        }
        if (std::isnan(zOut)) continue;
        double yEnd = kNaN;
        for (int k = 0; k < 6; ++k) {
          const double z = 0.5 * (zIn + zOut);
          int row = -1;
          const double y = outlineAt(z, prevRow, row);
          if (std::isnan(y)) {
            zOut = z;
          } else {
            zIn = z;
            yEnd = y;
          }
        }
        if (!std::isnan(yEnd)) outline.emplace_back(zIn, yEnd);
      }
      // A lobe's free lower border runs at least earMinLength front to back; a shorter one is a step in a ragged
      // scan edge (the MediaPipe face, which has no ears, "found" one 2.2 mm long on one seed of five).
      std::sort(outline.begin(), outline.end(), [](const Vector2d& a, const Vector2d& b) { return a.x() < b.x(); });
      const double length = outline.empty() ? 0.0 : outline.back().x() - outline.front().x();
      if (length >= params_.earMinLength * d_) {
        Vector3d p;
        double yLow = std::numeric_limits<double>::infinity();
        for (const Vector2d& q : outline) yLow = std::min(yLow, q.y());
        const double band = 0.05 * d_;
        const auto weight = [&](double y) { return std::pow(std::max(0.0, 1.0 - (y - yLow) / band), 2); };
        double ws = 0, zs = 0;
        for (std::size_t k = 0; k + 1 < outline.size(); ++k) {
          // Trapezoids of w and z·w over the segment.
          const Vector2d a = outline[k], b = outline[k + 1];
          const double dz = b.x() - a.x(), wa = weight(a.y()), wb = weight(b.y());
          ws += 0.5 * (wa + wb) * dz;
          zs += 0.5 * (wa * a.x() + wb * b.x()) * dz;
        }
        const double z = ws > 0 ? zs / ws : outline.front().x();
        // The outline's height at that depth (piecewise linear), and the lobe's surface 2 rows above it.
        double yAt = outline.front().y();
        for (std::size_t k = 0; k + 1 < outline.size(); ++k) {
          if (z < outline[k].x() || z > outline[k + 1].x()) continue;
          const double dz = outline[k + 1].x() - outline[k].x();
          const double t = dz > 0 ? (z - outline[k].x()) / dz : 0.0;
          yAt = (1 - t) * outline[k].y() + t * outline[k + 1].y();
          break;
        }
        p = Vector3d(hitP[static_cast<std::size_t>(bestR * cols + bestC)].x(), yLow, z);
        if (const double l = lateralAt(yAt + 2.0 * step_, z); !std::isnan(l)) p.x() = sx * l;
        e.p = view_.closest(p).p;
        e.flags = {"lobe-edge"};
        const double jumpScore = std::clamp(edgeJump[static_cast<std::size_t>(bestC)] / (2.0 * jump), 0.0, 1.0);
        const double width = std::clamp(columns * step_ / (0.15 * d_), 0.0, 1.0);
        e.confidence = std::clamp(0.5 + 0.25 * jumpScore + 0.2 * width, 0.0, 0.95);
        return e;
      }
    }
    // Proportions: the lobe's lowest point at the height of the nose base (subnasale 33; the neoclassical canon
    // puts the ear between the brow line and the nose base: the ICT head's found lobes are 7 mm below it, Lee's left
    // one 5 mm above), without 33 1.1 d below the eye centre; ~1.3 d behind the outer eye corner; onto the surface
    // seen from the side there. Where the scan has no surface there (it ends in front of the ear), the
    // point stays at the guess, off the scan and flagged: the mesh's closest point lay on the scan's rear edge,
    // 30-50 mm from the guess, and moved along that edge with the noise (fran360: SD 2.6 mm over five seeds).
    const Vector3d guess(sx * (uK + 0.5 * d_), usable(33) ? P(33).y() : E.y() - 1.1 * d_, K.z() - 1.3 * d_);
    const auto s = view_.cast(Vector3d(x0, guess.y(), guess.z()), Vector3d(-sx, 0, 0), uStart);
    e.flags = {"ear-not-found", "proportions"};
    if (s.hit) {
      e.p = s.p;
    } else {
      e.p = guess;
      e.flags.push_back("off-scan");
    }
    e.confidence = params_.proportionConfidence * 0.6;
    return e;
  }

  // ---- apple cheeks ----------------------------------------------------------------------------------------
  struct Region {
    double u0, u1, y0, y1;  // bounding box: lateral coordinate u = sx·x (mm) and height y (mm), face frame
    std::vector<Vector2d> polygon;  // (u, y), the cheek region of the paper's malar transition (points 47, 46, 45,
                                    // 54, 35 on the left), lowered below the lid and moved off the ala
    bool contains(double u, double y) const {
      bool in = false;
      for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
        const Vector2d& a = polygon[i];
        const Vector2d& b = polygon[j];
        if ((a.y() > y) != (b.y() > y) && u < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
      }
      return in;
    }
  };
  Region malarRegion(int sx) const {
    // Right: lower lid 40, 41, outer canthus 36, mouth corner 48, alar base 31. The inner canthus 39 is left out:
    // below it lies the nose's side wall, whose slope would make the region's medial edge its most prominent part.
    const std::array<int, 5>& ids = kMalarPoints[sx < 0 ? 0 : 1];
    Region r;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const Vector3d p = P(ids[k]);
      Vector2d q(sx * p.x(), p.y());
      if (k < 3) q.y() -= 0.15 * d_;  // below the lower lid (and the lid's fold)
      if (k == 4) q.x() += 0.15 * d_;  // past the ala's crease beside the alar base
      r.polygon.push_back(q);
    }
    r.u0 = r.u1 = r.polygon[0].x();
    r.y0 = r.y1 = r.polygon[0].y();
    for (const auto& q : r.polygon) {
      r.u0 = std::min(r.u0, q.x());
      r.u1 = std::max(r.u1, q.x());
      r.y0 = std::min(r.y0, q.y());
      r.y1 = std::max(r.y1, q.y());
    }
    return r;
  }

  Estimate malar(int sx) const {
    Estimate e;
    const Region rg = malarRegion(sx);
    // Below the eye, midway between the alar base and the outer eye corner: the fallback position.
    const Vector3d alar = P(sx < 0 ? 31 : 35), canthus = P(sx < 0 ? 36 : 45);
    const auto fallback = [&](const char* why) {
      const Vector3d guess(0.5 * (alar.x() + canthus.x()), 0.5 * (alar.y() + canthus.y()), zFront_);
      const auto s = view_.cast(guess, -Vector3d::UnitZ(), 4.0 * d_);
      e.p = s.hit ? s.p : view_.closest(Vector3d(guess.x(), guess.y(), alar.z())).p;
      e.flags = {why, "proportions"};
      e.confidence = params_.proportionConfidence * 0.5;
      return e;
    };
    // Implausible detections (alar base lateral to the eye corner, lid below the mouth corners) leave no region;
    // that is reported on the point rather than failing the scan's other points.
    if (rg.u1 - rg.u0 < 4 * step_ || rg.y1 - rg.y0 < 4 * step_) return fallback("region-empty");
    const int cols = static_cast<int>((rg.u1 - rg.u0) / step_) + 1;
    const int rows = static_cast<int>((rg.y1 - rg.y0) / step_) + 1;
    std::vector<double> z(static_cast<std::size_t>(rows * cols), kNaN);
    const auto at = [cols](int r, int c) { return static_cast<std::size_t>(r * cols + c); };
    std::vector<char> inside(z.size(), 0);
    int insideCount = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (!rg.contains(rg.u0 + c * step_, rg.y0 + r * step_)) continue;
        inside[at(r, c)] = 1;
        ++insideCount;
        const auto s = view_.cast(Vector3d(sx * (rg.u0 + c * step_), rg.y0 + r * step_, zFront_),
                                  -Vector3d::UnitZ(), 4.0 * d_);
        if (s.hit) z[at(r, c)] = s.p.z();
      }
    const auto onBorder = [&](int r, int c) {
      for (const auto& [dr, dc] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        const int rr = r + dr, cc = c + dc;
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols || !inside[at(rr, cc)]) return true;
      }
      return false;
    };
    // Plane z = a·u + b·y + c through the border samples (least squares).
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vector3d rhs = Vector3d::Zero();
    int border = 0, valid = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (std::isnan(z[at(r, c)])) continue;
        ++valid;
        if (!onBorder(r, c)) continue;
        const Vector3d q(rg.u0 + c * step_, rg.y0 + r * step_, 1.0);
        A += q * q.transpose();
        rhs += q * z[at(r, c)];
        ++border;
      }
    if (insideCount < 16) return fallback("region-empty");
    if (border < 6 || valid < insideCount / 3) return fallback("cheek-not-scanned");
    const Vector3d plane = A.ldlt().solve(rhs);
    std::vector<double> prom(z.size(), kNaN);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        if (!std::isnan(z[at(r, c)]))
          prom[at(r, c)] = z[at(r, c)] - plane.dot(Vector3d(rg.u0 + c * step_, rg.y0 + r * step_, 1.0));
    // Normalised Gaussian smoothing (holes do not pull the map down).
    const double sigma = std::max(params_.malarSmoothing * d_, 1e-9) / step_;
    const int rad = static_cast<int>(std::ceil(2.5 * sigma));
    std::vector<double> sm(z.size(), kNaN);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (std::isnan(prom[at(r, c)])) continue;
        double sw = 0, s = 0;
        for (int dr = -rad; dr <= rad; ++dr)
          for (int dc = -rad; dc <= rad; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if (rr < 0 || cc < 0 || rr >= rows || cc >= cols || std::isnan(prom[at(rr, cc)])) continue;
            const double w = std::exp(-0.5 * (dr * dr + dc * dc) / (sigma * sigma));
            sw += w;
            s += w * prom[at(rr, cc)];
          }
        sm[at(r, c)] = s / sw;
      }
    // The prior place (Params::malarPriorLateral/Depth; u lateral, y up): below the eye centre towards the outer
    // canthus, between the lower lid and the alar base.
    const Vector3d eye = eyeCentre(sx < 0 ? 36 : 42);
    const std::array<int, 5>& ids = kMalarPoints[sx < 0 ? 0 : 1];
    const double lidY = 0.5 * (P(ids[0]).y() + P(ids[1]).y());
    const double u0 = sx * eye.x() + params_.malarPriorLateral * (sx * P(ids[2]).x() - sx * eye.x());
    const double y0 = lidY + params_.malarPriorDepth * (P(ids[4]).y() - lidY);
    const double priorR = params_.malarPriorRadius * d_, pull = params_.malarPriorPull * d_;
    const auto score = [&](int r, int c) {
      const double du = rg.u0 + c * step_ - u0, dy = rg.y0 + r * step_ - y0;
      return sm[at(r, c)] - pull * (du * du + dy * dy) / (priorR * priorR);
    };
    int br = -1, bc = -1;
    double bestScore = -std::numeric_limits<double>::infinity();
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        if (!std::isnan(sm[at(r, c)]) && score(r, c) > bestScore) {
          bestScore = score(r, c);
          br = r;
          bc = c;
        }
    const double best = sm[at(br, bc)];
    double u = rg.u0 + bc * step_, y = rg.y0 + br * step_;
    if (params_.malarPlateau > 0) {
      // The centroid of the score's top: the cells 4-connected to the maximum above `level`, weighted by their
      // height above it.
      const double level = bestScore - params_.malarPlateau * d_;
      std::vector<char> seen(z.size(), 0);
      std::vector<std::pair<int, int>> stack{{br, bc}};
      seen[at(br, bc)] = 1;
      double sw = 0, su = 0, sy = 0;
      while (!stack.empty()) {
        const auto [r, c] = stack.back();
        stack.pop_back();
        const double w = score(r, c) - level;
        sw += w;
        su += w * (rg.u0 + c * step_);
        sy += w * (rg.y0 + r * step_);
        for (const auto& [dr, dc] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
          const int rr = r + dr, cc = c + dc;
          if (rr < 0 || cc < 0 || rr >= rows || cc >= cols || seen[at(rr, cc)] || std::isnan(sm[at(rr, cc)]) ||
              score(rr, cc) <= level)
            continue;
          seen[at(rr, cc)] = 1;
          stack.emplace_back(rr, cc);
        }
      }
      if (sw > 0) {
        u = su / sw;
        y = sy / sw;
      }
    } else {
      // Sub-cell refinement: a parabola through the maximum and its neighbours, per axis.
      const auto refine = [&](double m, double p0, double p1) {
        const double den = p0 - 2 * m + p1;
        return den < 0 ? std::clamp(0.5 * (p0 - p1) / den, -0.5, 0.5) : 0.0;
      };
      if (bc > 0 && bc + 1 < cols && !std::isnan(sm[at(br, bc - 1)]) && !std::isnan(sm[at(br, bc + 1)]))
        u += step_ * refine(bestScore, score(br, bc - 1), score(br, bc + 1));
      if (br > 0 && br + 1 < rows && !std::isnan(sm[at(br - 1, bc)]) && !std::isnan(sm[at(br + 1, bc)]))
        y += step_ * refine(bestScore, score(br - 1, bc), score(br + 1, bc));
    }
    auto s = view_.cast(Vector3d(sx * u, y, zFront_), -Vector3d::UnitZ(), 4.0 * d_);
    if (!s.hit) s = view_.closest(Vector3d(sx * u, y, z[at(br, bc)]));
    e.p = s.p;
    e.flags = {"prominence"};
    // On the region's edge: the point's own cell (the top's centroid, or the highest cell) within half the smoothing
    // of a cell outside the region.
    const int pr = std::clamp(static_cast<int>(std::lround((y - rg.y0) / step_)), 0, rows - 1);
    const int pc = std::clamp(static_cast<int>(std::lround((u - rg.u0) / step_)), 0, cols - 1);
    const int edge = std::max(1, static_cast<int>(std::round(0.5 * sigma)));
    bool onEdge = false;
    for (int dr = -edge; dr <= edge; ++dr)
      for (int dc = -edge; dc <= edge; ++dc) {
        const int rr = pr + dr, cc = pc + dc;
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols || !inside[at(rr, cc)]) onEdge = true;
      }
    double conf = 0.4 + 0.5 * std::clamp(best / (0.04 * d_), 0.0, 1.0);
    if (onEdge) {
      e.flags.push_back("region-edge");
      conf *= 0.5;
    }
    e.confidence = conf;
    return e;
  }

  // ---- submental -------------------------------------------------------------------------------------------
  Estimate submental() const {
    Estimate e;
    const Vector3d M = P(8);
    // A point in the air below and in front of menton; the under-chin surface and the neck are seen from it.
    const Vector3d c(xMid_, M.y() - 0.4 * d_, M.z() + 0.3 * d_);
    const bool inAir = !view_.cast(c, Vector3d::UnitZ(), 4.0 * d_).hit;
    const Vector3d a = Vector3d::UnitY(), b = -Vector3d::UnitZ();  // θ from up (0) through back (90°) to down
    const Vector3d toM = M - c;
    const double thetaM = std::atan2(-toM.z(), toM.y());
    std::vector<ProfilePoint> pts;
    if (inAir)
      pts = sweepProfile(view_, c, a, b, std::max(0.0, thetaM - 0.35), 170.0 * kPi / 180, step_ / (0.6 * d_),
                         2.0 * d_, false, 0.06 * d_);
    // Menton's sample: the hit nearest to M; the under-chin run starts after it where the normal is more down
    // than forward and ends where it is more forward than down.
    std::size_t im = pts.size();
    double bestD = 0.25 * d_;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (pts[i].s.hit && (pts[i].s.p - M).norm() < bestD) {
        bestD = (pts[i].s.p - M).norm();
        im = i;
      }
    std::size_t runBegin = pts.size(), runEnd = pts.size();
    bool truncated = false;
    if (im < pts.size()) {
      for (std::size_t i = im; i < pts.size(); ++i) {
        if (!pts[i].s.hit || !pts[i].normal.allFinite()) continue;
        if (-pts[i].normal.y() > pts[i].normal.z()) {
          runBegin = i;
          break;
        }
      }
      double lastArc = runBegin < pts.size() ? pts[runBegin].arc : kNaN;
      for (std::size_t i = runBegin; i < pts.size(); ++i) {
        if (!pts[i].s.hit) continue;
        if (pts[i].arc - lastArc > 0.15 * d_) truncated = true;
        lastArc = pts[i].arc;
        if (!pts[i].normal.allFinite()) continue;
        if (pts[i].normal.z() > -pts[i].normal.y()) {
          runEnd = i;
          break;
        }
      }
    }
    if (runBegin < pts.size() && runEnd < pts.size() && !truncated) {
      const double mid = 0.5 * (pts[runBegin].arc + pts[runEnd].arc);
      const ProfilePoint* best = nullptr;
      for (std::size_t i = runBegin; i <= runEnd; ++i)
        if (pts[i].s.hit && (!best || std::abs(pts[i].arc - mid) < std::abs(best->arc - mid))) best = &pts[i];
      e.p = best->s.p;
      e.flags = {"under-chin-profile"};
      const double len = pts[runEnd].arc - pts[runBegin].arc;
      // Plausible under-chin lengths 0.3..1.2 d.
      double plaus = 1.0;
      if (len < 0.3 * d_) plaus = std::max(0.3, len / (0.3 * d_));
      if (len > 1.2 * d_) plaus = std::max(0.3, 1.2 * d_ / len);
      e.confidence = 0.85 * plaus;
      return e;
    }
    // Proportions: 0.35 d behind and 0.1 d below menton, onto the surface: onto the midline profile where it
    // reaches from menton (its point nearest the guess, between samples but not across a gap), else the mesh's
    // closest point. A scan cut off under the chin ends in a ragged edge, and the closest point slid along it
    // sideways with the noise (fran_cut, three seeds: x −1.3 … −5.1 mm; SD 2.0 mm).
    const Vector3d guess(xMid_, M.y() - 0.1 * d_, M.z() - 0.35 * d_);
    std::optional<Vector3d> onProfile;
    if (im < pts.size()) {
      double bestD2 = std::numeric_limits<double>::infinity();
      std::size_t atSample = pts.size();  // the sample onProfile is, when it is one (not between two)
      const ProfilePoint* prev = nullptr;
      for (std::size_t i = im; i < pts.size(); ++i) {
        if (!pts[i].s.hit) continue;
        Vector3d q = pts[i].s.p;
        bool sample = true;
        if (prev && pts[i].arc - prev->arc <= 0.15 * d_) {
          const Vector3d seg = pts[i].s.p - prev->s.p;
          const double t =
              seg.squaredNorm() > 0 ? std::clamp((guess - prev->s.p).dot(seg) / seg.squaredNorm(), 0.0, 1.0) : 0.0;
          q = prev->s.p + t * seg;
          sample = t >= 1.0;
        }
        if ((q - guess).squaredNorm() < bestD2) {
          bestD2 = (q - guess).squaredNorm();
          onProfile = q;
          atSample = sample ? i : pts.size();
        }
        prev = &pts[i];
      }
      // The profile ends at that sample (the scan's edge under the chin, short of the guess): the point is where the
      // surface ends between it and the next sample (10 halvings of the ray angle), 0.015 d back along the profile
      // (the very end of a scan's edge curls in depth), not the last sample, which moved by a whole step (~1.2 mm)
      // as each noise seed's edge lay a little sooner or later (the ICT head's seeds 7-11: 0.51 mm SD).
      if (atSample + 1 < pts.size() && !pts[atSample + 1].s.hit) {
        const Vector3d last =
            sweepEnd(view_, c, a, b, pts[atSample].theta, pts[atSample + 1].theta, pts[atSample].s.p, 2.0 * d_, false);
        // Back along the chain of hits from the end.
        std::vector<Vector3d> chain{last};
        for (std::size_t i = atSample + 1; i-- > im;)
          if (pts[i].s.hit) chain.push_back(pts[i].s.p);
        double back = 0.015 * d_;
        Vector3d q = chain.back();
        for (std::size_t i = 1; i < chain.size(); ++i) {
          const double len = (chain[i] - chain[i - 1]).norm();
          if (len >= back) {
            q = chain[i - 1] + (back / len) * (chain[i] - chain[i - 1]);
            break;
          }
          back -= len;
        }
        onProfile = q;
      }
    }
    e.p = view_.closest(onProfile ? *onProfile : guess).p;
    e.flags = {inAir ? (runBegin < pts.size() ? "profile-truncated" : "no-under-chin") : "chin-occluded",
               "proportions"};
    e.confidence = params_.proportionConfidence * 0.6;
    return e;
  }

  HairProfile midlineHair() const { return hairProfile(xMid_, browMid_); }
  bool hasColour() const { return view_.hasColour(); }
  const FaceView& view() const { return view_; }

 private:
  Vector3d eyeCentre(int first) const {
    Vector3d s = Vector3d::Zero();
    for (int i = first; i < first + 6; ++i) s += P(i);
    return s / 6.0;
  }

  // Whether a face-frame point lies outside what the booth scans: outside the projector's image or every camera's
  // (a 1 % margin), or behind them. Only with a rig; false without one.
  bool outsideFieldOfView(const Vector3d& face) const {
    if (!rig_) return false;
    const Vector3d p = set_.frame.toRig(face);
    const auto inView = [&](const calib::DeviceModel& dev) {
      if (dev.width <= 0 || dev.height <= 0 || !(calib::toDevice(dev, p).z() > 0)) return false;
      const Eigen::Vector2d px = calib::project(dev, p);
      const double mx = 0.01 * dev.width, my = 0.01 * dev.height;
      return px.allFinite() && px.x() >= mx && px.x() <= dev.width - mx && px.y() >= my && px.y() <= dev.height - my;
    };
    if (!inView(rig_->projector)) return true;
    return std::none_of(rig_->cameras.begin(), rig_->cameras.end(), inView);
  }

  FaceView view_;
  const LandmarkSet& set_;
  const ExtraPointParams& params_;
  const calib::Rig* rig_ = nullptr;
  double d_ = 0, xMid_ = 0, zFront_ = 0, step_ = 0;
  Vector3d eyeMid_, browMid_;
};

void checkParams(const ExtraPointParams& p) {
  const auto bad = [](const std::string& what) {
    throw InvalidInputError("estimateExtraPoints: ExtraPointParams." + what);
  };
  if (!(p.profileStep > 0 && p.profileStep <= 0.1)) bad("profileStep must be in (0, 0.1] (units of d)");
  if (!(p.skinThreshold > 0)) bad("skinThreshold must be > 0");
  if (!(p.minColourViewCos >= 0 && p.minColourViewCos <= 1)) bad("minColourViewCos must be in 0..1");
  if (!(p.hairRun > 0 && p.hairRun <= 1)) bad("hairRun must be in (0, 1] (units of d)");
  if (!(p.hairFraction >= 0.5 && p.hairFraction <= 1)) bad("hairFraction must be in 0.5..1");
  if (!(p.hairPatchHalfWidth >= 0 && p.hairPatchHalfWidth <= 0.5))
    bad("hairPatchHalfWidth must be in 0..0.5 (units of d)");
  if (!(p.hairPatchFraction >= 0 && p.hairPatchFraction <= 1)) bad("hairPatchFraction must be in 0..1");
  if (!(p.hairSearchStart >= 0 && p.hairSearchStart <= 1)) bad("hairSearchStart must be in 0..1 (units of d)");
  if (!(p.foreheadTurnDeg >= 10 && p.foreheadTurnDeg <= 89)) bad("foreheadTurnDeg must be in 10..89");
  if (!(p.earJump > 0 && p.earJump <= 1)) bad("earJump must be in (0, 1] (units of d)");
  if (!(p.earMinLength >= 0 && p.earMinLength <= 1)) bad("earMinLength must be in [0, 1] (units of d)");
  if (!(p.earBackdrop > 0 && p.earBackdrop <= 1)) bad("earBackdrop must be in (0, 1] (units of d)");
  if (!(p.malarSmoothing >= 0 && p.malarSmoothing <= 0.5)) bad("malarSmoothing must be in 0..0.5 (units of d)");
  if (!(p.malarPriorLateral >= -1 && p.malarPriorLateral <= 1)) bad("malarPriorLateral must be in -1..1");
  if (!(p.malarPriorDepth >= 0 && p.malarPriorDepth <= 1)) bad("malarPriorDepth must be in 0..1");
  if (!(p.malarPriorRadius > 0 && p.malarPriorRadius <= 1)) bad("malarPriorRadius must be in (0, 1] (units of d)");
  if (!(p.malarPriorPull >= 0 && p.malarPriorPull <= 1)) bad("malarPriorPull must be in 0..1 (units of d)");
  if (!(p.malarPlateau >= 0 && p.malarPlateau <= 0.05)) bad("malarPlateau must be in 0..0.05 (units of d)");
  if (!(p.proportionConfidence >= 0 && p.proportionConfidence <= 1)) bad("proportionConfidence must be in 0..1");
}

void checkPoint(const LandmarkSet& set, int i) {
  const Landmark& l = set[i];
  if (!l.usable() || !l.rigMm.allFinite())
    throw InvalidInputError("estimateExtraPoints: landmark " + std::to_string(i) + " (" +
                            std::string(pointInfo(i).name) + ") is not usable (missing, zero confidence or not finite)");
}

void store(LandmarkSet& set, int index, const Estimate& e, const FaceFrame& frame) {
  Landmark& l = set[index];
  if (l.source == Source::Manual) return;
  l.rigMm = frame.toRig(e.p);
  l.source = e.p.allFinite() ? Source::Estimated : Source::Missing;
  l.confidence = e.p.allFinite() ? e.confidence : 0.0;
  l.views.clear();
  l.flags = e.flags;
}

}  // namespace

double interOcularDistance(const LandmarkSet& set) {
  Vector3d r = Vector3d::Zero(), l = Vector3d::Zero();
  for (int i = 36; i < 42; ++i) {
    checkPoint(set, i);
    checkPoint(set, i + 6);
    r += set[i].rigMm;
    l += set[i + 6].rigMm;
  }
  return (r - l).norm() / 6.0;
}

void estimateExtraPoints(const Mesh& mesh, const measure::ClosestPointQuery& tree, LandmarkSet& set,
                         const ExtraPointParams& params, const calib::Rig* rig) {
  checkParams(params);
  if (!set.hasFrame) throw InvalidInputError("estimateExtraPoints: the landmark set has no face frame (fit it first)");
  if (!set.frame.R.allFinite() || !set.frame.t.allFinite() ||
      (set.frame.R.transpose() * set.frame.R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      set.frame.R.determinant() < 0)
    throw InvalidInputError("estimateExtraPoints: the face frame's R is not a rotation");
  if (tree.faceCount() != mesh.F.rows())
    throw InvalidInputError("estimateExtraPoints: the tree was built from another mesh (" +
                            std::to_string(tree.faceCount()) + " faces, mesh has " + std::to_string(mesh.F.rows()) +
                            ")");
  const FaceFrame frame = set.frame;
  const auto usable = [&](int i) { return set[i].usable() && set[i].rigMm.allFinite(); };

  // The scale d needs both eyes: without it no extra point can be placed (each is a missing point, not an error).
  std::vector<int> eyesMissing;
  for (int i = 36; i < 48; ++i)
    if (!usable(i)) eyesMissing.push_back(i);
  if (!eyesMissing.empty()) {
    for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
      Estimate e;
      e.flags = {"not-found", "needs-" + std::string(pointInfo(eyesMissing.front()).name)};
      store(set, i, e, frame);
    }
    set.warnings.push_back({"extra-points-missing", "no extra point (68-73) estimated: the eye landmark " +
                                                        std::string(pointInfo(eyesMissing.front()).name) +
                                                        " is not usable, and the eyes set the face's scale"});
    return;
  }
  const double d = interOcularDistance(set);
  if (!(d >= 20.0 && d <= 150.0))
    throw InvalidInputError("estimateExtraPoints: inter-ocular distance " + std::to_string(d) +
                            " mm is implausible (20..150 mm expected): are the points in mm and in order?");

  const Estimator est(mesh, tree, set, params, rig);
  const auto log = logger("landmarks");

  // What each point is estimated from (besides the eyes); one of these not usable makes that point missing, with
  // the flags "not-found" and "needs-<name>", and the other points are still estimated.
  const auto needs = [&](int index) -> std::vector<int> {
    switch (index) {
      case pt::kHairlineCentre: return {21, 22, 33};
      case pt::kHairlineRight: return {19, 21, 22, 33};
      case pt::kHairlineLeft: return {24, 21, 22, 33};
      case pt::kEarlobeRight: return {0};
      case pt::kEarlobeLeft: return {16};
      case pt::kMalarRight: return {kMalarPoints[0].begin(), kMalarPoints[0].end()};
      case pt::kMalarLeft: return {kMalarPoints[1].begin(), kMalarPoints[1].end()};
      case pt::kSubmental: return {8};
      default: return {};
    }
  };
  std::string missingNames, missingWhy;
  const auto estimate = [&](int index, const auto& run) {
    Estimate e;
    std::string why;
    for (const int i : needs(index))
      if (!usable(i)) {
        why = pointInfo(i).name;
        break;
      }
    if (why.empty() && (index == pt::kHairlineCentre || index == pt::kSubmental) && !est.hasMidline())
      why = "midline";
    if (why.empty()) {
      try {
        e = run();
      } catch (const std::exception& ex) {
        // A failure inside one estimate (e.g. a degenerate mesh region) costs that point only.
        log->warn("extra point {} ({}) not estimated: {}", index, pointInfo(index).name, ex.what());
        e = Estimate{};
        e.flags = {"not-found", "estimation-failed"};
        why = ex.what();
      }
    } else {
      e.flags = {"not-found", "needs-" + why};
      why = "needs " + why;
    }
    if (!e.p.allFinite() && set[index].source != Source::Manual) {
      missingNames += (missingNames.empty() ? "" : ", ") + std::string(pointInfo(index).name);
      if (missingWhy.empty()) missingWhy = why;
      if (e.flags.empty() || e.flags.front() != "not-found") e.flags.insert(e.flags.begin(), "not-found");
    }
    store(set, index, e, frame);
  };

  // Hairline: the skin model from this face's cheeks and lower forehead, then the three profiles.
  const bool browsUsable = usable(21) && usable(22) && usable(33);
  // The midline profile is swept once: the skin samples and the hairline centre share it.
  std::optional<Estimator::HairProfile> midline;
  const auto midlineHair = [&]() -> const Estimator::HairProfile& {
    if (!midline) midline = est.midlineHair();
    return *midline;
  };
  SkinModel skin;
  if (est.hasColour() && browsUsable) {
    std::vector<std::array<double, 3>> skinSamples;
    est.addCheekSamples(skinSamples);
    if (est.hasMidline()) est.addSkinSamples(midlineHair(), skinSamples);
    skin = learnSkin(skinSamples);
    if (!skin.valid) log->warn("extra points: too few coloured skin samples ({}) for the hairline", skinSamples.size());
  }
  estimate(pt::kHairlineCentre, [&] { return est.hairline(midlineHair(), skin, est.hasColour()); });
  estimate(pt::kHairlineRight,
           [&] { return est.hairline(est.hairProfile(est.P(19).x(), est.P(19)), skin, est.hasColour()); });
  estimate(pt::kHairlineLeft,
           [&] { return est.hairline(est.hairProfile(est.P(24).x(), est.P(24)), skin, est.hasColour()); });
  estimate(pt::kEarlobeRight, [&] { return est.earlobe(-1); });
  estimate(pt::kEarlobeLeft, [&] { return est.earlobe(+1); });
  estimate(pt::kMalarRight, [&] { return est.malar(-1); });
  estimate(pt::kMalarLeft, [&] { return est.malar(+1); });
  estimate(pt::kSubmental, [&] { return est.submental(); });
  if (!missingNames.empty())
    set.warnings.push_back({"extra-points-missing", "extra points not estimated: " + missingNames + " (" + missingWhy +
                                                        "); the other extra points are"});
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    const auto& l = set[i];
    std::string flags;
    for (const auto& f : l.flags) flags += (flags.empty() ? "" : ",") + f;
    log->debug("extra point {} ({}): confidence {:.2f}, flags {}", i, pointInfo(i).name, l.confidence, flags);
  }
}

void estimateExtraPoints(const Mesh& mesh, LandmarkSet& set, const ExtraPointParams& params) {
  const measure::ClosestPointQuery tree(mesh);
  estimateExtraPoints(mesh, tree, set, params);
}

}  // namespace facebooth::landmarks
