// report.json and the scan folder.
#include "facebooth/reconstruct/reconstruct.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"

#include <fstream>
#include <sstream>

namespace facebooth::reconstruct {

nlohmann::json toJson(const ReconstructReport& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views) {
    nlohmann::json pixels = nlohmann::json::object(), subject = nlohmann::json::object();
    for (int s = 0; s < sl::kPixelStatusCount; ++s) {
      pixels[sl::statusName(static_cast<sl::PixelStatus>(s))] = v.statusCounts[static_cast<std::size_t>(s)];
      subject[sl::statusName(static_cast<sl::PixelStatus>(s))] = v.subjectCounts[static_cast<std::size_t>(s)];
    }
    views.push_back({{"name", v.name},
                     {"pixels", pixels},
                     {"lit_pixels", v.litPixels},
                     {"subject_pixels", subject},
                     {"subject_lit_pixels", v.subjectLitPixels},
                     {"median_modulation", v.medianModulation},
                     {"averaged_pixels", v.averagedPixels},
                     {"clipped_fit_pixels", v.clippedFitPixels},
                     {"points", v.points},
                     {"background_points", v.background},
                     {"icp",
                      {{"registered", v.registered},
                       {"translation_mm", v.icp.translationMm},
                       {"rotation_deg", v.icp.rotationDeg},
                       {"rms_before_mm", v.icp.rmsBeforeMm},
                       {"rms_after_mm", v.icp.rmsAfterMm},
                       {"pairs", v.icp.pairs},
                       {"iterations", v.icp.iterations},
                       {"converged", v.icp.converged}}}});
  }
  nlohmann::json warnings = nlohmann::json::array();
  for (const auto& w : r.warnings) warnings.push_back({{"code", w.code}, {"camera", w.camera}, {"message", w.message}});
  const auto& s = r.surface;
  const auto& t = r.texture;
  return {{"format", "facebooth-scan-report"},
          {"version", 1},
          {"source", r.source},
          {"units", "mm"},
          {"frame", "rig (the centre camera's frame)"},
          {"timings_ms",
           {{"decode", r.decodeMs},
            {"triangulate", r.triangulateMs},
            {"register", r.registerMs},
            {"surface", r.surfaceMs},
            {"texture", r.textureMs},
            {"landmarks", r.landmarksMs},
            {"total", r.totalMs},
            {"precompute", r.precomputeMs}}},
          {"views", views},
          {"surface",
           {{"voxel_mm", s.voxelMm},
            {"blocks", s.blocks},
            {"voxels", s.voxels},
            {"removed_components", s.removedComponents},
            {"filled_holes", s.filledHoles},
            {"open_boundaries", s.openBoundaries},
            {"integrate_ms", s.integrateMs},
            {"extract_ms", s.extractMs},
            {"cleanup_ms", s.cleanupMs}}},
          {"texture",
           {{"charts", t.charts},
            {"texel_mm", t.texelMm},
            {"atlas_fill", t.atlasFill},
            {"view_share", t.viewShare},
            {"untextured_fraction", t.untexturedFraction},
            {"ms", t.ms}}},
          {"mesh", {{"vertices", r.vertices}, {"faces", r.faces}, {"area_mm2", r.areaMm2}}},
          {"coverage", r.coverage},
          {"quality", {{"ok", !r.lowQuality()}, {"warnings", warnings}}}};
}

void writeScan(const Scan& scan, const std::filesystem::path& dir, bool overwrite) {
  io::writeFolderAtomically(dir, overwrite, "scan", [&](const std::filesystem::path& staging) {
    Mesh mesh = scan.mesh;
    mesh.textureName = "texture.png";  // written beside mesh.ply under this name (see io::writeMesh)
    io::writeMesh(staging / "mesh.ply", mesh);
    io::writeFileAtomically(staging / "report.json", toJson(scan.report).dump(2) + "\n");
    calib::writeRig(scan.rig, staging / "rig.json");
    if (!scan.views.empty()) std::filesystem::create_directories(staging / "views");
    for (const ScanView& v : scan.views) io::writeImage(staging / "views" / (v.name + ".png"), v.image);
    if (scan.landmarks) landmarks::writeLandmarks(*scan.landmarks, staging / "landmarks.json");
  });
}

ScanFolder readScanFolder(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw FileError(dir, "not a scan folder (no such directory)");
  for (const char* required : {"mesh.ply", "rig.json", "report.json"}) {
    if (!fs::is_regular_file(dir / required))
      throw FileError(dir, std::string("not a complete scan folder: ") + required + " is missing");
  }
  ScanFolder out;
  out.dir = dir;
  out.mesh = io::readMesh(dir / "mesh.ply");
  out.rig = calib::readRig(dir / "rig.json");
  {
    std::ifstream in(dir / "report.json");
    std::stringstream text;
    text << in.rdbuf();
    try {
      out.report = nlohmann::json::parse(text.str());
    } catch (const nlohmann::json::exception& e) {
      throw FileError(dir / "report.json", std::string("malformed JSON: ") + e.what());
    }
  }
  for (const calib::DeviceModel& cam : out.rig.cameras) {
    const fs::path file = dir / "views" / (cam.name + ".png");
    if (!fs::exists(file)) continue;  // a camera without a white-light frame
    cv::Mat image = io::readImage(file);
    if (image.cols != cam.width || image.rows != cam.height) {
      throw FileError(file, "is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) + " but camera " +
                                cam.name + " is " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
    }
    out.views.push_back({cam.name, std::move(image)});
  }
  if (fs::exists(dir / "landmarks.json")) out.landmarks = landmarks::readLandmarks(dir / "landmarks.json");
  return out;
}

}  // namespace facebooth::reconstruct
