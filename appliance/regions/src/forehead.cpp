// Forehead (paper section 3.4): a cross-shaped core (cores "vertical" and "horizontal"; the crossing belongs to
// "vertical") and a transition polygon from the brows 17-21 / 22-26, the nasion 27 and the hairline 69, 68, 70.
#include "parts.hpp"
#include "selection.hpp"

#include <algorithm>
#include <cmath>

namespace facebooth::regions::detail {

Region selectForehead(const FaceContext& face, const Preset& preset) {
  PartBuilder b("forehead", face, preset);
  if (!b.require({17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 68, 69, 70})) return b.finish();
  const Eigen::Vector3d p17 = b.P(17), p26 = b.P(26), p21 = b.P(21);
  const double xm = b.P(27).x();
  // The paper: x between pts[17].x and pts[26].x, y between the midpoint of 21/22 and the hairline 68; the cross's
  // bars are not specified: the vertical bar is a band about the midline, the horizontal one a band across the
  // forehead's middle (preset fractions of the brow -> hairline height). The core stays hairline_margin_mm below the
  // hairline so that hair is never moved; z from point 21.
  const double yb = 0.5 * (b.P(21).y() + b.P(22).y());
  const double margin = b.mm("hairline_margin_mm");
  const double yTop = b.P(68).y() - margin;
  const double ySideTop = std::min(b.P(69).y(), b.P(70).y()) - margin;
  const double span = b.P(68).y() - yb;
  const double hLo = yb + b.value("horizontal_low") * span,
               hHi = std::min(yb + b.value("horizontal_high") * span, ySideTop);
  const double vhw = b.mm("vertical_half_width_mm");
  const double xL = p17.x() + b.mm("side_margin_mm"), xR = p26.x() - b.mm("side_margin_mm");
  const double zLo = p21.z() - b.mm("z_back_mm"), zHi = p21.z() + b.mm("z_front_mm");
  const double facing = b.value("max_facing_deg");
  if (!(yTop > yb) || !(hHi > hLo)) {
    b.fail("the hairline (68: y " + std::to_string(b.P(68).y()) + " mm) is too close to the brows for a cross");
    return b.finish();
  }
  const auto inZ = [&](const Eigen::Vector3d& v) { return v.z() > zLo && v.z() < zHi; };
  // Added: the core keeps scan_edge_margin_mm (surface distance) from the scan's open edge. A booth scan of the
  // forehead ends at the hair (dark hair gives the scanner too little contrast), and where the hairline points come
  // from proportions (above that edge) the ragged hair fragments along the edge would otherwise be in the core.
  const std::vector<char> edge = b.nearBoundary(b.mm("scan_edge_margin_mm"));
  const auto awayFromEdge = [&](std::vector<char> mask) {
    std::size_t cut = 0;
    for (std::size_t v = 0; v < mask.size(); ++v)
      if (mask[v] && edge[v]) {
        mask[v] = 0;
        ++cut;
      }
    if (cut > 0)
      b.note(std::to_string(cut) + " core candidates within " + std::to_string(b.mm("scan_edge_margin_mm")) +
             " mm of the scan's edge left to the transition");
    return mask;
  };
  const double yVert = 0.5 * (yb + yTop), yHor = 0.5 * (hLo + hHi);
  // Added: the cross's four inner corners (where the bars meet, x = xm ± vhw at y = hLo and hHi) are rounded with
  // corner_radius_mm: a point beside the vertical bar and within the radius above or below the horizontal one
  // belongs to the core when it lies outside the fillet circle, centred (radius, radius) off the corner into the
  // empty quadrant. A plateau pushed with a sharp re-entrant corner makes the biharmonic transition kink there (a
  // corner singularity: 30-50° of dihedral change on fran_cut at a third of the forehead's range).
  const double rho = b.mm("corner_radius_mm");
  const auto inFillet = [&](const Eigen::Vector3d& v) {
    if (!(rho > 0)) return false;
    const double dx = std::abs(v.x() - xm) - vhw;  // beyond the vertical bar's side
    if (!(dx >= 0 && dx < rho)) return false;
    for (const double yc : {hHi, hLo}) {
      const double dy = yc == hHi ? v.y() - hHi : hLo - v.y();  // beyond the horizontal bar, away from it
      if (dy >= 0 && dy < rho && std::hypot(rho - dx, rho - dy) > rho) return true;
    }
    return false;
  };
  b.addCore("vertical",
            awayFromEdge(b.candidates(
                [&](const Eigen::Vector3d& v) {
                  const bool bar = std::abs(v.x() - xm) < vhw || inFillet(v);
                  return bar && v.x() > xL && v.x() < xR && v.y() > yb && v.y() < yTop && inZ(v);
                },
                facing)),
            {Seed{Eigen::Vector3d(xm, yVert, 0), "the forehead's centre", true}}, "forehead (vertical bar)");
  const double armR = 0.5 * (xL + xm - vhw), armL = 0.5 * (xR + xm + vhw);
  b.addCore(
      "horizontal",
      awayFromEdge(b.candidates(
          [&](const Eigen::Vector3d& v) { return v.x() > xL && v.x() < xR && v.y() > hLo && v.y() < hHi && inZ(v); },
          facing)),
      {Seed{Eigen::Vector3d(armR, yHor, 0), "the right arm's centre", true},
       Seed{Eigen::Vector3d(armL, yHor, 0), "the left arm's centre", true}},
      "forehead (horizontal bar)");
  // The transition polygon: brows 17..21, nasion 27, brows 22..26 along the bottom, up the sides to the hairline
  // 70, 68, 69 (x widened by transition_side_mm beyond 17 and 26 so the bar's ends have room).
  const double side = b.mm("transition_side_mm");
  std::vector<Eigen::Vector2d> poly;
  poly.emplace_back(p17.x() - side, p17.y());
  for (int i = 18; i <= 21; ++i) poly.push_back(b.P(i).head<2>());
  poly.push_back(b.P(27).head<2>());
  for (int i = 22; i <= 25; ++i) poly.push_back(b.P(i).head<2>());
  poly.emplace_back(p26.x() + side, p26.y());
  poly.emplace_back(p26.x() + side, b.P(70).y());
  poly.push_back(b.P(70).head<2>());
  poly.push_back(b.P(68).head<2>());
  poly.push_back(b.P(69).head<2>());
  poly.emplace_back(p17.x() - side, b.P(69).y());
  b.setTransition(
      b.candidates([&](const Eigen::Vector3d& v) { return inZ(v) && insidePolygon(poly, v.head<2>()); }, facing),
      "forehead (polygon)");
  Region r = b.finish();
  if (r.available()) {
    r.geometry["vertical_bar_x"] = xm;
    r.geometry["vertical_bar_half_width"] = vhw;
  }
  return r;
}

}  // namespace facebooth::regions::detail
