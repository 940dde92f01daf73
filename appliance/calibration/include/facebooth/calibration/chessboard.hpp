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

// Sub-pixel refinement of detected corners on a (less noisy) image of the same view, e.g. the mean of the
// evenly lit frames of a capture (sl::evenlyLitMean): cv::cornerSubPix with a half window that grows with the
// board's squares in the image, halfWindowPerSquare × the shortest distance between neighbouring corners, capped
// at maxHalfWindowPx and at least minHalfWindowPx. Larger windows average more edge pixels: on the simulated booth
// the corners' error against the truth drops from 0.065 px (the sector-based detector, one frame) to 0.040 px
// (the mean of 46 frames, half window 14); see the calibration README.
struct CornerRefineParams {
  double halfWindowPerSquare = 0.4;  // of the shortest neighbour distance: the window stays off the next corner
  int maxHalfWindowPx = 14;
  int minHalfWindowPx = 3;
  double maxShiftPx = 1.0;  // a corner that moves farther is left where the detector put it (counted)
};
struct CornerRefinement {
  int halfWindowPx = 0;  // used
  int kept = 0;          // corners left unrefined (moved more than maxShiftPx)
  double meanShiftPx = 0.0;
};
// corners in boardCorners' order for board (as detectBoardCorners returns them). image: 8-bit or 32-bit float,
// one channel. \throw InvalidInputError for a bad image or a corner count that is not the board's.
CornerRefinement refineBoardCorners(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2f>& corners,
                                    const CornerRefineParams& params = {});

}  // namespace facebooth::calib
