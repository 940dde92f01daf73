// `facebooth calibrate` (the rig from chessboard capture folders) and `facebooth
// simulate-calibration` (such folders from the simulated booth, with the rig that rendered them).
#include "commands.hpp"

#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/chessboard_scene.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/sim_params.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <regex>
#include <unistd.h>

namespace facebooth::cli {
namespace fs = std::filesystem;
namespace {

// The issue's targets for a calibration of the simulated booth against the rig that rendered it.
constexpr double kMaxFocalErrorPercent = 0.1;     // fx, fy
constexpr double kMaxPrincipalErrorFraction = 1e-3;  // cx, cy: 0.1 % of the focal length (px), i.e. the optical
                                                     // axis within 0.057°; the K entries relative to its scale
constexpr double kMaxTranslationErrorMm = 0.1;
constexpr double kMaxRotationErrorDeg = 0.05;

struct CalibrateCliOptions {
  std::vector<fs::path> dirs;
  fs::path out;
  std::string board;  // COLSxROWS inner corners
  double squareMm = 0.0;
  bool json = false;
  bool force = false;
  bool joint = true;
};

struct SimulateCalibrationOptions {
  fs::path out;
  int poses = 12;
  std::optional<std::uint64_t> seed;
  fs::path rig;
  fs::path config;
  bool force = false;
};

std::optional<calib::BoardSpec> boardOption(const CalibrateCliOptions& o) {
  if (o.board.empty() && o.squareMm == 0.0) return std::nullopt;
  if (o.board.empty() || o.squareMm == 0.0)
    throw InvalidInputError("--board and --square go together (inner corners COLSxROWS and the square side in mm)");
  std::smatch m;
  static const std::regex kBoard(R"((\d+)[xX×](\d+))");
  if (!std::regex_match(o.board, m, kBoard))
    throw InvalidInputError("--board must be COLSxROWS inner corners, e.g. 7x9, not '" + o.board + "'");
  calib::BoardSpec spec{cv::Size(std::stoi(m[1]), std::stoi(m[2])), o.squareMm};
  if (spec.innerCorners.width < 2 || spec.innerCorners.height < 2 || spec.innerCorners.width > 100 ||
      spec.innerCorners.height > 100)
    throw InvalidInputError("--board: 2..100 inner corners per side, not '" + o.board + "'");
  if (!(o.squareMm > 0.0) || !std::isfinite(o.squareMm))
    throw InvalidInputError("--square must be a positive size in mm");
  return spec;
}

// true_rig.json beside the pose folders (all in one parent), as simulate-calibration writes it.
std::optional<fs::path> trueRigFile(const std::vector<fs::path>& dirs) {
  const fs::path parent = fs::absolute(dirs.front()).lexically_normal().parent_path();
  for (const fs::path& d : dirs)
    if (fs::absolute(d).lexically_normal().parent_path() != parent) return std::nullopt;
  if (std::error_code ec; fs::is_regular_file(parent / "true_rig.json", ec)) return parent / "true_rig.json";
  return std::nullopt;
}

int calibrate(const CalibrateCliOptions& opt, const GlobalOptions& global) {
  auto log = logger("calib");
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.dirs.empty()) throw InvalidInputError("no capture folders given (one per board pose)");
  if (std::error_code ec; fs::exists(opt.out, ec) && !opt.force)
    throw FileError(opt.out, "exists (pass --force to replace it)");
  if (std::error_code ec; fs::is_directory(opt.out, ec)) throw FileError(opt.out, "is a folder, not a rig.json file");

  calib::CalibrateOptions co;
  co.board = boardOption(opt);
  co.jointRefinement = opt.joint;
  co.progress = stderrProgress(global.quiet);
  const std::vector<fs::path> dirs = calib::expandCaptureFolders(opt.dirs);
  if (!global.quiet) std::cerr << "calibrate: " << dirs.size() << " capture folders\n";
  const calib::CaptureCalibration cal = calib::calibrateFromCaptures(dirs, co);

  if (const fs::path parent = fs::absolute(opt.out).parent_path(); !fs::exists(parent)) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw FileError(parent, "cannot create the output's parent folder: " + ec.message());
  }
  io::writeFileAtomically(opt.out, calib::formatRig(cal.rig));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json summary = {
      {"out", opt.out.string()},
      {"board", {{"inner_corners", {cal.board.innerCorners.width, cal.board.innerCorners.height}},
                 {"square_mm", cal.board.squareMm}}},
      {"projector", {{"width", cal.projectorSize.width}, {"height", cal.projectorSize.height}}},
      {"folders", dirs.size()},
      {"wall_ms", ms},
      {"cameras", nlohmann::json::array()}};
  for (const auto& c : cal.cameras) {
    nlohmann::json used = nlohmann::json::array(), missed = nlohmann::json::array();
    for (int v : c.calibration.stereoViews) used.push_back(c.views[static_cast<std::size_t>(v)].string());
    for (const auto& m : c.missed) missed.push_back(m.string());
    summary["cameras"].push_back({{"camera", c.camera},
                                  {"camera_rms_px", c.calibration.cameraReport.rms},
                                  {"projector_rms_px", c.calibration.projectorReport.rms},
                                  {"stereo_rms_px", c.calibration.stereoRms},
                                  {"camera_only_rms_px", c.calibration.cameraOnly.report.rms},
                                  {"views_used", c.calibration.stereoViews.size()},
                                  {"views_with_board", c.views.size()},
                                  {"used", used},
                                  {"missed", missed}});
  }

  if (cal.joint) {
    nlohmann::json devices = nlohmann::json::array();
    for (const auto& d : cal.joint->devices)
      devices.push_back({{"device", d.device}, {"points", d.points}, {"rms_before_px", d.rmsBefore},
                         {"rms_after_px", d.rmsAfter}});
    summary["joint_refinement"] = {{"parameters", cal.joint->parameters}, {"residuals", cal.joint->residuals},
                                   {"iterations", cal.joint->iterations}, {"rms_before_px", cal.joint->rmsBefore},
                                   {"rms_after_px", cal.joint->rmsAfter}, {"devices", devices}};
  }

  std::optional<nlohmann::json> truth;
  if (const auto file = trueRigFile(dirs)) {
    const calib::Rig trueRig = calib::readRig(*file);
    // The errors of a rig against the true one, and whether they are within the issue's tolerances.
    auto judge = [&](const calib::Rig& rig) {
      const auto errors = calib::rigErrors(rig, trueRig);
      nlohmann::json devices = nlohmann::json::array();
      double maxF = 0, maxC = 0, maxT = 0, maxR = 0;
      bool intrinsicsOk = true, rotationsOk = true, translationsOk = true;
      for (std::size_t i = 0; i < errors.size(); ++i) {
        const auto& e = errors[i];
        const calib::DeviceModel& d = i == 0 ? trueRig.projector : trueRig.cameras[i - 1];
        const double cLimit = kMaxPrincipalErrorFraction * d.K(0, 0);
        maxF = std::max({maxF, e.fxPercent, e.fyPercent});
        maxC = std::max({maxC, e.cxPx, e.cyPx});
        maxT = std::max(maxT, e.translationMm);
        maxR = std::max(maxR, e.rotationDeg);
        intrinsicsOk = intrinsicsOk && e.fxPercent <= kMaxFocalErrorPercent && e.fyPercent <= kMaxFocalErrorPercent &&
                       e.cxPx <= cLimit && e.cyPx <= cLimit;
        rotationsOk = rotationsOk && e.rotationDeg <= kMaxRotationErrorDeg;
        translationsOk = translationsOk && e.translationMm <= kMaxTranslationErrorMm;
        devices.push_back({{"device", e.device}, {"fx_percent", e.fxPercent}, {"fy_percent", e.fyPercent},
                           {"cx_px", e.cxPx}, {"cy_px", e.cyPx}, {"t_mm", e.translationMm},
                           {"rotation_deg", e.rotationDeg}});
      }
      return nlohmann::json{{"devices", devices},
                            {"max_focal_percent", maxF},
                            {"max_principal_px", maxC},
                            {"max_t_mm", maxT},
                            {"max_rotation_deg", maxR},
                            {"intrinsics_within_tolerance", intrinsicsOk},
                            {"rotations_within_tolerance", rotationsOk},
                            {"translations_within_tolerance", translationsOk},
                            {"within_issue_tolerances", intrinsicsOk && rotationsOk && translationsOk}};
    };
    truth = judge(cal.rig);
    (*truth)["file"] = file->string();
    summary["truth"] = *truth;
    // The pairwise (camera-projector) rig before the joint refinement, for comparison.
    if (cal.joint) summary["pairwise_truth"] = judge(cal.pairwiseRig);
  }

  if (opt.json) {
    std::cout << summary.dump(2) << "\n";
    return 0;
  }
  std::printf("rig written to %s (%zu camera%s + projector %d×%d; board %d×%d inner corners, %.2f mm squares)\n",
              opt.out.string().c_str(), cal.rig.cameras.size(), cal.rig.cameras.size() == 1 ? "" : "s",
              cal.projectorSize.width, cal.projectorSize.height, cal.board.innerCorners.width,
              cal.board.innerCorners.height, cal.board.squareMm);
  for (const auto& c : cal.cameras)
    std::printf("  %-8s RMS camera %.3f px, projector %.3f px, stereo %.3f px; %zu of %zu views used\n",
                c.camera.c_str(), c.calibration.cameraReport.rms, c.calibration.projectorReport.rms,
                c.calibration.stereoRms, c.calibration.stereoViews.size(), dirs.size());
  if (cal.joint) {
    std::printf("joint refinement (%d parameters, %d residuals, %d iterations): RMS %.3f -> %.3f px\n",
                cal.joint->parameters, cal.joint->residuals, cal.joint->iterations, cal.joint->rmsBefore,
                cal.joint->rmsAfter);
    for (const auto& d : cal.joint->devices)
      std::printf("  %-9s RMS %.3f -> %.3f px over %d points\n", d.device.c_str(), d.rmsBefore, d.rmsAfter,
                  d.points);
  }
  if (truth) {
    std::printf("against the true rig %s:\n", (*truth)["file"].get<std::string>().c_str());
    for (const auto& d : (*truth)["devices"])
      std::printf("  %-9s fx %.4f %%, fy %.4f %%, cx %.2f px, cy %.2f px, t %.4f mm, R %.4f°\n",
                  d["device"].get<std::string>().c_str(), d["fx_percent"].get<double>(),
                  d["fy_percent"].get<double>(), d["cx_px"].get<double>(), d["cy_px"].get<double>(),
                  d["t_mm"].get<double>(), d["rotation_deg"].get<double>());
    auto verdict = [&](const char* key) { return (*truth)[key].get<bool>() ? "within" : "OUTSIDE"; };
    std::printf("  intrinsics %s 0.1 %%, rotations %s 0.05°, translations %s 0.1 mm (the issue's tolerances)\n",
                verdict("intrinsics_within_tolerance"), verdict("rotations_within_tolerance"),
                verdict("translations_within_tolerance"));
  }
  return 0;
}

// Renders one board pose through every camera: the texture frame and one frame per pattern.
capture::CaptureSet renderPose(const calib::Rig& rig, const Mesh& board, const sl::PatternSet& patterns,
                               const sim::SimParams& params) {
  const sim::BoothRenderer renderer(rig, board, params);
  const int cams = renderer.cameraCount();
  cv::parallel_for_(cv::Range(0, cams), [&](const cv::Range& r) {
    for (int c = r.start; c < r.end; ++c) renderer.prepare(c);
  });
  capture::CaptureSet set;
  set.source = "simulated booth";
  set.rig = rig;
  set.patterns = patterns;
  set.cameras.resize(static_cast<std::size_t>(cams));
  const int perCamera = static_cast<int>(patterns.size()) + 1;  // + the texture frame
  for (int c = 0; c < cams; ++c) {
    set.cameras[c].name = rig.cameras[c].name;
    set.cameras[c].frames.resize(patterns.size());
  }
  cv::parallel_for_(cv::Range(0, cams * perCamera), [&](const cv::Range& r) {
    for (int job = r.start; job < r.end; ++job) {
      const int c = job / perCamera, k = job % perCamera;
      auto& cam = set.cameras[static_cast<std::size_t>(c)];
      if (k == 0) cam.texture = renderer.renderTexture(c, 0);
      else cam.frames[static_cast<std::size_t>(k - 1)] = renderer.renderPattern(c, patterns.images[k - 1], k);
    }
  });
  return set;
}

// Which cameras a pose is meant to show the whole board to (metadata for the technician): the pose table's camera
// index names a camera of the default booth's layout; another rig (--rig) may have fewer cameras.
std::string seenWholeBy(const calib::Rig& rig, const sim::ChessboardPose& pose) {
  if (pose.forCamera < 0) return "all cameras";
  const auto c = static_cast<std::size_t>(pose.forCamera);
  return c < rig.cameras.size() ? rig.cameras[c].name : "camera " + std::to_string(pose.forCamera);
}

int simulateCalibration(const SimulateCalibrationOptions& opt, const GlobalOptions& global) {
  auto log = logger("sim");
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw InvalidInputError("--out is required");
  if (std::error_code ec; fs::exists(opt.out, ec) && !opt.force &&
                          (!fs::is_directory(opt.out, ec) || !fs::is_empty(opt.out, ec)))
    throw FileError(opt.out, "exists and is not empty (pass --force to replace it)");
  const std::vector<sim::ChessboardPose> poses = sim::calibrationPoses(opt.poses);
  const calib::Rig rig = opt.rig.empty() ? sim::defaultRig() : calib::readRig(opt.rig);
  sim::SimParams params =
      sim::calibrationPreflight(opt.config.empty() ? sim::SimParams{} : sim::readSimParams(opt.config));
  if (opt.seed) params.seed = *opt.seed;
  sim::validate(params);
  const sl::PatternSet patterns = sl::patternSet("gray-phase-rows", rig.projector.width, rig.projector.height);
  const calib::BoardSpec board = sim::calibrationBoard();
  const Mesh boardMesh = sim::chessboardMesh(board);

  // Everything goes to a staging folder beside the output, renamed into place when complete.
  const fs::path out = fs::absolute(opt.out).lexically_normal();
  std::error_code ec;
  fs::create_directories(out.parent_path(), ec);
  if (ec) throw FileError(out.parent_path(), "cannot create the output's parent folder: " + ec.message());
  const fs::path staging =
      out.parent_path() / ("." + out.filename().string() + ".staging-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec) throw FileError(staging, "cannot create the staging folder: " + ec.message());
  try {
    const ProgressFn progress = stderrProgress(global.quiet);
    for (std::size_t i = 0; i < poses.size(); ++i) {
      report(progress, "render poses", static_cast<double>(i) / static_cast<double>(poses.size()));
      sim::SimParams poseParams = params;
      poseParams.seed = params.seed + i;  // independent noise per pose
      capture::CaptureSet set =
          renderPose(rig, sim::posedChessboard(boardMesh, board, poses[i]), patterns, poseParams);
      const Eigen::Isometry3d T = sim::boardToRig(board, poses[i]);
      std::vector<double> Tm;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) Tm.push_back(T.matrix()(r, c));
      set.metadata["calibration_board"] = {
          {"inner_corners", {board.innerCorners.width, board.innerCorners.height}},
          {"square_mm", board.squareMm}};
      set.metadata["board_pose"] = {
          {"tilt_x_deg", poses[i].tiltXDeg},
          {"tilt_y_deg", poses[i].tiltYDeg},
          {"centre_mm", {poses[i].centreMm.x(), poses[i].centreMm.y(), poses[i].centreMm.z()}},
          {"board_to_rig", Tm},
          {"seen_whole_by", seenWholeBy(rig, poses[i])},
          {"frame", calib::kRigFrameName}};
      set.metadata["simulator"] = nlohmann::json::parse(sim::formatSimParams(poseParams));
      char name[32];
      std::snprintf(name, sizeof name, "pose_%02zu", i);
      capture::writeCaptureSet(set, staging / name, false);
      log->info("{}: board tilted {}°, {}° at ({}, {}, {}) mm", name, poses[i].tiltXDeg, poses[i].tiltYDeg,
                poses[i].centreMm.x(), poses[i].centreMm.y(), poses[i].centreMm.z());
    }
    report(progress, "render poses", 1.0);
    calib::writeRig(rig, staging / "true_rig.json");
    const fs::path old = out.parent_path() / ("." + out.filename().string() + ".old-" + std::to_string(::getpid()));
    const bool replace = fs::exists(out, ec);
    if (replace) fs::rename(out, old);
    fs::rename(staging, out);
    if (replace) fs::remove_all(old, ec);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("calibration captures written to %s: %zu board poses (pose_00 ..), %zu cameras, %zu frames + texture "
              "each; board %d×%d inner corners of %.0f mm; the rig that rendered them: true_rig.json (%.0f ms)\n",
              opt.out.string().c_str(), poses.size(), rig.cameras.size(), patterns.size(),
              board.innerCorners.width, board.innerCorners.height, board.squareMm, ms);
  return 0;
}

}  // namespace

void addCalibrateCommands(CLI::App& app, const GlobalOptions& global, Command* run) {
  auto opt = std::make_shared<CalibrateCliOptions>();
  CLI::App* cal = app.add_subcommand(
      "calibrate", "The rig (cameras + projector) from chessboard capture folders, one board pose each -> rig.json");
  cal->add_option("CAPTURE_DIRS", opt->dirs,
                  "Capture folders (capture sets, or Gray-code folders with graycode_pattern/ beside them), or a "
                  "folder holding them")
      ->required();
  cal->add_option("--out", opt->out, "Output rig.json")->required();
  cal->add_option("--board", opt->board, "Chessboard inner corners COLSxROWS (when the captures do not name it)");
  cal->add_option("--square", opt->squareMm, "Chessboard square side (mm, with --board)");
  cal->add_flag("--json", opt->json, "Print the result as one JSON object on stdout");
  cal->add_flag("--force", opt->force, "Replace an existing --out file");
  cal->add_flag("--joint,!--pairwise", opt->joint,
                "--joint (the default): refine every camera, the projector and every board pose together (bundle "
                "adjustment) after the pairwise calibrations, printing each device's RMS before/after; --pairwise: "
                "keep the pairwise (camera-projector) rig");
  cal->callback([run, opt, &global] { *run = [opt, &global] { return calibrate(*opt, global); }; });

  auto sopt = std::make_shared<SimulateCalibrationOptions>();
  CLI::App* sim = app.add_subcommand(
      "simulate-calibration",
      "The simulated booth photographs its chessboard in several poses: DIR/pose_NN capture sets + true_rig.json");
  sim->add_option("--out", sopt->out, "Output folder")->required();
  sim->add_option("--poses", sopt->poses,
                  "Number of board poses (3.." + std::to_string(sim::kMaxCalibrationPoses) + ")")
      ->capture_default_str();
  sim->add_option("--seed", sopt->seed, "Noise seed (pose i uses seed + i)");
  sim->add_option("--rig", sopt->rig, "Rig to render with (rig.json) instead of the default booth");
  sim->add_option("--config", sopt->config, "Simulator parameters (JSON, see appliance/simulator/README.md)");
  sim->add_flag("--force", sopt->force, "Replace an existing output folder");
  sim->callback([run, sopt, &global] { *run = [sopt, &global] { return simulateCalibration(*sopt, global); }; });
}

}  // namespace facebooth::cli
