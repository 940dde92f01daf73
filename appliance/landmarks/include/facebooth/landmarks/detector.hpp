// The 2D face detector interface of the landmark core: faces with their 68 iBUG points in one camera image. The
// dlib implementation is the adapter facebooth::landmarks_dlib (dlib_detector.hpp); tests use mocks.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <vector>

namespace facebooth::landmarks {

// One face in one image. Pixels in OpenCV's convention (centre of the top-left pixel = (0,0), u right, v down),
// at the image's full resolution.
struct FaceDetection2D {
  cv::Rect2d box;                            // the face box (dlib's convention: brows to chin, jaw to jaw), px
  double score = 0;                          // detector score (higher = surer); 0 for a box given by the caller
  std::array<Eigen::Vector2d, 68> points{};  // iBUG 68 points (indices as points.hpp), px
};

class FaceDetector2D {
 public:
  virtual ~FaceDetector2D() = default;

  // Every face found in image8u (CV_8UC1 grey or CV_8UC3 RGB, 8-bit), LARGEST BOX FIRST; empty when none.
  // Must be safe to call from several threads at once. \throw InvalidInputError on an empty/wrong-type image.
  virtual std::vector<FaceDetection2D> detect(const cv::Mat& image8u) const = 0;

  // The 68 points of the face inside `box` (px, full resolution), e.g. a box projected from another view through
  // the rig: no face detection is run. score of the result = 0. std::nullopt when the detector cannot place the
  // points (box outside the image). Thread-safe like detect().
  virtual std::optional<FaceDetection2D> predictInBox(const cv::Mat& image8u, const cv::Rect2d& box) const = 0;
};

}  // namespace facebooth::landmarks
