// Chessboard corner model and detection.
#include "facebooth/calibration/chessboard.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace facebooth::calib {

std::vector<cv::Point3f> boardCorners(const BoardSpec& board) {
  if (board.innerCorners.width < 2 || board.innerCorners.height < 2)
    throw InvalidInputError("chessboard: need at least 2×2 inner corners, got " +
                            std::to_string(board.innerCorners.width) + "×" + std::to_string(board.innerCorners.height));
  if (!(board.squareMm > 0.0) || !std::isfinite(board.squareMm))
    throw InvalidInputError("chessboard: square size must be a positive length (mm), got " +
                            std::to_string(board.squareMm));
  std::vector<cv::Point3f> pts;
  pts.reserve(static_cast<std::size_t>(board.innerCorners.area()));
  for (int r = 0; r < board.innerCorners.height; ++r)
    for (int c = 0; c < board.innerCorners.width; ++c)
      pts.emplace_back(static_cast<float>(c * board.squareMm), static_cast<float>(r * board.squareMm), 0.0f);
  return pts;
}

std::optional<std::vector<cv::Point2f>> detectBoardCorners(const cv::Mat& image, const BoardSpec& board,
                                                           const CornerDetectParams& params) {
  if (image.empty()) throw InvalidInputError("chessboard detection: empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw InvalidInputError("chessboard detection: need an 8-bit grey or 3-channel image, got type " +
                            std::to_string(image.type()));
  boardCorners(board);  // validates the spec
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);  // channel order only changes the weights
  else
    grey = image;

  std::vector<cv::Point2f> corners;
  if (params.sectorBased) {
    if (!cv::findChessboardCornersSB(grey, board.innerCorners, corners,
                                     cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY))
      return std::nullopt;
  } else {
    // CALIB_CB_FAST_CHECK: without it the classic detector tries every threshold and dilation on an
    // image with no board in it (a face capture took over 10 minutes at 1456x1088); with it, such an
    // image is rejected in milliseconds by the quick corner test OpenCV documents for this case.
    if (!cv::findChessboardCorners(grey, board.innerCorners, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK))
      return std::nullopt;
    const int w = std::max(2, params.subPixWindowPx);
    cv::cornerSubPix(grey, corners, cv::Size(w, w), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  }
  if (static_cast<int>(corners.size()) != board.innerCorners.area()) return std::nullopt;
  return corners;
}

CornerRefinement refineBoardCorners(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2f>& corners,
                                    const CornerRefineParams& params) {
  if (image.empty() || image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_32F))
    throw InvalidInputError("corner refinement: need a non-empty one-channel 8-bit or float image");
  const int cols = board.innerCorners.width, rows = board.innerCorners.height;
  if (static_cast<int>(corners.size()) != board.innerCorners.area())
    throw InvalidInputError("corner refinement: " + std::to_string(corners.size()) + " corners for a " +
                            std::to_string(cols) + "×" + std::to_string(rows) + " board");
  double shortest = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f& p = corners[static_cast<std::size_t>(r * cols + c)];
      if (c + 1 < cols) shortest = std::min(shortest, static_cast<double>(cv::norm(p - corners[r * cols + c + 1])));
      if (r + 1 < rows) shortest = std::min(shortest, static_cast<double>(cv::norm(p - corners[(r + 1) * cols + c])));
    }
  CornerRefinement out;
  out.halfWindowPx = std::clamp(static_cast<int>(params.halfWindowPerSquare * shortest), params.minHalfWindowPx,
                                params.maxHalfWindowPx);
  std::vector<cv::Point2f> refined = corners;
  cv::cornerSubPix(image, refined, cv::Size(out.halfWindowPx, out.halfWindowPx), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  double shift = 0.0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const double d = cv::norm(refined[i] - corners[i]);
    if (!(d <= params.maxShiftPx)) {
      ++out.kept;
      continue;
    }
    shift += d;
    corners[i] = refined[i];
  }
  const int moved = static_cast<int>(corners.size()) - out.kept;
  out.meanShiftPx = moved > 0 ? shift / moved : 0.0;
  return out;
}

}  // namespace facebooth::calib
