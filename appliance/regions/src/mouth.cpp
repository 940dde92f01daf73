// Mouth (paper section 3.3): the upper lip (eqs. 3.11, 3.12) and the lower lip (eqs. 3.13, 3.14).
#include "parts.hpp"
#include "selection.hpp"

#include <cmath>

namespace facebooth::regions::detail {
namespace {

Region selectLip(const FaceContext& face, const Preset& preset, bool upper) {
  PartBuilder b(upper ? "upper_lip" : "lower_lip", face, preset);
  if (!b.require({48, 54, 62, upper ? 51 : 57, upper ? 50 : 56, upper ? 52 : 58})) return b.finish();
  const Eigen::Vector3d p48 = b.P(48), p54 = b.P(54), p62 = b.P(62);
  const double xLo = 0.75 * p48.x() + 0.25 * p54.x(), xHi = 0.25 * p48.x() + 0.75 * p54.x();
  const double zh = b.mm("z_half_mm");
  const double side = b.mm("transition_side_mm");
  const double facing = b.value("max_facing_deg");
  // Upper (3.11): 0.75 pts[48].x + 0.25 pts[54].x < x < 0.25 pts[48].x + 0.75 pts[54].x; pts[62].y < y < pts[51].y;
  // |z - pts[62].z| < 40. Lower (3.13): the same x; pts[57].y < y < pts[62].y; the same z.
  const double yLo = upper ? p62.y() : b.P(57).y();
  const double yHi = upper ? b.P(51).y() : p62.y();
  const int a = upper ? 50 : 56, m = upper ? 51 : 57, c = upper ? 52 : 58;
  b.addCore("",
            b.candidates(
                [&](const Eigen::Vector3d& v) {
                  return v.x() > xLo && v.x() < xHi && v.y() > yLo && v.y() < yHi && std::abs(v.z() - p62.z()) < zh;
                },
                facing),
            {Seed{b.P(m), "point " + std::to_string(m)}, Seed{b.P(a), "point " + std::to_string(a)},
             Seed{b.P(c), "point " + std::to_string(c)}},
            upper ? "3.11" : "3.13");
  // Upper (3.12): pts[48].x - 3 < x < pts[54].x + 3; pts[62].y < y < pts[51].y + 4. Lower (3.14): the same x;
  // pts[57].y - 4 < y < pts[62].y. The same z.
  const double tLo = upper ? p62.y() : b.P(57).y() - b.mm("transition_below_mm");
  const double tHi = upper ? b.P(51).y() + b.mm("transition_above_mm") : p62.y();
  b.setTransition(b.candidates(
                      [&](const Eigen::Vector3d& v) {
                        return v.x() > p48.x() - side && v.x() < p54.x() + side && v.y() > tLo && v.y() < tHi &&
                               std::abs(v.z() - p62.z()) < zh;
                      },
                      facing),
                  upper ? "3.12" : "3.14");
  return b.finish();
}

}  // namespace

Region selectUpperLip(const FaceContext& face, const Preset& preset) { return selectLip(face, preset, true); }
Region selectLowerLip(const FaceContext& face, const Preset& preset) { return selectLip(face, preset, false); }

}  // namespace facebooth::regions::detail
