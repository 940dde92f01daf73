// One device's calibration through cv::calibrateCamera.
#include "facebooth/calibration/device_calibration.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <string>

namespace facebooth::calib {
namespace {

DeviceModel toDeviceModel(const std::string& name, cv::Size size, const cv::Mat& K, const cv::Mat& dist) {
  DeviceModel d;
  d.name = name;
  d.width = size.width;
  d.height = size.height;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d.K(r, c) = K.at<double>(r, c);
  const cv::Mat dv = dist.reshape(1, 1);
  for (int i = 0; i < 5; ++i) d.dist[static_cast<std::size_t>(i)] = i < dv.cols ? dv.at<double>(0, i) : 0.0;
  return d;
}

}  // namespace

std::vector<cv::Point2f> projectBoard(const DeviceModel& device, const BoardPose& pose,
                                      const std::vector<cv::Point3f>& boardPoints) {
  cv::Matx33d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = device.K(r, c);
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(device.dist.data()));
  cv::Vec3d rvec;
  cv::Rodrigues(pose.R, rvec);
  std::vector<cv::Point2f> px;
  cv::projectPoints(boardPoints, rvec, pose.t, K, dist, px);
  return px;
}

DeviceCalibration calibrateDevice(const std::string& name, cv::Size imageSize,
                                  const std::vector<std::vector<cv::Point3f>>& boardObjectPoints,
                                  const std::vector<std::vector<cv::Point2f>>& imagePoints, const BoardSpec& board,
                                  const DeviceCalibrationParams& params) {
  const std::string what = "calibration of " + name;
  if (imageSize.width <= 0 || imageSize.height <= 0) throw InvalidInputError(what + ": image size must be positive");
  if (boardObjectPoints.size() != imagePoints.size())
    throw InvalidInputError(what + ": " + std::to_string(boardObjectPoints.size()) + " object-point views but " +
                            std::to_string(imagePoints.size()) + " image-point views");
  if (imagePoints.size() < 3)
    throw InvalidInputError(what + ": need at least 3 board views, got " + std::to_string(imagePoints.size()));
  for (std::size_t v = 0; v < imagePoints.size(); ++v) {
    if (boardObjectPoints[v].size() != imagePoints[v].size())
      throw InvalidInputError(what + ": view " + std::to_string(v) + " has " +
                              std::to_string(boardObjectPoints[v].size()) + " board points but " +
                              std::to_string(imagePoints[v].size()) + " image points");
    if (imagePoints[v].size() < 6)
      throw InvalidInputError(what + ": view " + std::to_string(v) + " has only " +
                              std::to_string(imagePoints[v].size()) + " points (need 6)");
    for (const auto& p : imagePoints[v])
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        throw InvalidInputError(what + ": view " + std::to_string(v) + " has a non-finite image point");
  }

  int flags = 0;
  if (params.fixK3) flags |= cv::CALIB_FIX_K3;
  if (params.zeroTangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (params.fixAspectRatio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat dist = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat stdInt, stdExt, perView;
  double rms = 0.0;
  try {
    rms = cv::calibrateCamera(
        boardObjectPoints, imagePoints, imageSize, K, dist, rvecs, tvecs, stdInt, stdExt, perView, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, std::max(1, params.maxIterations), 1e-12));
  } catch (const cv::Exception& e) {
    throw SolverError(what + ": cv::calibrateCamera failed: " + e.what());
  }
  if (!std::isfinite(rms) || !cv::checkRange(K) || !cv::checkRange(dist) || K.at<double>(0, 0) <= 0.0 ||
      K.at<double>(1, 1) <= 0.0)
    throw SolverError(what + ": the solve returned a non-finite or degenerate model");

  DeviceCalibration out;
  out.device = toDeviceModel(name, imageSize, K, dist);
  out.report.rms = rms;
  out.report.boardSize = board.innerCorners;
  out.report.squareMm = board.squareMm;
  for (std::size_t v = 0; v < imagePoints.size(); ++v) {
    out.report.perViewRms.push_back(perView.at<double>(static_cast<int>(v), 0));
    out.report.cornersPerView.push_back(static_cast<int>(imagePoints[v].size()));
    BoardPose pose;
    cv::Rodrigues(rvecs[v], pose.R);
    pose.t = cv::Vec3d(tvecs[v].reshape(1, 3));
    out.boardPoses.push_back(pose);
  }
  return out;
}

}  // namespace facebooth::calib
