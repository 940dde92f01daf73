// `facebooth reconstruct`: a capture folder -> SCAN_DIR with mesh.ply, texture.png and report.json.
#include "commands.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

#include <chrono>
#include <filesystem>
#include <iostream>

namespace facebooth::cli {
namespace fs = std::filesystem;
namespace {}  // namespace

int reconstructCapture(const ReconstructOptions& opt, const GlobalOptions& global) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  // Refuse early what writeScan would refuse at the end.
  const fs::path out(opt.out);
  std::error_code ec;
  if (fs::exists(out, ec) && (!fs::is_directory(out, ec) || !fs::is_empty(out, ec)) && !opt.force)
    throw FileError(out, "exists and is not empty (choose another folder or add --force)");
  if (const fs::path parent = fs::absolute(out).parent_path(); !fs::exists(parent)) {
    fs::create_directories(parent, ec);
    if (ec) throw FileError(parent, "cannot create the output's parent folder: " + ec.message());
  }

  const auto tLoad = Clock::now();
  capture::CaptureSet set = capture::readCaptureSet(opt.capture);
  if (!opt.rig.empty()) set.rig = calib::readRig(opt.rig);
  const double loadMs = ms(tLoad);

  reconstruct::ReconstructParams params;
  params.buildTexture = !opt.noTexture;
  if (opt.vertices > 0) params.surface.targetVertices = opt.vertices;
  reconstruct::Reconstructor recon(set.rig, params);
  if (!opt.noLandmarks) recon.setLandmarkDetector(std::make_shared<landmarks::DlibFaceDetector>());
  reconstruct::Scan scan = recon(set, stderrProgress(global.quiet));
  scan.report.precomputeMs = recon.precomputeMs();

  const auto tWrite = Clock::now();
  reconstruct::writeScan(scan, out, opt.force);
  const double writeMs = ms(tWrite);

  const auto& r = scan.report;
  if (opt.json) {
    nlohmann::json j = reconstruct::toJson(r);
    j["scan"] = fs::absolute(out).string();
    j["timings_ms"]["load"] = loadMs;
    j["timings_ms"]["write"] = writeMs;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "scan written to " << out.string() << "\n";
  std::cout << "  mesh:     " << r.vertices << " vertices, " << r.faces << " triangles, " << r.areaMm2 / 100.0
            << " cm² (mm, rig frame)\n";
  for (const auto& v : r.views) {
    std::cout << "  " << v.name << ": " << v.points << " points";
    if (v.registered) std::cout << ", ICP " << v.icp.translationMm << " mm / " << v.icp.rotationDeg << "°";
    std::cout << "\n";
  }
  if (scan.landmarks) {
    int found = 0;
    for (const auto& p : scan.landmarks->points) found += p.usable() ? 1 : 0;
    std::cout << "  landmarks: " << found << " of " << scan.landmarks->points.size() << " points, face frame "
              << (scan.landmarks->hasFrame ? "fitted" : "missing") << " (landmarks.json)";
    if (!scan.landmarks->warnings.empty()) {
      std::cout << "; notes:";
      for (const auto& w : scan.landmarks->warnings) std::cout << " " << w.code;
    }
    std::cout << "\n";
  }
  std::cout << "  time:     " << r.totalMs << " ms (+ " << r.precomputeMs << " ms calibration tables, " << loadMs
            << " ms load, " << writeMs << " ms write)\n";
  if (r.warnings.empty()) {
    std::cout << "  quality:  no problem found\n";
  } else {
    std::cout << "  quality:  LOW — " << r.warnings.size() << " warning(s):\n";
    for (const auto& w : r.warnings)
      std::cout << "    " << w.code << (w.camera.empty() ? "" : " (" + w.camera + ")") << ": " << w.message << "\n";
  }
  return 0;
}

void addReconstructCommand(CLI::App& app, const GlobalOptions& global, Command* run) {
  auto opt = std::make_shared<ReconstructOptions>();
  CLI::App* cmd =
      app.add_subcommand("reconstruct",
                         "Decode, triangulate, register and fuse a capture folder into a textured scan (SCAN_DIR: "
                         "mesh.ply, texture.png, report.json, rig.json, views/, landmarks.json)");
  cmd->add_option("capture", opt->capture, "Capture folder (written by a scan or by `simulate`)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", opt->out, "Scan folder to write")->required();
  cmd->add_option("--rig", opt->rig, "Calibration to use instead of the capture's rig.json")->check(CLI::ExistingFile);
  cmd->add_option("--vertices", opt->vertices, "Target vertex count of the mesh (default 100000)");
  cmd->add_flag("--no-texture", opt->noTexture, "Skip the texture atlas (geometry and report only)");
  cmd->add_flag("--no-landmarks", opt->noLandmarks, "Skip the landmarks (no landmarks.json)");
  cmd->add_flag("--force", opt->force, "Replace an existing non-empty scan folder");
  cmd->add_flag("--json", opt->json, "Print the report (report.json, plus load/write times) on stdout");
  cmd->callback([run, opt, &global] { *run = [opt, &global] { return reconstructCapture(*opt, global); }; });
}

}  // namespace facebooth::cli
