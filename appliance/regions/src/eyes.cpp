// Eyes (paper section 3.1, eqs. 3.1 and 3.2): one region, cores "right" (36-41) and "left" (42-47).
#include "facebooth/core/error.hpp"
#include "parts.hpp"
#include "selection.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace facebooth::regions::detail {

Region selectEyes(const FaceContext& face, const Preset& preset, const GeometrySliders& sliders) {
  PartBuilder b("eyes", face, preset);
  if (!b.require({36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47})) return b.finish();
  double p = 0;  // the eye-size slider (mm of this face); eq. 3.2 widens the transition with it
  if (const auto it = sliders.find("size"); it != sliders.end()) {
    if (!std::isfinite(it->second)) throw InvalidInputError("eyes: the 'size' slider is not a finite number");
    p = it->second;
  }
  const double x0 = b.mm("x0_mm"), z0 = b.mm("z0_mm");
  const double n1 = b.mm("n1_mm"), n2 = b.mm("n2_mm"), n3 = b.mm("n3_mm"), n4 = b.mm("n4_mm");
  // Eq. 3.2 gives the transition x reach a*p only, none at p = 0, so the core would touch fixed vertices at the eye
  // corners: a base reach X0 + transition_x_mm is added (README).
  const double xt = x0 + b.mm("transition_x_mm") + b.value("a") * std::abs(p);

  struct Side {
    const char* name;
    int outer, inner;  // eye corners: 36/39 (right), 45/42 (left)
    int lid[4];        // the parabola's points: 36-39 (right), 42-45 (left)
    int seeds[2];      // upper-lid points
  };
  const Side sides[] = {{"right", 36, 39, {36, 37, 38, 39}, {37, 38}}, {"left", 45, 42, {42, 43, 44, 45}, {43, 44}}};
  struct Box {
    double lo, hi, zc;
    std::array<double, 3> q;  // y1 = q0 x^2 + q1 x + q2
  };
  std::vector<Box> boxes;
  for (const Side& s : sides) {
    std::vector<double> xs, ys;
    for (const int i : s.lid) {
      xs.push_back(b.P(i).x());
      ys.push_back(b.P(i).y());
    }
    Box box;
    box.q = fitParabola(xs, ys);
    box.lo = std::min(b.P(s.outer).x(), b.P(s.inner).x());
    box.hi = std::max(b.P(s.outer).x(), b.P(s.inner).x());
    box.zc = b.P(s.inner).z();
    boxes.push_back(box);
  }
  // y - y1(x), with the parabola evaluated at x clamped to the corners' span: beyond the corners a lid parabola
  // drops steeply (it is a fit of the lid between them, not of the skin around), which would tilt the boxes' ends.
  const auto dy = [](const Box& box, const Eigen::Vector3d& v) {
    const double x = std::clamp(v.x(), box.lo, box.hi);
    return v.y() - (box.q[0] * x * x + box.q[1] * x + box.q[2]);
  };
  const double facing = b.value("max_facing_deg");
  for (std::size_t k = 0; k < 2; ++k) {
    const Box& box = boxes[k];
    // Eq. 3.1: pts[36].x - X0 < x < pts[39].x + X0; n1 < y - y1(x) < n2; |z - pts[39].z| < Z0 (mirrored: 42, 45).
    const auto core = b.candidates(
        [&](const Eigen::Vector3d& v) {
          const double d = dy(box, v);
          return v.x() > box.lo - x0 && v.x() < box.hi + x0 && d > n1 && d < n2 && std::abs(v.z() - box.zc) < z0;
        },
        facing);
    const Side& s = sides[k];
    b.addCore(s.name, core,
              {Seed{b.P(s.seeds[0]), "point " + std::to_string(s.seeds[0])},
               Seed{b.P(s.seeds[1]), "point " + std::to_string(s.seeds[1])}},
              "3.1");
  }
  // Eq. 3.2: pts[36].x - a*p < x < pts[39].x + a*p (+ the base reach); n3 < y - y1(x) < n4; the same z.
  const auto transition = b.candidates(
      [&](const Eigen::Vector3d& v) {
        for (const Box& box : boxes) {
          const double d = dy(box, v);
          if (v.x() > box.lo - xt && v.x() < box.hi + xt && d > n3 && d < n4 && std::abs(v.z() - box.zc) < z0)
            return true;
        }
        return false;
      },
      facing);
  b.setTransition(transition, "3.2");
  std::ostringstream n;
  n << "transition reaches " << xt << " mm beyond the eye corners (eq. 3.2's a*p = " << b.value("a") * std::abs(p)
    << " mm plus a base of X0 + " << b.mm("transition_x_mm") << " mm); lid parabolas evaluated within the corners";
  b.note(n.str());
  return b.finish();
}

}  // namespace facebooth::regions::detail
