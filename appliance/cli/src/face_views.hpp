// Picture cameras placed in the face frame: the views every booth picture uses (landmark picture, region previews,
// before/after renders), so that they all look at a face the same way.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/render/render.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>

namespace facebooth::cli {

// A camera `distanceMm` from `targetFace` (face frame, mm), turned by yaw about the face's y axis (negative = from
// the subject's right) and tilted by pitch (positive = from below), the face's y axis up in the picture.
calib::DeviceModel faceCamera(const landmarks::FaceFrame& frame, const Eigen::Vector3d& targetFace, double distanceMm,
                              double yawDeg, double pitchDeg, int width, int height, double verticalFovDeg);

// The mesh's own colouring: its texture when it has one, else its vertex colours, else clay.
render::Shading naturalShading(const Mesh& mesh);

// A caption in the picture's top left corner (dark text).
void caption(cv::Mat& image, const std::string& text);

}  // namespace facebooth::cli
