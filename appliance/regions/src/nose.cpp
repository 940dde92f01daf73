// Nose (paper section 3.2): the bridge (eqs. 3.4-3.6, cores "I" and "II"), the tip (eqs. 3.9, 3.10) and the alae
// (built like the tip's from 31/35, cores "right" and "left").
#include "parts.hpp"
#include "selection.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace facebooth::regions::detail {

Region selectNoseBridge(const FaceContext& face, const Preset& preset) {
  PartBuilder b("nose_bridge", face, preset);
  if (!b.require({27, 28, 29, 30})) return b.finish();
  const Eigen::Vector3d p27 = b.P(27), p29 = b.P(29), p30 = b.P(30);
  const double hw = b.mm("half_width_mm");
  const double zLo = p27.z() - b.mm("z_back_mm"), zHi = p30.z() + b.mm("z_front_mm");
  const double facing = b.value("max_facing_deg");
  const auto inZ = [&](const Eigen::Vector3d& v) { return v.z() > zLo && v.z() < zHi; };
  // Eq. 3.4: |x - pts[30].x| < 3; pts[29].y < y < pts[27].y; pts[27].z - 20 < z < pts[30].z + 20.
  b.addCore("I",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return std::abs(v.x() - p30.x()) < hw && v.y() > p29.y() && v.y() < p27.y() && inZ(v);
                },
                facing),
            {Seed{b.P(28), "point 28"}}, "3.4");
  // Eq. 3.5: |x - pts[30].x| < 3; pts[30].y + 2 < y < pts[29].y; the same z.
  const double iiBottom = p30.y() + b.mm("ii_bottom_mm");
  b.addCore("II",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return std::abs(v.x() - p30.x()) < hw && v.y() > iiBottom && v.y() < p29.y() && inZ(v);
                },
                facing),
            {Seed{p29, "point 29"}, Seed{0.5 * (p29 + p30), "the midpoint of points 29 and 30"}}, "3.5");
  // Eq. 3.6: |x - pts[30].x| < 15; pts[30].y - 2 < y < pts[27].y + 5; the same z.
  const double thw = b.mm("transition_half_width_mm");
  const double tLo = p30.y() - b.mm("transition_below_mm"), tHi = p27.y() + b.mm("transition_above_mm");
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        return std::abs(v.x() - p30.x()) < thw && v.y() > tLo && v.y() < tHi && inZ(v);
                      },
                      facing),
                  "3.6");
  return b.finish();
}

Region selectNoseTip(const FaceContext& face, const Preset& preset) {
  PartBuilder b("nose_tip", face, preset);
  if (!b.require({29, 30, 31, 33, 35})) return b.finish();
  const Eigen::Vector3d p29 = b.P(29), p30 = b.P(30), p33 = b.P(33);
  // Eq. 3.9's band |x - pts[30].x| < 1 holds a column of a few vertices on a real scan (at 0.65 mm vertex spacing,
  // 2-3 per row) and no tip: widened to a fraction of the alar width (an operator weights toward the centre with
  // Region::weights).
  const double alarWidth = std::abs(b.P(35).x() - b.P(31).x());
  const double paperHw = b.mm("half_width_mm");
  const double hw = std::max(paperHw, b.value("width_fraction") * alarWidth);
  const double zh = b.mm("z_half_mm");
  const double mid = 0.5 * (p29.y() + p30.y());
  const double facing = b.value("max_facing_deg");
  // Eq. 3.9: |x - pts[30].x| < 1 (widened); pts[33].y < y < (pts[29].y + pts[30].y)/2 + p3; |z - pts[30].z| < 20.
  const double top = mid + b.mm("core_top_mm");
  b.addCore("",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return std::abs(v.x() - p30.x()) < hw && v.y() > p33.y() && v.y() < top &&
                         std::abs(v.z() - p30.z()) < zh;
                },
                facing),
            {Seed{p30, "point 30"}}, "3.9");
  // Eq. 3.10: |x - pts[30].x| < 10; pts[33].y - 2 < y < (pts[29].y + pts[30].y)/2 + 8 + a; |z - pts[30].z| < 20.
  // The half width is at least the widened core's (+ the ring).
  const double thw = std::max(b.mm("transition_half_width_mm"), hw + face.mm(preset.get("general.ring_mm")));
  const double tLo = p33.y() - b.mm("transition_below_mm");
  const double tHi = mid + b.mm("transition_above_mm") + b.mm("a_mm");
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        return std::abs(v.x() - p30.x()) < thw && v.y() > tLo && v.y() < tHi &&
                               std::abs(v.z() - p30.z()) < zh;
                      },
                      facing),
                  "3.10");
  std::ostringstream n;
  n << "tip band widened from eq. 3.9's +-" << paperHw << " mm to +-" << hw << " mm (" << b.value("width_fraction")
    << " x the alar width " << alarWidth << " mm); weight toward the centre with Region::weights";
  b.note(n.str());
  return b.finish();
}

Region selectAlae(const FaceContext& face, const Preset& preset) {
  PartBuilder b("alae", face, preset);
  if (!b.require({31, 35})) return b.finish();
  const double lat = b.mm("lateral_mm"), med = b.mm("medial_mm"), below = b.mm("below_mm"), above = b.mm("above_mm");
  const double zh = b.mm("z_half_mm");
  const double tLat = b.mm("transition_lateral_mm"), tMed = b.mm("transition_medial_mm");
  const double tBelow = b.mm("transition_below_mm"), tAbove = b.mm("transition_above_mm");
  const double facing = b.value("max_facing_deg");
  // The paper: "regions from points 31 and 35 (x, y) and 31 (z), built like the tip's". Each wing's box is placed
  // on its own alar base point (x, y and z: the left wing's depth from 35, the mirror of the paper's 31), lateral =
  // away from the midline (-x on the subject's right).
  struct Side {
    const char* name;
    int point;
    double out;  // -1 right (lateral = -x), +1 left
  };
  const Side sides[] = {{"right", 31, -1.0}, {"left", 35, 1.0}};
  for (const Side& s : sides) {
    const Eigen::Vector3d c = b.P(s.point);
    b.addCore(s.name,
              b.candidates(
                  [&](const Eigen::Vector3d& v) {
                    const double u = s.out * (v.x() - c.x());  // > 0 lateral
                    return u > -med && u < lat && v.y() > c.y() - below && v.y() < c.y() + above &&
                           std::abs(v.z() - c.z()) < zh;
                  },
                  facing),
              {Seed{c, "point " + std::to_string(s.point)}}, "3.9 (alae)");
  }
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        for (const Side& s : sides) {
                          const Eigen::Vector3d c = b.P(s.point);
                          const double u = s.out * (v.x() - c.x());
                          if (u > -tMed && u < tLat && v.y() > c.y() - tBelow && v.y() < c.y() + tAbove &&
                              std::abs(v.z() - c.z()) < zh)
                            return true;
                        }
                        return false;
                      },
                      facing),
                  "3.10 (alae)");
  return b.finish();
}

}  // namespace facebooth::regions::detail
