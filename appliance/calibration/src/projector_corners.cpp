// Local homographies from camera pixels to decoded projector coordinates (Moreno & Taubin 2012).
#include "facebooth/calibration/projector_corners.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <string>

namespace facebooth::calib {
namespace {

void checkMaps(const cv::Mat& col, const cv::Mat& row) {
  if (col.empty() || row.empty()) throw InvalidInputError("projector corners: empty projector coordinate map");
  if (col.type() != CV_32FC1 || row.type() != CV_32FC1)
    throw InvalidInputError("projector corners: projector coordinate maps must be CV_32FC1");
  if (col.size() != row.size())
    throw InvalidInputError("projector corners: column map " + std::to_string(col.cols) + "×" +
                            std::to_string(col.rows) + " and row map " + std::to_string(row.cols) + "×" +
                            std::to_string(row.rows) + " differ in size");
}

std::optional<ProjectorCorner> fitCorner(const cv::Mat& col, const cv::Mat& row, const cv::Point2f& cam,
                                         const LocalHomographyParams& params) {
  if (!std::isfinite(cam.x) || !std::isfinite(cam.y)) return std::nullopt;
  const int h = std::max(2, params.windowHalfPx);
  const int cx = static_cast<int>(std::lround(cam.x));
  const int cy = static_cast<int>(std::lround(cam.y));
  if (cx - h < 0 || cy - h < 0 || cx + h >= col.cols || cy + h >= col.rows) return std::nullopt;

  // Camera pixels relative to the corner (conditioning), projector coordinates as decoded.
  std::vector<cv::Point2f> src, dst;
  src.reserve(static_cast<std::size_t>((2 * h + 1) * (2 * h + 1)));
  dst.reserve(src.capacity());
  for (int y = cy - h; y <= cy + h; ++y) {
    const float* c = col.ptr<float>(y);
    const float* r = row.ptr<float>(y);
    for (int x = cx - h; x <= cx + h; ++x) {
      if (!std::isfinite(c[x]) || !std::isfinite(r[x])) continue;
      src.emplace_back(static_cast<float>(x) - cam.x, static_cast<float>(y) - cam.y);
      dst.emplace_back(c[x], r[x]);
    }
  }
  const int valid = static_cast<int>(src.size());
  if (valid < std::max(8, params.minValidPixels)) return std::nullopt;

  cv::Mat mask;
  cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, params.ransacThresholdPx, mask, 2000, 0.999);
  if (H.empty() || !cv::checkRange(H)) return std::nullopt;
  // RANSAC's model comes from 4 quantised samples: refit by least squares on its inliers and
  // re-select the inliers with the refined model (twice), so the consensus no longer depends on
  // the lucky sample.
  std::vector<cv::Point2f> mapped;
  const double thr2 = params.ransacThresholdPx * params.ransacThresholdPx;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<cv::Point2f> s, d;
    for (int i = 0; i < valid; ++i)
      if (mask.at<unsigned char>(i)) {
        s.push_back(src[static_cast<std::size_t>(i)]);
        d.push_back(dst[static_cast<std::size_t>(i)]);
      }
    if (s.size() < 8) return std::nullopt;
    cv::Mat refined = cv::findHomography(s, d, 0);
    if (refined.empty() || !cv::checkRange(refined)) return std::nullopt;
    H = refined;
    cv::perspectiveTransform(src, mapped, H);
    for (int i = 0; i < valid; ++i) {
      const cv::Point2f e = mapped[static_cast<std::size_t>(i)] - dst[static_cast<std::size_t>(i)];
      mask.at<unsigned char>(i) = e.dot(e) <= thr2 ? 1 : 0;
    }
  }
  const int inliers = cv::countNonZero(mask);
  if (inliers < params.minInlierFraction * valid) return std::nullopt;

  // The corner is the origin of the window's coordinates: H·(0,0,1).
  const double w = H.at<double>(2, 2);
  if (std::abs(w) < 1e-12) return std::nullopt;
  ProjectorCorner out;
  out.projector = cv::Point2f(static_cast<float>(H.at<double>(0, 2) / w), static_cast<float>(H.at<double>(1, 2) / w));
  out.validPixels = valid;
  out.inliers = inliers;
  double sum = 0.0;
  for (int i = 0; i < valid; ++i) {
    if (!mask.at<unsigned char>(i)) continue;
    const cv::Point2f d = mapped[static_cast<std::size_t>(i)] - dst[static_cast<std::size_t>(i)];
    sum += d.dot(d);
  }
  out.rmsPx = std::sqrt(sum / std::max(1, inliers));
  return out;
}

}  // namespace

std::optional<ProjectorCorner> projectorCorner(const cv::Mat& projectorCol, const cv::Mat& projectorRow,
                                               const cv::Point2f& cameraPoint, const LocalHomographyParams& params) {
  checkMaps(projectorCol, projectorRow);
  return fitCorner(projectorCol, projectorRow, cameraPoint, params);
}

std::vector<std::optional<ProjectorCorner>> projectorCorners(const cv::Mat& projectorCol, const cv::Mat& projectorRow,
                                                             std::span<const cv::Point2f> cameraCorners,
                                                             const LocalHomographyParams& params) {
  checkMaps(projectorCol, projectorRow);
  std::vector<std::optional<ProjectorCorner>> out;
  out.reserve(cameraCorners.size());
  for (const auto& c : cameraCorners) out.push_back(fitCorner(projectorCol, projectorRow, c, params));
  return out;
}

}  // namespace facebooth::calib
