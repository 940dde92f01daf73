// Chessboard targets: the board's corner model (mm) and sub-pixel corner detection in an image.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace facebooth::calib {

// A planar chessboard. innerCorners follows OpenCV's patternSize: width = inner corners per
// board ROW (along the board's x), height = inner corners per board COLUMN (along y). For the
// board of the real captures (9 corners vertically, 7 horizontally) that is cv::Size(7, 9).
struct BoardSpec {
  cv::Size innerCorners{7, 9};
  double squareMm = 75.0;  // side of one square (mm)
};

// The inner corners in the BOARD frame (mm, z = 0): corner (c, r) at (c·square, r·square, 0),
// in OpenCV's detection order (row-major, r outer). \throw InvalidInputError for a bad spec.
std::vector<cv::Point3f> boardCorners(const BoardSpec& board);

struct CornerDetectParams {
  bool sectorBased = true;  // cv::findChessboardCornersSB (more accurate on blurred/noisy images);
                            // false = cv::findChessboardCorners + cv::cornerSubPix
  int subPixWindowPx = 7;   // half window of cornerSubPix (pixels) for the classic detector
};

// The board's inner corners in an 8-bit grey or BGR/RGB image, sub-pixel (pixels, OpenCV
// convention: centre of the top-left pixel = (0,0)), in boardCorners' order (up to the board's
// symmetry, which only changes the per-view board pose). std::nullopt when the whole board is
// not found (a view without a board is a normal outcome, not an error).
// \throw InvalidInputError for an empty image or an unsupported type.
std::optional<std::vector<cv::Point2f>> detectBoardCorners(const cv::Mat& image, const BoardSpec& board,
                                                           const CornerDetectParams& params = {});

}  // namespace facebooth::calib
