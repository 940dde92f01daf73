// `facebooth measure-spread SCAN_DIR SCAN_DIR... [--set CONTROL.SLIDER=VALUE ...] --out FILE`: the repeatability of
// the measurement table over repeated scans of one face (the simulated booth with several noise seeds, or a patient
// scanned twice), written as the measurement-spread file that `measure` and `report` read for their +/- column.
// With an edit, the same edit is applied to every scan and the spread of its region figures (volume ml, area cm²,
// displacements) and of every row's change is recorded too, for that edit list.
#include "commands.hpp"
#include "measure_table.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/edit/editor.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/measure/anthropometry.hpp"
#include "facebooth/measure/region_figures.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/regions/preset.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>

namespace facebooth::cli {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean and sample SD (n - 1) of the finite values; NaN for both with fewer than 2.
struct Spread {
  double mean = kNaN, sd = kNaN;
  int n = 0;
};
Spread spreadOf(const std::vector<double>& values) {
  Spread s;
  double sum = 0;
  for (double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++s.n;
    }
  if (s.n < 2) return s;
  s.mean = sum / s.n;
  double ss = 0;
  for (double v : values)
    if (std::isfinite(v)) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / (s.n - 1));
  return s;
}

json spreadJson(const std::vector<double>& values) {
  const Spread s = spreadOf(values);
  json v = json::array();
  for (double x : values) v.push_back(numberOrNull(x));
  return {{"mean", numberOrNull(s.mean)}, {"sd", numberOrNull(s.sd)}, {"n", s.n}, {"values", v}};
}

struct SpreadCliOptions {
  std::vector<std::string> scans;
  std::vector<std::string> set;
  std::string edits, preset, out;
  bool force = false;
  bool json = false;
};

// One scan's figures: its table, and with an edit the table after it and the region figures.
struct ScanFigures {
  std::vector<measure::Measurement> before, after;
  measure::RegionFigures region;
};

ScanFigures measureScan(const std::filesystem::path& dir, const regions::Preset& preset, const edit::EditState& state,
                        bool withEdit) {
  const reconstruct::ScanFolder scan = reconstruct::readScanFolder(dir);
  const landmarks::LandmarkSet& set = faceLandmarks(scan);
  ScanFigures f;
  f.before = measure::measureFace(scan.mesh, set);
  if (!withEdit) return f;
  edit::Editor editor(scan.mesh, set, preset);
  const Mesh edited = editor.editedMesh(editor.apply(state));
  f.region = measure::regionFigures(scan.mesh, edited.V, movedVertices(scan.mesh, edited.V));
  f.after = measure::measureFace(edited, measure::moveLandmarks(set, scan.mesh, edited.V));
  return f;
}

int runSpread(const SpreadCliOptions& opt) {
  // Bad input is refused before the expensive part: the folder count, the output, the edit list, the preset.
  if (opt.scans.size() < 2)
    throw InvalidInputError("measure-spread needs at least 2 scan folders of one face (repeated scans), got " +
                            std::to_string(opt.scans.size()));
  if (opt.out.empty()) throw InvalidInputError("--out is required");
  if (std::filesystem::exists(opt.out) && !opt.force)
    throw FileError(opt.out, "exists (pass --force to replace it)");
  edit::EditList edits;
  std::string presetName;
  if (!opt.edits.empty()) edits = edit::readEdits(opt.edits, &presetName);
  for (const std::string& s : opt.set) edits.push_back(edit::parseSetting(s));
  const regions::Preset preset = opt.preset.empty() ? regions::defaultPreset() : regions::readPreset(opt.preset);
  const edit::EditState state = edit::resolve(edits);
  const bool withEdit = !edits.empty();
  for (const std::string& s : opt.scans)
    if (!std::filesystem::is_directory(s)) throw FileError(s, "is not a scan folder");

  std::vector<ScanFigures> figures;
  for (const std::string& s : opt.scans) figures.push_back(measureScan(s, preset, state, withEdit));

  std::vector<std::vector<measure::Measurement>> tables;
  for (const ScanFigures& f : figures) tables.push_back(f.before);
  const std::vector<measure::Measurement> spread = measure::measurementSpread(tables);

  json rows = json::array();
  json byName = json::object();  // name -> SD (null when not valid in 2 scans): the rows at a glance
  for (std::size_t i = 0; i < spread.size(); ++i) {
    const measure::Measurement& m = spread[i];
    byName[m.name] = numberOrNull(m.valid ? m.uncertainty : kNaN);
    json values = json::array();
    for (const ScanFigures& f : figures) values.push_back(f.before[i].valid ? json(f.before[i].value) : json(nullptr));
    json row = {{"name", m.name},
                {"unit", m.unit},
                {"mean", numberOrNull(m.valid ? m.value : kNaN)},
                {"uncertainty", numberOrNull(m.valid ? m.uncertainty : kNaN)},
                {"valid", m.valid},
                {"reason", m.reason},
                {"values", values}};
    if (withEdit) {
      std::vector<double> deltas;
      for (const ScanFigures& f : figures)
        deltas.push_back(f.before[i].valid && f.after[i].valid ? f.after[i].value - f.before[i].value : kNaN);
      const Spread d = spreadOf(deltas);
      row["delta_mean"] = numberOrNull(d.mean);
      row["delta_uncertainty"] = numberOrNull(d.sd);
    }
    rows.push_back(row);
  }
  json regionsJson = json::array();
  if (withEdit) {
    auto column = [&](double measure::RegionFigures::*field) {
      std::vector<double> v;
      for (const ScanFigures& f : figures) v.push_back(f.region.*field);
      return spreadJson(v);
    };
    std::vector<double> counts;
    for (const ScanFigures& f : figures) counts.push_back(f.region.vertexCount);
    regionsJson.push_back({{"name", "edited"},
                           {"vertices", spreadJson(counts)},
                           {"area_change_cm2", column(&measure::RegionFigures::areaChangeCm2)},
                           {"volume_ml", column(&measure::RegionFigures::volumeMl)},
                           {"max_displacement_mm", column(&measure::RegionFigures::maxDisplacementMm)},
                           {"mean_displacement_mm", column(&measure::RegionFigures::meanDisplacementMm)},
                           {"mean_normal_displacement_mm", column(&measure::RegionFigures::meanNormalDisplacementMm)}});
  }
  // The largest SD per unit: the repeatability the issue bounds (distances ≤ 0.2 mm, region volume ≤ 0.05 ml).
  double maxMm = 0, maxDeg = 0;
  std::string maxMmName, maxDegName;
  for (const measure::Measurement& m : spread) {
    if (!m.valid) continue;
    if (m.unit == "mm" && m.uncertainty > maxMm) maxMm = m.uncertainty, maxMmName = m.name;
    if (m.unit == "deg" && m.uncertainty > maxDeg) maxDeg = m.uncertainty, maxDegName = m.name;
  }
  json scansJson = json::array();
  for (const std::string& s : opt.scans) scansJson.push_back(std::filesystem::absolute(s).lexically_normal().string());
  const json doc = {
      {"format", "facebooth-measurement-spread"},
      {"version", 1},
      {"definition", "1 SD (n - 1) of each measurement over repeated scans of one face; with an edit, of the region "
                     "figures and of each row's change under that edit list"},
      {"scans", scansJson},
      {"preset", preset.name},
      {"edits", json::parse(edit::formatEdits(edits, preset.name))["edits"]},
      {"max_sd", {{"mm", maxMm}, {"mm_name", maxMmName}, {"deg", maxDeg}, {"deg_name", maxDegName}}},
      {"sd_by_name", byName},
      {"measurements", rows},
      {"regions", regionsJson}};
  io::writeFileAtomically(opt.out, doc.dump(2) + "\n");

  if (opt.json) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  std::printf("measurement spread of %zu scans written to %s\n", opt.scans.size(), opt.out.c_str());
  std::printf("%-30s %-6s %10s %8s\n", "measurement", "unit", "mean", "SD");
  for (const measure::Measurement& m : spread) {
    const int d = unitDecimals(m.unit) + 1;
    std::printf("%-30s %-6s %10s %8s", m.name.c_str(), m.unit.c_str(), formatValue(m.valid ? m.value : kNaN, d).c_str(),
                formatValue(m.valid ? m.uncertainty : kNaN, d + 1).c_str());
    if (!m.valid) std::printf("  (%s)", m.reason.c_str());
    std::printf("\n");
  }
  std::printf("largest SD: %.3f mm (%s), %.3f deg (%s)\n", maxMm, maxMmName.c_str(), maxDeg, maxDegName.c_str());
  if (withEdit) {
    const json& r = regionsJson[0];
    std::printf("edited region: volume %+.4f ml (SD %.4f), area change %+.4f cm^2 (SD %.4f), max displacement %.3f mm "
                "(SD %.3f)\n",
                r["volume_ml"]["mean"].get<double>(), r["volume_ml"]["sd"].get<double>(),
                r["area_change_cm2"]["mean"].get<double>(), r["area_change_cm2"]["sd"].get<double>(),
                r["max_displacement_mm"]["mean"].get<double>(), r["max_displacement_mm"]["sd"].get<double>());
  }
  return 0;
}

}  // namespace

void addMeasureSpreadCommand(CLI::App& app, const GlobalOptions& /*global*/, Command* run) {
  auto opt = std::make_shared<SpreadCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "measure-spread",
      "The repeatability of the measurements over repeated scans of one face (1 SD per row; with --set, also of an "
      "edit's region figures) -> the measurement-spread JSON that `measure` and `report` show as +/-");
  cmd->add_option("scans", opt->scans, "Two or more scan folders of the same face (landmarks.json in each)")
      ->required();
  cmd->add_option("--out", opt->out, "The spread file to write (e.g. SCAN_DIR/measurement_spread.json)")->required();
  cmd->add_option("--set", opt->set, "An edit applied to every scan: CONTROL.SLIDER=VALUE (repeatable)");
  cmd->add_option("--edits", opt->edits, "An edits.json applied to every scan (before the --set values)");
  cmd->add_option("--preset", opt->preset, "Region preset JSON (default: the built-in one)");
  cmd->add_flag("--force", opt->force, "Replace an existing --out file");
  cmd->add_flag("--json", opt->json, "Print the spread file on stdout as well");
  cmd->callback([run, opt] { *run = [opt] { return runSpread(*opt); }; });
}

}  // namespace facebooth::cli
