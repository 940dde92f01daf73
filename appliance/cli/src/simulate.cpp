// `facebooth simulate` and `facebooth demo`: the simulated booth scanning a real face scan.
#include "commands.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/scan.hpp"
#include "facebooth/capture/simulated_booth.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/io/units.hpp"
#include "facebooth/sequencer/scan_timing.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"
#include "facebooth/simulator/sim_params.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <mutex>
#include <thread>
#include <vector>

namespace facebooth::cli {

namespace {
// The demo's edit (appliance/edit/README.md "A before/after"): both eyes, the nose bridge, both apple cheeks, the
// chin's length.
const std::vector<std::string> kDemoEdit = {"eyes.right=0.5",         "eyes.left=0.5",
                                            "nose_bridge.height=0.6", "apple_cheeks.right=1.2",
                                            "apple_cheeks.left=1.2",  "chin.length=1.5"};
}  // namespace
namespace fs = std::filesystem;
namespace {

struct SimulateOptions {
  fs::path mesh;
  fs::path texture;
  std::string scale = "auto";
  std::optional<std::uint64_t> seed;
  std::string patterns = "gray-phase";
  fs::path out;
  fs::path config;  // SimParams JSON
  fs::path rig;     // rig.json instead of the default rig
  fs::path timing;  // ScanTiming JSON
  std::string front = "auto";
  std::string up = "auto";
  double yawDeg = 0, pitchDeg = 0, rollDeg = 0;
  double seatMm = 500;
  std::vector<double> offsetMm{0.0, 0.0};  // nose tip off the centre camera's axis: rig x (right), y (down)
  bool force = false;
  bool json = false;
};

// The seat point (the nose tip's place) must lie in the centre camera's image, 10 % inside its edges: the rig frame is
// that camera's (or the only camera's) frame. \throw InvalidInputError naming the offset and the pixel otherwise.
// Called after placeAtSeat, which refuses a non-positive seat distance or a non-finite offset.
void checkSeatInView(const calib::Rig& rig, const sim::SeatParams& seat) {
  const calib::DeviceModel* centre = &rig.cameras.front();
  for (const auto& c : rig.cameras)
    if (c.name == "centre") centre = &c;
  const Eigen::Vector3d tip(seat.offsetMm.x(), seat.offsetMm.y(), seat.seatDistanceMm);
  const Eigen::Vector2d px = calib::project(*centre, tip);
  const double mx = 0.1 * centre->width, my = 0.1 * centre->height;
  if (!(px.x() >= mx && px.x() <= centre->width - mx && px.y() >= my && px.y() <= centre->height - my))
    throw InvalidInputError(fmt::format(
        "--offset {},{} mm at --seat {} mm puts the nose tip at pixel ({:.0f}, {:.0f}) of the {} camera's {}x{} image, "
        "outside its central 80 %",
        seat.offsetMm.x(), seat.offsetMm.y(), seat.seatDistanceMm, px.x(), px.y(), centre->name, centre->width,
        centre->height));
}

// Progress on stderr: one line per stage change and every 10 %, so logs stay readable.

int simulate(const SimulateOptions& opt, const GlobalOptions& global) {
  auto log = logger("sim");
  const auto t0 = std::chrono::steady_clock::now();
  auto ms = [&] { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(); };
  if (opt.out.empty()) throw InvalidInputError("--out is required");
  if (const fs::path parent = fs::absolute(opt.out).parent_path(); !fs::exists(parent)) {
    std::error_code ec;
    fs::create_directories(parent, ec);  // like mkdir -p: the capture folder itself appears only when complete
    if (ec) throw FileError(parent, "cannot create the output's parent folder: " + ec.message());
  }
  // Refuse early what writeCaptureSet would refuse at the end, before a minute of rendering.
  if (std::error_code ec;
      fs::exists(opt.out, ec) && !opt.force && (!fs::is_directory(opt.out, ec) || !fs::is_empty(opt.out, ec)))
    throw FileError(opt.out, "exists and is not empty (pass --force to replace it)");

  // 1. The scan, in mm, turned y-up (a z-up export is read upright before its units are judged).
  io::ReadOptions ro;
  applyScale(opt.scale, "--scale", ro);
  ro.texture = opt.texture;
  const sim::FrontAxis frontInScan = sim::parseFrontAxis(opt.front);
  io::ReadReport rr;
  sim::UpChoice up;
  Mesh mesh = readUpright(opt.mesh, ro, opt.up, frontInScan, &rr, &up);
  log->info("{}: {} vertices, {} triangles, {}; {}", opt.mesh.string(), mesh.vertexCount(), mesh.faceCount(), rr.format,
            rr.unitsSentence.empty() ? "units: " + std::to_string(rr.mmPerUnit) + " mm/unit" : rr.unitsSentence);
  for (const auto& w : rr.warnings) log->warn("{}: {}", opt.mesh.string(), w);

  // 2. Seat it in the booth, refusing a seat the centre camera cannot see (a scan of the backdrop).
  const calib::Rig rig = opt.rig.empty() ? sim::defaultRig() : calib::readRig(opt.rig);
  sim::SeatParams seat;
  // --front is in the file's frame; the seat works on the turned scan.
  seat.front = frontInScan == sim::FrontAxis::Auto ? sim::FrontAxis::Auto
                                                   : sim::frontAxisOf(ro.toYUp * sim::frontVector(frontInScan));
  seat.yawDeg = opt.yawDeg;
  seat.pitchDeg = opt.pitchDeg;
  seat.rollDeg = opt.rollDeg;
  seat.seatDistanceMm = opt.seatMm;
  seat.offsetMm = Eigen::Vector2d(opt.offsetMm[0], opt.offsetMm[1]);  // CLI11 takes exactly two
  sim::PlacementReport placement;
  Mesh truth = sim::placeAtSeat(std::move(mesh), seat, &placement);
  checkSeatInView(rig, seat);
  // The placement in the file's own frame (x_rig = R·x_file + t), as the manifest records it.
  placement.R = placement.R * ro.toYUp;
  placement.frontInMesh = ro.toYUp.transpose() * placement.frontInMesh;
  placement.noseTipInMesh = ro.toYUp.transpose() * placement.noseTipInMesh;
  log->info("placement: {} (confidence {:.2f}), nose tip {} mm from the centre camera, ({}, {}) mm off its axis",
            placement.method, placement.confidence, opt.seatMm, seat.offsetMm.x(), seat.offsetMm.y());

  // 3. The booth: sensor model, patterns.
  sim::SimParams params = opt.config.empty() ? sim::SimParams{} : sim::readSimParams(opt.config);
  if (opt.seed) params.seed = *opt.seed;
  params.seatDistanceMm = opt.seatMm;
  sim::validate(params);
  sl::PatternSet patterns = sl::patternSet(opt.patterns, rig.projector.width, rig.projector.height);
  sequencer::ScanTiming timing;
  if (!opt.timing.empty()) {
    auto t = sequencer::loadScanTiming(opt.timing);
    if (!t) throw InvalidInputError(t.error().what());
    timing = *t;
  }

  auto renderer = std::make_shared<sim::BoothRenderer>(rig, truth, params);
  {
    // The per-camera ray casting, in parallel (the scan would otherwise do it camera by camera).
    std::vector<std::thread> threads;
    std::vector<std::string> errors(rig.cameras.size());
    for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c)
      threads.emplace_back([&, c] {
        try {
          renderer->prepare(c);
        } catch (const std::exception& e) {
          errors[c] = e.what();
        }
      });
    for (auto& t : threads) t.join();
    for (const auto& e : errors)
      if (!e.empty()) throw InvalidInputError("simulator: " + e);
  }
  const double prepareMs = ms();
  log->info("scene prepared ({} cameras, {:.0f} ms so far)", rig.cameras.size(), prepareMs);

  // 4. The scan: the same orchestration as the real booth, on the mock chip.
  capture::SimulatedBooth booth(renderer, patterns);
  capture::ScanRequest req;
  req.board = booth.board();
  req.timing = timing;
  req.patterns = patterns;
  req.rig = rig;
  for (const auto& c : rig.cameras) req.cameraIds.push_back("sim:" + c.name);
  req.stream.format = params.bitDepth == 10 ? capture::PixelFormat::Mono16 : capture::PixelFormat::Mono8;
  req.match.latencyNs = booth.cameraParams().latencyNs;
  req.frameTimeout = std::chrono::milliseconds(60000);  // rendering, not readout, sets the pace here
  req.source = "simulated booth";
  req.progress = stderrProgress(global.quiet);
  auto set = capture::scan(booth.gpio(), booth, req);
  if (!set) throw InvalidInputError("scan failed: " + set.error().what());
  const double scanMs = ms() - prepareMs;

  // 5. The capture set, with the simulator's ground truth.
  set->metadata["simulator"] = nlohmann::json::parse(sim::formatSimParams(params));
  set->metadata["input"] = {{"mesh", fs::absolute(opt.mesh).string()},
                            {"format", rr.format},
                            {"mm_per_unit", rr.mmPerUnit},
                            {"units", rr.unitsSentence},
                            {"texture", rr.textureFile.string()}};
  set->metadata["truth"] = {{"mesh", "truth/mesh.ply"}, {"units", "mm"}, {"frame", calib::kRigFrameName}};
  auto m = [](const auto& mat) {
    std::vector<double> v;
    for (int r = 0; r < mat.rows(); ++r)
      for (int c = 0; c < mat.cols(); ++c) v.push_back(mat(r, c));
    return v;
  };
  set->metadata["placement"] = {{"method", placement.method},
                                {"confidence", placement.confidence},
                                {"up_in_mesh", m(Eigen::Vector3d(ro.toYUp.row(1).transpose()))},
                                {"up_method", up.method},
                                {"front_in_mesh", m(placement.frontInMesh)},
                                {"nose_tip_in_mesh_mm", m(placement.noseTipInMesh)},
                                {"seat_point_mm", {seat.offsetMm.x(), seat.offsetMm.y(), seat.seatDistanceMm}},
                                {"R", m(placement.R)},
                                {"t_mm", m(placement.t)}};
  capture::writeCaptureSet(*set, opt.out, opt.force, [&](const fs::path& staging) {
    fs::create_directories(staging / "truth");
    io::writeMesh(staging / "truth" / "mesh.ply", truth);
  });
  const double totalMs = ms();

  const auto& seqReport = set->metadata["sequence"];
  nlohmann::json summary = {
      {"out", opt.out.string()},
      {"mesh",
       {{"file", opt.mesh.string()},
        {"vertices", truth.vertexCount()},
        {"triangles", truth.faceCount()},
        {"mm_per_unit", rr.mmPerUnit},
        {"units", rr.unitsSentence}}},
      {"placement", placement.method},
      {"patterns", {{"set", patterns.name}, {"frames", patterns.size()}}},
      {"cameras", rig.cameras.size()},
      {"frames_per_camera", patterns.size() + (set->cameras.front().texture.empty() ? 0 : 1)},
      {"seed", params.seed},
      {"lateness_us", seqReport.value("lateness_us", nlohmann::json::object())},
      {"wall_ms",
       {{"prepare", prepareMs}, {"scan", scanMs}, {"write", totalMs - prepareMs - scanMs}, {"total", totalMs}}}};
  if (opt.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::cout << "capture set written to " << opt.out.string() << "\n"
              << "  scan:     " << opt.mesh.string() << " (" << truth.vertexCount() << " vertices, "
              << truth.faceCount() << " triangles, " << rr.mmPerUnit << " mm/unit)\n"
              << "  patterns: " << patterns.name << ", " << patterns.size() << " frames + texture, "
              << rig.cameras.size() << " cameras\n"
              << "  truth:    " << (opt.out / "truth" / "mesh.ply").string() << " (rig frame, mm)\n"
              << "  time:     " << static_cast<long>(totalMs) << " ms\n";
  }
  return 0;
}

void addSimulateOptions(CLI::App* cmd, SimulateOptions& o) {
  cmd->add_option("--texture", o.texture, "Texture image to use instead of the one the mesh file names");
  cmd->add_option("--scale", o.scale,
                  "Mesh units: auto (recognise a head's size), mm, cm, m, inch, or a number of mm per file unit")
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "Noise seed (same seed, same images)");
  cmd->add_option("--patterns", o.patterns,
                  "Pattern set: gray-phase, gray-phase-rows, graycode, or a folder of projector-sized PNGs")
      ->capture_default_str();
  cmd->add_option("--config", o.config, "Simulator parameters (JSON, see appliance/simulator/README.md)");
  cmd->add_option("--rig", o.rig, "Rig calibration file (rig.json) instead of the default booth");
  cmd->add_option("--timing", o.timing, "Scan timing file (JSON, see firmware/README.md)");
  cmd->add_option("--front", o.front, "Where the face looks in the mesh's own frame: auto, +z, -z, +x, -x, +y, -y")
      ->capture_default_str();
  cmd->add_option("--up", o.up,
                  "Which axis of the mesh points to the top of the head: auto (+y or +z, whichever way up the face is "
                  "its own mirror image), +y, -y, +z, -z, +x, -x")
      ->capture_default_str();
  cmd->add_option("--yaw", o.yawDeg, "Extra head turn (degrees, + toward the right camera)");
  cmd->add_option("--pitch", o.pitchDeg, "Extra head tilt (degrees, + chin up)");
  cmd->add_option("--roll", o.rollDeg, "Extra head roll (degrees)");
  cmd->add_option("--seat", o.seatMm, "Nose tip distance from the centre camera (mm)")->capture_default_str();
  cmd->add_option("--offset", o.offsetMm,
                  "Nose tip off the centre camera's axis, X,Y in mm (rig x right, y down: a patient sitting off "
                  "centre)")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  cmd->add_flag("--force", o.force, "Replace an existing non-empty output folder");
  cmd->add_flag("--json", o.json, "Print the summary as JSON on stdout");
}

}  // namespace

std::string defaultDataDir() {
  if (const char* env = std::getenv("FACEBOOTH_DATA")) return env;
  return FACEBOOTH_DEFAULT_DATA_DIR;
}

void addSimulateCommands(CLI::App& app, const GlobalOptions& global, Command* run) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sim = app.add_subcommand(
      "simulate", "The simulated booth scans a face mesh and writes a capture set (frames, rig, truth mesh)");
  sim->add_option("--mesh", opt->mesh, "Face scan: PLY, OBJ, STL, VTK or glTF/GLB")
      ->required()
      ->check(CLI::ExistingFile);
  sim->add_option("--out", opt->out, "Output capture folder")->required();
  addSimulateOptions(sim, *opt);
  sim->callback([run, opt, &global] { *run = [opt, &global] { return simulate(*opt, global); }; });

  auto demo = std::make_shared<SimulateOptions>();
  auto dataDir = std::make_shared<std::string>(defaultDataDir());
  CLI::App* d = app.add_subcommand("demo",
                                   "The main job on the simulated booth: scan the bundled Lee Perry-Smith head "
                                   "(OUT/capture), reconstruct it with its landmarks (OUT/scan), edit it (OUT/edit, "
                                   "with measurements.json) and write the consultation report (OUT/report.pdf, "
                                   "pages in OUT/report)");
  d->add_option("--out", demo->out, "Output folder")->required();
  d->add_option("--data", *dataDir, "Folder of the shared test data (scans/, photos/)")->capture_default_str();
  d->add_option("--seed", demo->seed, "Noise seed");
  d->add_flag("--force", demo->force, "Replace an existing output folder");
  d->add_flag("--json", demo->json, "Print the summary as JSON on stdout");
  d->callback([run, demo, dataDir, &global] {
    *run = [demo, dataDir, &global] {
      SimulateOptions o = *demo;
      o.mesh = fs::path(*dataDir) / "scans" / "lee_perry_smith" / "LeePerrySmith.obj";
      if (!fs::exists(o.mesh))
        throw FileError(o.mesh, "the demo scan is missing (pass --data with the shared data folder)");
      std::error_code ec;
      fs::create_directories(o.out, ec);
      if (ec) throw FileError(o.out, "cannot create the output folder: " + ec.message());
      const fs::path root = o.out;
      o.out = root / "capture";
      if (!global.quiet) std::cerr << "demo: the simulated booth scans " << o.mesh.string() << "\n";
      if (const int rc = simulate(o, global); rc != 0) return rc;
      // With --json stdout carries the capture summary only; each later step's figures are in its own files.
      const auto step = [&](const std::function<int(const GlobalOptions&)>& body) {
        if (!o.json) return body(global);
        GlobalOptions quiet = global;
        quiet.quiet = true;
        std::streambuf* saved = std::cout.rdbuf(nullptr);
        try {
          const int rc = body(quiet);
          std::cout.rdbuf(saved);
          return rc;
        } catch (...) {
          std::cout.rdbuf(saved);
          throw;
        }
      };
      if (!global.quiet) std::cerr << "demo: reconstructing the scan\n";
      ReconstructOptions r;
      r.capture = o.out.string();
      r.out = (root / "scan").string();
      r.force = o.force;
      if (const int rc = step([&](const GlobalOptions& g) { return reconstructCapture(r, g); }); rc != 0) return rc;
      // An edit as a doctor makes one (the edit README's before/after of Lee), its measurements and the report.
      if (!global.quiet) std::cerr << "demo: editing the scan (" << kDemoEdit.size() << " sliders)\n";
      EditOptions e;
      e.scan = r.out;
      e.set.assign(kDemoEdit.begin(), kDemoEdit.end());
      e.out = (root / "edit").string();
      e.force = o.force;
      if (const int rc = step([&](const GlobalOptions&) { return runEdit(e); }); rc != 0) return rc;
      if (!global.quiet) std::cerr << "demo: measuring what changed and writing the consultation report\n";
      ReportOptions rep;
      rep.scan = r.out;
      rep.edited = e.out;
      rep.out = (root / "report.pdf").string();
      rep.png = (root / "report").string();
      rep.table = (root / "edit" / "measurements.json").string();  // the table the report draws
      rep.session = "demo";
      if (const int rc = step([&](const GlobalOptions& g) { return runReport(rep, g); }); rc != 0) return rc;
      if (!global.quiet && !o.json)
        std::cout << "demo: scan " << r.out << ", edit " << e.out << " (measurements.json), report " << rep.out
                  << "\n";
      return 0;
    };
  });
}

}  // namespace facebooth::cli
