// The reconstruction pipeline: a capture set -> per camera decode and triangulation -> registration (ICP) ->
// fused surface -> texture atlas, with a report of every stage and of what was wrong with the capture.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/core/progress.hpp"
#include "facebooth/fusion/registration.hpp"
#include "facebooth/fusion/surface.hpp"
#include "facebooth/reconstruct/landmark_stage.hpp"
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/structured_light/triangulate.hpp"
#include "facebooth/texture/texture_atlas.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace facebooth::reconstruct {

struct ReconstructParams {
  // The decoder's thresholds for face scans: a pixel is kept when its decoded column's standard deviation from the
  // noise measured on the capture is ≤ 1 projector px (≈ 0.3 mm at the seat), instead of a fixed 8-grey-level
  // modulation floor; the fixed floors only reject what is noise whatever the noise level (structured_light README).
  sl::DecodeParams decode = [] {
    sl::DecodeParams p;
    p.maxPhaseNoisePx = 1.0;
    p.minModulation = 3.0;
    p.minContrast = 5.0;
    p.averageLowSignal = true;  // a pixel too noisy alone is decoded from its 3×3 neighbourhood (0.65 mm)
    p.fitClippedPhase = true;   // the brightest skin, clipped at some phase steps, is read from the others
    return p;
  }();
  sl::TriangulateParams triangulate;
  // The working volume: points farther than workingRadiusMm from workingCentreMm (rig frame) are background
  // (the wall behind the seat, the booth's frame) and dropped before fusion. The defaults fit the booth's seat
  // (the nose tip at about 500 mm in front of the centre camera; a head reaches ~250 mm behind it).
  Eigen::Vector3d workingCentreMm{0.0, 0.0, 560.0};
  double workingRadiusMm = 280.0;
  bool refineRegistration = true;  // point-to-plane ICP of the side views onto the centre view
  fusion::IcpParams icp;
  // When the fine ICP does not converge or leaves a large residual (a camera knocked by millimetres), a coarse pass
  // with pairs up to this far apart (mm) runs first and the fine pass follows from its result.
  double coarseIcpCorrespondenceMm = 15.0;
  fusion::SurfaceParams surface;
  bool buildTexture = true;
  texture::AtlasParams texture;
  // Quality thresholds, as fractions of the lit pixels in the image box of the camera's kept points: beyond them
  // the report carries a warning (the scan is still produced) ...
  double maxSaturatedFraction = 0.02;  // saturated pixels / lit pixels of a camera
  // Low-modulation pixels / lit pixels: a still, well-exposed head gives 10-34 % (hair, eyebrows, eyes, the dim wall
  // at the silhouette all lie inside the box, and with the face scans' 5-grey-level contrast floor their dimmest
  // pixels count as lit: Lee's centre view 33.7 %); defocus, noise or dark skin raise it.
  double maxLowModulationFraction = 0.45;
  double maxInconsistentFraction = 0.03;  // phase/code disagreements / lit pixels: a moving head or defocus
  double maxIcpCorrectionMm = 1.0;        // a larger ICP correction: the calibration does not fit, or motion
  double maxIcpCorrectionDeg = 0.5;
  double maxIcpResidualMm = 0.35;  // RMS point-to-plane residual after ICP (noise alone gives ~0.05)
  // Head motion (sl::estimateMotion on each camera's kept-point pixels: the first white frame against the repeated
  // one at the end and white + black against every Gray pair's sum): a "motion" warning when the largest image
  // shift of the subject, in mm at its depth (shift px · depth / fx), exceeds maxMotionMm and motionSigmas of its
  // standard error. Simulated (structured_light README): still heads 0.003-0.009 mm, the default motion 0.12-0.41 mm.
  double maxMotionMm = 0.05;
  double motionSigmas = 5.0;
  // ... and below these it is an error (nothing to reconstruct).
  std::size_t minPointsPerScan = 20000;  // points in the working volume over all cameras
};

// One camera's part of the report.
struct ViewReport {
  std::string name;
  std::array<int, sl::kPixelStatusCount> statusCounts{};  // pixels per decode status (sl::PixelStatus order)
  int litPixels = 0;                                      // pixels the projector reaches (not Shadow)
  // The same counts inside the image box of the points kept (the face, not the wall or the hair around it): the
  // quality warnings are judged on these.
  std::array<int, sl::kPixelStatusCount> subjectCounts{};
  int subjectLitPixels = 0;
  double medianModulation = 0;  // of the valid pixels, grey levels of the frames
  int averagedPixels = 0;       // valid pixels decoded from their 3×3 neighbourhood (dark skin)
  int clippedFitPixels = 0;     // valid pixels decoded from their unclipped phase samples (bright skin)
  std::size_t points = 0;       // triangulated points in the working volume
  std::size_t background = 0;   // triangulated points outside it (dropped)
  bool registered = false;      // ICP ran for this view (the centre view is the reference)
  fusion::IcpResult icp;        // identity for the reference view
};

// A finding about the capture: code = "saturated", "low-modulation", "inconsistent-code" (motion or defocus),
// "motion" (the head moved during the patterns; the message gives the shift in px and mm, the camera and the
// frame), "icp-correction" (calibration or motion), "icp-residual", "camera-without-points", "texture-gaps",
// "icp-not-converged".
struct QualityWarning {
  std::string code;
  std::string camera;  // "" when it concerns the whole scan
  std::string message;
};

struct ReconstructReport {
  std::string source;                    // the capture set's source
  std::vector<ViewReport> views;         // in the rig's camera order
  std::vector<QualityWarning> warnings;  // empty = nothing noticed
  fusion::SurfaceReport surface;
  texture::AtlasReport texture;
  std::size_t vertices = 0, faces = 0;
  double areaMm2 = 0;   // surface area of the mesh
  double coverage = 0;  // fraction of the mesh area seen by at least one camera's texture
  // Wall time per stage (ms): decode, triangulate, register, surface, texture, total (this process; loading the
  // capture and writing the scan are the caller's and not included).
  double decodeMs = 0, triangulateMs = 0, registerMs = 0, surfaceMs = 0, textureMs = 0, totalMs = 0;
  double landmarksMs = 0;  // the landmark stage (0 without a detector)
  double precomputeMs = 0;  // ray tables of the calibration (once per rig; 0 when reused)
  bool lowQuality() const { return !warnings.empty(); }
};

// One camera's white-light frame, kept with the scan: landmark detection works on it, and a technician can see what
// each camera saw.
struct ScanView {
  std::string name;  // the rig camera's name
  cv::Mat image;     // CV_8UC3 RGB, or CV_8UC1 from a mono sensor; the rig camera's size
};

struct Scan {
  Mesh mesh;                    // mm, rig frame, CCW from outside, with UVs, texture, vertex colours and normals
  calib::Rig rig;               // the calibration the scan was made with
  std::vector<ScanView> views;  // the white-light frames, in the rig's camera order (cameras without one omitted)
  ReconstructReport report;
  std::optional<landmarks::LandmarkSet> landmarks;  // when the Reconstructor has a landmark detector and found a face
};

// Precompute/solve split: the constructor builds what depends on the calibration only (each camera's table of
// undistorted rays); operator() reconstructs one capture set taken with that rig. Not thread-safe per object
// (one scan at a time); the stages inside run in parallel.
// \throw InvalidInputError for an invalid rig (see calib::validate).
class Reconstructor {
 public:
  explicit Reconstructor(calib::Rig rig, ReconstructParams params = {});
  // \throw InvalidInputError when the capture does not fit the rig (camera names, frame or pattern sizes), when
  // a camera's frames are missing or malformed, or when no surface is found in the working volume (projector
  // dark, no face in view) — naming what was wrong; SolverError if a stage fails numerically.
  Scan operator()(const capture::CaptureSet& set, const ProgressFn& progress = {}) const;
  const calib::Rig& rig() const { return rig_; }
  // Adds the landmark stage (locateLandmarks, landmark_stage.hpp) after the texture: Scan::landmarks is then set,
  // or, when no usable face is found, left empty with the warning "no-landmarks" naming why (the scan itself is
  // still complete). nullptr removes the stage. The detector must outlive the Reconstructor's use of it.
  void setLandmarkDetector(std::shared_ptr<const landmarks::FaceDetector2D> detector,
                           LandmarkStageParams params = {});
  double precomputeMs() const { return precomputeMs_; }

 private:
  calib::Rig rig_;
  ReconstructParams params_;
  std::vector<std::unique_ptr<sl::Triangulator>> triangulators_;  // per rig camera
  double precomputeMs_ = 0;
  std::shared_ptr<const landmarks::FaceDetector2D> detector_;
  LandmarkStageParams landmarkParams_;
};

// One-shot: Reconstructor(set.rig, params)(set).
Scan reconstruct(const capture::CaptureSet& set, const ReconstructParams& params = {}, const ProgressFn& progress = {});

// The report as JSON (report.json): stage times, per view decode statistics, points, ICP correction, counts,
// coverage, warnings (see README.md for the schema).
nlohmann::json toJson(const ReconstructReport& report);

// Writes SCAN_DIR = { mesh.ply (binary PLY, mm, rig frame, per-vertex colour, normal and UV), texture.png,
// report.json, rig.json (the calibration with the registration's corrections), views/<camera>.png (the white-light
// frames), landmarks.json (when the scan has landmarks) } ATOMICALLY: into a staging folder beside
// `dir`, renamed into place only when complete. An existing non-empty `dir` is replaced only with `overwrite`.
// \throw FileError.
void writeScan(const Scan& scan, const std::filesystem::path& dir, bool overwrite);

// A scan folder read back (what the later steps — landmarks, editing, measurement — start from).
struct ScanFolder {
  std::filesystem::path dir;
  Mesh mesh;                    // mesh.ply with its texture
  calib::Rig rig;               // rig.json
  std::vector<ScanView> views;  // views/<camera>.png for each rig camera that has one
  nlohmann::json report;        // report.json as written
  std::optional<landmarks::LandmarkSet> landmarks;  // landmarks.json when present
};

// Reads SCAN_DIR. \throw FileError naming the folder and the missing or malformed file (mesh.ply, rig.json,
// report.json are required; a view whose size does not match its rig camera is malformed).
ScanFolder readScanFolder(const std::filesystem::path& dir);

}  // namespace facebooth::reconstruct
