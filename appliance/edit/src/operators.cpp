// The operators of the paper's section 3 (operators.hpp explains the field form). All geometry is done in the face
// frame (x = subject's right -> left, y up, z out of the face, mm) and the fields are rotated to the rig frame at
// the end.
#include "facebooth/edit/operators.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/points.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace facebooth::edit {
namespace {

namespace pt = landmarks::pt;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

// Rows of the face-frame field for the listed vertices, zero-initialised.
MatX3d zeros(const std::vector<int>& vertices) { return MatX3d::Zero(static_cast<Eigen::Index>(vertices.size()), 3); }

int rowOf(const std::vector<int>& vertices, int v) {
  auto it = std::lower_bound(vertices.begin(), vertices.end(), v);
  return static_cast<int>(it - vertices.begin());
}

// A smooth bump: 1 at s = 0 falling to 0 at |s| = 1 with zero slope at both ends (raised cosine).
double bump(double s) {
  s = std::min(std::abs(s), 1.0);
  return 0.5 * (1.0 + std::cos(kPi * s));
}

// A push tapering towards a core's sides, at u = 0 (the middle) .. 1 (a side): 1 up to `from`, then a raised cosine
// down to `to` at u = 1, reached flat.
double sideTaper(double u, double from, double to) {
  return u < from ? 1.0 : to + (1.0 - to) * bump((u - from) / (1.0 - from));
}

// The least-squares parabola y = a x^2 + b x + c through (x_i, y_i).
Eigen::Vector3d fitParabola(const std::vector<double>& x, const std::vector<double>& y) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(x.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) << x[i] * x[i], x[i], 1.0;
    b(static_cast<Eigen::Index>(i)) = y[i];
  }
  return A.colPivHouseholderQr().solve(b);
}
double evalParabola(const Eigen::Vector3d& p, double x) { return (p(0) * x + p(1)) * x + p(2); }

constexpr double kLidCornerBlend = 0.3;  // lidField: the zero crossing at the eye corners, blended C1

// Eq. 3.3: the lid parabola through the four upper-lid points is refitted with the middle two moved up by 1 mm and
// the corners kept; the vertical displacement per mm of slider is the difference of the two parabolas, which is the
// parabola through (x_corner, 0), (x_mid1, 1), (x_mid2, 1), (x_corner2, 0) (the fit is linear in y). It is scaled to
// 1 at its crest and clipped at 0 outside the corners (a parabola continued past the corners would pull the skin
// beyond the eye down), the clip blended smooth (below).
void lidField(const regions::FaceContext& face, const std::vector<int>& core, const std::vector<int>& all,
              const std::array<int, 4>& lid, MatX3d& field) {
  std::vector<double> xs, ys{0.0, 1.0, 1.0, 0.0};
  for (int i : lid) xs.push_back(face.point(i).x());
  const Eigen::Vector3d g = fitParabola(xs, ys);
  const double x0 = std::min(xs.front(), xs.back()), x1 = std::max(xs.front(), xs.back());
  double crest = 0;
  for (int s = 0; s <= 100; ++s) crest = std::max(crest, evalParabola(g, x0 + (x1 - x0) * s / 100.0));
  if (!(crest > 1e-6)) throw InvalidInputError("eyes: the lid points 36-39 / 42-45 do not form an arc");
  // The parabola crosses zero at the eye corners with a slope, inside the core (which reaches 3 mm beyond them), and
  // cut off there at 0 it kinked the lid by up to 7 degrees at a third of the range on the scans (mediapipe, at the
  // outer corner). The cut is blended C1 over |p| < δ = kLidCornerBlend of the crest: there max(0, p) is replaced
  // by (p + δ)² / 4δ, so the corners themselves rise by δ/4 of the lid's move.
  const double delta = kLidCornerBlend;
  for (int v : core) {
    const double p = evalParabola(g, face.V(v, 0)) / crest;
    const double dy = p >= delta ? p : p <= -delta ? 0.0 : (p + delta) * (p + delta) / (4.0 * delta);
    field(rowOf(all, v), 1) = dy;
  }
}

const std::vector<int>& coreOf(const regions::Region& region, const std::string& name) {
  auto it = region.cores.find(name);
  if (it == region.cores.end())
    throw InvalidInputError(region.part + ": the region has no core '" + name + "'");
  return it->second;
}

// Rotation fields about the face-frame x axis through `pivot` for an angle t where +t turns the part "up/forward"
// (see controls.cpp): R(-t) r = r - sin t K r + (1 - cos t) K^2 r with K r = e_x x r. Returns {-K r, K^2 r}.
void rotationFields(const regions::FaceContext& face, const std::vector<int>& all, const Vector3d& pivot,
                    const std::vector<double>& weight, MatX3d& sinField, MatX3d& cosField) {
  const Vector3d ex = Vector3d::UnitX();
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Vector3d r = face.V.row(all[k]).transpose() - pivot;
    const Vector3d kr = ex.cross(r);
    const Vector3d k2r = ex.cross(kr);
    sinField.row(static_cast<Eigen::Index>(k)) = -weight[k] * kr.transpose();
    cosField.row(static_cast<Eigen::Index>(k)) = weight[k] * k2r.transpose();
  }
}

// Radial weight of the core around `centre`: 1 there, a raised cosine to 0 at the farthest core vertex.
std::vector<double> radialWeight(const regions::FaceContext& face, const std::vector<int>& all,
                                 const Vector3d& centre, bool planar) {
  std::vector<double> r(all.size());
  double rmax = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    Vector3d d = face.V.row(all[k]).transpose() - centre;
    if (planar) d.z() = 0;
    r[k] = d.norm();
    rmax = std::max(rmax, r[k]);
  }
  std::vector<double> w(all.size(), 1.0);
  if (rmax > 0)
    for (std::size_t k = 0; k < all.size(); ++k) w[k] = bump(r[k] / rmax);
  return w;
}

// The forehead cross's two bars (added; the paper gives the cross, not how its bars blend): each slider pushes its
// own bar's strip at full weight and fades out along the other bar's arms with a C1 smoothstep over kCrossFadeMm of
// surface distance (scaled with the face; 30 mm: 15 mm left the vertical slider at 4-56 degrees over the five scans,
// 30 mm at 7-23). The vertical strip is the vertical bar proper (the "vertical" core within the region's
// vertical_bar_half_width of its centre line, with the crossing; the fillets at the inner corners fade like the
// arms), the horizontal one the "horizontal" arms plus the crossing's rows (y within the arms' extent), so the
// crossing takes both pushes. Before, the weights were a partition of unity (w_h = 1 - w_v) smoothed over a few
// rings: each slider's field dropped from full to zero within ~3 mm inside the core (the other bar was pinned), and
// a third of the range kinked that ramp by 17-44 degrees on the scans (horizontal now 4.4-7.1, vertical 7-23).
constexpr double kCrossFadeMm = 30.0;
constexpr double kBarTaperFrom = 0.5, kBarTaperTo = 0.5;  // the vertical push across the bar (crossWeights)
void crossWeights(const regions::FaceContext& face, const regions::Region& region, const std::vector<int>& all,
                  std::vector<double>& wv, std::vector<double>& wh) {
  const std::vector<int>& vertical = coreOf(region, "vertical");
  const std::vector<int>& horizontal = coreOf(region, "horizontal");
  const std::size_t nv = static_cast<std::size_t>(face.V.rows());
  double yLo = std::numeric_limits<double>::infinity(), yHi = -yLo;
  for (int v : horizontal) {
    yLo = std::min(yLo, face.V(v, 1));
    yHi = std::max(yHi, face.V(v, 1));
  }
  std::vector<char> inAll(nv, 0);
  for (int v : all) inAll[static_cast<std::size_t>(v)] = 1;
  const double fade = face.mm(kCrossFadeMm);
  // The weight over `all` of the surface distance (within `all`) from a strip of it.
  const auto weights = [&](const std::vector<int>& strip) {
    std::vector<double> d(nv, std::numeric_limits<double>::infinity());
    for (int v : strip)
      if (inAll[static_cast<std::size_t>(v)]) d[static_cast<std::size_t>(v)] = 0;
    regions::edgePathDistances(face, d, &inAll, fade);
    std::vector<double> w(all.size(), 0.0);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const double t = d[static_cast<std::size_t>(all[k])] / fade;
      w[k] = t >= 1.0 ? 0.0 : 1.0 - t * t * (3.0 - 2.0 * t);
    }
    return w;
  };
  std::vector<int> crossing = horizontal;
  for (int v : vertical)
    if (face.V(v, 1) >= yLo && face.V(v, 1) <= yHi) crossing.push_back(v);
  // The vertical slider's full-weight strip is the bar proper; the fillets at the cross's inner corners fade like
  // the arms (at full weight their curved borders met the band with the bar's whole push: 8-10 degrees there on
  // three of the five scans).
  std::vector<int> bar;
  const auto x0 = region.geometry.find("vertical_bar_x"), hw = region.geometry.find("vertical_bar_half_width");
  if (x0 != region.geometry.end() && hw != region.geometry.end()) {
    for (int v : vertical)
      if (std::abs(face.V(v, 0) - x0->second) < hw->second) bar.push_back(v);
  }
  wv = weights(bar.empty() ? vertical : bar);
  wh = weights(crossing);
  // Across the bar the vertical push tapers towards its sides: full over the middle half of its width, then a raised
  // cosine down to half at the bar's sides, reached flat; the fade beyond the bar starts from that half. The bar is
  // wide (its sides 31-35 mm off the midline on the scans), and above the arms its sides meet the band: at the full
  // push there, 5.6-7.3 degrees at a third of the range on three of the five scans, 2.9-4.5 with the taper.
  if (!bar.empty()) {
    for (std::size_t k = 0; k < all.size(); ++k) {
      const double u = std::min(std::abs(face.V(all[k], 0) - x0->second) / hw->second, 1.0);
      wv[k] *= sideTaper(u, kBarTaperFrom, kBarTaperTo);
    }
  }
}

constexpr double kLipBulgeSpan = 2.0;  // the lip fullness parabola's span in vermilion heights (operatorFields)
// The lip fullness tapers sideways: full over the middle 40 % of the core's width, then a raised cosine down to 60 %
// at the core's side ends, reached flat (operatorFields).
constexpr double kLipTaperFrom = 0.4, kLipTaperTo = 0.6;
// The profile's curvature grows as 1/h² with the lip's height h at the midline (its crest is the slider's value
// whatever the height): below this height (mm at the reference face) the crest's lead over the borders shrinks as
// (h / kLipMinHeightMm)², so the curvature stays that of a lip this high (operatorFields). fran360's smiling upper
// lip is 1.9 mm high (1.8 at the reference face); the other shared scans' lips are 3.0-9.7 mm there.
constexpr double kLipMinHeightMm = 2.5;
// The lip fullness profile at s, the normalised height from the contact line (0) to the vermilion-skin border (1),
// 1 at the crest (s = 1/2): the parabola 1 - ((2s - 1) / span)² over the middle half of the height, and beyond a
// quarter of the height from either border its point mirror about that inflection, so both borders are reached flat
// (at 7/8 of the crest, with the parabola's curvature throughout).
double lipBulge(double s) {
  const auto parabola = [](double x) {
    const double u = (2.0 * x - 1.0) / kLipBulgeSpan;
    return 1.0 - u * u;
  };
  if (s < 0.25) return 2.0 * parabola(0.25) - parabola(0.5 - s);
  if (s > 0.75) return 2.0 * parabola(0.75) - parabola(1.5 - s);
  return parabola(s);
}

// The direction "along the normals" at the scale of the region: the vertex normals averaged with their
// neighbours' (kNormalSmoothing Jacobi sweeps over the 1-ring, the neighbours outside the core included) and
// normalised. A scan's per-vertex normals turn by several degrees from vertex to vertex (marching-cubes facets, a
// subdivided mesh's flat faces); pushing a plateau along them bends each triangle by p·dn/h — 9 degrees of dihedral
// change at 1.3 mm on the ICT head — while the surface's normal at the scale of a cheek or a jaw is smooth.
constexpr int kNormalRings = 12;
constexpr int kNormalSmoothing = 40;
MatX3d smoothNormals(const regions::FaceContext& face, const std::vector<int>& all) {
  // The vertices within kNormalSmoothing rings of the core take part; the others keep their normal.
  std::vector<int> local = all;
  std::vector<char> in(static_cast<std::size_t>(face.V.rows()), 0);
  for (int v : all) in[static_cast<std::size_t>(v)] = 1;
  std::vector<int> frontier = all;
  for (int ring = 0; ring < kNormalRings; ++ring) {
    std::vector<int> next;
    for (int v : frontier)
      for (int u : face.neighbours[static_cast<std::size_t>(v)])
        if (!in[static_cast<std::size_t>(u)]) {
          in[static_cast<std::size_t>(u)] = 1;
          next.push_back(u);
          local.push_back(u);
        }
    frontier.swap(next);
  }
  std::vector<int> row(static_cast<std::size_t>(face.V.rows()), -1);  // vertex -> row of `local`
  for (std::size_t k = 0; k < local.size(); ++k) row[static_cast<std::size_t>(local[k])] = static_cast<int>(k);
  MatX3d n(static_cast<Eigen::Index>(local.size()), 3), next(static_cast<Eigen::Index>(local.size()), 3);
  for (std::size_t k = 0; k < local.size(); ++k) n.row(static_cast<Eigen::Index>(k)) = face.N.row(local[k]);
  for (int it = 0; it < kNormalSmoothing; ++it) {
    for (std::size_t k = 0; k < local.size(); ++k) {
      Eigen::RowVector3d s = n.row(static_cast<Eigen::Index>(k));
      for (int u : face.neighbours[static_cast<std::size_t>(local[k])]) {
        const int r = row[static_cast<std::size_t>(u)];
        if (r >= 0) s += n.row(r); else s += face.N.row(u);
      }
      const double len = s.norm();
      next.row(static_cast<Eigen::Index>(k)) = len > 0 ? Eigen::RowVector3d(s / len) : n.row(static_cast<Eigen::Index>(k));
    }
    n.swap(next);
  }
  MatX3d out(static_cast<Eigen::Index>(all.size()), 3);
  for (std::size_t k = 0; k < all.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = n.row(static_cast<Eigen::Index>(k));
  return out;
}

// "Along the normals" for a plateau push: the subset's area-weighted MEAN normal (one direction per core). A
// reconstructed scan's surface folds back on itself under the chin and the jaw and is rough at the scale of its
// triangles, so per-vertex directions — even smoothed over a few millimetres — differ by tens of degrees between
// neighbours there and a 1.6 mm push turns triangles over (chin projection on fran_cut), while one direction moves
// the core rigidly and cannot fold it; the band carries the rest. `perVertex` keeps the smoothed per-vertex normals
// where the operator means a swelling (the nose tip's size).
MatX3d normalField(const regions::FaceContext& face, const std::vector<int>& all, const std::vector<int>& subset,
                   const std::vector<double>* weight, double sign = 1.0, bool perVertex = false) {
  Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
  for (int v : subset) mean += face.N.row(v);
  if (mean.norm() > 0) mean.normalize();
  // The smoothed per-vertex normals only where they are used (they cost 40 sweeps over the core and 12 rings).
  const MatX3d normals = perVertex || mean.norm() == 0 ? smoothNormals(face, all) : MatX3d();
  MatX3d f = zeros(all);
  for (int v : subset) {
    const int r = rowOf(all, v);
    const double w = weight ? (*weight)[static_cast<std::size_t>(r)] : 1.0;
    f.row(r) = sign * w * (perVertex || mean.norm() == 0 ? Eigen::RowVector3d(normals.row(r)) : mean);
  }
  return f;
}

MatX3d directionField(const std::vector<int>& all, const Vector3d& dir, const std::vector<double>* weight) {
  MatX3d f = zeros(all);
  for (std::size_t k = 0; k < all.size(); ++k)
    f.row(static_cast<Eigen::Index>(k)) = (weight ? (*weight)[k] : 1.0) * dir.transpose();
  return f;
}

}  // namespace

OperatorFields operatorFields(const ControlSpec& spec, const regions::FaceContext& face,
                              const regions::Region& region) {
  if (!region.available()) throw InvalidInputError(spec.name + ": " + region.unavailable);
  OperatorFields out;
  out.vertices = region.allCore();
  const std::vector<int>& all = out.vertices;
  if (all.empty()) throw InvalidInputError(spec.name + ": the region '" + region.part + "' is empty on this scan");
  std::vector<MatX3d>& f = out.fields;
  const std::string& c = spec.name;

  if (c == "eyes") {
    // Eq. 3.3 per eye; field 0 = the right eye (slider size + right), field 1 = the left (size + left).
    MatX3d right = zeros(all), left = zeros(all);
    lidField(face, coreOf(region, "right"), all, {36, 37, 38, 39}, right);
    lidField(face, coreOf(region, "left"), all, {42, 43, 44, 45}, left);
    f = {right, left};
  } else if (c == "nose_bridge") {
    // Eq. 3.7-3.8: in the sagittal plane rotated so that nasion -> tip is the z' axis, p1 shifts the fitted dorsum
    // curves along y' (a uniform displacement perpendicular to the nasion-tip line, out of the face) and p2 turns
    // them about the nasion (the change of theta).
    const Vector3d n27 = face.point(pt::kNasion), n30 = face.point(pt::kPronasale);
    Vector3d u(0, n30.y() - n27.y(), n30.z() - n27.z());
    if (u.norm() < 1e-6) throw InvalidInputError("nose_bridge: nasion and pronasale coincide");
    u.normalize();
    Vector3d perp = Vector3d::UnitX().cross(u);
    if (perp.z() < 0) perp = -perp;
    std::vector<double> ones(all.size(), 1.0);
    MatX3d s = zeros(all), k2 = zeros(all);
    rotationFields(face, all, n27, ones, s, k2);
    f = {directionField(all, perp, nullptr), s, k2};
  } else if (c == "nose_tip") {
    // Eq. 3.9-3.10 with the tip band widened (regions); the paper's p2 (projection), p3 (up/down rotation) and p4
    // (along the normals) as sliders, weighted toward pronasale so that the tip moves and its border follows.
    const Vector3d tip = face.point(pt::kPronasale);
    const std::vector<double> w = radialWeight(face, all, tip, false);
    const Vector3d pivot = 0.5 * (face.point(pt::kSubalareRight) + face.point(pt::kSubalareLeft));
    MatX3d s = zeros(all), k2 = zeros(all);
    rotationFields(face, all, pivot, w, s, k2);
    f = {directionField(all, Vector3d::UnitZ(), &w), s, k2, normalField(face, all, all, &w, 1.0, true)};
  } else if (c == "nose_tip_curvature") {
    // The paper's p1: the tip's profile parabola in y-z about pronasale changes its curvature: z moves by
    // k (1 - ((y - y30)/h)^2), h the core's half height, fading sideways with the radial weight.
    const Vector3d tip = face.point(pt::kPronasale);
    const std::vector<double> w = radialWeight(face, all, tip, false);
    double h = 0;
    for (int v : all) h = std::max(h, std::abs(face.V(v, 1) - tip.y()));
    MatX3d z = zeros(all);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const double t = h > 0 ? (face.V(all[k], 1) - tip.y()) / h : 0.0;
      z(static_cast<Eigen::Index>(k), 2) = std::max(0.0, 1.0 - t * t) * std::sqrt(w[k]);
    }
    f = {z};
  } else if (c == "alae") {
    // The paper moves the wings along their normals. On a real nose the normals of a wing turn through almost
    // 180 degrees from the alar-facial groove over the rim into the nostril, so a normal push of the whole core
    // pulls the rim apart (folds at 2 mm on the ICT head). "Width" is a lateral move: each wing translates away from
    // the midline (face x), its shape kept.
    MatX3d lateral = zeros(all);
    for (const auto& [side, sign] : {std::pair{"right", -1.0}, std::pair{"left", 1.0}})
      for (int v : coreOf(region, side)) lateral(rowOf(all, v), 0) = sign;
    f = {lateral};
  } else if (c == "upper_lip" || c == "lower_lip") {
    // Eq. 3.11-3.14. Fullness: the lip's y-z profile bulges forward, 1 mm at its crest (the middle of the normalised
    // height t between the lip's two borders) per mm of slider; projection: the lip translates in z. Changed: the
    // paper's bulge parabola 4 t (1 - t) ends at the two borders with slope 4 d / h: on a 3.9 mm high vermilion
    // (fran_cut) a 1 mm crest kinked the border by 27-52 degrees on the scans and +3 mm folded the whole lip. A
    // border crossed by a displacement *gradient* kinks whatever the band does, most of all at the contact line,
    // where the two lips meet in a folded crease (a shear of slope g turns a face by up to atan g). So the profile
    // (lipBulge) is a parabola of a quarter of the paper's curvature over the middle half of the lip that turns flat
    // towards both borders: the borders come forward by 7/8 of the crest as rigid strips (the everted vermilion of
    // a fuller lip), and the band carries a translation there, as it does for a projection.
    // Both borders are the lip lines at the vertex's x (regions::lipLines): the lips curve (Cupid's bow, the
    // contact line falling towards the corners), and a border taken as the height of 51 or 62 put its crease where
    // the profile has slope (fran360: 9.8 degrees at a third of the range on the contact crease 4 mm off the
    // midline). The region keeps the paper's boxes: a core bounded by the lines themselves did worse (up to 6.9
    // degrees on the ICT scan, where its border then ran along the open mouth), as did a profile fitted to the
    // box-clipped lines (a lower lip height, so a steeper profile: 11.7 on fran360). Sideways the fullness tapers
    // to 60 % at the core's ends (kLipTaperTo), as filler is placed: the paper's box ends the core across the lip
    // with the full bulge (Lee, with other noise seeds: up to 6.4 degrees at the side ends, 3.6 with the taper).
    // A lip under kLipMinHeightMm keeps that height's curvature (fran360's 1.9 mm smiling upper lip: 4.1-5.9
    // degrees over five noise seeds, on the core's side of the vermilion border at the midline; 2.3-2.9 capped).
    const bool upper = c == "upper_lip";
    const regions::LipLines lines = regions::lipLines(face);
    const regions::LipLine& contact = lines.contact;
    const regions::LipLine& border = upper ? lines.upperBorder : lines.lowerBorder;
    const double xm = face.point(upper ? pt::kLabialeSuperius : pt::kLabialeInferius).x();
    const double hm = border.at(xm) - contact.at(xm);  // > 0 upper, < 0 lower
    if (!(upper ? hm > 0 : hm < 0)) throw InvalidInputError(c + ": the lip's borders are out of order on this scan");
    // A thin lip's profile keeps the curvature of a kLipMinHeightMm lip: the crest still comes forward by the
    // slider, the borders by more than 7/8 of it (1 - bend / 8).
    const double bend = std::min(1.0, std::pow(std::abs(hm) / face.mm(kLipMinHeightMm), 2));
    double xMin = std::numeric_limits<double>::infinity(), xMax = -xMin;
    for (int v : coreOf(region, "")) {
      xMin = std::min(xMin, face.V(v, 0));
      xMax = std::max(xMax, face.V(v, 0));
    }
    MatX3d full = zeros(all);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const double x = face.V(all[k], 0);
      const double u = std::clamp(std::abs(2.0 * x - xMin - xMax) / std::max(xMax - xMin, 1e-9), 0.0, 1.0);
      const double w = sideTaper(u, kLipTaperFrom, kLipTaperTo);
      // The height floors at half the midline's, so where the lines converge the profile's slope stays bounded.
      const double lo = contact.at(x);
      const double h = std::copysign(std::max(std::abs(border.at(x) - lo), 0.5 * std::abs(hm)), hm);
      const double t = std::clamp((face.V(all[k], 1) - lo) / h, 0.0, 1.0);
      full(static_cast<Eigen::Index>(k), 2) = w * (1.0 - bend * (1.0 - lipBulge(t)));
    }
    f = {full, directionField(all, Vector3d::UnitZ(), nullptr)};
  } else if (c == "forehead") {
    std::vector<double> wv, wh;
    crossWeights(face, region, all, wv, wh);
    f = {normalField(face, all, all, &wv), normalField(face, all, all, &wh)};
  } else if (c == "masseter") {
    f = {normalField(face, all, coreOf(region, "right"), nullptr), normalField(face, all, coreOf(region, "left"), nullptr)};
  } else if (c == "apple_cheeks") {
    // A dome on each malar point: raised cosine of the in-plane distance, 1 mm at the centre per mm of slider.
    MatX3d right = zeros(all), left = zeros(all);
    MatX3d normals;  // smoothed per-vertex normals, only for a core without a mean normal
    for (const auto& [side, idx, dome] : {std::tuple{"right", pt::kMalarRight, &right},
                                         std::tuple{"left", pt::kMalarLeft, &left}}) {
      const std::vector<int>& core = coreOf(region, side);
      const Vector3d centre = face.point(idx);
      double rmax = 0;
      for (int v : core) rmax = std::max(rmax, (face.V.row(v).head<2>() - centre.head<2>().transpose()).norm());
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (int v : core) mean += face.N.row(v);
      if (mean.norm() > 0) mean.normalize();
      if (mean.norm() == 0 && normals.rows() == 0) normals = smoothNormals(face, all);
      for (int v : core) {
        const double r = (face.V.row(v).head<2>() - centre.head<2>().transpose()).norm();
        const Eigen::RowVector3d dir = mean.norm() > 0 ? mean : Eigen::RowVector3d(normals.row(rowOf(all, v)));
        dome->row(rowOf(all, v)) = (rmax > 0 ? bump(r / rmax) : 1.0) * dir;
      }
    }
    f = {right, left};
  } else if (c == "chin") {
    f = {normalField(face, all, all, nullptr), directionField(all, -Vector3d::UnitY(), nullptr)};
  } else if (c == "double_chin") {
    f = {normalField(face, all, all, nullptr, -1.0)};
  } else {
    throw InvalidInputError("no operator for control '" + c + "'");
  }
  // Face frame -> rig frame: d_rig = R^T d_face, i.e. row * R.
  const Eigen::Matrix3d& R = face.landmarks.frame.R;
  for (MatX3d& field : f) field = (field * R).eval();
  return out;
}

std::vector<double> operatorCoefficients(const ControlSpec& spec, const EditState& state) {
  const auto v = [&](const char* slider) { return state.value(spec.name, slider); };
  const auto rad = [](double deg) { return deg * kPi / 180.0; };
  const std::string& c = spec.name;
  if (c == "eyes") return {v("size") + v("right"), v("size") + v("left")};
  if (c == "nose_bridge") {
    const double t = rad(v("tilt"));
    return {v("height"), std::sin(t), 1.0 - std::cos(t)};
  }
  if (c == "nose_tip") {
    const double t = rad(v("rotation"));
    return {v("projection"), std::sin(t), 1.0 - std::cos(t), v("size")};
  }
  if (c == "nose_tip_curvature") return {v("curvature")};
  if (c == "alae") return {v("width")};
  if (c == "upper_lip" || c == "lower_lip") return {v("fullness"), v("projection")};
  if (c == "forehead") return {v("vertical"), v("horizontal")};
  if (c == "masseter") return {v("right"), v("left")};
  if (c == "apple_cheeks") return {v("right"), v("left")};
  if (c == "chin") return {v("projection"), v("length")};
  if (c == "double_chin") return {v("reduction")};
  throw InvalidInputError("no operator for control '" + c + "'");
}

}  // namespace facebooth::edit
