// landmark_eval: how accurate and how stable the booth's 3D landmarks are, on capture folders of the simulated booth
// (each with truth/mesh.ply, the seated scan in the rig frame). Per capture it reconstructs the scan, finds the
// landmarks (dlib), and measures
//  - the LIFTING error: the points found on the reconstructed scan against the SAME 2D detections lifted onto the
//    ground-truth mesh (so only the scan's geometry differs) — mean, median, max over the usable points 0..67 (and
//    per point, with where and how each was found on the scan, "points", and on the truth, "truth_points");
//  - with --ict-indices (the ICT FaceKit head): the detected 3D points against the 68 landmark vertices of the true
//    mesh, inner points 17..67 (the jaw 0..16 is a silhouette in 2D and differs by nature) — mean, median, max;
//  - the time of the lifting surface with its ray-cast tree (reconstruct::LandmarkSurface), of detection + lifting +
//    frame (findLandmarks) and of the extra points.
// With several captures of the same head (e.g. `facebooth simulate --seed N`): the stability, the SD of each point
// over the captures (rig frame: the head is seated identically), mean and max over the points, for 0..67 and the
// extra points 68..75 separately; and the same SD of each capture's detections lifted onto the truth mesh
// ("stability_sd_truth_*"): the detector's share of the spread, the rest of it being the scan's (its surface, its
// border) and the lifting's on it.
// Usage: landmark_eval CAPTURE_DIR... [--scans SCAN_DIR...] [--ict-indices FILE] [--shape-boxes N] [--detect-boxes N]
//        [--detect-jaw-boxes N]
// [--no-refit] [--no-mirror] [--json]
// (--scans: the captures' scan folders, same order, read instead of reconstructing the captures again.)
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/lifting.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/reconstruct/landmark_stage.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

using namespace facebooth;
namespace lm = facebooth::landmarks;

namespace {

// Passes every call to dlib and keeps what it answered per camera image, so that the same 2D points can be lifted
// onto another mesh.
class RecordingDetector final : public lm::FaceDetector2D {
 public:
  RecordingDetector(std::map<const uchar*, std::string> cameraOf, const lm::DlibDetectorParams& params)
      : dlib_(params), cameraOf_(std::move(cameraOf)) {}
  std::vector<lm::FaceDetection2D> detect(const cv::Mat& image) const override {
    auto faces = dlib_.detect(image);
    std::lock_guard lock(mutex_);
    if (!faces.empty()) primary_ = {cameraOf_.at(image.data), faces.front(), true};
    return faces;
  }
  std::optional<lm::FaceDetection2D> predictInBox(const cv::Mat& image, const cv::Rect2d& box) const override {
    auto face = dlib_.predictInBox(image, box);
    std::lock_guard lock(mutex_);
    if (face) others_.push_back({cameraOf_.at(image.data), *face, false});
    return face;
  }
  std::vector<lm::ViewDetection> detections() const {
    std::vector<lm::ViewDetection> out{primary_};
    out.insert(out.end(), others_.begin(), others_.end());
    return out;
  }

 private:
  lm::DlibFaceDetector dlib_;
  std::map<const uchar*, std::string> cameraOf_;
  mutable std::mutex mutex_;
  mutable lm::ViewDetection primary_;
  mutable std::vector<lm::ViewDetection> others_;
};

struct Stats {
  double mean = 0, median = 0, max = 0;
  int n = 0;
};
Stats stats(std::vector<double> v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  for (double x : v) s.mean += x / s.n;
  s.median = v[v.size() / 2];
  s.max = v.back();
  return s;
}
nlohmann::json toJson(const Stats& s) { return {{"mean_mm", s.mean}, {"median_mm", s.median}, {"max_mm", s.max}, {"points", s.n}}; }

// One landmark as the evaluation prints it: where and how it was found.
nlohmann::json pointJson(int id, const lm::Landmark& p) {
  return {{"id", id},
          {"rig_mm", p.usable() ? nlohmann::json{p.rigMm.x(), p.rigMm.y(), p.rigMm.z()} : nlohmann::json()},
          {"flags", p.flags},
          {"views", p.views},
          {"confidence", p.confidence}};
}

std::vector<int> readIctIndices(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("multipie68 68:", 0) != 0) continue;
    std::stringstream s(line.substr(14));
    std::vector<int> out;
    int i = 0;
    while (s >> i) out.push_back(i);
    if (out.size() == 68) return out;
  }
  throw std::runtime_error(file + ": no 'multipie68 68:' line with 68 indices");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"landmark accuracy and stability on simulated-booth capture folders"};
  std::vector<std::string> captures;
  std::vector<std::string> scans;
  std::string ictIndices;
  bool json = false;
  lm::DlibDetectorParams dlibParams;
  app.add_option("captures", captures, "Capture folders (with truth/mesh.ply)")->required()->check(CLI::ExistingDirectory);
  app.add_option("--scans", scans, "The captures' scan folders (same order), read instead of reconstructing")
      ->check(CLI::ExistingDirectory);
  app.add_option("--ict-indices", ictIndices, "ICT FaceKit landmark_vertex_indices.txt (captures of the ICT head)")
      ->check(CLI::ExistingFile);
  app.add_flag("--json", json, "JSON on stdout");
  app.add_option("--shape-boxes", dlibParams.shapeBoxes, "dlib: boxes the shape is averaged over (1 = the box alone)");
  app.add_option("--detect-boxes", dlibParams.detectBoxes,
                 "dlib: boxes the detected (primary view's) shape is averaged over (1 = the box alone)");
  app.add_option("--detect-jaw-boxes", dlibParams.detectJawBoxes,
                 "dlib: boxes the detected shape's jaw contour 0-16 is averaged over (at least --detect-boxes)");
  app.add_option("--box-jitter", dlibParams.boxJitter, "dlib: the boxes' shift and scale, fraction of the width");
  app.add_option("--refit-from-boxes", dlibParams.refitFromBoxes, "dlib: boxes of the answer the box is refitted to");
  bool noRefit = false;
  app.add_flag("--no-refit", noRefit, "dlib: keep the detector's box (no refit to the mean shape)");
  bool noMirror = false;
  app.add_flag("--no-mirror", noMirror, "dlib: no second answer per box in the mirror image");
  reconstruct::LandmarkStageParams stage;
  app.add_option("--border-smooth", stage.borderSmoothIterations,
                 "Taubin steps on the scan's outer border before lifting (reconstruct::landmarkSurface; 0 = none)");
  CLI11_PARSE(app, argc, argv);
  dlibParams.refitBox = !noRefit;
  dlibParams.mirrored = !noMirror;
  if (!scans.empty() && scans.size() != captures.size()) {
    std::cerr << "landmark_eval: --scans needs one scan folder per capture (" << captures.size() << ")\n";
    return 2;
  }
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };

  nlohmann::json out = {{"captures", nlohmann::json::array()}};
  std::vector<lm::LandmarkSet> sets, truthSets;
  for (std::size_t k = 0; k < captures.size(); ++k) {
    const std::string& dir = captures[k];
    const calib::Rig trueRig = calib::readRig(dir + "/rig.json");
    const Mesh truth = io::readMesh(dir + "/truth/mesh.ply", {.units = io::Units::Millimetres});
    reconstruct::Scan scan;
    if (scans.empty()) {
      const capture::CaptureSet set = capture::readCaptureSet(dir);
      scan = reconstruct::Reconstructor(set.rig)(set);
    } else {
      reconstruct::ScanFolder folder = reconstruct::readScanFolder(scans[k]);
      scan.mesh = std::move(folder.mesh);
      scan.rig = std::move(folder.rig);
      scan.views = std::move(folder.views);
    }

    std::map<const uchar*, std::string> cameraOf;
    std::vector<lm::CameraImage> images;
    for (const auto& v : scan.views) {
      images.push_back({v.name, v.image});
      cameraOf[v.image.data] = v.name;
    }
    const RecordingDetector detector(cameraOf, dlibParams);
    auto t0 = Clock::now();
    const reconstruct::LandmarkSurface surface(scan.mesh, stage);
    const double surfaceMs = ms(t0);
    t0 = Clock::now();
    lm::LandmarkSet found = lm::findLandmarks(surface.tree(), scan.rig, images, detector);
    const double findMs = ms(t0);
    t0 = Clock::now();
    std::string extraError;
    try {
      lm::estimateExtraPoints(surface.mesh(), surface.tree(), found);
    } catch (const std::exception& e) {
      extraError = e.what();  // reported; the detected points are still evaluated
    }
    const double extraMs = ms(t0);

    // The same detections lifted onto the truth, through the true rig.
    const measure::ClosestPointQuery truthTree(truth);
    const lm::LandmarkSet onTruth = lm::liftDetections(truthTree, trueRig, detector.detections());
    std::vector<double> lift, liftInner, liftPerPoint(lm::kDetectedCount, -1);  // -1: not usable on either side
    for (int i = 0; i < lm::kDetectedCount; ++i) {
      if (!found[i].usable() || !onTruth[i].usable()) continue;
      const double e = (found[i].rigMm - onTruth[i].rigMm).norm();
      lift.push_back(e);
      liftPerPoint[static_cast<std::size_t>(i)] = e;
      if (i >= 17) liftInner.push_back(e);
    }
    nlohmann::json c = {{"capture", dir},
                        {"lifting_error", toJson(stats(lift))},
                        {"lifting_error_inner_17_67", toJson(stats(liftInner))},
                        {"lifting_error_per_point_mm", liftPerPoint},
                        {"surface_ms", surfaceMs},
                        {"find_ms", findMs},
                        {"extra_ms", extraMs},
                        {"extra_error", extraError},
                        {"warnings", nlohmann::json::array()}};
    for (const auto& w : found.warnings) c["warnings"].push_back(w.code);
    for (int i = 0; i < lm::kPointCount; ++i) c["points"].push_back(pointJson(i, found[i]));
    // The same detections on the truth: where, and how found there.
    for (int i = 0; i < lm::kDetectedCount; ++i) c["truth_points"].push_back(pointJson(i, onTruth[i]));
    if (!ictIndices.empty()) {
      const std::vector<int> idx = readIctIndices(ictIndices);
      std::vector<double> e, perPoint(68, -1);
      for (int i = 17; i < 68; ++i) {
        if (!found[i].usable() || idx[i] >= truth.vertexCount()) continue;
        const double d = (found[i].rigMm - truth.V.row(idx[i]).transpose()).norm();
        e.push_back(d);
        perPoint[i] = d;
      }
      c["ict_error_inner_17_67"] = toJson(stats(e));
      c["ict_error_per_point_mm"] = perPoint;
    }
    out["captures"].push_back(c);
    sets.push_back(std::move(found));
    truthSets.push_back(onTruth);
    if (!json) std::cerr << c.dump(2) << "\n";
  }
  if (sets.size() >= 2) {
    // SD of each point over the captures (-1: fewer than two usable captures), and stats over points first..last.
    auto sd = [](const std::vector<lm::LandmarkSet>& all, int first, int last, std::vector<double>& perPoint) {
      std::vector<double> v;
      for (int i = first; i <= last; ++i) {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        int n = 0;
        for (const auto& s : all)
          if (s[i].usable()) mean += s[i].rigMm, ++n;
        if (n < 2) continue;
        mean /= n;
        double ss = 0;
        for (const auto& s : all)
          if (s[i].usable()) ss += (s[i].rigMm - mean).squaredNorm();
        v.push_back(std::sqrt(ss / (n - 1)));
        perPoint[static_cast<std::size_t>(i)] = v.back();
      }
      return stats(v);
    };
    std::vector<double> perPoint(lm::kPointCount, -1), truthPerPoint(lm::kDetectedCount, -1);
    out["stability_sd_0_67"] = toJson(sd(sets, 0, 67, perPoint));
    out["stability_sd_inner_17_67"] = toJson(sd(sets, 17, 67, perPoint));
    out["stability_sd_extra_68_75"] = toJson(sd(sets, 68, lm::kPointCount - 1, perPoint));
    out["stability_captures"] = sets.size();
    out["stability_sd_per_point_mm"] = perPoint;
    out["stability_sd_truth_0_67"] = toJson(sd(truthSets, 0, 67, truthPerPoint));
    out["stability_sd_truth_jaw_0_16"] = toJson(sd(truthSets, 0, 16, truthPerPoint));
    out["stability_sd_truth_per_point_mm"] = truthPerPoint;
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}
