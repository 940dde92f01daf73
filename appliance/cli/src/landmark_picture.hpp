// The landmark picture: the scan rendered from the front and three-quarter (subject's right) with every landmark
// numbered (the paper's ids) and the face frame's axes — the technician's check and the README's figure.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"

#include <opencv2/core.hpp>

namespace facebooth::cli {

// RGB picture (two panels side by side, each panelHeight px high, 9:11). Markers: red = detected, blue =
// estimated, green = manual; hollow = hidden behind the surface in that view; a dim colour = confidence below 0.5.
// \throw InvalidInputError when the set has no face frame (the views are placed in it).
cv::Mat landmarkPicture(const Mesh& meshRig, const landmarks::LandmarkSet& set, int panelHeight = 1100);

}  // namespace facebooth::cli
