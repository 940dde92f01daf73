// `facebooth edit SCAN_DIR --set CONTROL.SLIDER=VALUE ... --out OUT_DIR` and `facebooth controls`: the region
// editing engine on a scan folder, and the table of every control and slider.
#include "commands.hpp"
#include "face_views.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/edit/controls.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/edit/editor.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/regions/preset.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <iostream>

namespace facebooth::cli {
namespace {

using nlohmann::json;

// Front and three-quarter views of the edited area, before (left) and after (right): the top row in the scan's
// own colours, the bottom row in clay (the shape alone, where a change of a millimetre shows).
cv::Mat beforeAfter(const Mesh& before, const Mesh& after, const edit::Editor& editor,
                    const edit::EditOutcome& outcome) {
  const regions::FaceContext& face = editor.face();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, sum = Eigen::Vector3d::Zero();
  for (int v : outcome.core) {
    const Eigen::Vector3d p = face.V.row(v).transpose();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    sum += p;
  }
  for (int v : outcome.band) {
    lo = lo.cwiseMin(face.V.row(v).transpose());
    hi = hi.cwiseMax(face.V.row(v).transpose());
  }
  const Eigen::Vector3d centre = sum / static_cast<double>(std::max<std::size_t>(1, outcome.core.size()));
  // Frame the edited area (core + band) with a margin, but never tighter than a 70 mm field (context).
  const double extent = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 70.0}) * 1.35;
  const double fov = 24.0;
  const double distance = 0.5 * extent / std::tan(fov * M_PI / 360.0);
  const int w = 560, h = 640;
  const double yaw = centre.x() > 5 ? 40.0 : -40.0;  // the side the area is on (face x > 0 = subject's left)
  const auto view = [&](const Mesh& m, double yawDeg, render::Shading shading, const std::string& title) {
    const calib::DeviceModel cam = faceCamera(face.landmarks.frame, centre, distance, yawDeg, 0, w, h, fov);
    render::Rendering r = render::renderMesh(m, cam, {.shading = shading, .ambient = 0.45, .diffuse = 0.6});
    caption(r.image, title);
    return r.image;
  };
  const render::Shading natural = naturalShading(before);
  cv::Mat top, bottom, out;
  cv::hconcat(view(before, 0, natural, "before"), view(after, 0, natural, "after"), top);
  cv::hconcat(view(before, yaw, render::Shading::Clay, "before (shape)"),
              view(after, yaw, render::Shading::Clay, "after (shape)"), bottom);
  cv::vconcat(top, bottom, out);
  return out;
}

}  // namespace

int runEdit(const EditOptions& opt) {
  using Clock = std::chrono::steady_clock;
  // Refuse bad input before any work: the settings, the edit list, the preset.
  edit::EditList edits;
  std::string presetName;
  if (!opt.edits.empty()) edits = edit::readEdits(opt.edits, &presetName);
  for (const std::string& s : opt.set) edits.push_back(edit::parseSetting(s));
  const regions::Preset preset = opt.preset.empty() ? regions::defaultPreset() : regions::readPreset(opt.preset);
  const edit::EditState state = edit::resolve(edits);

  const reconstruct::ScanFolder scan = reconstruct::readScanFolder(opt.scan);
  if (!scan.landmarks)
    throw FileError(scan.dir / "landmarks.json",
                    "is missing: the editor needs the scan's landmarks (run `facebooth landmarks` on the scan)");
  const auto t0 = Clock::now();
  edit::Editor editor(scan.mesh, *scan.landmarks, preset);
  const auto t1 = Clock::now();
  const edit::EditOutcome outcome = editor.apply(state);
  const auto t2 = Clock::now();
  const Mesh edited = editor.editedMesh(outcome);

  json report = {{"format", "facebooth-edit-report"},
                 {"version", 1},
                 {"scan", scan.dir.string()},
                 {"preset", preset.name},
                 {"active", outcome.active},
                 {"clamped", outcome.clamped},
                 {"core_vertices", outcome.core.size()},
                 {"band_vertices", outcome.band.size()},
                 {"vertices", edited.vertexCount()},
                 {"faces", edited.faceCount()},
                 {"timings_ms",
                  {{"prepare", std::chrono::duration<double, std::milli>(t1 - t0).count()},
                   {"apply", std::chrono::duration<double, std::milli>(t2 - t1).count()},
                   {"factor", outcome.factorMs}}}};
  double maxMove = 0;
  for (Eigen::Index v = 0; v < edited.vertexCount(); ++v)
    maxMove = std::max(maxMove, (edited.V.row(v) - scan.mesh.V.row(v)).norm());
  report["max_displacement_mm"] = maxMove;

  io::writeFolderAtomically(opt.out, opt.force, "edit", [&](const std::filesystem::path& dir) {
    io::writeMesh(dir / "mesh.ply", edited);
    io::writeFileAtomically(dir / "edits.json", edit::formatEdits(edits, preset.name));
    io::writeFileAtomically(dir / "report.json", report.dump(2) + "\n");
    if (!opt.noPictures && !outcome.active.empty())
      io::writeImage(dir / "before_after.png", beforeAfter(scan.mesh, edited, editor, outcome));
  });

  if (opt.json) {
    std::cout << report.dump(2) << "\n";
    return 0;
  }
  std::cout << "edited scan written to " << opt.out << "\n";
  if (outcome.active.empty()) std::cout << "  no control is active: the mesh is the original\n";
  for (const std::string& c : outcome.active) {
    std::cout << "  " << c << ":";
    for (const edit::SliderSpec& s : edit::control(c).sliders)
      std::cout << " " << s.name << "=" << state.value(c, s.name) << " " << s.unit;
    std::cout << "\n";
  }
  for (const std::string& c : outcome.clamped) std::cout << "  clamped: " << c << "\n";
  std::cout << "  moved:   " << outcome.core.size() << " core + " << outcome.band.size()
            << " transition vertices, at most " << maxMove << " mm\n";
  return 0;
}

namespace {

int runControls(bool asJson) {
  if (asJson) {
    json list = json::array();
    for (const edit::ControlSpec& c : edit::controls()) {
      json sliders = json::array();
      for (const edit::SliderSpec& s : c.sliders)
        sliders.push_back({{"name", s.name},
                           {"unit", s.unit},
                           {"min", s.min},
                           {"max", s.max},
                           {"default", s.defaultValue},
                           {"geometry", s.geometry},
                           {"description", s.description}});
      list.push_back({{"name", c.name},
                      {"part", c.part},
                      {"paper", c.paper},
                      {"description", c.description},
                      {"sliders", sliders}});
    }
    std::cout << json{{"format", "facebooth-controls"}, {"version", 1}, {"controls", list}}.dump(2) << "\n";
    return 0;
  }
  for (const edit::ControlSpec& c : edit::controls()) {
    std::cout << c.name << " (region " << c.part << ", paper " << c.paper << "): " << c.description << "\n";
    for (const edit::SliderSpec& s : c.sliders)
      std::cout << "  " << c.name << "." << s.name << "  [" << s.min << " .. " << s.max << "] " << s.unit
                << ", default " << s.defaultValue << ": " << s.description << "\n";
  }
  return 0;
}

}  // namespace

void addEditCommands(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<EditOptions>();
  CLI::App* cmd = app.add_subcommand(
      "edit", "Edit a scan's face regions with the sliders (`facebooth controls` lists them): writes the edited "
              "mesh (same topology), the edit list and before/after pictures");
  cmd->add_option("scan", opt->scan, "Scan folder with landmarks.json (written by `facebooth reconstruct`)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--set", opt->set, "A slider CONTROL.SLIDER=VALUE, e.g. nose_bridge.height=1.5; repeatable");
  cmd->add_option("--edits", opt->edits, "Start from this edits.json (a previous edit); --set values follow it")
      ->check(CLI::ExistingFile);
  cmd->add_option("--preset", opt->preset, "Region preset JSON (default: the built-in paper preset)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", opt->out, "Output folder: mesh.ply, edits.json, report.json, before_after.png")
      ->required();
  cmd->add_flag("--force", opt->force, "Replace an existing non-empty output folder");
  cmd->add_flag("--json", opt->json, "Print the edit report (JSON) on stdout");
  cmd->add_flag("--no-pictures", opt->noPictures, "Skip the before/after renders");
  cmd->callback([run, opt] { *run = [opt] { return runEdit(*opt); }; });

  auto asJson = std::make_shared<bool>(false);
  CLI::App* ctl = app.add_subcommand("controls", "List every edit control and slider with unit, range and default");
  ctl->add_flag("--json", *asJson, "As JSON");
  ctl->callback([run, asJson] { *run = [asJson] { return runControls(*asJson); }; });
}

}  // namespace facebooth::cli
