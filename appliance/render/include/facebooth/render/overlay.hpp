// Drawing on top of a rendering: points with labels and coordinate axes, projected through the picture camera and
// hidden where the surface covers them (the rendering's depth).
#pragma once

#include "facebooth/render/render.hpp"

#include <string>
#include <vector>

namespace facebooth::render {

struct Marker {
  Eigen::Vector3d position;  // same frame as the camera's pose (mm)
  std::string label;         // drawn beside the marker; "" = none
  Eigen::Vector3d colour{1.0, 0.1, 0.1};  // RGB 0..1
};

// Draws each marker as a filled dot (radius in px) with its label, on rendering.image, in place. A marker whose
// depth lies more than `occlusionToleranceMm` behind the rendered surface at its pixel is drawn hollow (hidden
// behind the surface); markers outside the picture or behind the camera are skipped. Returns how many were drawn.
int drawMarkers(Rendering& rendering, const calib::DeviceModel& camera, const std::vector<Marker>& markers,
                int radiusPx = 4, double fontScale = 0.4, double occlusionToleranceMm = 2.0);

// Draws three axes from `origin` along the columns of `axes` (unit vectors, same frame as the camera), each
// `lengthMm` long, in red (x), green (y), blue (z), labelled "x", "y", "z". Axes are drawn over the surface.
void drawAxes(Rendering& rendering, const calib::DeviceModel& camera, const Eigen::Vector3d& origin,
              const Eigen::Matrix3d& axes, double lengthMm, int thicknessPx = 2);

}  // namespace facebooth::render
