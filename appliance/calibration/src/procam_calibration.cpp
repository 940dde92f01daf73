// Camera + projector calibration: camera, projector corners by local homographies, projector,
// stereo pose.
#include "facebooth/calibration/procam_calibration.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <string>

namespace facebooth::calib {
namespace {

cv::Mat toCv(const Eigen::Matrix3d& K) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = K(r, c);
  return m;
}

cv::Mat toCv(const std::array<double, 5>& d) {
  cv::Mat m(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) m.at<double>(0, i) = d[static_cast<std::size_t>(i)];
  return m;
}

void fromCv(DeviceModel& d, const cv::Mat& K, const cv::Mat& dist) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d.K(r, c) = K.at<double>(r, c);
  const cv::Mat dv = dist.reshape(1, 1);
  for (int i = 0; i < 5; ++i) d.dist[static_cast<std::size_t>(i)] = i < dv.cols ? dv.at<double>(0, i) : 0.0;
}

CalibrationReport report(const BoardSpec& board, const std::vector<int>& counts, const cv::Mat& perViewErrors,
                         int column) {
  CalibrationReport r;
  r.boardSize = board.innerCorners;
  r.squareMm = board.squareMm;
  double sum = 0.0;
  int n = 0;
  for (std::size_t v = 0; v < counts.size(); ++v) {
    const double e = perViewErrors.at<double>(static_cast<int>(v), column);
    r.perViewRms.push_back(e);
    r.cornersPerView.push_back(counts[v]);
    sum += e * e * counts[v];
    n += counts[v];
  }
  r.rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  return r;
}

}  // namespace

ProcamCalibration calibrateProcam(std::span<const ProcamView> views, const BoardSpec& board, cv::Size cameraSize,
                                  cv::Size projectorSize, const std::string& cameraName, const ProcamParams& params) {
  const std::vector<cv::Point3f> object = boardCorners(board);
  if (views.size() < 3)
    throw InvalidInputError("procam calibration: need at least 3 board views, got " + std::to_string(views.size()));
  if (projectorSize.width <= 0 || projectorSize.height <= 0)
    throw InvalidInputError("procam calibration: projector size must be positive");
  for (std::size_t v = 0; v < views.size(); ++v) {
    const auto& view = views[v];
    const std::string name = "procam calibration: view " + std::to_string(v);
    if (view.cameraCorners.size() != object.size())
      throw InvalidInputError(name + ": " + std::to_string(view.cameraCorners.size()) +
                              " camera corners, the board has " + std::to_string(object.size()));
    if (view.projectorCol.size() != cameraSize || view.projectorRow.size() != cameraSize)
      throw InvalidInputError(name + ": projector coordinate maps are not of the camera's size " +
                              std::to_string(cameraSize.width) + "×" + std::to_string(cameraSize.height));
  }
  auto log = logger("calib");

  // 1. The camera from every corner of every view.
  std::vector<std::vector<cv::Point3f>> allObject(views.size(), object);
  std::vector<std::vector<cv::Point2f>> allCamera;
  for (const auto& v : views) allCamera.push_back(v.cameraCorners);
  ProcamCalibration out;
  out.cameraOnly = calibrateDevice(cameraName, cameraSize, allObject, allCamera, board, params.camera);
  log->info("camera '{}': RMS {:.4f} px over {} views", cameraName, out.cameraOnly.report.rms, views.size());

  // 2. Projector corners by local homographies; the views with enough of them.
  std::vector<std::vector<cv::Point3f>> stObject;
  std::vector<std::vector<cv::Point2f>> stCamera, stProjector;
  std::vector<int> counts;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const auto corners =
        projectorCorners(views[v].projectorCol, views[v].projectorRow, views[v].cameraCorners, params.homography);
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> c, p;
    for (std::size_t i = 0; i < corners.size(); ++i) {
      if (!corners[i]) continue;
      o.push_back(object[i]);
      c.push_back(views[v].cameraCorners[i]);
      p.push_back(corners[i]->projector);
    }
    log->info("view {}: {} of {} corners in projector pixels", v, p.size(), corners.size());
    if (static_cast<int>(p.size()) < std::max(6, params.minProjectorCornersPerView)) continue;
    out.stereoViews.push_back(static_cast<int>(v));
    counts.push_back(static_cast<int>(p.size()));
    stObject.push_back(std::move(o));
    stCamera.push_back(std::move(c));
    stProjector.push_back(std::move(p));
  }
  if (stObject.size() < 3)
    throw InvalidInputError("procam calibration: only " + std::to_string(stObject.size()) +
                            " views have enough decoded corners for the projector (need 3)");

  // 3. The projector as an inverse camera.
  out.projectorOnly = calibrateDevice("projector", projectorSize, stObject, stProjector, board, params.projector);
  log->info("projector: RMS {:.4f} px over {} views", out.projectorOnly.report.rms, stObject.size());

  // 4. Stereo: the pose camera -> projector (and, with joint refinement, both intrinsics).
  cv::Mat Kc = toCv(out.cameraOnly.device.K), dc = toCv(out.cameraOnly.device.dist);
  cv::Mat Kp = toCv(out.projectorOnly.device.K), dp = toCv(out.projectorOnly.device.dist);
  int flags = params.jointRefinement ? cv::CALIB_USE_INTRINSIC_GUESS : cv::CALIB_FIX_INTRINSIC;
  if (params.jointRefinement) {
    // stereoCalibrate's flags apply to both devices: keep a coefficient fixed if either keeps it.
    if (params.camera.fixK3 || params.projector.fixK3) flags |= cv::CALIB_FIX_K3;
    if (params.camera.zeroTangential || params.projector.zeroTangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  }
  cv::Mat R, T, E, F, perView;
  double rms = 0.0;
  try {
    rms = cv::stereoCalibrate(stObject, stCamera, stProjector, Kc, dc, Kp, dp, cameraSize, R, T, E, F, perView, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  } catch (const cv::Exception& e) {
    throw SolverError(std::string("procam calibration: cv::stereoCalibrate failed: ") + e.what());
  }
  if (!std::isfinite(rms) || !cv::checkRange(R) || !cv::checkRange(T) || !cv::checkRange(Kc) || !cv::checkRange(Kp))
    throw SolverError("procam calibration: the stereo solve returned a non-finite model");

  out.camera = out.cameraOnly.device;
  out.projector = out.projectorOnly.device;
  fromCv(out.camera, Kc, dc);
  fromCv(out.projector, Kp, dp);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.projector.R(r, c) = R.at<double>(r, c);
    out.projector.t(r) = T.at<double>(r, 0);
  }
  out.stereoRms = rms;
  out.boardPoints = std::move(stObject);
  out.cameraPoints = std::move(stCamera);
  out.projectorPoints = std::move(stProjector);
  out.cameraReport = report(board, counts, perView, 0);
  out.projectorReport = report(board, counts, perView, 1);
  log->info("stereo: RMS {:.4f} px (camera {:.4f}, projector {:.4f}), baseline {:.2f} mm", rms, out.cameraReport.rms,
            out.projectorReport.rms, out.projector.t.norm());
  return out;
}

Rig assembleRig(std::span<const ProcamCalibration> perCamera) {
  if (perCamera.size() != 3)
    throw InvalidInputError("rig assembly: need the calibrations of 3 cameras (left, centre, right), got " +
                            std::to_string(perCamera.size()));
  const ProcamCalibration& centre = perCamera[kCentreCamera];
  Rig rig;
  rig.projector = centre.projector;  // x_proj = R_c·x_rig + t_c: the centre camera is the rig frame
  for (std::size_t i = 0; i < perCamera.size(); ++i) {
    const ProcamCalibration& c = perCamera[i];
    if (c.projector.width != centre.projector.width || c.projector.height != centre.projector.height)
      throw InvalidInputError("rig assembly: camera " + std::to_string(i) + " was calibrated with a " +
                              std::to_string(c.projector.width) + "×" + std::to_string(c.projector.height) +
                              " projector, the centre camera with " + std::to_string(centre.projector.width) + "×" +
                              std::to_string(centre.projector.height));
    DeviceModel cam = c.camera;
    cam.R = c.projector.R.transpose() * centre.projector.R;
    cam.t = c.projector.R.transpose() * (centre.projector.t - c.projector.t);
    rig.cameras.push_back(std::move(cam));
  }
  rig.cameras[kCentreCamera].R.setIdentity();
  rig.cameras[kCentreCamera].t.setZero();
  validate(rig);
  return rig;
}

}  // namespace facebooth::calib
