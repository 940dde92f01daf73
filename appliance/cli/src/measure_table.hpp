// The measurement table of a scan and of its edit (what `facebooth measure` prints and `facebooth report` draws):
// measureFace before and after (the landmarks moved by the edit), the region figures over the moved vertices, the
// per-vertex normal displacement for the heat map, and the uncertainties from a measurement-spread file.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/measure/anthropometry.hpp"
#include "facebooth/measure/region_figures.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace facebooth::cli {

struct MeasureInputs {
  std::filesystem::path scan;    // SCAN_DIR (mesh.ply, landmarks.json, ...)
  std::filesystem::path edited;  // OUT_DIR of `facebooth edit` ("" = the scan alone)
  std::filesystem::path spread;  // measurement-spread JSON ("" = SCAN_DIR/measurement_spread.json when present)
  std::filesystem::path preset;  // the region preset the edit used ("" = the built-in one), for the per-control figures
};

// One edit control's region figures: regionFigures over that control's region on this scan (its cores + transition,
// as the editor selects them for the edit's slider values).
struct ControlFigures {
  std::string control;
  measure::RegionFigures figures;
};

struct MeasureResult {
  std::filesystem::path scanDir, editedDir;
  Mesh original;                       // the scan's mesh (texture included)
  Mesh edited;                         // the original with OUT_DIR/mesh.ply's vertices (== original without --edited)
  landmarks::LandmarkSet set;          // the scan's landmarks
  landmarks::LandmarkSet movedSet;     // moved by the edit (moveLandmarks); == set without --edited
  bool hasEdit = false;
  std::vector<measure::Measurement> before, after;  // anthropometryTable() order; after empty without --edited
  std::vector<double> uncertainty;     // per row, 1 SD in the row's unit: sqrt(repeatability² + landmark²); NaN where
                                       // the spread file has no repeatability for the row
  std::vector<double> repeatability;   // per row, the spread file's SD (the booth's repeat scans of a face); NaN if none
  std::vector<double> landmarkUncertainty;  // per row, measure::Measurement::landmarkUncertainty of this scan (before)
  std::string uncertaintySource;       // the spread file used, "" when none
  std::vector<double> deltaUncertainty;  // per row, 1 SD of the change under this edit; NaN unless the spread file
                                         // was measured under this edit list
  std::map<std::string, double> regionUncertainty;  // region figure key (volume_ml, area_change_cm2, ...) -> 1 SD,
                                                    // for this edit list only; empty otherwise
  std::string editUncertaintyNote;     // why the change's/region's +/- is unknown with a spread file, "" otherwise
  std::vector<int> movedVertices;      // vertices whose position differs (the edited region)
  measure::RegionFigures region;       // over movedVertices (all zero without --edited)
  std::vector<ControlFigures> perControl;  // each active control of OUT_DIR/edits.json (table order); empty without
  std::string perControlNote;          // why perControl is empty with an edit ("" otherwise)
  Eigen::VectorXd normalDisplacement;  // per vertex, mm (+ outward); zeros without --edited
  nlohmann::json edits = nlohmann::json::array();  // OUT_DIR/edits.json's "edits" (control, slider, unit, value)
};

// Reads and measures. \throw FileError for a missing/malformed folder or file (mesh.ply, landmarks.json, the spread
// file), InvalidInputError when OUT_DIR/mesh.ply has not the scan's topology (vertex count and triangles).
MeasureResult computeMeasurements(const MeasureInputs& inputs);

// The JSON of `facebooth measure --json`: {"format", "version", "scan", "edited", "uncertainty_source",
// "edit_uncertainty_note", "measurements": [{name, unit, before, after, delta, uncertainty, repeatability_uncertainty,
// landmark_uncertainty, delta_uncertainty, valid, reason, definition, reference}], "regions": [{name, vertices, faces, area_before_cm2, area_after_cm2,
// area_change_cm2, volume_ml, max_displacement_mm, mean_displacement_mm, mean_normal_displacement_mm,
// uncertainty: {figure: SD}}, then one object of the same keys per active control, "name" the control]},
// "per_control_note"; NaN/unknown values are null.
nlohmann::json measurementsJson(const MeasureResult& result);

// The scan's landmarks, which must have a face frame (the measurements are defined in it). \throw FileError when
// landmarks.json is missing, InvalidInputError when it has no face frame.
const landmarks::LandmarkSet& faceLandmarks(const reconstruct::ScanFolder& scan);
// The vertices whose position differs bit for bit between the original and editedV (the edited region), ascending.
std::vector<int> movedVertices(const Mesh& original, const MatX3d& editedV);
// A JSON number, or null for NaN/infinity.
nlohmann::json numberOrNull(double v);

// A number for a table cell: fixed with `decimals`, "-" for NaN.
std::string formatValue(double v, int decimals);
// Decimals for a row's unit (mm/deg: 2, ratio: 3).
int unitDecimals(const std::string& unit);

}  // namespace facebooth::cli
