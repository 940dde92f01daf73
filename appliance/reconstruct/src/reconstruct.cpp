#include "facebooth/reconstruct/reconstruct.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/structured_light/motion.hpp"

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

namespace facebooth::reconstruct {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string percent(double f) {
  std::ostringstream s;
  s.precision(f < 0.1 ? 2 : 3);
  s << 100.0 * f << " %";
  return s.str();
}

int bitDepthOf(const capture::CameraFrames& cam) {
  return !cam.frames.empty() && cam.frames.front().type() == CV_16UC1 ? 10 : 8;
}

// The capture must have been taken with (a rig of the shape of) `rig`: same camera names and sizes, the projector
// of the pattern set's size. Checked before any work so that a wrong calibration is named, not reconstructed.
void checkFits(const capture::CaptureSet& set, const calib::Rig& rig) {
  if (set.cameras.empty()) throw InvalidInputError("the capture has no camera");
  for (const auto& cam : set.cameras)
    if (cam.frames.empty()) throw InvalidInputError("camera '" + cam.name + "' has no frames");
  const auto& p = set.patterns.params;
  if (p.width != rig.projector.width || p.height != rig.projector.height)
    throw InvalidInputError("the calibration does not fit the capture: its projector is " +
                            std::to_string(rig.projector.width) + "x" + std::to_string(rig.projector.height) +
                            ", the patterns are " + std::to_string(p.width) + "x" + std::to_string(p.height));
  for (const auto& cam : set.cameras) {
    const auto it = std::find_if(rig.cameras.begin(), rig.cameras.end(),
                                 [&](const calib::DeviceModel& d) { return d.name == cam.name; });
    if (it == rig.cameras.end())
      throw InvalidInputError("the calibration does not fit the capture: it has no camera '" + cam.name + "'");
    const cv::Mat& f = cam.frames.front();
    if (f.cols != it->width || f.rows != it->height)
      throw InvalidInputError("the calibration does not fit the capture: camera '" + cam.name + "' is calibrated at " +
                              std::to_string(it->width) + "x" + std::to_string(it->height) + ", its frames are " +
                              std::to_string(f.cols) + "x" + std::to_string(f.rows));
  }
  capture::validate(set);  // one frame per pattern, equal sizes and types, names as in the set's rig
}

double medianOf(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Median modulation of the valid pixels (a subsample of at most ~50k pixels is plenty).
double medianModulation(const sl::DecodedView& view) {
  std::vector<float> values;
  const int step = std::max(1, static_cast<int>(std::sqrt(double(view.col.total()) / 50000.0)));
  for (int y = 0; y < view.status.rows; y += step) {
    const uint8_t* s = view.status.ptr<uint8_t>(y);
    const float* m = view.modulation.ptr<float>(y);
    for (int x = 0; x < view.status.cols; x += step)
      if (s[x] == static_cast<uint8_t>(sl::PixelStatus::Valid)) values.push_back(m[x]);
  }
  return medianOf(values);
}

// Keeps the points inside the working volume; returns how many were dropped.
std::size_t cropToWorkingVolume(sl::PointCloud& cloud, const Eigen::Vector3f& centre, float radius) {
  std::size_t kept = 0;
  const float r2 = radius * radius;
  const bool colour = cloud.colour.size() == cloud.size();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if ((cloud.points[i] - centre).squaredNorm() > r2) continue;
    cloud.points[kept] = cloud.points[i];
    cloud.normals[kept] = cloud.normals[i];
    cloud.confidence[kept] = cloud.confidence[i];
    cloud.pixel[kept] = cloud.pixel[i];
    if (colour) cloud.colour[kept] = cloud.colour[i];
    ++kept;
  }
  const std::size_t dropped = cloud.size() - kept;
  cloud.points.resize(kept);
  cloud.normals.resize(kept);
  cloud.confidence.resize(kept);
  cloud.pixel.resize(kept);
  if (colour) cloud.colour.resize(kept);
  return dropped;
}

// Pixels per status inside the bounding box of the cloud's pixels (the subject's part of the image).
std::array<int, sl::kPixelStatusCount> countsInBox(const sl::DecodedView& view, const sl::PointCloud& cloud) {
  std::array<int, sl::kPixelStatusCount> counts{};
  if (cloud.size() == 0) return counts;
  float x0 = cloud.pixel[0].x(), x1 = x0, y0 = cloud.pixel[0].y(), y1 = y0;
  for (const auto& p : cloud.pixel) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  for (int y = int(y0); y <= int(y1); ++y) {
    const uint8_t* s = view.status.ptr<uint8_t>(y);
    for (int x = int(x0); x <= int(x1); ++x) ++counts[s[x]];
  }
  return counts;
}

// The camera model that sees the ICP-corrected points as the calibration saw the uncorrected ones: a point X of
// the corrected cloud was T⁻¹·X before the correction T, so x_dev = R·T⁻¹·X + t.
calib::DeviceModel movedBy(calib::DeviceModel d, const Eigen::Isometry3d& T) {
  const Eigen::Isometry3d inv = T.inverse();
  const Eigen::Vector3d t = d.R * inv.translation() + d.t;
  d.R = d.R * inv.linear();
  d.t = t;
  return d;
}

// One camera's motion check, with the scale that turns its image shift into mm at the subject.
struct ViewMotion {
  std::string camera;
  sl::MotionEstimate estimate;
  double mmPerPx = 0;  // median depth of the kept points (camera z, mm) / fx
  double shiftMm() const { return estimate.maxShiftPx * mmPerPx; }
};

// The motion check of one camera on the pixels of its kept points (the subject, not the wall or the hair around it).
ViewMotion checkMotion(const capture::CaptureSet& set, const capture::CameraFrames& frames,
                       const calib::DeviceModel& dev, const sl::PointCloud& cloud, int bitDepth) {
  ViewMotion vm;
  vm.camera = dev.name;
  if (cloud.size() == 0) return vm;
  cv::Mat subject = cv::Mat::zeros(dev.height, dev.width, CV_8UC1);
  std::vector<float> depth;
  depth.reserve(cloud.size() / 16 + 1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int x = std::clamp(static_cast<int>(std::lround(cloud.pixel[i].x())), 0, dev.width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(cloud.pixel[i].y())), 0, dev.height - 1);
    subject.at<uint8_t>(y, x) = 255;
    if (i % 16 == 0) depth.push_back(static_cast<float>((dev.R * cloud.points[i].cast<double>() + dev.t).z()));
  }
  sl::MotionParams mp;
  mp.bitDepth = bitDepth;
  vm.estimate = sl::estimateMotion(set.patterns, frames.frames, subject, mp);
  vm.mmPerPx = medianOf(depth) / dev.K(0, 0);
  return vm;
}

void addWarning(ReconstructReport& r, std::string code, std::string camera, std::string message) {
  logger("recon")->warn("{}{}: {}", camera.empty() ? "" : camera + ": ", code, message);
  r.warnings.push_back({std::move(code), std::move(camera), std::move(message)});
}

}  // namespace

Reconstructor::Reconstructor(calib::Rig rig, ReconstructParams params) : rig_(std::move(rig)), params_(params) {
  calib::validate(rig_);
  const auto t0 = Clock::now();
  for (const auto& cam : rig_.cameras)
    triangulators_.push_back(std::make_unique<sl::Triangulator>(cam, rig_.projector, params_.triangulate));
  precomputeMs_ = msSince(t0);
}

Scan Reconstructor::operator()(const capture::CaptureSet& set, const ProgressFn& progress) const {
  auto log = logger("recon");
  const auto t0 = Clock::now();
  checkFits(set, rig_);
  Scan scan;
  scan.rig = rig_;
  for (const auto& cam : set.cameras) {
    if (!cam.texture.empty()) scan.views.push_back({cam.name, cam.texture});
  }
  ReconstructReport& rep = scan.report;
  rep.source = set.source;

  // 1. Per camera: decode, triangulate, drop the background.
  std::vector<sl::PointCloud> clouds;
  std::vector<int> rigIndex;  // rig camera index of each cloud
  const Eigen::Vector3f centre = params_.workingCentreMm.cast<float>();
  const float radius = static_cast<float>(params_.workingRadiusMm);
  std::size_t totalPoints = 0, totalLit = 0, totalValid = 0, totalPixels = 0, totalBackground = 0;
  std::vector<ViewMotion> motion;  // per camera with frames
  for (std::size_t r = 0; r < rig_.cameras.size(); ++r) {
    const calib::DeviceModel& dev = rig_.cameras[r];
    const auto it = std::find_if(set.cameras.begin(), set.cameras.end(),
                                 [&](const capture::CameraFrames& c) { return c.name == dev.name; });
    if (it == set.cameras.end()) continue;  // a capture may have fewer cameras than the rig (one failed)
    report(progress, "decode", double(r) / rig_.cameras.size());
    auto td = Clock::now();
    sl::DecodeParams dp = params_.decode;
    if (dp.bitDepth == 0) dp.bitDepth = bitDepthOf(*it);
    const sl::DecodedView view = sl::decode(set.patterns, it->frames, dp);
    rep.decodeMs += msSince(td);

    ViewReport vr;
    vr.name = dev.name;
    vr.statusCounts = view.counts;
    vr.litPixels = static_cast<int>(view.col.total()) - view.count(sl::PixelStatus::Shadow);
    vr.medianModulation = medianModulation(view);
    vr.averagedPixels = view.averaged;
    vr.clippedFitPixels = view.clippedFits;
    totalLit += vr.litPixels;
    totalValid += view.count(sl::PixelStatus::Valid);
    totalPixels += view.col.total();

    report(progress, "triangulate", double(r) / rig_.cameras.size());
    auto tt = Clock::now();
    sl::PointCloud cloud;
    if (dp.bitDepth == 8 || params_.triangulate.bitDepth == dp.bitDepth) {
      cloud = (*triangulators_[r])(view);
    } else {
      sl::TriangulateParams tp = params_.triangulate;
      tp.bitDepth = dp.bitDepth;  // the confidence scale follows the frames' depth
      cloud = sl::triangulate(view, dev, rig_.projector, tp);
    }
    vr.background = cropToWorkingVolume(cloud, centre, radius);
    vr.points = cloud.size();
    rep.triangulateMs += msSince(tt);
    totalPoints += vr.points;
    totalBackground += vr.background;

    vr.subjectCounts = countsInBox(view, cloud);
    const auto tm = Clock::now();
    motion.push_back(checkMotion(set, *it, dev, cloud, dp.bitDepth));
    rep.decodeMs += msSince(tm);
    for (int k = 0; k < sl::kPixelStatusCount; ++k)
      if (k != static_cast<int>(sl::PixelStatus::Shadow)) vr.subjectLitPixels += vr.subjectCounts[k];
    if (vr.subjectLitPixels > 0) {
      const double lit = vr.subjectLitPixels;
      auto share = [&](sl::PixelStatus st) { return vr.subjectCounts[static_cast<int>(st)] / lit; };
      const double sat = share(sl::PixelStatus::Saturated);
      const double low = share(sl::PixelStatus::LowModulation);
      const double inc = share(sl::PixelStatus::InconsistentCode);
      if (sat > params_.maxSaturatedFraction)
        addWarning(rep, "saturated", dev.name, percent(sat) + " of the lit pixels are saturated: lower the exposure");
      if (low > params_.maxLowModulationFraction)
        addWarning(rep, "low-modulation", dev.name,
                   percent(low) +
                       " of the lit pixels have too little pattern contrast (defocus, dark skin, "
                       "ambient light): their depth is left out");
      if (inc > params_.maxInconsistentFraction)
        addWarning(rep, "inconsistent-code", dev.name,
                   percent(inc) +
                       " of the lit pixels decode inconsistently (the head moved during the scan, or "
                       "strong defocus)");
    }
    if (vr.points == 0) {
      addWarning(rep, "camera-without-points", dev.name, "no point of this camera lies in the working volume");
    } else {
      clouds.push_back(std::move(cloud));
      rigIndex.push_back(static_cast<int>(r));
    }
    rep.views.push_back(vr);
  }

  // Head motion: one finding for the scan, named after the camera that saw the largest shift.
  if (!motion.empty()) {
    const auto worst = std::max_element(motion.begin(), motion.end(), [](const ViewMotion& a, const ViewMotion& b) {
      return a.shiftMm() < b.shiftMm();
    });
    const sl::MotionEstimate& e = worst->estimate;
    std::ostringstream all;
    all.precision(2);
    for (const auto& m : motion)
      all << (&m == &motion.front() ? "" : ", ") << m.camera << " " << std::fixed << m.estimate.maxShiftPx << " px";
    log->debug("motion check: {} ({})", all.str(),
               e.spansSequence ? "whole sequence" : "Gray frames only: the capture has no repeated white frame");
    if (worst->shiftMm() > params_.maxMotionMm && e.maxShiftPx > params_.motionSigmas * e.maxShiftErrorPx) {
      std::ostringstream m;
      m.precision(2);
      m << std::fixed << "the head moved during the scan: the subject shifted by " << e.maxShiftPx << " px ("
        << worst->shiftMm() << " mm) in the " << worst->camera << " camera's image between the first frame and frame "
        << e.maxShiftFrame << " (" << set.patterns.info[static_cast<std::size_t>(e.maxShiftFrame)].name
        << "); all cameras: " << all.str() << ". Depth is blurred by the movement: scan again with the head still";
      addWarning(rep, "motion", worst->camera, m.str());
    }
  }

  if (totalPoints < params_.minPointsPerScan) {
    std::ostringstream m;
    if (totalPixels > 0 && double(totalLit) / double(totalPixels) < 0.01)
      m << "no projected pattern reached any camera (white and black frames differ by less than "
        << params_.decode.minContrast << " grey levels in " << percent(1.0 - double(totalLit) / totalPixels)
        << " of the pixels): is the projector on and the capture complete?";
    else if (totalValid > 0 && totalBackground > totalPoints)
      m << "no surface in the working volume (" << totalPoints << " points within " << params_.workingRadiusMm
        << " mm of the seat, " << totalBackground << " behind or beside it): is a face in front of the cameras?";
    else
      m << "too few decoded points (" << totalPoints << ", at least " << params_.minPointsPerScan
        << " needed): " << percent(totalLit ? double(totalValid) / totalLit : 0.0)
        << " of the lit pixels decoded (see the per-camera statistics with --verbose)";
    for (const auto& v : rep.views)
      log->debug("{}: lit {} valid {} low-modulation {} saturated {} inconsistent {} points {} background {}", v.name,
                 v.litPixels, v.statusCounts[0], v.statusCounts[2], v.statusCounts[3], v.statusCounts[4], v.points,
                 v.background);
    throw InvalidInputError(m.str());
  }

  // 2. Registration: the side views onto the reference (the centre camera, or the view with most points).
  auto tr = Clock::now();
  report(progress, "register", 0.0);
  std::size_t ref = 0;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    if (rigIndex[i] == calib::kCentreCamera) {
      ref = i;
      break;
    }
    if (clouds[i].size() > clouds[ref].size()) ref = i;
  }
  std::vector<Eigen::Isometry3d> corrections(clouds.size(), Eigen::Isometry3d::Identity());
  auto viewOf = [&](std::size_t i) -> ViewReport& {
    const std::string& name = rig_.cameras[static_cast<std::size_t>(rigIndex[i])].name;
    return *std::find_if(rep.views.begin(), rep.views.end(), [&](const ViewReport& v) { return v.name == name; });
  };
  if (params_.refineRegistration) {
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      if (i == ref) continue;
      ViewReport& vr = viewOf(i);
      // A result is usable when it had enough pairs and improved the fit; the iteration limit may stop a large
      // correction short of the 1e-4 mm convergence test and still leave it far better than the calibration.
      auto usable = [&](const fusion::IcpResult& r) {
        return r.pairs >= params_.icp.minPairs && (r.converged || r.rmsAfterMm < r.rmsBeforeMm);
      };
      fusion::IcpResult icp = fusion::alignPointToPlane(clouds[i], clouds[ref], params_.icp);
      if (!usable(icp) || !icp.converged || icp.rmsAfterMm > params_.maxIcpResidualMm) {
        // A calibration off by more than the correspondence distance (a knocked camera): a coarse pass with
        // distant pairs first, then the fine pass from there.
        fusion::IcpParams coarse = params_.icp;
        coarse.maxCorrespondenceMm = params_.coarseIcpCorrespondenceMm;
        coarse.huberMm = 4.0 * params_.icp.huberMm;
        coarse.maxNormalAngleDeg = std::max(params_.icp.maxNormalAngleDeg, 60.0);
        coarse.maxIterations = 3 * params_.icp.maxIterations;
        const fusion::IcpResult first = fusion::alignPointToPlane(clouds[i], clouds[ref], coarse);
        if (usable(first)) {
          sl::PointCloud moved = clouds[i];
          fusion::transformCloud(moved, first.transform);
          fusion::IcpResult fine = fusion::alignPointToPlane(moved, clouds[ref], params_.icp);
          if (usable(fine) && (!usable(icp) || fine.rmsAfterMm < icp.rmsAfterMm)) {
            fine.transform = fine.transform * first.transform;
            const Eigen::AngleAxisd aa(fine.transform.linear());
            fine.translationMm = fine.transform.translation().norm();
            fine.rotationDeg = std::abs(aa.angle()) * 180.0 / std::numbers::pi;
            fine.rmsBeforeMm = first.rmsBeforeMm;
            fine.iterations += first.iterations;
            icp = fine;
          }
        }
      }
      vr.icp = icp;
      vr.registered = usable(icp);
      if (!vr.registered) {
        addWarning(rep, "icp-not-converged", vr.name,
                   "registration onto the centre view did not converge (" + std::to_string(icp.pairs) +
                       " overlapping points): the calibration is used as it is");
        continue;
      }
      corrections[i] = icp.transform;
      fusion::transformCloud(clouds[i], icp.transform);
      if (icp.translationMm > params_.maxIcpCorrectionMm || icp.rotationDeg > params_.maxIcpCorrectionDeg) {
        std::ostringstream m;
        m.precision(3);
        m << "registration moved this view by " << icp.translationMm << " mm / " << icp.rotationDeg
          << "°: the calibration does not fit this capture, or the head moved";
        addWarning(rep, "icp-correction", vr.name, m.str());
      }
      if (icp.rmsAfterMm > params_.maxIcpResidualMm) {
        std::ostringstream m;
        m.precision(3);
        m << "after registration the views still differ by " << icp.rmsAfterMm
          << " mm RMS: motion between cameras, or a poor calibration";
        addWarning(rep, "icp-residual", vr.name, m.str());
      }
      log->debug("{}: ICP {} mm, {}°, residual {} -> {} mm ({} pairs, {} iterations)", vr.name, icp.translationMm,
                 icp.rotationDeg, icp.rmsBeforeMm, icp.rmsAfterMm, icp.pairs, icp.iterations);
    }
  }
  rep.registerMs = msSince(tr);

  // 3. The surface.
  auto ts = Clock::now();
  report(progress, "surface", 0.0);
  std::vector<Eigen::Vector3d> centres;
  for (std::size_t i = 0; i < clouds.size(); ++i)
    centres.push_back(corrections[i] * calib::deviceCentre(rig_.cameras[static_cast<std::size_t>(rigIndex[i])]));
  scan.mesh = fusion::fuseSurface(clouds, centres, params_.surface, &rep.surface);
  rep.surfaceMs = msSince(ts);
  report(progress, "surface", 1.0);

  // The scan's own rig: each camera moved by its registration correction, so that the saved calibration and the
  // mesh agree (the landmark stage and any later re-projection cast rays through it).
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    const auto c = static_cast<std::size_t>(rigIndex[i]);
    scan.rig.cameras[c] = movedBy(rig_.cameras[c], corrections[i]);
  }

  // 4. The texture, from the white-light frames, with each camera moved by its registration correction.
  auto tx = Clock::now();
  if (params_.buildTexture) {
    report(progress, "texture", 0.0);
    std::vector<texture::TextureView> views;
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      const calib::DeviceModel& dev = rig_.cameras[static_cast<std::size_t>(rigIndex[i])];
      const auto it = std::find_if(set.cameras.begin(), set.cameras.end(),
                                   [&](const capture::CameraFrames& c) { return c.name == dev.name; });
      if (it->texture.empty()) continue;
      views.push_back({dev.name, movedBy(dev, corrections[i]), it->texture});
    }
    if (views.empty()) {
      addWarning(rep, "texture-gaps", "", "the capture has no texture frame: the scan is untextured");
    } else {
      texture::buildTextureAtlas(scan.mesh, views, params_.texture, &rep.texture);
      rep.coverage = 1.0 - rep.texture.untexturedFraction;
      if (rep.texture.untexturedFraction > 0.05)
        addWarning(rep, "texture-gaps", "",
                   percent(rep.texture.untexturedFraction) +
                       " of the surface was seen by no camera's texture frame (filled from its surroundings)");
    }
    report(progress, "texture", 1.0);
  }
  rep.textureMs = msSince(tx);

  if (!scan.mesh.hasNormals()) scan.mesh.N = vertexNormals(scan.mesh);

  // 5. Landmarks (when a detector is set): a scan without a usable face is still a scan, flagged.
  if (detector_) {
    const auto tl = Clock::now();
    report(progress, "landmarks", 0.0);
    try {
      scan.landmarks = locateLandmarks(scan.mesh, scan.rig, scan.views, *detector_, landmarkParams_);
    } catch (const InvalidInputError& e) {
      addWarning(rep, "no-landmarks", "", std::string("landmarks not found: ") + e.what());
    }
    rep.landmarksMs = msSince(tl);
    report(progress, "landmarks", 1.0);
  }
  rep.vertices = static_cast<std::size_t>(scan.mesh.vertexCount());
  rep.faces = static_cast<std::size_t>(scan.mesh.faceCount());
  rep.areaMm2 = surfaceArea(scan.mesh);
  rep.totalMs = msSince(t0);
  log->info("reconstructed {} vertices, {} faces in {:.0f} ms ({} warning{})", rep.vertices, rep.faces, rep.totalMs,
            rep.warnings.size(), rep.warnings.size() == 1 ? "" : "s");
  return scan;
}

void Reconstructor::setLandmarkDetector(std::shared_ptr<const landmarks::FaceDetector2D> detector,
                                        LandmarkStageParams params) {
  detector_ = std::move(detector);
  landmarkParams_ = std::move(params);
}

Scan reconstruct(const capture::CaptureSet& set, const ReconstructParams& params, const ProgressFn& progress) {
  const Reconstructor r(set.rig, params);
  Scan scan = r(set, progress);
  scan.report.precomputeMs = r.precomputeMs();
  return scan;
}

}  // namespace facebooth::reconstruct
