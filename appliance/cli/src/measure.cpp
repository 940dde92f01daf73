// `facebooth measure SCAN_DIR [--edited OUT_DIR] [--spread FILE] [--json]`: the anthropometry table of a scan, and
// with --edited the same table on the edited mesh (landmarks carried by the edit), the change, and the region
// figures of the edit (area, signed volume, displacements) over the vertices the edit moved.
#include "commands.hpp"
#include "measure_table.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/edit/controls.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/edit/editor.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/measure/heat_map.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/regions/preset.hpp"

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>

namespace facebooth::cli {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json readJsonFile(const std::filesystem::path& file, const char* what) {
  std::ifstream in(file);
  if (!in) throw FileError(file, std::string("cannot be read (") + what + ")");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw FileError(file, std::string("is not valid JSON (") + what + "): " + e.what());
  }
}

// The spread file: {"measurements": [{"name": ..., "uncertainty": SD, "delta_uncertainty": SD}, ...], "edits": [...],
// "regions": [{"name": "edited", "volume_ml": {"sd": ...}, ...}]} (what `measure-spread` writes; only "measurements"
// with "name" and "uncertainty" is required, so measurementSpread's rows written as `measure --json` does are
// accepted). Rows without a finite uncertainty stay unknown.
struct SpreadFile {
  std::map<std::string, double> sd, deltaSd;   // per measurement name
  std::map<std::string, double> regionSd;      // region figure key -> SD (for the spread's edit list)
  std::map<std::string, double> edits;         // "control.slider" -> value: the edit the delta/region SDs are for
  bool hasEdit = false;
};

double readSd(const std::filesystem::path& file, const json& v, const std::string& what) {
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0)
    throw FileError(file, "has a negative or non-numeric uncertainty for '" + what + "'");
  return v.get<double>();
}

// An edits.json-shaped list as "control.slider" -> value, a later entry replacing an earlier one (resolve()'s rule).
std::map<std::string, double> editMap(const json& edits) {
  std::map<std::string, double> out;
  if (!edits.is_array()) return out;
  for (const json& e : edits)
    if (e.is_object() && e.contains("control") && e.contains("slider") && e.contains("value") &&
        e["value"].is_number())
      out[e["control"].get<std::string>() + "." + e["slider"].get<std::string>()] = e["value"].get<double>();
  return out;
}

SpreadFile readSpread(const std::filesystem::path& file) {
  const json j = readJsonFile(file, "measurement spread");
  if (!j.is_object() || !j.contains("measurements") || !j["measurements"].is_array())
    throw FileError(file, "has no \"measurements\" list (measurement spread: [{\"name\", \"uncertainty\"}])");
  SpreadFile out;
  for (const json& row : j["measurements"]) {
    if (!row.is_object() || !row.contains("name") || !row["name"].is_string())
      throw FileError(file, "has a measurement without a \"name\" string");
    const std::string name = row["name"].get<std::string>();
    if (const auto u = row.find("uncertainty"); u != row.end() && !u->is_null()) out.sd[name] = readSd(file, *u, name);
    if (const auto u = row.find("delta_uncertainty"); u != row.end() && !u->is_null())
      out.deltaSd[name] = readSd(file, *u, name + " (change)");
  }
  if (j.contains("edits") && j["edits"].is_array() && !j["edits"].empty()) {
    out.hasEdit = true;
    out.edits = editMap(j["edits"]);
  }
  if (j.contains("regions") && j["regions"].is_array())
    for (const json& region : j["regions"]) {
      if (!region.is_object() || region.value("name", "") != "edited") continue;
      for (const auto& [key, value] : region.items())
        if (value.is_object() && value.contains("sd") && !value["sd"].is_null())
          out.regionSd[key] = readSd(file, value["sd"], "region " + key);
    }
  return out;
}

struct MeasureCliOptions {
  std::string scan, edited, spread, preset;
  bool json = false;
};

int runMeasure(const MeasureCliOptions& opt) {
  const MeasureResult r = computeMeasurements({opt.scan, opt.edited, opt.spread, opt.preset});
  if (opt.json) {
    std::cout << measurementsJson(r).dump(2) << "\n";
    return 0;
  }
  std::printf("scan: %s\n", r.scanDir.string().c_str());
  if (r.hasEdit) std::printf("edited: %s\n", r.editedDir.string().c_str());
  std::printf("uncertainty (1 SD): %s\n\n",
              r.uncertaintySource.empty() ? "not known (no measurement_spread.json in the scan folder, no --spread)"
                                          : r.uncertaintySource.c_str());
  std::printf("%-30s %-6s %10s %10s %10s %8s %8s\n", "measurement", "unit", "before", "after", "delta", "+/-",
              "delta+/-");
  for (std::size_t i = 0; i < r.before.size(); ++i) {
    const measure::Measurement& b = r.before[i];
    const int d = unitDecimals(b.unit);
    const double after = r.hasEdit && r.after[i].valid ? r.after[i].value : kNaN;
    const double delta = b.valid && std::isfinite(after) ? after - b.value : kNaN;
    std::printf("%-30s %-6s %10s %10s %10s %8s %8s", b.name.c_str(), b.unit.c_str(),
                formatValue(b.valid ? b.value : kNaN, d).c_str(), formatValue(after, d).c_str(),
                formatValue(delta, d).c_str(), formatValue(r.uncertainty[i], d).c_str(),
                formatValue(r.deltaUncertainty[i], d).c_str());
    if (!b.valid) std::printf("  (%s)", b.reason.c_str());
    else if (r.hasEdit && !r.after[i].valid) std::printf("  (after: %s)", r.after[i].reason.c_str());
    std::printf("\n");
  }
  if (r.hasEdit) {
    const measure::RegionFigures& f = r.region;
    std::printf("\nedited region (%d moved vertices, %d triangles):\n", f.vertexCount, f.faceCount);
    std::printf("  area %.3f -> %.3f cm^2 (%+.4f), volume %+.4f ml, displacement max %.3f mm, mean %.3f mm, "
                "mean normal %+.3f mm\n",
                f.areaBeforeCm2, f.areaAfterCm2, f.areaChangeCm2, f.volumeMl, f.maxDisplacementMm,
                f.meanDisplacementMm, f.meanNormalDisplacementMm);
    if (const auto it = r.regionUncertainty.find("volume_ml"); it != r.regionUncertainty.end())
      std::printf("  volume +/- %.4f ml (1 SD over the repeated scans, this edit)\n", it->second);
    if (!r.editUncertaintyNote.empty()) std::printf("  (%s)\n", r.editUncertaintyNote.c_str());
    for (const ControlFigures& c : r.perControl)
      std::printf("  %-20s %6d vertices: area %+.4f cm^2, volume %+.4f ml, displacement max %.3f mm, mean %.3f mm\n",
                  c.control.c_str(), c.figures.vertexCount, c.figures.areaChangeCm2, c.figures.volumeMl,
                  c.figures.maxDisplacementMm, c.figures.meanDisplacementMm);
    if (!r.perControlNote.empty()) std::printf("  (per control: %s)\n", r.perControlNote.c_str());
  }
  return 0;
}

}  // namespace

json numberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const landmarks::LandmarkSet& faceLandmarks(const reconstruct::ScanFolder& scan) {
  if (!scan.landmarks)
    throw FileError(scan.dir / "landmarks.json",
                    "is missing: the measurements need the scan's landmarks (run `facebooth landmarks` on the scan)");
  if (!scan.landmarks->hasFrame)
    throw InvalidInputError(scan.dir.string() + "/landmarks.json has no face frame: the measurements are defined in it");
  return *scan.landmarks;
}

std::vector<int> movedVertices(const Mesh& original, const MatX3d& editedV) {
  std::vector<int> moved;
  for (Eigen::Index v = 0; v < original.vertexCount(); ++v)
    if (editedV.row(v) != original.V.row(v)) moved.push_back(static_cast<int>(v));
  return moved;
}

std::string formatValue(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

int unitDecimals(const std::string& unit) { return unit == "ratio" ? 3 : 2; }

namespace {

// Each active control's region figures: the editor selects the control's region on the scan for the edit's slider
// values (the same selection `facebooth edit` made), and regionFigures runs over its cores + transition. Regions of
// several controls may overlap (a vertex in two bands counts in both), so the per-control volumes need not add up
// to the whole edit's.
// `edits` is edits.json as read (null when the file is missing).
void perControlFigures(MeasureResult& r, const json& edits, const std::filesystem::path& editsFile,
                       const std::filesystem::path& preset) {
  if (edits.is_null()) {
    r.perControlNote = "no edits.json beside the edited mesh: the figures per control are not known";
    return;
  }
  std::string presetName;
  const edit::EditList list = edit::parseEdits(edits.dump(), editsFile, &presetName);
  const regions::Preset p = preset.empty() ? regions::defaultPreset() : regions::readPreset(preset);
  if (!presetName.empty() && presetName != p.name) {
    r.perControlNote = "the edit used the region preset '" + presetName + "', not '" + p.name +
                       "': pass it with --preset for the figures per control";
    return;
  }
  const edit::EditState state = edit::resolve(list);
  edit::Editor editor(r.original, r.set, p);
  for (const edit::ControlSpec& c : edit::controls()) {
    if (!state.active(c.name)) continue;
    const regions::Region& region = editor.region(c.name, state);
    if (!region.available()) {
      r.perControlNote = c.name + " is not available on this scan (" + region.unavailable + ")";
      continue;
    }
    std::vector<int> vertices = region.allCore();
    vertices.insert(vertices.end(), region.transition.begin(), region.transition.end());
    std::sort(vertices.begin(), vertices.end());
    r.perControl.push_back({c.name, measure::regionFigures(r.original, r.edited.V, vertices)});
  }
}

json regionJson(const std::string& name, const std::string& definition, const measure::RegionFigures& f) {
  return {{"name", name},
          {"definition", definition},
          {"vertices", f.vertexCount},
          {"faces", f.faceCount},
          {"area_before_cm2", f.areaBeforeCm2},
          {"area_after_cm2", f.areaAfterCm2},
          {"area_change_cm2", f.areaChangeCm2},
          {"volume_ml", f.volumeMl},
          {"max_displacement_mm", f.maxDisplacementMm},
          {"mean_displacement_mm", f.meanDisplacementMm},
          {"mean_normal_displacement_mm", f.meanNormalDisplacementMm}};
}

}  // namespace

MeasureResult computeMeasurements(const MeasureInputs& in) {
  MeasureResult r;
  const reconstruct::ScanFolder scan = reconstruct::readScanFolder(in.scan);
  r.set = faceLandmarks(scan);
  r.scanDir = scan.dir;
  r.original = scan.mesh;
  r.edited = r.original;
  r.movedSet = r.set;
  r.normalDisplacement = Eigen::VectorXd::Zero(r.original.vertexCount());

  // Uncertainty: the spread file, if any (read before the expensive part so a bad file fails fast).
  std::filesystem::path spreadFile = in.spread;
  if (spreadFile.empty() && std::filesystem::exists(scan.dir / "measurement_spread.json"))
    spreadFile = scan.dir / "measurement_spread.json";
  SpreadFile spread;
  if (!spreadFile.empty()) {
    spread = readSpread(spreadFile);
    r.uncertaintySource = spreadFile.string();
  }

  if (!in.edited.empty()) {
    r.hasEdit = true;
    r.editedDir = in.edited;
    if (!std::filesystem::is_directory(in.edited))
      throw FileError(in.edited, "is not a folder (the --edited OUT_DIR written by `facebooth edit`)");
    const std::filesystem::path meshFile = in.edited / "mesh.ply";
    if (!std::filesystem::exists(meshFile))
      throw FileError(meshFile, "is missing: --edited needs the OUT_DIR of `facebooth edit`");
    const Mesh e = io::readMesh(meshFile);
    if (e.vertexCount() != r.original.vertexCount() || e.faceCount() != r.original.faceCount() ||
        e.F != r.original.F)
      throw InvalidInputError(meshFile.string() + " has not the scan's topology (" + std::to_string(e.vertexCount()) +
                              " vertices, " + std::to_string(e.faceCount()) + " triangles vs the scan's " +
                              std::to_string(r.original.vertexCount()) + " and " +
                              std::to_string(r.original.faceCount()) +
                              " with the same triangles): --edited must be an edit of this scan");
    r.edited.V = e.V;
    const std::filesystem::path editsFile = in.edited / "edits.json";
    json editsJson;  // null when there is no edits.json
    if (std::filesystem::exists(editsFile)) {
      editsJson = readJsonFile(editsFile, "edit list");
      if (editsJson.contains("edits") && editsJson["edits"].is_array()) r.edits = editsJson["edits"];
    }
    r.movedVertices = movedVertices(r.original, r.edited.V);
    r.region = measure::regionFigures(r.original, r.edited.V, r.movedVertices);
    perControlFigures(r, editsJson, editsFile, in.preset);
    r.normalDisplacement = measure::normalDisplacement(r.original, r.edited.V);
    r.movedSet = measure::moveLandmarks(r.set, r.original, r.edited.V);
  }

  r.before = measure::measureFace(r.original, r.set);
  if (r.hasEdit) r.after = measure::measureFace(r.edited, r.movedSet);
  r.uncertainty.assign(r.before.size(), kNaN);
  r.repeatability.assign(r.before.size(), kNaN);
  r.landmarkUncertainty.assign(r.before.size(), kNaN);
  r.deltaUncertainty.assign(r.before.size(), kNaN);
  // The ±: the booth's repeatability of the row combined with this scan's landmark term (independent errors). The
  // landmark term is the extra doubt of points found the weak way here; without a repeatability it is not shown as
  // the ± alone (it would understate the booth's noise), only in the JSON.
  for (std::size_t i = 0; i < r.before.size(); ++i) {
    r.landmarkUncertainty[i] = r.before[i].landmarkUncertainty;
    if (const auto it = spread.sd.find(r.before[i].name); it != spread.sd.end()) {
      r.repeatability[i] = it->second;
      const double l = std::isfinite(r.landmarkUncertainty[i]) ? r.landmarkUncertainty[i] : 0.0;
      r.uncertainty[i] = std::hypot(it->second, l);
    }
  }
  // The change's and the region's spread hold for the edit they were measured under: used only when the spread
  // file's edit list is this edit's (same sliders, same values).
  if (r.hasEdit && spread.hasEdit) {
    if (spread.edits == editMap(r.edits)) {
      for (std::size_t i = 0; i < r.before.size(); ++i)
        if (const auto it = spread.deltaSd.find(r.before[i].name); it != spread.deltaSd.end())
          r.deltaUncertainty[i] = it->second;
      r.regionUncertainty = spread.regionSd;
    } else {
      r.editUncertaintyNote = "the spread file was measured under another edit list: the change's and the region's "
                              "+/- are not known for this edit";
    }
  } else if (r.hasEdit && !spreadFile.empty()) {
    r.editUncertaintyNote = "the spread file holds no edit: the change's and the region's +/- are not known";
  }
  return r;
}

json measurementsJson(const MeasureResult& r) {
  json rows = json::array();
  for (std::size_t i = 0; i < r.before.size(); ++i) {
    const measure::Measurement& b = r.before[i];
    const double before = b.valid ? b.value : kNaN;
    const double after = r.hasEdit && r.after[i].valid ? r.after[i].value : kNaN;
    const double delta = std::isfinite(before) && std::isfinite(after) ? after - before : kNaN;
    const bool valid = b.valid && (!r.hasEdit || r.after[i].valid);
    std::string reason = b.reason;
    if (b.valid && r.hasEdit && !r.after[i].valid) reason = "after the edit: " + r.after[i].reason;
    rows.push_back({{"name", b.name},
                    {"unit", b.unit},
                    {"before", numberOrNull(before)},
                    {"after", numberOrNull(after)},
                    {"delta", numberOrNull(delta)},
                    {"uncertainty", numberOrNull(r.uncertainty[i])},
                    {"repeatability_uncertainty", numberOrNull(r.repeatability[i])},
                    {"landmark_uncertainty", numberOrNull(r.landmarkUncertainty[i])},
                    {"delta_uncertainty", numberOrNull(r.deltaUncertainty[i])},
                    {"valid", valid},
                    {"reason", reason},
                    {"definition", b.definition},
                    {"reference", b.reference}});
  }
  json regions = json::array();
  if (r.hasEdit) {
    regions.push_back(regionJson(
        "edited", "the vertices whose position differs between the scan and the edited mesh", r.region));
    json u = json::object();
    for (const auto& [key, sd] : r.regionUncertainty) u[key] = sd;
    regions.back()["uncertainty"] = u;  // 1 SD per figure, {} when not known for this edit
    for (const ControlFigures& c : r.perControl) {
      regions.push_back(regionJson(c.control,
                                   "the control's region on this scan: its cores and transition for the edit's "
                                   "slider values (regions of several controls may overlap)",
                                   c.figures));
      regions.back()["uncertainty"] = json::object();
    }
  }
  return {{"format", "facebooth-measurements"},
          {"version", 1},
          {"scan", r.scanDir.string()},
          {"edited", r.hasEdit ? json(r.editedDir.string()) : json(nullptr)},
          {"uncertainty_source", r.uncertaintySource.empty() ? json(nullptr) : json(r.uncertaintySource)},
          {"uncertainty_note", r.uncertaintySource.empty()
                                   ? "no measurement-spread file (SCAN_DIR/measurement_spread.json or --spread): "
                                     "uncertainty unknown"
                                   : "1 SD per row: the measurement-spread file's repeatability combined with this "
                                     "scan's landmark term, sqrt(repeatability_uncertainty² + landmark_uncertainty²); "
                                     "the change's delta_uncertainty is the spread file's alone (both tables use the "
                                     "same landmarks, moved by the edit: their placement errors cancel in the change)"},
          {"edit_uncertainty_note", r.editUncertaintyNote.empty() ? json(nullptr) : json(r.editUncertaintyNote)},
          {"per_control_note", r.perControlNote.empty() ? json(nullptr) : json(r.perControlNote)},
          {"measurements", rows},
          {"regions", regions}};
}

void addMeasureCommand(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<MeasureCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "measure", "The anthropometry table of a scan (mm, deg, ratios), and with --edited before/after/delta and the "
                 "edit's region figures (area cm^2, volume ml, displacement mm)");
  cmd->add_option("scan", opt->scan, "Scan folder with landmarks.json (written by `facebooth reconstruct`)")
      ->required();
  cmd->add_option("--edited", opt->edited, "The OUT_DIR of `facebooth edit` on this scan (same topology)");
  cmd->add_option("--spread", opt->spread,
                  "Measurement-spread JSON ({\"measurements\": [{\"name\", \"uncertainty\"}]}, 1 SD per row); "
                  "default SCAN_DIR/measurement_spread.json when present");
  cmd->add_option("--preset", opt->preset,
                  "The region preset JSON the edit used (default: the built-in one), for the figures per control");
  cmd->add_flag("--json", opt->json, "Print the table as JSON");
  cmd->callback([run, opt] { *run = [opt] { return runMeasure(*opt); }; });
}

}  // namespace facebooth::cli
