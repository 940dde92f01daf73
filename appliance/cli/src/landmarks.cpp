// `facebooth landmarks SCAN_DIR`: (re)computes landmarks.json from the scan's white-light views, carries the
// operator's manual corrections over, applies new ones, and draws the landmark picture.
#include "commands.hpp"
#include "landmark_picture.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"
#include "facebooth/landmarks/manual.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/reconstruct/landmark_stage.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

#include <chrono>
#include <iostream>
#include <optional>
#include <sstream>

namespace facebooth::cli {
namespace {

struct LandmarksOptions {
  std::string scan;
  std::vector<std::string> set;  // NAME=X,Y,Z (rig frame, mm)
  bool resetManual = false;
  bool noDetect = false;
  std::string picture;
  bool json = false;
};

// "nasion=1.5,-20,480" -> (index, position). \throw InvalidInputError naming the malformed part.
std::pair<int, Eigen::Vector3d> parseSet(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw InvalidInputError("--set " + text + ": expected NAME=X,Y,Z (rig frame, mm), e.g. earlobe_l=68,40,545");
  const int index = landmarks::pointIndex(text.substr(0, eq));
  std::stringstream in(text.substr(eq + 1));
  Eigen::Vector3d p;
  char c1 = 0, c2 = 0;
  if (!(in >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
      !p.allFinite())
    throw InvalidInputError("--set " + text + ": the position must be three numbers X,Y,Z (rig frame, mm)");
  return {index, p};
}

int runLandmarks(const LandmarksOptions& opt) {
  using Clock = std::chrono::steady_clock;
  std::vector<std::pair<int, Eigen::Vector3d>> sets;
  for (const std::string& s : opt.set) sets.push_back(parseSet(s));  // refuse bad input before any work

  reconstruct::ScanFolder scan = reconstruct::readScanFolder(opt.scan);
  landmarks::LandmarkSet set;
  std::vector<std::string> kept;
  const auto t0 = Clock::now();
  // The surface the points are lifted onto and placed on, built when they are (not for --no-detect alone, which only
  // rewrites or draws the file): the scan's copy with its border smoothed, and its ray-cast tree.
  std::optional<reconstruct::LandmarkSurface> surface;
  auto landmarkSurface = [&]() -> const reconstruct::LandmarkSurface& {
    if (!surface) surface.emplace(scan.mesh);
    return *surface;
  };
  if (opt.noDetect) {
    if (!scan.landmarks)
      throw FileError(scan.dir / "landmarks.json", "is missing: run `facebooth landmarks` without --no-detect first");
    set = *scan.landmarks;
  } else {
    if (scan.views.empty())
      throw FileError(scan.dir / "views", "holds no camera image: the landmarks cannot be detected");
    const landmarks::DlibFaceDetector detector;
    set = reconstruct::locateLandmarks(landmarkSurface(), scan.rig, scan.views, detector);
    if (scan.landmarks && !opt.resetManual) kept = reconstruct::keepManualPoints(*scan.landmarks, set);
  }
  for (const auto& [index, p] : sets) landmarks::setManualPoint(set, index, p);
  // Manual points may have moved the frame the extra points are placed in: place them again (manual ones stay).
  if (!sets.empty() || !kept.empty())
    landmarks::estimateExtraPoints(landmarkSurface().mesh(), landmarkSurface().tree(), set, {}, &scan.rig);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  landmarks::writeLandmarks(set, scan.dir / "landmarks.json");
  if (!opt.picture.empty()) io::writeImage(opt.picture, landmarkPicture(scan.mesh, set));

  if (opt.json) {
    std::cout << landmarks::formatLandmarks(set) << "\n";
    return 0;
  }
  int usable = 0, detected = 0, estimated = 0, manual = 0, low = 0;
  for (const auto& p : set.points) {
    if (!p.usable()) continue;
    ++usable;
    detected += p.source == landmarks::Source::Detected;
    estimated += p.source == landmarks::Source::Estimated;
    manual += p.source == landmarks::Source::Manual;
    low += p.confidence < 0.5;
  }
  std::cout << "landmarks written to " << (scan.dir / "landmarks.json").string() << "\n"
            << "  points:  " << usable << " of " << set.points.size() << " (" << detected << " detected, " << estimated
            << " estimated, " << manual << " manual; " << low << " below confidence 0.5)\n"
            << "  frame:   " << (set.hasFrame ? "fitted (origin at the nasion, x to the subject's left, y up, z out)"
                                              : "not fitted")
            << "\n";
  if (!kept.empty()) {
    std::cout << "  kept manual corrections:";
    for (const auto& k : kept) std::cout << " " << k;
    std::cout << "\n";
  }
  for (const auto& w : set.warnings) std::cout << "  note:    " << w.code << ": " << w.message << "\n";
  std::cout << "  time:    " << ms << " ms\n";
  if (!opt.picture.empty()) std::cout << "  picture: " << opt.picture << "\n";
  return 0;
}

}  // namespace

void addLandmarksCommand(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<LandmarksOptions>();
  CLI::App* cmd = app.add_subcommand(
      "landmarks",
      "Find the 74 landmarks and the face frame of a scan folder again (SCAN_DIR/landmarks.json), keeping manual "
      "corrections; set points by hand; draw the landmark picture");
  cmd->add_option("scan", opt->scan, "Scan folder (written by `facebooth reconstruct`)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--set", opt->set,
                  "A manual correction NAME=X,Y,Z (rig frame, mm; names as in landmarks.json, e.g. earlobe_l); "
                  "repeatable");
  cmd->add_flag("--reset-manual", opt->resetManual, "Drop the manual corrections of the existing landmarks.json");
  cmd->add_flag("--no-detect", opt->noDetect,
                "Start from the existing landmarks.json instead of detecting again (with --set or --picture)");
  cmd->add_option("--picture", opt->picture, "Write the landmark picture (PNG: front and three-quarter views)");
  cmd->add_flag("--json", opt->json, "Print landmarks.json on stdout");
  cmd->callback([run, opt] { *run = [opt] { return runLandmarks(*opt); }; });
}

}  // namespace facebooth::cli
