// The simulated booth's rig: one projector and three cameras on an arc around the seat.
#pragma once

#include "facebooth/calibration/rig.hpp"

namespace facebooth::sim {

// The default booth (rig frame = centre camera, see calib::kRigFrameName; mm):
// - cameras "left", "centre", "right": IMX296-like 1456×1088, 3.45 µm pixels, 8 mm lens
//   (fx ≈ 2319 px), small barrel distortion (k1 ≈ -0.1), principal points a few px off centre;
//   left/right at ±35° on an arc of radius 500 mm around the seat point (0, 0, 500), all aimed
//   at it.
// - "projector": 1280×800, fx = 1750 px (DMD 5.4 µm, 9.45 mm lens), k1 = -0.035, centre at
//   x = +100 mm (baseline to the centre camera), y = -20 mm, aimed at the seat point. Its pixel
//   footprint at the seat (~0.29 mm) is 1.35× the camera's (~0.216 mm): not an integer ratio; it
//   covers ~370×230 mm there (the whole face).
calib::Rig defaultRig();

}  // namespace facebooth::sim
