// `facebooth regions SCAN_DIR --out regions.ply`: the paper's deformation (red) and transition (green) regions of
// every part on the scan, as a vertex-coloured PLY, per-part renders and a JSON summary.
#include "commands.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/regions/regions.hpp"
#include "facebooth/render/render.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>

namespace facebooth::cli {
namespace {

namespace fs = std::filesystem;

struct RegionsOptions {
  std::string scan;
  std::string out;
  std::vector<std::string> parts;
  std::string png;
  std::string sheet;
  std::string preset;
  std::vector<std::string> sliders;  // NAME=VALUE geometry sliders
  bool json = false;
};

const Eigen::Matrix<std::uint8_t, 1, 3> kCore(220, 30, 30), kTransition(40, 180, 60), kGrey(180, 180, 180);

// The scan's own colour per vertex (its vertex colours; the texture sampled at each vertex's first corner; else grey).
MatX3u8 baseColours(const Mesh& mesh) {
  if (mesh.hasColors()) return mesh.C;
  MatX3u8 c(mesh.V.rows(), 3);
  c.rowwise() = kGrey;
  if (mesh.hasUV() && mesh.hasTexture()) {
    const cv::Mat& t = mesh.texture;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d uv = mesh.TC.row(mesh.FTC(f, k)).transpose();
        const int x = std::clamp(static_cast<int>(uv.x() * t.cols), 0, t.cols - 1);
        const int y = std::clamp(static_cast<int>((1.0 - uv.y()) * t.rows), 0, t.rows - 1);
        const cv::Vec3b p = t.at<cv::Vec3b>(y, x);
        c.row(mesh.F(f, k)) << p[0], p[1], p[2];
      }
  }
  return c;
}

void paint(MatX3u8& colours, const regions::Region& r) {
  for (const int v : r.transition) colours.row(v) = kTransition;
  for (const int v : r.allCore()) colours.row(v) = kCore;
}

// The picture camera of a part: in front of the face (face frame), from below for the double chin, from the subject's
// right for the masseter so that the jaw's side shows.
calib::DeviceModel partCamera(const landmarks::FaceFrame& frame, const std::string& part, int size) {
  double yaw = 0, pitch = 0;
  Eigen::Vector3d target(0, -35, -10);
  if (part == "double_chin") {
    pitch = 50;
    target = Eigen::Vector3d(0, -90, -30);
  } else if (part == "masseter") {
    yaw = -55;  // the subject's right side (the left core is its mirror image)
    pitch = 10;
    target = Eigen::Vector3d(-30, -50, -40);
  }
  const double yr = yaw * std::numbers::pi / 180, pr = pitch * std::numbers::pi / 180;
  const Eigen::Vector3d dir(std::sin(yr) * std::cos(pr), -std::sin(pr), std::cos(yr) * std::cos(pr));
  const Eigen::Vector3d up = (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(dir) * dir).normalized();
  return render::lookAt(frame.toRig(target + 600.0 * dir), frame.toRig(target), frame.R.transpose() * up, size, size,
                        22.0);
}

cv::Mat partPicture(const Mesh& mesh, const landmarks::FaceFrame& frame, const MatX3u8& base, const regions::Region& r,
                    int size) {
  MatX3u8 colours = base;
  if (r.available()) paint(colours, r);
  render::RenderOptions ro;
  ro.vertexColours = std::move(colours);
  ro.ambient = 0.5;
  ro.diffuse = 0.55;
  render::Rendering rendering = render::renderMesh(mesh, partCamera(frame, r.part, size), ro);
  cv::Mat img = rendering.image;
  const double fs = size / 560.0;
  const int left = size / 10;  // inside the contact sheet's crop
  const int thick = size < 400 ? 1 : 2;
  cv::putText(img, r.part, {left, static_cast<int>(30 * fs) + 6}, cv::FONT_HERSHEY_SIMPLEX, std::max(0.42, 0.8 * fs),
              {20, 20, 20}, thick, cv::LINE_AA);
  if (!r.available())
    cv::putText(img, "unavailable", {left, static_cast<int>(60 * fs) + 12}, cv::FONT_HERSHEY_SIMPLEX,
                std::max(0.36, 0.6 * fs), {200, 0, 0}, 1, cv::LINE_AA);
  return img;
}

regions::GeometrySliders parseSliders(const std::vector<std::string>& items) {
  regions::GeometrySliders s;
  for (const auto& item : items) {
    const auto eq = item.find('=');
    std::size_t used = 0;
    double v = 0;
    bool ok = eq != std::string::npos && eq > 0;
    if (ok) {
      try {
        v = std::stod(item.substr(eq + 1), &used);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || used != item.size() - eq - 1 || !std::isfinite(v))
      throw InvalidInputError("--slider " + item + ": expected NAME=VALUE with a number (e.g. radius=12)");
    const std::string name = item.substr(0, eq);
    if (name != "radius" && name != "size")
      throw InvalidInputError("--slider " + item + ": unknown geometry slider '" + name + "' (radius, size)");
    s[name] = v;
  }
  return s;
}

int runRegions(const RegionsOptions& opt) {
  // Refuse bad arguments before any work.
  std::vector<std::string> parts = opt.parts.empty() ? regions::partNames() : opt.parts;
  for (const auto& p : parts)
    if (std::find(regions::partNames().begin(), regions::partNames().end(), p) == regions::partNames().end()) {
      std::string all;
      for (const auto& n : regions::partNames()) all += (all.empty() ? "" : ", ") + n;
      throw InvalidInputError("--part " + p + ": unknown part (parts: " + all + ")");
    }
  const regions::GeometrySliders sliders = parseSliders(opt.sliders);
  const regions::Preset preset = opt.preset.empty() ? regions::defaultPreset() : regions::readPreset(opt.preset);

  reconstruct::ScanFolder scan = reconstruct::readScanFolder(opt.scan);
  if (!scan.landmarks)
    throw FileError(scan.dir / "landmarks.json",
                    "is missing: the regions need the scan's landmarks (run `facebooth landmarks " + opt.scan + "`)");
  const regions::FaceContext face = regions::makeFaceContext(scan.mesh, *scan.landmarks, preset);

  std::vector<regions::Region> found;
  std::vector<double> selectMs;
  for (const auto& p : parts) {
    const auto t0 = std::chrono::steady_clock::now();
    found.push_back(regions::selectRegion(p, face, preset, sliders));
    selectMs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }

  // Everything computed: now write (each file atomically; the picture folder first, so a bad one writes nothing).
  if (!opt.png.empty()) {
    std::error_code ec;
    fs::create_directories(opt.png, ec);
    if (ec) throw FileError(opt.png, "cannot create the picture folder: " + ec.message());
  }
  const MatX3u8 base = baseColours(scan.mesh);
  if (!opt.out.empty()) {
    Mesh out;
    out.V = scan.mesh.V;
    out.F = scan.mesh.F;
    out.C = base;
    for (const auto& r : found) paint(out.C, r);
    io::writeMesh(opt.out, out);
  }
  std::vector<cv::Mat> pictures;
  if (!opt.png.empty() || !opt.sheet.empty()) {
    const int size = opt.png.empty() ? 200 : 560;  // the sheet's cell size when only the sheet is asked for
    for (const auto& r : found) pictures.push_back(partPicture(scan.mesh, scan.landmarks->frame, base, r, size));
  }
  if (!opt.png.empty()) {
    for (std::size_t i = 0; i < found.size(); ++i)
      io::writeImage(fs::path(opt.png) / (found[i].part + ".png"), pictures[i]);
  }
  if (!opt.sheet.empty()) {
    // A small sheet (README figures): 170 x 200 px cells, colours reduced to 4 bits per channel (PNG then compresses
    // the shading about 3x, invisible at this size). Cells are the renders' central 170 of 200 columns (the face; the
    // caption starts at x = 10, kept by shifting).
    const int cols = 4, cell = 200, cellW = 170;
    const int rows = static_cast<int>((pictures.size() + cols - 1) / cols);
    cv::Mat sheet(rows * cell, cols * cellW, CV_8UC3, cv::Scalar(255, 255, 255));
    for (std::size_t i = 0; i < pictures.size(); ++i) {
      cv::Mat p;
      cv::resize(pictures[i], p, {cell, cell}, 0, 0, cv::INTER_AREA);
      p(cv::Rect((cell - cellW) / 2, 0, cellW, cell))
          .copyTo(sheet(cv::Rect(static_cast<int>(i % cols) * cellW, static_cast<int>(i / cols) * cell, cellW, cell)));
    }
    sheet.forEach<cv::Vec3b>([](cv::Vec3b& px, const int*) {
      for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>((px[k] & 0xF0) | 0x08);
    });
    io::writeImage(opt.sheet, sheet);
  }

  if (opt.json) {
    nlohmann::json j;
    j["scan"] = opt.scan;
    j["preset"] = preset.name;
    j["iod_mm"] = face.iodMm;
    j["scale"] = face.scale;
    j["vertices"] = scan.mesh.V.rows();
    nlohmann::json arr = nlohmann::json::array();
    for (std::size_t i = 0; i < found.size(); ++i) {
      const regions::Region& r = found[i];
      nlohmann::json e;
      e["select_ms"] = selectMs[i];
      e["part"] = r.part;
      e["available"] = r.available();
      e["unavailable"] = r.unavailable;
      nlohmann::json cores = nlohmann::json::object();
      for (const auto& [name, core] : r.cores) cores[name.empty() ? "core" : name] = core.size();
      e["cores"] = cores;
      e["core_vertices"] = r.allCore().size();
      e["transition_vertices"] = r.transition.size();
      e["notes"] = r.notes;
      arr.push_back(e);
    }
    j["parts"] = arr;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "regions of " << opt.scan << " (preset " << preset.name << ", inter-ocular " << face.iodMm
            << " mm, scale " << face.scale << ")\n";
  for (const auto& r : found) {
    std::cout << "  " << r.part << ": ";
    if (!r.available()) {
      std::cout << "unavailable: " << r.unavailable << "\n";
      continue;
    }
    for (const auto& [name, core] : r.cores) std::cout << (name.empty() ? "core" : name) << " " << core.size() << ", ";
    std::cout << "transition " << r.transition.size() << "\n";
  }
  if (!opt.out.empty()) std::cout << "  written: " << opt.out << "\n";
  return 0;
}

}  // namespace

void addRegionsCommand(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<RegionsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "regions",
      "The paper's editing regions of a scan: deformation (core) vertices red, transition green, the rest in the "
      "scan's colour, as a PLY; per-part renders; counts and notes");
  cmd->add_option("scan", opt->scan, "Scan folder with landmarks.json (written by `facebooth reconstruct`)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", opt->out, "The coloured mesh (PLY, rig frame, mm, vertex colours)");
  cmd->add_option("--part", opt->parts,
                  "A part to select (repeatable; default: all): eyes, nose_bridge, nose_tip, "
                  "alae, upper_lip, lower_lip, forehead, masseter, apple_cheeks, chin, double_chin");
  cmd->add_option(
      "--png", opt->png,
      "Write DIR/<part>.png, a render of each part's regions (created if absent): from the front; the double chin "
      "from below, the masseter from the subject's right");
  cmd->add_option("--sheet", opt->sheet, "Write one contact sheet of every part's render (PNG)");
  cmd->add_option("--preset", opt->preset, "A region preset (JSON; keys it lacks keep the built-in paper values)");
  cmd->add_option("--slider", opt->sliders,
                  "A geometry slider NAME=VALUE: radius (apple cheeks' disc, mm), size (eyes, mm; widens the "
                  "transition); repeatable");
  cmd->add_flag("--json", opt->json, "Print per part the vertex counts, notes and unavailable reasons (JSON)");
  cmd->callback([run, opt] {
    if (opt->out.empty() && opt->png.empty() && opt->sheet.empty() && !opt->json)
      throw CLI::ValidationError("regions", "nothing to do: give --out, --png, --sheet or --json");
    *run = [opt] { return runRegions(*opt); };
  });
}

}  // namespace facebooth::cli
