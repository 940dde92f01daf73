// Face and chin (paper section 3.5): masseter (cores "right"/"left"), apple cheeks (discs, "right"/"left"), chin,
// double chin.
#include "facebooth/core/error.hpp"
#include "parts.hpp"
#include "selection.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace facebooth::regions::detail {

Region selectMasseter(const FaceContext& face, const Preset& preset) {
  PartBuilder b("masseter", face, preset);
  // The paper: the right side from jaw points 3, 4 ("11, 12 on the other side" in the digest; the original names
  // 3-5 and 11-13 as the face points, and the mirror of 3, 4 is 13, 12, which we use).
  if (!b.require({3, 4, 6, 12, 13, 10, 21, 22, 31, 35, 48, 54, 71, 72})) return b.finish();
  const double lat = b.mm("lateral_mm"), med = b.mm("medial_mm"), below = b.mm("below_mm"), above = b.mm("above_mm");
  const double back = b.mm("back_mm"), front = b.mm("front_mm");
  const double tLat = b.mm("transition_lateral_mm"), tBelow = b.mm("transition_below_mm");
  const double tBack = b.mm("transition_back_mm"), tFront = b.mm("transition_front_mm");
  const double facing = b.value("max_facing_deg");
  struct Side {
    const char* name;
    int j1, j2, jaw6, lobe, corner, alar, brow;
    double out;  // -1 right (lateral = -x), +1 left
  };
  const Side sides[] = {{"right", 3, 4, 6, 71, 48, 31, 21, -1.0}, {"left", 13, 12, 10, 72, 54, 35, 22, 1.0}};
  for (const Side& s : sides) {
    const Eigen::Vector3d a = b.P(s.j1), c = b.P(s.j2);
    const double uMin = std::min(s.out * a.x(), s.out * c.x()), uMax = std::max(s.out * a.x(), s.out * c.x());
    const double yMin = std::min(a.y(), c.y()), yMax = std::max(a.y(), c.y());
    const double zMin = std::min(a.z(), c.z()), zMax = std::max(a.z(), c.z());
    // Core from the jaw points' x, y, z: a box about the segment 3-4 (13-12), reaching into the cheek medially. Either
    // jaw point may lie past the scan's edge (a face turned or seated off the axis leaves one jaw angle unlit: a hole
    // fit beyond the scan): the core grows from the other (spare seeds), so the part stays available on the surface
    // the scan has.
    b.addCore(s.name,
              b.candidates(
                  [&](const Eigen::Vector3d& v) {
                    const double u = s.out * v.x();
                    return u > uMin - med && u < uMax + lat && v.y() > yMin - below && v.y() < yMax + above &&
                           v.z() > zMin - back && v.z() < zMax + front;
                  },
                  facing),
              {Seed{a, "point " + std::to_string(s.j1), false, true},
               Seed{c, "point " + std::to_string(s.j2), false, true}},
              "masseter core");
  }
  // Transition: x from the earlobe 71, the mouth corner 48 and the alar point 31, y from jaw point 6 and 31, z from
  // point 21 (the front bound) and the earlobe (the back bound): the polygon earlobe-top, alar, mouth corner,
  // mouth corner at 6's height, earlobe-bottom.
  std::vector<std::vector<Eigen::Vector2d>> polys;
  std::vector<std::pair<double, double>> zr;
  for (const Side& s : sides) {
    const Eigen::Vector3d lobe = b.P(s.lobe), alar = b.P(s.alar), corner = b.P(s.corner), j6 = b.P(s.jaw6);
    const double xl = lobe.x() + s.out * tLat, yb = j6.y() - tBelow;
    polys.push_back({{xl, alar.y()}, alar.head<2>(), corner.head<2>(), {corner.x(), yb}, {xl, yb}});
    zr.emplace_back(lobe.z() - tBack, b.P(s.brow).z() + tFront);
  }
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        for (std::size_t k = 0; k < polys.size(); ++k)
                          if (v.z() > zr[k].first && v.z() < zr[k].second && insidePolygon(polys[k], v.head<2>()))
                            return true;
                        return false;
                      },
                      facing),
                  "masseter transition");
  return b.finish();
}

Region selectAppleCheeks(const FaceContext& face, const Preset& preset, const GeometrySliders& sliders) {
  PartBuilder b("apple_cheeks", face, preset);
  if (!b.require({73, 74, 39, 40, 41, 36, 48, 31, 42, 47, 46, 45, 54, 35})) return b.finish();
  double r = b.mm("radius_mm");
  if (const auto it = sliders.find("radius"); it != sliders.end()) {
    if (!std::isfinite(it->second) || it->second <= 0)
      throw InvalidInputError("apple_cheeks: the 'radius' slider must be a positive number of mm, got " +
                              std::to_string(it->second));
    r = it->second;
  }
  const double zh = b.mm("z_half_mm"), margin = b.mm("transition_margin_mm");
  const double facing = b.value("max_facing_deg");
  struct Side {
    const char* name;
    int centre;
    int poly[6];
  };
  // The paper's left polygon 42, 47, 46, 45, 54, 35 and its mirror for the right.
  const Side sides[] = {{"right", 73, {39, 40, 41, 36, 48, 31}}, {"left", 74, {42, 47, 46, 45, 54, 35}}};
  const double lidMargin = b.mm("lid_margin_mm");
  for (const Side& s : sides) {
    const Eigen::Vector3d c = b.P(s.centre);
    // A disc of radius p1 around 72 (x, y); z from 72. Added: never above the lower lid less lid_margin_mm (the
    // lid points are the polygon's 2nd and 3rd), so a malar point estimated near the eye does not move the lid.
    const double yMax = std::min(b.P(s.poly[1]).y(), b.P(s.poly[2]).y()) - lidMargin;
    if (c.y() >= yMax) {
      std::ostringstream n;
      n << "core \"" << s.name << "\": the malar point " << s.centre << " lies within " << lidMargin
        << " mm of the lower lid; the disc is cut " << lidMargin << " mm below the lid";
      b.note(n.str());
    }
    b.addCore(s.name,
              b.candidates(
                  [&](const Eigen::Vector3d& v) {
                    return (v.head<2>() - c.head<2>()).norm() < r && std::abs(v.z() - c.z()) < zh && v.y() < yMax;
                  },
                  facing),
              {Seed{c, "point " + std::to_string(s.centre)}}, "apple cheek disc");
  }
  std::vector<std::vector<Eigen::Vector2d>> polys;
  for (const Side& s : sides) {
    std::vector<Eigen::Vector2d> poly;
    for (const int i : s.poly) poly.push_back(b.P(i).head<2>());
    polys.push_back(std::move(poly));
  }
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        for (std::size_t k = 0; k < 2; ++k)
                          if (std::abs(v.z() - b.P(sides[k].centre).z()) < zh + margin &&
                              insidePolygon(polys[k], v.head<2>(), margin))
                            return true;
                        return false;
                      },
                      facing),
                  "apple cheek polygon");
  std::ostringstream n;
  n << "disc radius " << r << " mm; transition polygon grown by " << margin << " mm";
  b.note(n.str());
  return b.finish();
}

Region selectChin(const FaceContext& face, const Preset& preset) {
  PartBuilder b("chin", face, preset);
  if (!b.require({5, 8, 11})) return b.finish();
  const Eigen::Vector3d p8 = b.P(8), p5 = b.P(5), p11 = b.P(11);
  const double hw = b.mm("half_width_mm"), below = b.mm("below_mm"), above = b.mm("above_mm");
  const double back = b.mm("back_mm"), front = b.mm("front_mm");
  const double facing = b.value("max_facing_deg");
  // Core around point 8 (x, y, z).
  b.addCore("",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return std::abs(v.x() - p8.x()) < hw && v.y() > p8.y() - below && v.y() < p8.y() + above &&
                         v.z() > p8.z() - back && v.z() < p8.z() + front;
                },
                facing),
            {Seed{p8, "point 8"}}, "chin core");
  // Transition from 5, 8, 11 (x, y) and 8 (z): the polygon 5, (5.x, below 8), (11.x, below 8), 11.
  const double yb = p8.y() - b.mm("transition_below_mm");
  const std::vector<Eigen::Vector2d> poly{p5.head<2>(), {p5.x(), yb}, {p11.x(), yb}, p11.head<2>()};
  const double zLo = p8.z() - b.mm("transition_back_mm"), zHi = p8.z() + b.mm("transition_front_mm");
  b.setTransition(
      b.candidates(
          [&](const Eigen::Vector3d& v) { return v.z() > zLo && v.z() < zHi && insidePolygon(poly, v.head<2>()); },
          facing),
      "chin transition");
  return b.finish();
}

Region selectDoubleChin(const FaceContext& face, const Preset& preset) {
  PartBuilder b("double_chin", face, preset);
  if (!b.require({8, 71, 72, 75})) return b.finish();
  const Eigen::Vector3d p75 = b.P(75), p8 = b.P(8), lr = b.P(71), ll = b.P(72);
  const double hw = b.mm("half_width_mm"), below = b.mm("below_mm"), above = b.mm("above_mm");
  const double back = b.mm("back_mm"), front = b.mm("front_mm");
  const double facing = b.value("max_facing_deg");
  // Core around point 73 (our 75; x, y, z).
  b.addCore("",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return std::abs(v.x() - p75.x()) < hw && v.y() > p75.y() - below && v.y() < p75.y() + above &&
                         v.z() > p75.z() - back && v.z() < p75.z() + front;
                },
                facing),
            {Seed{p75, "point 75 (submental)"}}, "double chin core");
  // Transition: x from the earlobes 71 (both sides), y and z from 8 and 71: below 8's height (+ above_mm), above the
  // core's bottom, behind 8 (+ front_mm) and in front of the earlobes (- back_mm).
  const double tl = b.mm("transition_lateral_mm");
  const double xLo = std::min(lr.x(), ll.x()) - tl, xHi = std::max(lr.x(), ll.x()) + tl;
  const double yLo = p75.y() - b.mm("transition_below_mm"), yHi = p8.y() + b.mm("transition_above_mm");
  const double zLo = std::min(lr.z(), ll.z()) - b.mm("transition_back_mm"), zHi = p8.z() + b.mm("transition_front_mm");
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        return v.x() > xLo && v.x() < xHi && v.y() > yLo && v.y() < yHi && v.z() > zLo && v.z() < zHi;
                      },
                      facing),
                  "double chin transition");
  return b.finish();
}

}  // namespace facebooth::regions::detail
