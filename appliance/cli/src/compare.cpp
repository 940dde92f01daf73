// `facebooth compare`: surface distances (scan -> reference) and completeness of a scan against a reference mesh.
#include "commands.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/io/units.hpp"
#include "facebooth/measure/surface_comparison.hpp"
#include "facebooth/simulator/placement.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

namespace facebooth::cli {
namespace fs = std::filesystem;
namespace {

struct CompareOptions {
  fs::path reference;
  fs::path scan;
  std::string region = "face";
  std::string referenceScale = "mm";
  std::string scanScale = "mm";
  double toleranceMm = 1.0;
  bool seat = false;
  std::string up = "auto";
  bool json = false;
};

// --reference-scale / --scan-scale, as simulate's --scale; geometry only.
io::ReadOptions readOptions(const std::string& scale, const char* flag) {
  io::ReadOptions ro;
  ro.loadTexture = false;
  applyScale(scale, flag, ro);
  return ro;
}

Mesh load(const fs::path& file, const std::string& scale, const char* flag) {
  io::ReadReport rr;
  Mesh mesh = io::readMesh(file, readOptions(scale, flag), &rr);
  auto log = logger("measure");
  log->info("{}: {} vertices, {} triangles, {} mm/unit", file.string(), mesh.vertexCount(), mesh.faceCount(),
            rr.mmPerUnit);
  for (const auto& w : rr.warnings) log->warn("{}: {}", file.string(), w);
  return mesh;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

int runCompare(const CompareOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  measure::ComparisonParams params;
  params.region = measure::parseCompareRegion(opt.region);  // a bad --region fails before any file is read
  params.completenessToleranceMm = opt.toleranceMm;
  Mesh reference;
  Mesh scan = load(opt.scan, opt.scanScale, "--scan-scale");
  if (opt.seat) {
    // Both meshes in the reference file's frame: seat the reference as `facebooth simulate` does (turned y-up, then
    // placed), the scan with it.
    io::ReadOptions ro = readOptions(opt.referenceScale, "--reference-scale");
    reference = readUpright(opt.reference, ro, opt.up, sim::FrontAxis::Auto, nullptr, nullptr);
    sim::PlacementReport placement;
    reference = sim::placeAtSeat(std::move(reference), sim::SeatParams{}, &placement);
    transform(scan, placement.R * ro.toYUp, placement.t);
  } else {
    reference = load(opt.reference, opt.referenceScale, "--reference-scale");
  }
  const measure::SurfaceComparison c = measure::compareSurfaces(reference, scan, params);
  const double wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  if (opt.json) {
    nlohmann::json j = {{"reference", opt.reference.string()},
                        {"scan", opt.scan.string()},
                        {"region", opt.region},
                        {"rms_mm", c.rmsMm},
                        {"mean_mm", c.meanMm},
                        {"p95_mm", c.p95Mm},
                        {"max_mm", c.maxMm},
                        {"completeness", c.completeness},
                        {"completeness_tolerance_mm", params.completenessToleranceMm},
                        {"scan_points", c.scanPoints},
                        {"reference_samples", c.referenceSamples},
                        {"region_area_mm2", c.regionAreaMm2},
                        {"wall_ms", wallMs}};
    j["nose_tip_mm"] = c.noseTipMm.allFinite()
                           ? nlohmann::json::array({c.noseTipMm.x(), c.noseTipMm.y(), c.noseTipMm.z()})
                           : nlohmann::json(nullptr);
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "scan " << opt.scan.string() << "\n  vs reference " << opt.reference.string() << " (region "
            << opt.region << ", rig frame, mm)\n"
            << "  distance scan -> reference over " << c.scanPoints << " scan vertices:\n"
            << "    rms  " << fixed(c.rmsMm, 4) << " mm\n"
            << "    mean " << fixed(c.meanMm, 4) << " mm\n"
            << "    p95  " << fixed(c.p95Mm, 4) << " mm\n"
            << "    max  " << fixed(c.maxMm, 4) << " mm\n"
            << "  completeness " << fixed(100 * c.completeness, 2) << " % of " << fixed(c.regionAreaMm2 / 100, 1)
            << " cm² seen by the centre camera within " << params.completenessToleranceMm << " mm ("
            << c.referenceSamples << " samples)\n";
  if (c.noseTipMm.allFinite())
    std::cout << "  nose tip     (" << fixed(c.noseTipMm.x(), 1) << ", " << fixed(c.noseTipMm.y(), 1) << ", "
              << fixed(c.noseTipMm.z(), 1) << ") mm\n";
  std::cout << "  time         " << static_cast<long>(wallMs) << " ms\n";
  return 0;
}

}  // namespace

void addCompareCommand(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Surface distances (scan -> reference, point-to-triangle) and completeness of a scan, in mm");
  cmd->add_option("--reference", opt->reference, "Reference mesh (e.g. a capture's truth/mesh.ply), rig frame")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--scan", opt->scan, "Scan mesh (e.g. SCAN_DIR/mesh.ply), rig frame")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--region", opt->region, "face (the frontal face region, see appliance/measure/README.md) or all")
      ->capture_default_str();
  cmd->add_option("--tolerance", opt->toleranceMm, "Completeness tolerance (mm)")->capture_default_str();
  cmd->add_option("--reference-scale", opt->referenceScale,
                  "Reference units: mm, auto, cm, m, inch, or a number of mm per file unit")
      ->capture_default_str();
  cmd->add_option("--scan-scale", opt->scanScale, "Scan units (as --reference-scale)")->capture_default_str();
  cmd->add_flag("--seat", opt->seat,
                "The meshes are in the reference file's own frame: seat the reference in the booth as `simulate` "
                "does and move the scan with it");
  cmd->add_option("--up", opt->up, "With --seat: the reference's up axis, as simulate's --up")->capture_default_str();
  cmd->add_flag("--json", opt->json,
                "Print one JSON object on stdout (rms_mm, mean_mm, p95_mm, max_mm, completeness...)");
  cmd->callback([run, opt] { *run = [opt] { return runCompare(*opt); }; });
}

}  // namespace facebooth::cli
