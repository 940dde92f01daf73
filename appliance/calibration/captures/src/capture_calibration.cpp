// The rig from chessboard capture folders: read each pose, find the board, decode the projector
// coordinates, calibrate each camera with the projector, assemble the rig.
#include "facebooth/calibration/capture_calibration.hpp"

#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>

namespace facebooth::calib {
namespace fs = std::filesystem;
namespace {

// One camera's share of one board pose.
struct CameraView {
  std::string name;
  cv::Size size;
  std::optional<std::vector<cv::Point2f>> corners;
  cv::Mat col, row;  // decoded projector coordinates (only when the board was found)
  double decodedFraction = 0.0;
  CornerRefinement refinement;  // of the corners on the evenly lit mean (refinedOnFrames > 0)
  int refinedOnFrames = 0;
};

// One capture folder = one board pose.
struct PoseData {
  fs::path dir;
  cv::Size projector;
  BoardSpec board;
  std::vector<CameraView> cameras;
};

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "×" + std::to_string(s.height); }

std::string graycodeName(std::size_t k, const char* prefix) {
  char name[48];
  std::snprintf(name, sizeof name, "%s_%02zu.png", prefix, k);
  return name;
}

// The board named by a capture's metadata, if any. \throw FileError if it is malformed.
std::optional<BoardSpec> metadataBoard(const nlohmann::json& metadata, const fs::path& dir) {
  const auto it = metadata.find("calibration_board");
  if (it == metadata.end()) return std::nullopt;
  const nlohmann::json& b = *it;
  const auto corners = b.find("inner_corners");
  const auto square = b.find("square_mm");
  if (!b.is_object() || corners == b.end() || square == b.end() || !corners->is_array() || corners->size() != 2 ||
      !(*corners)[0].is_number_integer() || !(*corners)[1].is_number_integer() || !square->is_number())
    throw FileError(dir / "manifest.json",
                    "metadata.calibration_board: expected {\"inner_corners\": [cols, rows], \"square_mm\": mm}");
  BoardSpec spec{cv::Size((*corners)[0].get<int>(), (*corners)[1].get<int>()), square->get<double>()};
  if (spec.innerCorners.width < 2 || spec.innerCorners.height < 2 || !(spec.squareMm > 0.0))
    throw FileError(dir / "manifest.json", "metadata.calibration_board: needs ≥ 2×2 corners and a positive square");
  return spec;
}

BoardSpec resolveBoard(const std::optional<BoardSpec>& fromMetadata, const std::optional<BoardSpec>& fromOptions,
                       const fs::path& dir) {
  if (fromMetadata && fromOptions &&
      (fromMetadata->innerCorners != fromOptions->innerCorners ||
       std::abs(fromMetadata->squareMm - fromOptions->squareMm) > 1e-9))
    throw InvalidInputError(dir.string() + ": the capture's board (" + sizeText(fromMetadata->innerCorners) +
                            " corners, " + std::to_string(fromMetadata->squareMm) + " mm) differs from the one given (" +
                            sizeText(fromOptions->innerCorners) + ", " + std::to_string(fromOptions->squareMm) +
                            " mm)");
  if (fromMetadata) return *fromMetadata;
  if (fromOptions) return *fromOptions;
  throw InvalidInputError(dir.string() +
                          ": the capture does not name its chessboard; give it (inner corners COLSxROWS and the "
                          "square size in mm, e.g. --board 7x9 --square 75)");
}

// An 8-bit image for corner detection (10-bit frames are scaled down).
cv::Mat eightBit(const cv::Mat& frame) {
  if (frame.depth() == CV_8U) return frame;
  cv::Mat out;
  frame.convertTo(out, CV_8U, 255.0 / 1023.0);
  return out;
}

void findAndDecode(CameraView& view, const cv::Mat& cornerImage, const sl::PatternSet& patterns,
                   std::span<const cv::Mat> frames, const BoardSpec& board, const sl::DecodeParams& decodeParams,
                   const CalibrateOptions& options) {
  view.corners = findBoardCorners(eightBit(cornerImage), board);
  if (!view.corners) return;
  if (options.refineCornersOnEvenLight) {
    const sl::EvenLight even = sl::evenlyLitMean(patterns, frames);
    if (even.frames >= 2) {
      view.refinement = refineBoardCorners(even.image, board, *view.corners, options.cornerRefine);
      view.refinedOnFrames = even.frames;
    }
  }
  sl::DecodedView decoded = sl::decode(patterns, frames, decodeParams);
  if (decoded.row.empty())
    throw InvalidInputError("pattern set '" + patterns.name +
                            "' encodes no rows; calibration needs columns and rows (e.g. gray-phase-rows)");
  view.col = std::move(decoded.col);
  view.row = std::move(decoded.row);
  view.decodedFraction = decoded.validFraction();
}

PoseData readCaptureSetPose(const fs::path& dir, const CalibrateOptions& options) {
  capture::CaptureSet set = capture::readCaptureSet(dir);
  PoseData pose;
  pose.dir = dir;
  pose.projector = cv::Size(set.patterns.params.width, set.patterns.params.height);
  pose.board = resolveBoard(metadataBoard(set.metadata, dir), options.board, dir);
  int white = -1;
  for (std::size_t k = 0; k < set.patterns.info.size(); ++k)
    if (set.patterns.info[k].kind == sl::PatternKind::White) white = static_cast<int>(k);
  for (capture::CameraFrames& cam : set.cameras) {
    CameraView view;
    view.name = cam.name;
    if (cam.frames.empty()) throw FileError(dir, "camera '" + cam.name + "' has no frames");
    view.size = cam.frames.front().size();
    const cv::Mat& cornerImage = !cam.texture.empty() ? cam.texture : white >= 0 ? cam.frames[white] : cv::Mat();
    if (cornerImage.empty())
      throw FileError(dir, "camera '" + cam.name + "' has neither a texture frame nor a white frame to find the board");
    try {
      findAndDecode(view, cornerImage, set.patterns, cam.frames, pose.board, options.decode, options);
    } catch (const InvalidInputError& e) {
      throw InvalidInputError(dir.string() + ": camera '" + cam.name + "': " + e.what());
    }
    cam.frames.clear();  // the frames are large; only the decoded maps are kept
    pose.cameras.push_back(std::move(view));
  }
  return pose;
}

// The pattern set of a GrayCodeFolder: OpenCV's Gray code for the projector size of the pattern
// folder, checked image by image against what that folder says was projected (once per folder).
using PatternCache = std::map<fs::path, sl::PatternSet>;

const sl::PatternSet& grayCodeSet(const fs::path& patternDir, PatternCache& cache) {
  const auto it = cache.find(patternDir);
  if (it != cache.end()) return it->second;
  const cv::Mat first = cv::imread((patternDir / "pattern_00.png").string(), cv::IMREAD_GRAYSCALE);
  if (first.empty()) throw FileError(patternDir / "pattern_00.png", "cannot read the pattern image");
  sl::PatternSet set = sl::grayCodePatterns(first.cols, first.rows);
  for (std::size_t k = 0; k < set.size(); ++k) {
    const fs::path file = patternDir / graycodeName(k, "pattern");
    const cv::Mat shown = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (shown.empty()) throw FileError(file, "missing: a " + sizeText(first.size()) + " Gray-code set has " +
                                                 std::to_string(set.size()) + " patterns");
    if (shown.size() != first.size() || cv::norm(shown, set.images[k], cv::NORM_INF) != 0.0)
      throw FileError(file, "is not OpenCV's Gray-code pattern " + std::to_string(k) + " for a " +
                                sizeText(first.size()) + " projector");
  }
  return cache.emplace(patternDir, std::move(set)).first->second;
}

PoseData readGrayCodeFolderPose(const fs::path& dir, const CalibrateOptions& options, PatternCache& cache) {
  const sl::PatternSet& patterns = grayCodeSet(dir.parent_path() / "graycode_pattern", cache);
  PoseData pose;
  pose.dir = dir;
  pose.projector = patterns.images.front().size();
  pose.board = resolveBoard(std::nullopt, options.board, dir);
  std::vector<cv::Mat> frames;
  int white = -1;
  for (std::size_t k = 0; k < patterns.size(); ++k) {
    const fs::path file = dir / graycodeName(k, "graycode");
    frames.push_back(cv::imread(file.string(), cv::IMREAD_GRAYSCALE));
    if (frames.back().empty())
      throw FileError(file, "missing or unreadable (the pattern folder has " + std::to_string(patterns.size()) +
                                " patterns)");
    if (frames.back().size() != frames.front().size())
      throw FileError(file, "is " + sizeText(frames.back().size()) + ", the first frame " +
                                sizeText(frames.front().size()));
    if (patterns.info[k].kind == sl::PatternKind::White) white = static_cast<int>(k);
  }
  if (fs::exists(dir / graycodeName(patterns.size(), "graycode")))
    throw FileError(dir / graycodeName(patterns.size(), "graycode"),
                    "one frame more than the " + std::to_string(patterns.size()) + " patterns projected");
  CameraView view;
  view.name = "camera";
  view.size = frames.front().size();
  try {
    findAndDecode(view, frames[white], patterns, frames, pose.board, options.grayCodeFolderDecode, options);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(dir.string() + ": " + e.what());
  }
  pose.cameras.push_back(std::move(view));
  return pose;
}

// The poses must agree with the first one: cameras (names, sizes), projector size, board.
void checkConsistent(const PoseData& first, const PoseData& pose) {
  const std::string where = pose.dir.string() + " (against " + first.dir.string() + ")";
  if (pose.cameras.size() != first.cameras.size())
    throw InvalidInputError(where + ": " + std::to_string(pose.cameras.size()) + " cameras, not " +
                            std::to_string(first.cameras.size()));
  for (std::size_t c = 0; c < pose.cameras.size(); ++c) {
    if (pose.cameras[c].name != first.cameras[c].name)
      throw InvalidInputError(where + ": camera " + std::to_string(c) + " is '" + pose.cameras[c].name + "', not '" +
                              first.cameras[c].name + "'");
    if (pose.cameras[c].size != first.cameras[c].size)
      throw InvalidInputError(where + ": camera '" + pose.cameras[c].name + "' frames are " +
                              sizeText(pose.cameras[c].size) + ", not " + sizeText(first.cameras[c].size));
  }
  if (pose.projector != first.projector)
    throw InvalidInputError(where + ": projector patterns are " + sizeText(pose.projector) + ", not " +
                            sizeText(first.projector));
  if (pose.board.innerCorners != first.board.innerCorners || pose.board.squareMm != first.board.squareMm)
    throw InvalidInputError(where + ": a different chessboard");
}

// The chessboard detector may return a pose's corners in either order along the grid (a board of even × odd
// squares is told apart from its half turn by the corner squares' colours, which the detector does not use): each
// camera's view stays self-consistent, but the joint refinement shares one board pose among every device. Per pose
// the cameras are matched to the reference camera's order (the centre camera, or the first that saw the board) by
// projecting through the pairwise rig; a camera whose corners fit better turned a half turn about the grid's middle
// gets its board points turned (and so do the projector corners decoded through it). Returns the count turned.
int alignCornerOrder(const Rig& rig, const BoardSpec& board, std::vector<BoardObservation>& obs, int poseCount) {
  const float w = static_cast<float>((board.innerCorners.width - 1) * board.squareMm);
  const float h = static_cast<float>((board.innerCorners.height - 1) * board.squareMm);
  auto turned = [&](std::vector<cv::Point3f>& pts) {
    for (cv::Point3f& q : pts) q = cv::Point3f(w - q.x, h - q.y, q.z);
  };
  const int refCamera = rig.cameras.size() == 3 ? kCentreCamera : 0;
  int flips = 0;
  for (int p = 0; p < poseCount; ++p) {
    const BoardObservation* ref = nullptr;
    for (const BoardObservation& o : obs)
      if (o.pose == p && o.device != kProjectorDevice && (!ref || o.device == refCamera)) ref = &o;
    if (!ref) continue;
    const DeviceModel& rc = rig.cameras[static_cast<std::size_t>(ref->device)];
    cv::Matx33d K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K(r, c) = rc.K(r, c);
    const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(rc.dist.data()));
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(ref->boardPoints, ref->pixels, K, dist, rvec, tvec)) continue;
    cv::Matx33d Rb;
    cv::Rodrigues(rvec, Rb);
    Eigen::Matrix3d Rcb;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rcb(r, c) = Rb(r, c);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // board -> rig
    T.linear() = rc.R.transpose() * Rcb;
    T.translation() = rc.R.transpose() * (Eigen::Vector3d(tvec[0], tvec[1], tvec[2]) - rc.t);
    const int refDevice = ref->device;
    for (BoardObservation& o : obs) {
      if (o.pose != p || o.device == kProjectorDevice || o.device == refDevice) continue;
      const DeviceModel& cam = rig.cameras[static_cast<std::size_t>(o.device)];
      double asIs = 0.0, half = 0.0;
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& q = o.boardPoints[i];
        const Eigen::Vector2d px(o.pixels[i].x, o.pixels[i].y);
        const Eigen::Vector3d a = T * Eigen::Vector3d(q.x, q.y, q.z), b = T * Eigen::Vector3d(w - q.x, h - q.y, q.z);
        if (toDevice(cam, a).z() > 0.0) asIs += (project(cam, a) - px).squaredNorm();
        else asIs = std::numeric_limits<double>::infinity();
        if (toDevice(cam, b).z() > 0.0) half += (project(cam, b) - px).squaredNorm();
        else half = std::numeric_limits<double>::infinity();
      }
      if (!(half < asIs)) continue;
      ++flips;
      const int camera = o.device;
      for (BoardObservation& q : obs)
        if (q.pose == p && (q.device == camera || (q.device == kProjectorDevice && q.source == camera)))
          turned(q.boardPoints);
    }
  }
  return flips;
}

}  // namespace

std::optional<std::vector<cv::Point2f>> findBoardCorners(const cv::Mat& image, const BoardSpec& board) {
  if (auto corners = detectBoardCorners(image, board)) return corners;
  CornerDetectParams classic;
  classic.sectorBased = false;
  return detectBoardCorners(image, board, classic);
}

CaptureLayout detectCaptureLayout(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw FileError(dir, "is not a folder");
  if (fs::exists(dir / "manifest.json", ec)) return CaptureLayout::CaptureSet;
  if (fs::exists(dir / "graycode_00.png", ec) &&
      fs::exists(dir.parent_path() / "graycode_pattern" / "pattern_00.png", ec))
    return CaptureLayout::GrayCodeFolder;
  throw FileError(dir,
                  "not a capture folder: neither manifest.json (a facebooth capture set) nor graycode_00.png with "
                  "../graycode_pattern/pattern_00.png beside it (a Gray-code capture folder)");
}

std::vector<fs::path> expandCaptureFolders(std::span<const fs::path> paths) {
  auto isCapture = [](const fs::path& p) {
    try {
      detectCaptureLayout(p);
      return true;
    } catch (const FileError&) {
      return false;
    }
  };
  std::vector<fs::path> out;
  for (const fs::path& p : paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec) || isCapture(p)) {
      out.push_back(p);
      continue;
    }
    std::vector<fs::path> inside;
    for (const auto& entry : fs::directory_iterator(p, ec))
      if (entry.is_directory(ec) && isCapture(entry.path())) inside.push_back(entry.path());
    std::sort(inside.begin(), inside.end());
    if (inside.empty()) out.push_back(p);
    out.insert(out.end(), inside.begin(), inside.end());
  }
  return out;
}

CaptureCalibration calibrateFromCaptures(std::span<const fs::path> dirs, const CalibrateOptions& options) {
  auto log = logger("calib");
  if (dirs.empty()) throw InvalidInputError("calibration: no capture folders given (one per board pose, ≥ 3)");
  std::vector<PoseData> poses;
  PatternCache patternCache;  // the pattern folder beside Gray-code capture folders, checked once
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    report(options.progress, "read and decode", static_cast<double>(i) / static_cast<double>(dirs.size()));
    const fs::path& dir = dirs[i];
    PoseData pose = detectCaptureLayout(dir) == CaptureLayout::CaptureSet ? readCaptureSetPose(dir, options)
                                                                          : readGrayCodeFolderPose(dir, options, patternCache);
    if (!poses.empty()) checkConsistent(poses.front(), pose);
    bool any = false;
    for (const CameraView& v : pose.cameras) {
      any = any || v.corners.has_value();
      if (v.corners && v.refinedOnFrames > 0)
        log->info("{}: camera '{}': board found, corners refined on the mean of {} evenly lit frames (half window "
                  "{} px, mean shift {:.3f} px, {} kept), {:.1f} % of the pixels decoded",
                  dir.string(), v.name, v.refinedOnFrames, v.refinement.halfWindowPx, v.refinement.meanShiftPx,
                  v.refinement.kept, 100.0 * v.decodedFraction);
      else if (v.corners)
        log->info("{}: camera '{}': board found, {:.1f} % of the pixels decoded", dir.string(), v.name,
                  100.0 * v.decodedFraction);
      else
        log->warn("{}: camera '{}' does not see the whole board; this pose is left out for it", dir.string(), v.name);
    }
    if (!any)
      throw InvalidInputError(dir.string() + ": no camera finds the whole " + sizeText(pose.board.innerCorners) +
                              " chessboard (wrong folder, wrong --board, or the board out of view)");
    poses.push_back(std::move(pose));
  }
  report(options.progress, "read and decode", 1.0);

  const PoseData& first = poses.front();
  const std::size_t cameraCount = first.cameras.size();
  if (cameraCount != 1 && cameraCount != 3)
    throw InvalidInputError("calibration: the captures have " + std::to_string(cameraCount) +
                            " cameras; a rig has 3 (left, centre, right) or 1");
  CaptureCalibration out;
  out.board = first.board;
  out.projectorSize = first.projector;
  for (std::size_t c = 0; c < cameraCount; ++c) {
    CameraCalibrationResult result;
    result.camera = first.cameras[c].name;
    report(options.progress, "calibrate " + result.camera, 0.0);
    std::vector<ProcamView> views;
    std::vector<int> poseOfView;  // index into poses of each view
    for (std::size_t p = 0; p < poses.size(); ++p) {
      PoseData& pose = poses[p];
      CameraView& v = pose.cameras[c];
      if (!v.corners) {
        result.missed.push_back(pose.dir);
        continue;
      }
      BoardObservation seen;
      seen.pose = static_cast<int>(p);
      seen.device = static_cast<int>(c);
      seen.boardPoints = boardCorners(out.board);
      seen.pixels = *v.corners;
      out.observations.push_back(std::move(seen));
      poseOfView.push_back(static_cast<int>(p));
      ProcamView pv;
      pv.cameraCorners = std::move(*v.corners);
      pv.projectorCol = std::move(v.col);
      pv.projectorRow = std::move(v.row);
      views.push_back(std::move(pv));
      result.views.push_back(pose.dir);
      result.decodedFraction.push_back(v.decodedFraction);
    }
    try {
      result.calibration =
          calibrateProcam(views, out.board, first.cameras[c].size, first.projector, result.camera, options.procam);
    } catch (const InvalidInputError& e) {
      throw InvalidInputError("camera '" + result.camera + "' (board seen in " + std::to_string(views.size()) + " of " +
                              std::to_string(poses.size()) + " folders): " + e.what());
    }
    views.clear();
    const ProcamCalibration& pc = result.calibration;
    for (std::size_t k = 0; k < pc.stereoViews.size(); ++k) {
      BoardObservation lit;
      lit.pose = poseOfView[static_cast<std::size_t>(pc.stereoViews[k])];
      lit.device = kProjectorDevice;
      lit.source = static_cast<int>(c);
      lit.boardPoints = pc.boardPoints[k];
      lit.pixels = pc.projectorPoints[k];
      out.observations.push_back(std::move(lit));
    }
    report(options.progress, "calibrate " + result.camera, 1.0);
    out.cameras.push_back(std::move(result));
  }

  if (cameraCount == 3) {
    std::vector<ProcamCalibration> perCamera;
    for (const auto& r : out.cameras) perCamera.push_back(r.calibration);
    out.rig = assembleRig(perCamera);
    for (std::size_t c = 0; c < 3; ++c) out.rig.cameras[c].name = out.cameras[c].camera;
  } else {
    out.rig.projector = out.cameras.front().calibration.projector;
    DeviceModel cam = out.cameras.front().calibration.camera;
    cam.name = out.cameras.front().camera;
    cam.R.setIdentity();
    cam.t.setZero();
    out.rig.cameras.push_back(std::move(cam));
  }
  out.rig.projector.name = "projector";
  validate(out.rig);
  out.pairwiseRig = out.rig;
  if (options.jointRefinement) {
    report(options.progress, "joint refinement", 0.0);
    if (const int flips = alignCornerOrder(out.pairwiseRig, out.board, out.observations, static_cast<int>(poses.size())))
      log->info("joint refinement: {} camera views had their corners in the other order along the grid", flips);
    out.joint = refineRig(out.pairwiseRig, out.observations, options.refinement);
    out.rig = out.joint->rig;
    for (const DeviceResidual& d : out.joint->devices)
      log->info("joint refinement: {}: RMS {:.4f} -> {:.4f} px over {} points", d.device, d.rmsBefore, d.rmsAfter,
                d.points);
    report(options.progress, "joint refinement", 1.0);
  }
  return out;
}

std::vector<DeviceError> rigErrors(const Rig& estimated, const Rig& truth) {
  if (estimated.cameras.size() != truth.cameras.size())
    throw InvalidInputError("rig comparison: " + std::to_string(estimated.cameras.size()) + " cameras against " +
                            std::to_string(truth.cameras.size()));
  auto one = [](const DeviceModel& e, const DeviceModel& t) {
    if (e.width != t.width || e.height != t.height)
      throw InvalidInputError("rig comparison: device '" + e.name + "' is " + std::to_string(e.width) + "×" +
                              std::to_string(e.height) + ", the true one " + std::to_string(t.width) + "×" +
                              std::to_string(t.height));
    DeviceError d;
    d.device = e.name;
    d.fxPercent = 100.0 * std::abs(e.K(0, 0) - t.K(0, 0)) / t.K(0, 0);
    d.fyPercent = 100.0 * std::abs(e.K(1, 1) - t.K(1, 1)) / t.K(1, 1);
    d.cxPx = std::abs(e.K(0, 2) - t.K(0, 2));
    d.cyPx = std::abs(e.K(1, 2) - t.K(1, 2));
    d.translationMm = (e.t - t.t).norm();
    d.rotationDeg = Eigen::AngleAxisd(e.R * t.R.transpose()).angle() * 180.0 / std::numbers::pi;
    return d;
  };
  std::vector<DeviceError> out{one(estimated.projector, truth.projector)};
  for (std::size_t c = 0; c < truth.cameras.size(); ++c) out.push_back(one(estimated.cameras[c], truth.cameras[c]));
  return out;
}

}  // namespace facebooth::calib
