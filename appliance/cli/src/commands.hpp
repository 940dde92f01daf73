// The facebooth command line: one function per subcommand, registered on a CLI11 app.
#pragma once

#include "facebooth/core/progress.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/simulator/placement.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::cli {

// Global flags every subcommand honours.
struct GlobalOptions {
  bool quiet = false;    // no progress, warnings only
  bool verbose = false;  // debug logging
};

// A subcommand's body; it throws on error (caught by main, which prints the message and exits non-zero).
using Command = std::function<int()>;

// Adds `simulate` and `demo` to `app`; *run is set to the parsed subcommand's body.
void addSimulateCommands(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `cameras`, `schedule` and `lights-off` (the booth technician's hardware checks).
void addHardwareCommands(CLI::App& app, Command* run);

// Adds `calibrate` (and `simulate-calibration`): the rig from chessboard capture folders.
void addCalibrateCommands(CLI::App& app, const GlobalOptions& global, Command* run);

// What `facebooth reconstruct` was asked for.
struct ReconstructOptions {
  std::string capture;  // capture folder
  std::string out;      // scan folder to write
  std::string rig;      // another calibration than the capture's own rig.json ("" = the capture's)
  bool json = false;    // the report on stdout instead of the summary
  bool force = false;   // replace an existing non-empty scan folder
  bool noTexture = false;
  bool noLandmarks = false;  // skip the landmark stage (no landmarks.json)
  std::size_t vertices = 0;  // target vertex count (0 = the default)
};

// Reconstructs opt.capture into opt.out (the body of `reconstruct`, also run by `demo`). Throws on error.
int reconstructCapture(const ReconstructOptions& opt, const GlobalOptions& global);

// Adds `reconstruct`: a capture folder -> the textured scan (mesh.ply, texture.png, report.json).
void addReconstructCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `landmarks`: (re)computes SCAN_DIR/landmarks.json, takes manual corrections, draws the landmark picture.
void addLandmarksCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `regions`: the paper's deformation/transition regions of a scan as a coloured PLY, renders and counts.
void addRegionsCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// What `facebooth edit` was asked for.
struct EditOptions {
  std::string scan;
  std::vector<std::string> set;  // CONTROL.SLIDER=VALUE
  std::string edits;             // an edits.json to start from
  std::string preset;
  std::string out;
  bool force = false;
  bool json = false;
  bool noPictures = false;
};
// The body of `edit` (also run by `demo`): OUT/mesh.ply, edits.json, report.json, before_after.png; a summary on
// stdout. Throws on error, nothing written.
int runEdit(const EditOptions& opt);

// What `facebooth report` was asked for.
struct ReportOptions {
  std::string scan, edited, out, png, patient, session, spread, preset;
  std::string table;  // also write the measurement table it draws here (`measure --json`'s JSON; "" = not)
};
// The body of `report` (also run by `demo`): the PDF at opt.out and, with opt.png, its pages as PNG, with
// opt.table the table as JSON. Throws on error, nothing written.
int runReport(const ReportOptions& opt, const GlobalOptions& global);

// Adds `edit` (the region sliders on a scan folder -> the edited mesh, edits.json, before/after pictures) and
// `controls` (every control and slider with unit, range and default).
void addEditCommands(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `compare`: surface distances between a scan and a reference mesh.
void addCompareCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `measure`: the anthropometry table of a scan, before/after an edit, and the edit's region figures.
void addMeasureCommand(CLI::App& app, const GlobalOptions& global, Command* run);
// Adds `measure-spread`: the repeatability of the table (and of an edit's region figures) over repeated scans.
void addMeasureSpreadCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// Adds `report`: the consultation report of an edit as a 2-page A4 PDF (cairo), optionally PNG pages.
void addReportCommand(CLI::App& app, const GlobalOptions& global, Command* run);

// Progress on stderr ("  <stage>: 40 %", each stage at most once per 10 %); empty when quiet.
ProgressFn stderrProgress(bool quiet);

// A mesh input's scale option (`flag` names it in the error): "auto", mm, cm, m, inch, or a number of mm per file
// unit, into ro.units / ro.mmPerUnit. \throw InvalidInputError for anything else.
void applyScale(const std::string& scale, std::string_view flag, io::ReadOptions& ro);

// A face scan read for the simulated booth (simulate, compare --seat), turned y-up while it is read so that the unit
// guess sees the head upright: `up` is --up (sim::parseUpAxis; auto tries +y and +z on texture-less reads, see
// sim::chooseUpAxis), `frontInFile` --front in the file's frame. ro.toYUp is set to the rotation used.
Mesh readUpright(const std::filesystem::path& file, io::ReadOptions& ro, const std::string& up,
                 sim::FrontAxis frontInFile, io::ReadReport* report, sim::UpChoice* choice);

// The folder of real test data (../shared/data of the source tree, or $FACEBOOTH_DATA).
std::string defaultDataDir();

}  // namespace facebooth::cli
