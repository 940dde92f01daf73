// The displacement heat map of an edit: per-vertex signed normal displacement, its diverging colours (Mesh::C) and
// a colour bar image for the report.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>

namespace facebooth::measure {

// d_i = (v1_i - v0_i)·n0_i (mm): the edited minus the original vertex along the original's area-weighted unit
// vertex normal (facebooth::vertexNormals), + outward (the counter-clockwise side), - inward. Exactly 0 where the
// vertex did not move. \throw InvalidInputError when editedV has not original.V's shape or is not finite.
Eigen::VectorXd normalDisplacement(const Mesh& original, const MatX3d& editedV);

// THE COLOUR SCALE: ColorBrewer's 11-class diverging "RdBu" (Brewer, colorbrewer2.org; colour-blind safe), run from
// its darkest blue #053061 at -range (inward) through #f7f7f7 (near white) at 0 to its darkest red #67001f at
// +range (outward), linear in the displacement between the 11 stops (sRGB interpolation); values beyond ±range
// take the end colours. The range is symmetric so equal colours mean equal |d| on both sides.
// The colour of displacement dMm for a range rangeMm > 0, as R, G, B. \throw InvalidInputError when rangeMm <= 0
// or is not finite.
std::array<std::uint8_t, 3> divergingColour(double dMm, double rangeMm);

// The symmetric range the heat map uses when the caller gives none: max |d| rounded up to 1, 2 or 5 × 10^k mm
// (at least 0.1 mm, so an identity edit still gets a scale).
double niceRange(const Eigen::VectorXd& d);

// Per-vertex colours (rows as Mesh::C) of displacements d for the range rangeMm (0 = niceRange(d)).
MatX3u8 heatMapColours(const Eigen::VectorXd& d, double rangeMm = 0);

struct ColourBarOptions {
  int widthPx = 600;       // whole image
  int heightPx = 110;      // whole image (bar + ticks + labels + caption)
  int ticks = 5;           // labelled ticks from -range to +range, odd so that 0 is one of them (>= 3)
  const char* caption = "normal displacement (mm): blue = inward, red = outward";
};

// A horizontal colour bar (cv::Mat CV_8UC3, RGB channel order like Mesh::texture) for the range rangeMm > 0: the
// scale of divergingColour from -range (left) to +range (right), tick marks with their values in mm (cv::putText,
// Hershey simplex, "+1.0"/"-1.0"/"0"), and the caption. \throw InvalidInputError for rangeMm <= 0, a size below
// 200 x 60 px or an even/too small tick count.
cv::Mat colourBar(double rangeMm, const ColourBarOptions& options = {});

}  // namespace facebooth::measure
