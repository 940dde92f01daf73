// The anthropometry table (anthropometry.hpp): landmark distances, surface-derived points (glabella, alar groove,
// columella, pogonion), angles, thirds and fifths, the mirror symmetry index; landmarks carried by an edit.
#include "facebooth/measure/anthropometry.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/measure/geodesic.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace facebooth::measure {

namespace pt = landmarks::pt;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kCanons = "neoclassical canons: Farkas et al. 1985, Plast Reconstr Surg 75:328";

// A surface search that found nothing: the row becomes invalid with this reason.
struct NotFound {
  std::string reason;
};

// The row definitions, in table order. The compute function is bound in measureFace.
struct RowSpec {
  const char* name;
  const char* unit;
  const char* definition;
  const char* reference;
  std::vector<int> points;
};

const std::vector<int> kSymmetryPoints = {0, 8, 16, 17, 21, 22, 26, 27, 30, 31, 33, 35, 36, 39, 40, 41, 42, 45, 46, 47,
                                          48, 54, 57};
const char* const kSymmetryDef =
    "RMS over the frontal face's vertices (seen from the face frame's +z, normal z > frontalMinNormalZ, inside the "
    "box x between the jaw ends 0/16, y from menton 8 to the hairline 68 or brows + 25 mm) of the distance from the "
    "vertex mirrored across x = 0 to the surface (mirrored vertices farther than symmetryMaxMm skipped)";
const char* const kSymmetryRef =
    "mirror-and-compare surface asymmetry (the scan mirrored across its mid-sagittal plane and compared with "
    "itself, as the symmetry analyses of clinical 3D systems)";

std::vector<RowSpec> rowSpecs() {
  using P = std::vector<int>;
  std::vector<RowSpec> r = {
      {"intercanthal_width", "mm", "straight en_r-en_l: dist(39, 42)", "Farkas 1994 en-en", P{39, 42}},
      {"intercanthal_width_surface", "mm",
       "en_r-en_l along the surface over the nasal bridge: the section by the plane through 39 and 42 that contains "
       "the face frame's z (forward) direction (plane-cut path, geodesic.hpp)",
       "Farkas 1994 en-en (tape)", P{39, 42}},
      {"palpebral_fissure_width_r", "mm", "straight ex_r-en_r: dist(36, 39)", "Farkas 1994 ex-en", P{36, 39}},
      {"palpebral_fissure_width_l", "mm", "straight en_l-ex_l: dist(42, 45)", "Farkas 1994 ex-en", P{42, 45}},
      {"palpebral_fissure_height_r", "mm", "upper lid mean(37, 38) to lower lid mean(41, 40), straight",
       "Farkas 1994 ps-pi", P{37, 38, 40, 41}},
      {"palpebral_fissure_height_l", "mm", "upper lid mean(43, 44) to lower lid mean(47, 46), straight",
       "Farkas 1994 ps-pi", P{43, 44, 46, 47}},
      {"nasal_length", "mm", "straight n-prn: dist(27, 30)", "Farkas 1994 n-prn", P{27, 30}},
      {"nasal_length_surface", "mm",
       "n-prn along the dorsum: the section by the plane through 27 and 30 that contains the direction "
       "x × (prn - n), the profile (the mid-sagittal plane when both lie on it) (plane-cut path)",
       "Farkas 1994 n-prn (tape)", P{27, 30}},
      {"nasal_tip_projection", "mm",
       "profile (y, z) distance of the tip prn from the line n 27 - alar crease ac; ac = the mean of the alar grooves "
       "(alar_width's) whose bottom is on the scan, one side serving, each at the deepest z of the profile within "
       "2 mm; prn = the midline profile's point farthest in front of that line between sn 33 and halfway from 30 to "
       "n, Goode's method",
       "Powell & Humphreys 1984, Proportions of the Aesthetic Face (Goode)", P{27, 30, 31, 33, 35}},
      {"goode_ratio", "ratio", "nasal_tip_projection / profile (y, z) length n 27 - prn (its tip); ideal 0.55-0.60",
       "Powell & Humphreys 1984 (Goode ratio)", P{27, 30, 31, 33, 35}},
      {"nasofrontal_angle", "deg",
       "profile angle g-n-prn at the nasion 27; glabella g = the most prominent (max z) midline surface point from "
       "2 mm above the nasion to 15 mm above the inner brows 21/22 (profile smoothed over 3 mm, refined by a "
       "parabola over 8 mm)",
       "rhinoplasty norm 115-135 deg (Powell & Humphreys 1984; Rohrich, Dallas Rhinoplasty)", P{21, 22, 27, 30}},
      {"nasolabial_angle", "deg",
       "profile angle between the columella tangent (the line through sn 33 touching the nose's midline underside "
       "from below) and sn 33 - ls 51",
       "rhinoplasty norm 90-105 deg (women), 90-95 deg (men) (Powell & Humphreys 1984; Sinno et al. 2016)",
       P{30, 33, 51}},
      {"alar_width", "mm",
       "al-al: x distance between the alar-facial grooves, found on the horizontal surface profile at the height "
       "of 31/35 + 2 mm (averaged over 3 mm of height) as the strongest concave turn (second difference over 2 mm, "
       "smoothed over 1 mm) 0-14 mm lateral of 31 / 35; invalid where a gap of that profile wider than 1 mm may "
       "hide a groove",
       "Farkas 1994 al-al", P{31, 33, 35}},
      {"mouth_width", "mm", "straight ch_r-ch_l: dist(48, 54)", "Farkas 1994 ch-ch", P{48, 54}},
      {"mouth_width_surface", "mm",
       "ch_r-ch_l over the upper lip: ch_r 48 -> m -> ch_l 54, m = the midline surface point (x = 0, seen from "
       "the front) at the middle of the upper vermilion (mean y of ls 51 and sto 62), each leg the section by the "
       "plane through its ends that contains the face frame's z (plane-cut paths; one plane through both corners "
       "would graze the lips into the mouth slit), pulled taut on the outside (each leg's convex hull in its plane, "
       "towards +z): the tape bridges the slit's crease near the corners instead of dipping into it",
       "Farkas 1994 ch-ch (tape)", P{48, 54}},
      {"upper_vermilion_height", "mm", "straight ls-sto: dist(51, 62)", "Farkas 1994 ls-sto", P{51, 62}},
      {"lower_vermilion_height", "mm", "straight sto-li: dist(66, 57)", "Farkas 1994 sto-li", P{57, 66}},
      {"chin_projection", "mm",
       "distance of the pogonion ahead of the line through the nasion 27 and the soft-tissue A point (+ ahead), in the "
       "mid-sagittal plane; A = the deepest point of the upper lip's midline profile between ls 51 and sn 33 (sn 33 "
       "where that profile has no concavity); pogonion = the most prominent midline surface point between the "
       "labiomental fold (the deepest point of the midline profile below its chord from 57 to 8) and the menton 8",
       "zero meridian (Gonzalez-Ulloa 1962) with the n-A line for the Frankfort vertical", P{8, 27, 33, 51, 57}},
      {"bigonial_width", "mm",
       "straight distance between the jaw-contour points 4 and 12 (the gonial region of the iBUG contour, the "
       "frontal-view estimate of go-go)",
       "Farkas 1994 go-go (estimate)", P{4, 12}},
      {"facial_third_upper", "mm", "y height trichion 68 - glabella g", kCanons, P{21, 22, 27, 30, 68}},
      {"facial_third_middle", "mm", "y height glabella g - subnasale 33", kCanons, P{21, 22, 27, 30, 33}},
      {"facial_third_lower", "mm", "y height subnasale 33 - menton 8", kCanons, P{8, 33}},
      {"facial_third_upper_ratio", "ratio", "upper / (upper + middle + lower); canon 1/3", kCanons,
       P{8, 21, 22, 27, 30, 33, 68}},
      {"facial_third_middle_ratio", "ratio", "middle / (upper + middle + lower); canon 1/3", kCanons,
       P{8, 21, 22, 27, 30, 33, 68}},
      {"facial_third_lower_ratio", "ratio", "lower / (upper + middle + lower); canon 1/3", kCanons,
       P{8, 21, 22, 27, 30, 33, 68}},
  };
  const char* fifthDef[5] = {"x width earlobe_r 71 - ex_r 36 (the right outer fifth)",
                             "x width ex_r 36 - en_r 39 (the right eye)", "x width en_r 39 - en_l 42 (between the eyes)",
                             "x width en_l 42 - ex_l 45 (the left eye)",
                             "x width ex_l 45 - earlobe_l 72 (the left outer fifth)"};
  const P fifthPts[5] = {P{36, 71}, P{36, 39}, P{39, 42}, P{42, 45}, P{45, 72}};
  static const std::array<std::string, 5> fifthName = {"facial_fifth_1", "facial_fifth_2", "facial_fifth_3",
                                                       "facial_fifth_4", "facial_fifth_5"};
  static const std::array<std::string, 5> fifthRatioName = {"facial_fifth_1_ratio", "facial_fifth_2_ratio",
                                                            "facial_fifth_3_ratio", "facial_fifth_4_ratio",
                                                            "facial_fifth_5_ratio"};
  for (int k = 0; k < 5; ++k) r.push_back({fifthName[k].c_str(), "mm", fifthDef[k], kCanons, fifthPts[k]});
  // A ratio depends on its own fifth's points and the two eyes'; only the outer ones on an earlobe.
  for (int k = 0; k < 5; ++k) {
    P pts{36, 39, 42, 45};
    if (k == 0) pts.push_back(71);
    if (k == 4) pts.push_back(72);
    r.push_back({fifthRatioName[k].c_str(), "ratio",
                 "facial_fifth_k / the mean eye width ((fifth 2 + fifth 4) / 2); canon 1", kCanons, pts});
  }
  r.push_back({"symmetry_rms", "mm", kSymmetryDef, kSymmetryRef, kSymmetryPoints});
  static const std::array<std::pair<std::string, std::string>, 6> regionRows = {{
      {"symmetry_rms_forehead", "symmetry RMS over the frontal vertices above the brows (y > max y of 17-26)"},
      {"symmetry_rms_eyes",
       "symmetry RMS over the frontal vertices from 6 mm below the lower lids (40, 41, 46, 47) to the brows' top, "
       "outside the nose box"},
      {"symmetry_rms_nose",
       "symmetry RMS over the frontal vertices with abs(x) <= max abs(x) of 31/35 + 3 mm and y from subnasale 33 - 1 mm "
       "to the nasion 27"},
      {"symmetry_rms_mouth",
       "symmetry RMS over the frontal vertices with abs(x) <= max abs(x) of 48/54 + 5 mm and y from li 57 - 3 mm to sn 33 "
       "- 1 mm"},
      {"symmetry_rms_chin", "symmetry RMS over the frontal vertices with abs(x) <= max abs(x) of 48/54 + 5 mm below li "
                            "57 - 3 mm"},
      {"symmetry_rms_cheeks", "symmetry RMS over the remaining frontal vertices (cheeks, jaw, temples)"},
  }};
  for (const auto& [name, def] : regionRows)
    r.push_back({name.c_str(), "mm", def.c_str(), kSymmetryRef, kSymmetryPoints});
  return r;
}

Vector3d yz(const Vector3d& p) { return {0, p.y(), p.z()}; }

std::string pointLabel(int i) {
  return std::string(landmarks::pointInfo(i).name) + " (" + std::to_string(i) + ")";
}

// The face-frame copy of the mesh with its trees and helpers for the surface searches.
class FaceSurface {
 public:
  FaceSurface(const Mesh& mesh, const landmarks::FaceFrame& frame) {
    fm_.V.resize(mesh.V.rows(), 3);
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) fm_.V.row(i) = frame.toFace(mesh.V.row(i).transpose()).transpose();
    fm_.F = mesh.F;
    paths_ = std::make_unique<SurfacePathQuery>(fm_);
    zTop_ = fm_.V.col(2).maxCoeff() + 10.0;
  }
  const Mesh& mesh() const { return fm_; }
  const ClosestPointQuery& tree() const { return paths_->tree(); }
  const SurfacePathQuery& paths() const { return *paths_; }

  // The first surface point seen looking along -z from in front of the face at (x, y).
  std::optional<Vector3d> front(double x, double y) const {
    const auto h = tree().firstHit({x, y, zTop_}, {0, 0, -1});
    if (h.face < 0) return std::nullopt;
    return h.point;
  }
  // The first surface point seen looking along dir from origin, within maxT.
  std::optional<Vector3d> ray(const Vector3d& origin, const Vector3d& dir, double maxT) const {
    const auto h = tree().firstHit(origin, dir, 0, maxT);
    if (h.face < 0) return std::nullopt;
    return h.point;
  }
  double zTop() const { return zTop_; }

 private:
  Mesh fm_;
  std::unique_ptr<SurfacePathQuery> paths_;
  double zTop_ = 0;
};

// Moving average of ys over the samples within ±half of each (the profiles have gaps where a ray missed).
std::vector<double> smoothed(const std::vector<double>& t, const std::vector<double>& v, double half) {
  std::vector<double> out(v.size());
  std::size_t lo = 0, hi = 0;
  double sum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    while (hi < v.size() && t[hi] <= t[i] + half) sum += v[hi++];
    while (t[lo] < t[i] - half) sum -= v[lo++];
    out[i] = sum / static_cast<double>(hi - lo);
  }
  return out;
}

// The abscissa of the extreme of samples (t, v) near index i: the vertex of the least-squares parabola over ±half,
// when it is an extreme of the right kind inside the window; else t[i].
double parabolaVertex(const std::vector<double>& t, const std::vector<double>& v, std::size_t i, double half,
                      bool most) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double u = t[k] - t[i];
    if (std::abs(u) > half) continue;
    const Eigen::Vector3d phi(u * u, u, 1);
    A += phi * phi.transpose();
    b += phi * v[k];
    ++n;
  }
  if (n < 5) return t[i];
  const Eigen::Vector3d c = A.ldlt().solve(b);
  if (!c.allFinite() || (most ? c[0] >= 0 : c[0] <= 0)) return t[i];
  const double u = -c[1] / (2 * c[0]);
  return std::abs(u) <= half ? t[i] + u : t[i];
}

// The midline (x = 0) front profile between y0 and y1: its most (or least) prominent point, robust to scan noise:
// the extreme of the profile smoothed over ±3 mm, refined to the vertex of the parabola fitted over ±8 mm.
// The midline (x = 0) front profile sampled every `step` from y0 to y1 (swapped if needed): the heights where the
// surface is hit.
void midlineProfile(const FaceSurface& s, double& y0, double& y1, double step, std::vector<double>& ys,
                    std::vector<double>& zs) {
  if (y1 < y0) std::swap(y0, y1);
  for (double y = y0; y <= y1 + 1e-9; y += step) {
    const auto p = s.front(0, y);
    if (!p) continue;
    ys.push_back(y);
    zs.push_back(p->z());
  }
}

Vector3d midlineExtreme(const FaceSurface& s, double y0, double y1, double step, bool most, const char* what) {
  std::vector<double> ys, zs;
  midlineProfile(s, y0, y1, step, ys, zs);
  if (ys.size() < 3) throw NotFound{std::string("no surface on the midline where the ") + what + " is searched"};
  const std::vector<double> sm = smoothed(ys, zs, 3.0);
  std::size_t best = 0;
  for (std::size_t i = 1; i < sm.size(); ++i)
    if (most ? sm[i] > sm[best] : sm[i] < sm[best]) best = i;
  const double y = std::clamp(parabolaVertex(ys, zs, best, 8.0, most), y0, y1);
  const auto p = s.front(0, y);
  if (!p) throw NotFound{std::string("no surface on the midline at the ") + what};
  return *p;
}

// Goode's nasal tip: the midline front profile's point farthest in (y, z) in front of the line n - ac, searched from
// y0 (the subnasale) to y1 (halfway up from dlib's point 30 to the nasion), refined by a parabola over ±2 mm. The
// farthest point is a flat maximum: it hardly moves when dlib's point 30 slides over the tip's curve from one scan to
// the next (the distance of point 30 itself had 0.28 mm SD over 5 noise seeds of Lee).
Vector3d nasalTip(const FaceSurface& s, const Vector3d& n, const Vector3d& ac, double y0, double y1, double step) {
  std::vector<double> ys, zs;
  midlineProfile(s, y0, y1, step, ys, zs);
  if (ys.size() < 5) throw NotFound{"no surface on the midline where the nasal tip is searched"};
  const Eigen::Vector2d n2(n.y(), n.z()), u = (Eigen::Vector2d(ac.y(), ac.z()) - n2).normalized();
  Eigen::Vector2d ahead(-u.y(), u.x());  // normal to the line, pointing out of the face (+z)
  if (ahead.y() < 0) ahead = -ahead;
  std::vector<double> d(ys.size());
  std::size_t best = 0;
  for (std::size_t i = 0; i < ys.size(); ++i) {
    d[i] = ahead.dot(Eigen::Vector2d(ys[i], zs[i]) - n2);
    if (d[i] > d[best]) best = i;
  }
  const double y = std::clamp(parabolaVertex(ys, d, best, 2.0, true), y0, y1);
  const auto p = s.front(0, y);
  if (!p) throw NotFound{"no surface on the midline at the nasal tip"};
  return *p;
}

// The lower end of the chin's vertical: the soft-tissue A point (subspinale, the superior labial sulcus), the deepest
// (least z) point of the upper lip's midline front profile between the heights of ls 51 and sn 33, sampled every
// 0.1 mm, from 8 mm behind to 3 mm ahead of 33's depth (not the nose ahead, not a ray through a hole). dlib's point
// 33 lies where the lip rises steeply into the nose's underside, so the depth its ray meets follows its 2D position
// and the scan's rounding of that corner (fran360: 0.31 mm of z over five noise seeds, which a line from the nasion
// through 33 carried 2.3-fold to the chin: chin_projection SD 0.25 mm). The sulcus is an extremum of the profile:
// its depth does not follow where on the corner 33 lies, nor where along the groove its deepest sample falls.
// nullopt when the deepest sample is within 0.5 mm of either end (the lip has no concavity there).
std::optional<Vector3d> softTissueA(const FaceSurface& s, const Vector3d& sn33, double yLs) {
  constexpr double kStep = 0.1, kEndMarginMm = 0.5, kBehindMm = 8.0, kAheadMm = 3.0;
  double yLo = yLs, yHi = sn33.y();
  std::vector<double> ys, zs;
  midlineProfile(s, yLo, yHi, kStep, ys, zs);
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < ys.size(); ++i) {
    if (zs[i] < sn33.z() - kBehindMm || zs[i] > sn33.z() + kAheadMm) continue;
    if (!best || zs[i] < zs[*best]) best = i;
  }
  if (!best || ys[*best] < yLo + kEndMarginMm || ys[*best] > yHi - kEndMarginMm) return std::nullopt;
  return Vector3d(0, ys[*best], zs[*best]);
}

// The labiomental fold: the deepest point of the midline front profile below its chord between y0 (under the chin,
// menton + 2 mm) and y1 (the lower lip's bottom, point 57), on the profile smoothed over ±3 mm, refined by a parabola
// over ±8 mm — the concavity between lip and chin, whatever the face's tilt. (The least prominent point of the range,
// the first definition, is the range's LOWER end on a prominent chin whose underside recedes, as fran_cut's does:
// z −5.0 there against −4.6 in the fold; the pogonion search was then squeezed into [menton + 1, menton + 2] and
// found the chin's underside, −8.0 mm, and a 1 mm chin edit that deepened the fold by a few tenths made the real
// chin, +5.6 mm, appear: the "+13.6 mm jump".) A profile with no concavity (every point on or above the chord) has
// no fold: NotFound, the row invalid.
Vector3d labiomentalFold(const FaceSurface& s, double y0, double y1, double step) {
  std::vector<double> ys, zs;
  midlineProfile(s, y0, y1, step, ys, zs);
  if (ys.size() < 5) throw NotFound{"no surface on the midline where the labiomental fold is searched"};
  const std::vector<double> sm = smoothed(ys, zs, 3.0);
  const double ya = ys.front(), yb = ys.back(), za = sm.front(), zb = sm.back();
  std::vector<double> depth(ys.size()), rawDepth(ys.size());
  std::size_t best = 0;
  for (std::size_t i = 0; i < ys.size(); ++i) {
    const double chord = za + (zb - za) * (ys[i] - ya) / (yb - ya);
    depth[i] = chord - sm[i];
    rawDepth[i] = chord - zs[i];
    if (depth[i] > depth[best]) best = i;
  }
  if (!(depth[best] > 0.1)) throw NotFound{"no labiomental fold (the midline profile between the lower lip and the "
                                           "menton has no concavity)"};
  const double y = std::clamp(parabolaVertex(ys, rawDepth, best, 8.0, true), y0, y1);
  const auto p = s.front(0, y);
  if (!p) throw NotFound{"no surface on the midline at the labiomental fold"};
  return *p;
}

// The alar-facial groove on one side: the strongest concave turn of the horizontal front profile z(x), the profile
// averaged over 7 rows (y ± 1.5 mm), the turn = the second difference over ±2 mm, smoothed over ±1 mm, its peak
// refined by a parabola over ±1 mm. `bottomSeen`: the profile has surface 1-2 mm to either side of the turn, so its
// depth is the groove's bottom; false where a hole beside the ala cut the profile at the turn (the depth is then the
// ala's wall: Lee's right groove, 4 mm in front of the face plane where the left one is 11 mm behind it).
struct AlarGroove {
  Vector3d point;
  bool bottomSeen = false;
};
AlarGroove alarGroove(const FaceSurface& s, const Vector3d& subalare, double yLevel, double sideSign, double step) {
  const double h = 2.0;
  std::vector<double> offs, zs;  // offs: the distance outward from the alar base (x = subalare.x + sideSign·off)
  for (double d = -2.0 - h; d <= 14.0 + h + 1e-9; d += step) {
    const double x = subalare.x() + sideSign * d;
    double sum = 0;
    int n = 0;
    for (double dy = -1.5; dy <= 1.5 + 1e-9; dy += 0.5) {
      const auto p = s.front(x, yLevel + dy);
      if (!p) break;
      sum += p->z();
      ++n;
    }
    if (n < 7) continue;
    offs.push_back(d);
    zs.push_back(sum / n);
  }
  const int k = static_cast<int>(std::lround(h / step));
  std::vector<double> ts, turns;
  for (int i = k; i + k < static_cast<int>(offs.size()); ++i) {
    // Only equally spaced neighbours (no gap from a missed ray).
    if (std::abs(offs[static_cast<std::size_t>(i + k)] - offs[static_cast<std::size_t>(i - k)] - 2 * h) > 1e-6)
      continue;
    ts.push_back(offs[static_cast<std::size_t>(i)]);
    turns.push_back(zs[static_cast<std::size_t>(i - k)] - 2 * zs[static_cast<std::size_t>(i)] +
                    zs[static_cast<std::size_t>(i + k)]);
  }
  if (ts.size() < 5) throw NotFound{std::string("too little surface lateral of the ") +
                                    (sideSign < 0 ? "right" : "left") + " alar base to find the alar groove"};
  const std::vector<double> sm = smoothed(ts, turns, 1.0);
  std::size_t best = 0;
  for (std::size_t i = 1; i < sm.size(); ++i)
    if (sm[i] > sm[best]) best = i;
  if (sm[best] < 0.05)
    throw NotFound{std::string("no alar-facial groove (concave turn) on the ") + (sideSign < 0 ? "right" : "left") +
                   " side 0-14 mm lateral of the alar base"};
  const double d = parabolaVertex(ts, sm, best, 1.0, true);
  // The profile must be whole over the search, from the alar base (offset 0) to 14 mm out: a gap wider than 1 mm may
  // hide the groove, and the strongest turn found is then another (fran_cut's right side, 3 noise seeds of 5: a hole
  // 3-5 mm beside the ala, and a weak turn on the cheek 14 mm out, alar width 49 mm instead of 35-41; a fourth seed:
  // the turn at the ala's own edge just before the hole).
  {
    const auto hole = [&](double from, double to) {
      std::ostringstream why;
      why << "a hole in the scan beside the " << (sideSign < 0 ? "right" : "left") << " ala (" << from << "-" << to
          << " mm lateral of the alar base) may hide its groove";
      throw NotFound{why.str()};
    };
    double last = 0.0;  // the alar base
    for (const double off : offs) {
      if (off < 0.0) continue;
      if (off - last > 1.0 + 1e-9) hole(last, off);
      last = off;
      if (off > 14.0) break;
    }
    const double end = 14.0 + 2.0 * step;  // the profile's end
    if (last <= 14.0 && end - last > 1.0 + 1e-9) hole(last, end);
  }
  // Its depth: the deepest point of the averaged profile within ±2 mm (the groove's bottom). The ala's side is a
  // wall on a booth scan (z drops ~9 mm within 1 mm of x), so the z at the turn itself would flip between the
  // wall's top and foot from one scan to the next.
  double zMin = std::numeric_limits<double>::infinity();
  bool inner = false, outer = false;
  for (std::size_t i = 0; i < offs.size(); ++i) {
    const double off = offs[i] - d;
    if (std::abs(off) <= 2.0) zMin = std::min(zMin, zs[i]);
    inner = inner || (off >= -2.0 && off <= -1.0);
    outer = outer || (off >= 1.0 && off <= 2.0);
  }
  if (!std::isfinite(zMin)) throw NotFound{"no surface at the alar groove"};
  return {{subalare.x() + sideSign * d, yLevel, zMin}, inner && outer};
}

// The columella tangent: the unit direction (forward, +z) of the line through sn that touches the nose's midline
// underside from below (the columella-lobule's lowest line; clinically the tangent from sn to the columella). The
// underside is sampled by rays up from under the nose (z from sn + 1 mm to the tip) and rays back from in front (y
// from sn to the tip); the tangent is the sample ahead of sn with the lowest elevation seen from sn. A line fitted to
// the underside instead turns with the few millimetres next to sn that a booth at face height scans (3 mm of 13 on
// fran_cut, 1.5° SD between noise seeds, and fast with sn's own placement); the touching line's direction is set by
// a point 5-15 mm ahead.
Vector3d columellaDirection(const FaceSurface& s, const Vector3d& sn, const Vector3d& prn, double step) {
  const double depth = prn.z() - sn.z();
  if (depth < 3) throw NotFound{"the nose tip is not ahead of the subnasale (no columella to follow)"};
  std::vector<Vector3d> pts;
  const auto keep = [&](const std::optional<Vector3d>& p) {
    if (p && p->y() >= sn.y() - 0.5 && p->y() <= prn.y() && p->z() >= sn.z() + 1.0) pts.push_back(yz(*p));
  };
  for (double z = sn.z() + 1.0; z <= prn.z() + 1e-9; z += step) {
    const Vector3d origin(0, sn.y() - 1.0, z);
    keep(s.ray(origin, {0, 1, 0}, prn.y() - origin.y()));
  }
  for (double y = sn.y(); y <= prn.y() + 1e-9; y += step) keep(s.front(0, y));
  if (pts.size() < 5) throw NotFound{"too few surface samples under the nose to find the columella tangent"};
  const Vector3d o = yz(sn);
  const Vector3d* best = nullptr;
  double bestElev = std::numeric_limits<double>::infinity();
  for (const auto& p : pts) {
    const double elev = std::atan2(p.y() - o.y(), p.z() - o.z());
    if (elev < bestElev) {
      bestElev = elev;
      best = &p;
    }
  }
  if (best->z() - o.z() < 3.0)
    throw NotFound{"the nose's underside is lowest within 3 mm of the subnasale (no columella ahead of it)"};
  return (*best - o).normalized();
}

struct SymmetryResult {
  double rms = 0;
  std::array<double, 6> regionRms{};
  std::array<int, 6> regionCount{};
  int count = 0;
};

SymmetryResult symmetry(const FaceSurface& s, const std::array<Vector3d, landmarks::kPointCount>& P,
                        const landmarks::LandmarkSet& set, const MeasureOptions& o) {
  const Mesh& m = s.mesh();
  const MatX3d N = vertexNormals(m);
  const double xMin = std::min(P[0].x(), P[16].x()), xMax = std::max(P[0].x(), P[16].x());
  double browTop = -1e9;
  for (int i = 17; i <= 26; ++i) browTop = std::max(browTop, P[static_cast<std::size_t>(i)].y());
  const double yTop = set[pt::kHairlineCentre].usable() ? P[68].y() : browTop + 25.0;
  const double yBottom = P[8].y();
  const double lidLow = std::min({P[40].y(), P[41].y(), P[46].y(), P[47].y()});
  const double noseHalf = std::max(std::abs(P[31].x()), std::abs(P[35].x())) + 3.0;
  const double mouthHalf = std::max(std::abs(P[48].x()), std::abs(P[54].x())) + 5.0;
  std::vector<int> idx;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Vector3d v = m.V.row(i).transpose();
    if (v.x() < xMin || v.x() > xMax || v.y() < yBottom || v.y() > yTop) continue;
    if (N(i, 2) <= o.frontalMinNormalZ) continue;
    idx.push_back(static_cast<int>(i));
  }
  SymmetryResult r;
  std::array<double, 6> sum{};
  double total = 0;
  for (int i : idx) {
    const Vector3d v = m.V.row(i).transpose();
    const auto seen = s.front(v.x(), v.y());
    if (!seen || (*seen - v).norm() > 0.5) continue;  // hidden (eyeball behind a lid, mouth interior, under the nose)
    const Vector3d mirrored(-v.x(), v.y(), v.z());
    const auto hit = s.tree().closest(mirrored, o.symmetryMaxMm);
    if (hit.face < 0) continue;
    const double d2 = hit.distance * hit.distance;
    const double ax = std::abs(v.x());
    int region = 5;  // cheeks and the rest
    if (ax <= noseHalf && v.y() >= P[33].y() - 1.0 && v.y() <= P[27].y()) region = 2;
    else if (ax <= mouthHalf && v.y() >= P[57].y() - 3.0 && v.y() < P[33].y() - 1.0) region = 3;
    else if (ax <= mouthHalf && v.y() < P[57].y() - 3.0) region = 4;
    else if (v.y() > browTop) region = 0;
    else if (v.y() >= lidLow - 6.0) region = 1;
    sum[static_cast<std::size_t>(region)] += d2;
    ++r.regionCount[static_cast<std::size_t>(region)];
    total += d2;
    ++r.count;
  }
  if (r.count == 0) throw NotFound{"no frontal vertex of the face could be compared with its mirror image"};
  r.rms = std::sqrt(total / r.count);
  for (std::size_t k = 0; k < 6; ++k)
    r.regionRms[k] = r.regionCount[k] > 0 ? std::sqrt(sum[k] / r.regionCount[k]) : std::nan("");
  return r;
}

}  // namespace

double angleBetweenDeg(const Vector3d& u, const Vector3d& v) {
  const double nu = u.norm(), nv = v.norm();
  if (!(nu > 0) || !(nv > 0)) throw InvalidInputError("angleBetweenDeg: a direction has zero length");
  // atan2 of |u×v| and u·v: accurate near 0 and 180 degrees too.
  return std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / kPi;
}

double angleDeg(const Vector3d& a, const Vector3d& vertex, const Vector3d& b) {
  if ((a - vertex).norm() == 0 || (b - vertex).norm() == 0)
    throw InvalidInputError("angleDeg: a ray end coincides with the angle's vertex");
  return angleBetweenDeg(a - vertex, b - vertex);
}

double sagittalAngleDeg(const Vector3d& a, const Vector3d& vertex, const Vector3d& b) {
  return angleDeg(yz(a), yz(vertex), yz(b));
}

std::vector<Measurement> anthropometryTable() {
  std::vector<Measurement> out;
  for (const RowSpec& s : rowSpecs()) {
    Measurement m;
    m.name = s.name;
    m.unit = s.unit;
    m.definition = s.definition;
    m.reference = s.reference;
    m.points = s.points;
    out.push_back(std::move(m));
  }
  return out;
}

double landmarkSdMm(double confidence, double scaleMm) {
  if (!(confidence > 0)) return std::numeric_limits<double>::infinity();
  return scaleMm * std::max(0.0, 1.0 / std::min(confidence, 1.0) - 1.0);
}

std::vector<Measurement> measureFace(const Mesh& mesh, const landmarks::LandmarkSet& set, const MeasureOptions& o) {
  if (!set.hasFrame) throw InvalidInputError("measureFace: the landmark set has no face frame (fit one first)");
  if (mesh.F.rows() == 0) throw InvalidInputError("measureFace: the mesh has no triangles");
  if (!(o.profileStepMm > 0 && o.profileStepMm <= 2) || !(o.symmetryMaxMm > 0) || !(o.tapeStepMm >= 0) || !(o.bridgeGapMm >= 0) ||
      !(o.frontalMinNormalZ > -1 && o.frontalMinNormalZ < 1) || !(o.landmarkSdPerConfidenceMm >= 0))
    throw InvalidInputError("measureFace: profileStepMm must be in (0, 2] mm, symmetryMaxMm > 0, tapeStepMm and bridgeGapMm >= 0, "
                            "frontalMinNormalZ in (-1, 1), landmarkSdPerConfidenceMm >= 0");
  validate(mesh);
  const FaceSurface s(mesh, set.frame);
  std::array<Vector3d, landmarks::kPointCount> P;
  for (int i = 0; i < landmarks::kPointCount; ++i)
    P[static_cast<std::size_t>(i)] =
        set[i].usable() ? set.faceMm(i) : Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double step = o.profileStepMm;

  // Surface-derived points, computed on first use (each may fail with NotFound).
  std::optional<Vector3d> glabella, pogonion;
  // Each side's groove, or why it was not found (nasal_tip_projection can do with one side).
  struct GrooveSearch {
    std::optional<AlarGroove> groove;
    std::string notFound;
  };
  std::optional<GrooveSearch> grooveR, grooveL;
  std::optional<std::pair<Vector3d, double>> tip;  // Goode's tip (y, z) and its projection
  std::optional<SymmetryResult> sym;
  std::optional<std::string> symFail;
  const auto getGlabella = [&]() {
    if (!glabella) {
      const double yTop = std::max(P[21].y(), P[22].y()) + 15.0;
      glabella = midlineExtreme(s, P[27].y() + 2.0, yTop, step, true, "glabella");
    }
    return *glabella;
  };
  const auto alarLevel = [&]() { return 0.5 * (P[31].y() + P[35].y()) + 2.0; };
  const auto searchGroove = [&](std::optional<GrooveSearch>& g, int base, double sideSign) -> const GrooveSearch& {
    if (!g) {
      g.emplace();
      try {
        g->groove = alarGroove(s, P[static_cast<std::size_t>(base)], alarLevel(), sideSign, step);
      } catch (const NotFound& e) {
        g->notFound = e.reason;
      }
    }
    return *g;
  };
  const auto getGrooves = [&]() {
    const GrooveSearch& r = searchGroove(grooveR, 31, -1.0);
    const GrooveSearch& l = searchGroove(grooveL, 35, +1.0);
    if (!r.groove) throw NotFound{r.notFound};
    if (!l.groove) throw NotFound{l.notFound};
    return std::make_pair(*r.groove, *l.groove);
  };
  const auto getPogonion = [&]() {
    if (!pogonion) {
      const Vector3d fold = labiomentalFold(s, P[8].y() + 2.0, P[57].y(), step);
      pogonion = midlineExtreme(s, P[8].y() + 1.0, fold.y(), step, true, "pogonion");
    }
    return *pogonion;
  };
  const auto getSymmetry = [&]() -> const SymmetryResult& {
    if (!sym) sym = symmetry(s, P, set, o);
    return *sym;
  };
  // A tape from a to b in the plane that contains the chord and `along`; taut: pulled taut towards the face frame's
  // z (SurfacePathOptions::tautOutward), as the mouth's tape is, so that it bridges the mouth slit's crease, which it
  // runs along near the corners and which a noisy scan resolves differently on every capture.
  const auto tape = [&](const Vector3d& a, const Vector3d& b, const Vector3d& along, bool taut) {
    try {
      SurfacePathOptions po;
      po.planeNormal = along;
      if (taut) po.tautOutward = Vector3d::UnitZ();
      po.tapeStepMm = o.tapeStepMm;
      po.bridgeGapMm = o.bridgeGapMm;
      return s.paths().path(a, b, po).lengthMm;
    } catch (const SolverError& e) {
      throw NotFound{e.what()};
    }
  };
  const auto surfacePath = [&](int a, int b, const Vector3d& along) {
    return tape(P[static_cast<std::size_t>(a)], P[static_cast<std::size_t>(b)], along, false);
  };
  const auto dist = [&](int a, int b) { return (P[static_cast<std::size_t>(a)] - P[static_cast<std::size_t>(b)]).norm(); };
  const auto mean2 = [&](int a, int b) { return Vector3d(0.5 * (P[static_cast<std::size_t>(a)] + P[static_cast<std::size_t>(b)])); };
  const auto thirds = [&]() {
    const Vector3d g = getGlabella();
    return std::array<double, 3>{P[68].y() - g.y(), g.y() - P[33].y(), P[33].y() - P[8].y()};
  };
  const auto fifths = [&]() {
    return std::array<double, 5>{P[36].x() - P[71].x(), P[39].x() - P[36].x(), P[42].x() - P[39].x(),
                                 P[45].x() - P[42].x(), P[72].x() - P[45].x()};
  };
  // Goode's tip on the midline profile (nasalTip) and its distance from the line n - ac, both in (y, z).
  const auto goodeTip = [&]() -> std::pair<Vector3d, double> {
    if (tip) return *tip;
    // ac: the mean of the grooves found whose bottom is on the scan (Goode measured on a lateral photograph: one
    // side serves).
    const GrooveSearch& gr = searchGroove(grooveR, 31, -1.0);
    const GrooveSearch& gl = searchGroove(grooveL, 35, +1.0);
    Vector3d sum = Vector3d::Zero();
    int used = 0;
    for (const GrooveSearch* g : {&gr, &gl})
      if (g->groove && g->groove->bottomSeen) {
        sum += g->groove->point;
        ++used;
      }
    if (used == 0)
      throw NotFound{!gr.groove ? gr.notFound
                     : !gl.groove
                         ? gl.notFound
                         : std::string("the alar grooves' bottoms are not on the scan (holes beside the alae)")};
    const Vector3d ac = yz(Vector3d(sum / used));
    const Vector3d n = yz(P[27]);
    const Vector3d prn = yz(nasalTip(s, n, ac, P[33].y(), 0.5 * (P[27].y() + P[30].y()), step));
    const Vector3d u = (ac - n).normalized();
    const Vector3d w = prn - n;
    tip = std::make_pair(prn, (w - w.dot(u) * u).norm());
    return *tip;
  };

  std::vector<std::function<double()>> compute = {
      [&] { return dist(39, 42); },
      [&] { return surfacePath(39, 42, Vector3d::UnitZ()); },
      [&] { return dist(36, 39); },
      [&] { return dist(42, 45); },
      [&] { return (mean2(37, 38) - mean2(40, 41)).norm(); },
      [&] { return (mean2(43, 44) - mean2(46, 47)).norm(); },
      [&] { return dist(27, 30); },
      [&] { return surfacePath(27, 30, Vector3d::UnitX().cross(P[30] - P[27])); },
      [&] { return goodeTip().second; },
      [&] {
        const auto [prn, projection] = goodeTip();
        return projection / (prn - yz(P[27])).norm();
      },
      [&] { return sagittalAngleDeg(getGlabella(), P[27], P[30]); },
      [&] {
        const Vector3d c = columellaDirection(s, P[33], P[30], step);
        return angleBetweenDeg(c, yz(P[51]) - yz(P[33]));
      },
      [&] {
        const auto [r, l] = getGrooves();
        return l.point.x() - r.point.x();
      },
      [&] { return dist(48, 54); },
      [&] {
        const double y = 0.5 * (P[51].y() + P[62].y());
        const auto front = s.front(0, y);
        if (!front) throw NotFound{"no surface on the midline at the upper vermilion's middle"};
        return tape(P[48], *front, Vector3d::UnitZ(), true) + tape(*front, P[54], Vector3d::UnitZ(), true);
      },
      [&] { return dist(51, 62); },
      [&] { return dist(66, 57); },
      [&] {
        // The pogonion's distance ahead of the line through the nasion and the soft-tissue A point (dlib's 33 where
        // the upper lip's profile has no concavity), in the mid-sagittal plane.
        const Vector3d n = yz(P[27]);
        const Vector3d a = yz(softTissueA(s, P[33], P[51].y()).value_or(P[33]));
        if (!((n - a).norm() > 1.0)) throw NotFound{"the nasion and the upper lip's point coincide"};
        const Vector3d ahead = Vector3d::UnitX().cross((n - a).normalized());  // x cross up: out of the face
        return ahead.dot(yz(getPogonion()) - n);
      },
      [&] { return dist(4, 12); },
      [&] { return thirds()[0]; },
      [&] { return thirds()[1]; },
      [&] { return thirds()[2]; },
  };
  for (int k = 0; k < 3; ++k)
    compute.push_back([&, k] {
      const auto t = thirds();
      return t[static_cast<std::size_t>(k)] / (t[0] + t[1] + t[2]);
    });
  for (int k = 0; k < 5; ++k) compute.push_back([&, k] { return fifths()[static_cast<std::size_t>(k)]; });
  for (int k = 0; k < 5; ++k)
    compute.push_back([&, k] {
      const auto f = fifths();
      return f[static_cast<std::size_t>(k)] / (0.5 * (f[1] + f[3]));
    });
  compute.push_back([&] { return getSymmetry().rms; });
  for (int k = 0; k < 6; ++k)
    compute.push_back([&, k] {
      const SymmetryResult& r = getSymmetry();
      if (r.regionCount[static_cast<std::size_t>(k)] == 0)
        throw NotFound{"no frontal vertex of this region could be compared with its mirror image"};
      return r.regionRms[static_cast<std::size_t>(k)];
    });

  std::vector<Measurement> out = anthropometryTable();
  if (out.size() != compute.size())
    throw SolverError("measureFace: internal: " + std::to_string(out.size()) + " rows but " +
                      std::to_string(compute.size()) + " computations");
  for (std::size_t i = 0; i < out.size(); ++i) {
    Measurement& m = out[i];
    if (!o.surfaceDistances && m.name.ends_with("_surface")) {
      m.reason = "along-surface distances are off (MeasureOptions::surfaceDistances)";
      continue;
    }
    std::string missing;
    for (int p : m.points)
      if (!set[p].usable()) {
        if (!missing.empty()) missing.append(", ");
        missing.append(pointLabel(p));
      }
    if (!missing.empty()) {
      m.reason = "missing landmark " + missing;
      continue;
    }
    // A point the scan did not show (an extra point placed from facial proportions: no hairline above a bald or cut
    // forehead, no ear in view) would make the row echo the proportions, not the face: the row is invalid, its
    // reason naming the point first (the report's note column shows the start).
    std::string guessed;
    for (int p : m.points)
      if (set[p].hasFlag("proportions")) {
        if (!guessed.empty()) guessed.append(", ");
        guessed.append(pointLabel(p));
      }
    if (!guessed.empty()) {
      m.reason = guessed + (guessed.find(',') == std::string::npos ? " is" : " are") +
                 " not on this scan (placed from facial proportions)";
      continue;
    }
    try {
      const double v = compute[i]();
      if (!std::isfinite(v)) {
        m.reason = "the value is not finite (degenerate landmark positions)";
        continue;
      }
      m.value = v;
      m.valid = true;
    } catch (const NotFound& e) {
      m.reason = e.reason;
    } catch (const InvalidInputError& e) {
      m.reason = e.what();
    }
  }

  // The landmark term: each valid row re-evaluated with one point moved by ±σ_j along each face-frame axis (the
  // surface-derived points recomputed each time, since they are found from the landmarks); a side whose evaluation
  // fails (a profile search that no longer finds its feature) leaves a one-sided difference; both failing leave the
  // row's term unknown.
  if (o.landmarkUncertainty) {
    const auto evaluate = [&](std::size_t i, double& v) {
      glabella.reset();  // the surface-derived points are searched from the (moved) landmarks
      grooveR.reset();
      grooveL.reset();
      tip.reset();
      pogonion.reset();
      try {
        v = compute[i]();
        return std::isfinite(v);
      } catch (const NotFound&) {
        return false;
      } catch (const InvalidInputError&) {
        return false;
      }
    };
    for (std::size_t i = 0; i < out.size(); ++i) {
      Measurement& m = out[i];
      if (!m.valid || m.name.starts_with("symmetry")) continue;
      double sum = 0.0;
      bool known = true;
      std::vector<int> points = m.points;
      std::sort(points.begin(), points.end());
      points.erase(std::unique(points.begin(), points.end()), points.end());
      for (int p : points) {
        const double sd = landmarkSdMm(set[p].confidence, o.landmarkSdPerConfidenceMm);
        if (!(sd > 0)) continue;
        Vector3d& q = P[static_cast<std::size_t>(p)];
        const Vector3d keep = q;
        for (int axis = 0; axis < 3 && known; ++axis) {
          double up = 0, down = 0;
          q = keep;
          q[axis] += sd;
          const bool hasUp = evaluate(i, up);
          q = keep;
          q[axis] -= sd;
          const bool hasDown = evaluate(i, down);
          if (hasUp && hasDown) sum += 0.25 * (up - down) * (up - down);
          else if (hasUp) sum += (up - m.value) * (up - m.value);
          else if (hasDown) sum += (down - m.value) * (down - m.value);
          else known = false;
        }
        q = keep;
      }
      m.landmarkUncertainty = known ? std::sqrt(sum) : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return out;
}

landmarks::LandmarkSet moveLandmarks(const landmarks::LandmarkSet& set, const Mesh& original, const MatX3d& editedV) {
  if (original.F.rows() == 0) throw InvalidInputError("moveLandmarks: the mesh has no triangles");
  if (editedV.rows() != original.V.rows())
    throw InvalidInputError("moveLandmarks: the edited mesh has " + std::to_string(editedV.rows()) +
                            " vertices, the original " + std::to_string(original.V.rows()));
  if (!editedV.allFinite()) throw InvalidInputError("moveLandmarks: the edited vertices are not all finite");
  const ClosestPointQuery tree(original);
  landmarks::LandmarkSet out = set;
  for (int i = 0; i < landmarks::kPointCount; ++i) {
    landmarks::Landmark& lm = out[i];
    if (lm.source == landmarks::Source::Missing || !lm.rigMm.allFinite()) continue;
    if (lm.hasFlag("off-scan")) continue;
    const auto hit = tree.closest(lm.rigMm);
    Vector3d d = Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const int v = original.F(hit.face, k);
      d += hit.barycentric[k] * (editedV.row(v) - original.V.row(v)).transpose();
    }
    lm.rigMm += d;
  }
  return out;
}

std::vector<Measurement> measurementSpread(const std::vector<std::vector<Measurement>>& scans) {
  if (scans.size() < 2)
    throw InvalidInputError("measurementSpread: needs the measurements of at least 2 scans, got " +
                            std::to_string(scans.size()));
  for (std::size_t s = 1; s < scans.size(); ++s) {
    if (scans[s].size() != scans[0].size())
      throw InvalidInputError("measurementSpread: scan " + std::to_string(s) + " has " +
                              std::to_string(scans[s].size()) + " rows, scan 0 " + std::to_string(scans[0].size()));
    for (std::size_t i = 0; i < scans[0].size(); ++i)
      if (scans[s][i].name != scans[0][i].name)
        throw InvalidInputError("measurementSpread: row " + std::to_string(i) + " of scan " + std::to_string(s) +
                                " is " + scans[s][i].name + ", of scan 0 " + scans[0][i].name);
  }
  std::vector<Measurement> out = scans[0];
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::vector<double> v;
    for (const auto& scan : scans)
      if (scan[i].valid) v.push_back(scan[i].value);
    Measurement& m = out[i];
    m.landmarkUncertainty = std::nan("");  // a property of one scan, not of the spread
    if (v.size() < 2) {
      m.valid = false;
      m.value = m.uncertainty = std::nan("");
      m.reason = "valid in " + std::to_string(v.size()) + " of " + std::to_string(scans.size()) +
                 " scans (a spread needs 2)";
      continue;
    }
    double mean = 0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    double ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
    m.value = mean;
    m.uncertainty = std::sqrt(ss / static_cast<double>(v.size() - 1));
    m.valid = true;
    m.reason.clear();
  }
  return out;
}

}  // namespace facebooth::measure
