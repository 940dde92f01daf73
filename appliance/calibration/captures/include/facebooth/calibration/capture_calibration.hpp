// The rig from folders of chessboard captures: each folder one board pose under the projector's
// patterns (a facebooth capture set, or the real shared procam layout), calibrated per camera and
// assembled into the booth's rig.
#pragma once

#include "facebooth/calibration/chessboard.hpp"
#include "facebooth/calibration/procam_calibration.hpp"
#include "facebooth/calibration/rig.hpp"
#include "facebooth/calibration/rig_refinement.hpp"
#include "facebooth/core/progress.hpp"
#include "facebooth/structured_light/decode.hpp"

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace facebooth::calib {

// The kinds of capture folder calibrateFromCaptures reads (see detectCaptureLayout).
enum class CaptureLayout {
  CaptureSet,  // a facebooth capture set: manifest.json (+ rig.json, cameras/<name>/...), 1..3 cameras
  GrayCodeFolder,  // the real shared layout: graycode_00.png .. graycode_NN.png (OpenCV GrayCodePattern order:
                   // column and row Gray code with inverses, then white, black) and, beside the folder, a
                   // graycode_pattern/ folder with the projected pattern_NN.png (gives the projector size)
};

// Recognises a folder by its files: manifest.json -> CaptureSet; else graycode_00.png in it and
// ../graycode_pattern/pattern_00.png beside it -> GrayCodeFolder.
// \throw FileError(dir, ...) when it is neither (or not a folder).
CaptureLayout detectCaptureLayout(const std::filesystem::path& dir);

// The capture folders named by paths: a capture folder stays; a folder that is not one but holds
// capture folders (the output of `simulate-calibration`, or procam_calibration_chessboard/) stands
// for them, in name order. Anything else is kept, for detectCaptureLayout to reject by name.
std::vector<std::filesystem::path> expandCaptureFolders(std::span<const std::filesystem::path> paths);

// The board's inner corners in a frame: detectBoardCorners' sector-based detector, and when it
// fails the classic detector + cornerSubPix (the sector-based one, with its accuracy flags, misses
// boards of large squares seen obliquely that the classic one finds: 10 of the simulator's 15
// camera views of its first 5 calibration poses). std::nullopt when neither finds the whole board.
std::optional<std::vector<cv::Point2f>> findBoardCorners(const cv::Mat& image, const BoardSpec& board);

struct CalibrateOptions {
  // The board; used when a capture's metadata does not name one ("calibration_board":
  // {"inner_corners": [cols, rows], "square_mm": s}, as `simulate-calibration` writes). When both
  // exist they must agree. Neither -> InvalidInputError.
  std::optional<BoardSpec> board;
  ProcamParams procam;  // per-camera calibration parameters (k3 fixed by default)
  // The corners found in the texture (or white) frame are refined on the mean of the capture's evenly lit frames
  // (sl::evenlyLitMean: white, Gray pairs, complete phase sets) with a window scaled to the squares
  // (refineBoardCorners). On the simulated booth: corner error 0.065 -> 0.040 px, projector corners 0.053 -> 0.035
  // px against the truth; on the real captures camera RMS 0.315 -> 0.312 px. false: the detector's corners as found.
  bool refineCornersOnEvenLight = true;
  CornerRefineParams cornerRefine;
  // After the per-camera calibrations and their assembly: one bundle adjustment of every device and board pose
  // (refineRig). On the simulated booth, with the corners refined on the evenly lit mean, it places the side cameras
  // closer to the truth than the pairwise rig in three of four sets measured (max |Δt| 7 poses 0.14 vs 0.22 mm; 12
  // poses 0.11 vs 0.15, 0.065 vs 0.094, 0.074 vs 0.072 mm; README, "What limits"). false: the
  // pairwise rig (`facebooth calibrate --pairwise`).
  bool jointRefinement = true;
  RigRefinementParams refinement;
  // Decoding of capture sets (their own pattern sets: gray-phase-rows, graycode).
  sl::DecodeParams decode;
  // Decoding of GrayCodeFolder captures: the source tool's thresholds (black_thr 40, white_thr 5).
  sl::DecodeParams grayCodeFolderDecode = [] {
    sl::DecodeParams p;
    p.minContrast = 40.0;
    p.minBitContrast = 5.0;
    return p;
  }();
  ProgressFn progress;  // stages "read", "decode", "calibrate <camera>"; may be empty
};

// One camera's part of the result.
struct CameraCalibrationResult {
  std::string camera;                        // the capture's camera name ("left", "centre", "camera", ...)
  ProcamCalibration calibration;             // camera + projector, x_proj = R·x_cam + t (mm)
  std::vector<std::filesystem::path> views;  // the capture folders whose board this camera saw, in the order
                                             // of calibration's views (stereoViews index into this)
  std::vector<std::filesystem::path> missed;  // folders where this camera did not find the whole board
  std::vector<double> decodedFraction;        // per view: fraction of camera pixels decoded (0..1)
};

struct CaptureCalibration {
  Rig rig;  // pairwiseRig, or its joint refinement with CalibrateOptions::jointRefinement
  Rig pairwiseRig;  // 3 cameras: assembleRig (rig frame = centre camera); 1 camera: that camera's frame
  // Every observation of the board, pose = index into the capture folders: each camera's corners (all of them) and
  // the projector's corners decoded through each camera (of the views its calibration used).
  std::vector<BoardObservation> observations;
  std::optional<RigRefinement> joint;  // the joint refinement's result (residuals before/after per device)
  BoardSpec board;
  cv::Size projectorSize;
  std::vector<CameraCalibrationResult> cameras;  // in the rig's camera order
};

// Calibrates the rig from chessboard capture folders (one board pose each; ≥ 3 per camera). Every
// folder must have the same cameras (names, sizes) and projector size. Per folder and camera:
// corners in the texture frame (or the white frame), the structured-light frames decoded to
// projector (col, row) -> calibrateProcam per camera; three cameras -> assembleRig, one camera ->
// a single-camera rig (its frame is the rig frame); then, with options.jointRefinement, refineRig over every observation of every
// device in every pose, which makes the side cameras' poses consistent with the centre camera's through the shared
// board poses instead of through the projector alone. A folder in which no camera finds the board is
// an error (a wrong folder, not a bad pose); a camera that misses the board in some folders
// calibrates from the others.
// \throw FileError (unreadable/unknown folder), InvalidInputError (no board spec, mismatched
// cameras or sizes, 2 cameras, fewer than 3 views), SolverError.
CaptureCalibration calibrateFromCaptures(std::span<const std::filesystem::path> dirs, const CalibrateOptions& options);

// Differences of a calibrated rig from the true one (the simulator's), per device.
struct DeviceError {
  std::string device;
  double fxPercent = 0.0, fyPercent = 0.0;  // |f - f_true| / f_true · 100
  double cxPx = 0.0, cyPx = 0.0;            // |c - c_true| (px)
  double translationMm = 0.0;               // |t - t_true| (rig -> device, mm)
  double rotationDeg = 0.0;                 // angle of R·R_trueᵀ (degrees)
};

// Per device (projector first, then the cameras by index). \throw InvalidInputError if the rigs
// have different camera counts or sizes.
std::vector<DeviceError> rigErrors(const Rig& estimated, const Rig& truth);

}  // namespace facebooth::calib
