// The projector as an inverse camera: board corners in projector pixels from decoded structured
// light, through local homographies (Moreno & Taubin, "Simple, Accurate, and Robust
// Projector-Camera Calibration", 3DIMPVT 2012, sec. 3.2).
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <span>
#include <vector>

namespace facebooth::calib {

struct LocalHomographyParams {
  int windowHalfPx = 20;           // camera window (2h+1)² pixels around each corner (pixels)
  int minValidPixels = 200;        // fewer decoded pixels in the window -> corner not used
  double ransacThresholdPx = 1.5;  // projector px: RANSAC inlier distance (Gray-code quantisation
                                   // ±0.5 px plus decoding noise)
  double minInlierFraction = 0.6;  // fewer inliers (fraction of the valid pixels) -> corner not used
};

// One local homography fit: the projector pixel of a camera point and how it was obtained.
struct ProjectorCorner {
  cv::Point2f projector;  // projector pixel (OpenCV convention)
  int validPixels = 0;    // decoded camera pixels in the window
  int inliers = 0;        // of them, inliers of the homography
  double rmsPx = 0.0;     // RMS residual of the inliers (projector px)
};

// For one camera point (pixels): fits the homography H from the camera pixels of the window
// around it to their decoded projector coordinates (RANSAC, then least squares on the inliers;
// only finite (col,row) pairs are used) and returns H·corner. projectorCol/projectorRow: CV_32FC1,
// camera size, decoded projector column/row of each camera pixel, NaN where invalid.
// std::nullopt when the window is outside the image or has too few valid pixels/inliers.
// \throw InvalidInputError when the maps are empty, not CV_32FC1 or of different sizes.
std::optional<ProjectorCorner> projectorCorner(const cv::Mat& projectorCol, const cv::Mat& projectorRow,
                                               const cv::Point2f& cameraPoint,
                                               const LocalHomographyParams& params = {});

// projectorCorner for every camera corner, in order.
std::vector<std::optional<ProjectorCorner>> projectorCorners(const cv::Mat& projectorCol, const cv::Mat& projectorRow,
                                                             std::span<const cv::Point2f> cameraCorners,
                                                             const LocalHomographyParams& params = {});

}  // namespace facebooth::calib
