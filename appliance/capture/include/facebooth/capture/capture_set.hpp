// The capture set: what one scan produces (every camera's frame per projected pattern, the texture frames,
// the rig calibration, the pattern set) and its folder on disk.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace facebooth::capture {

// One camera's part of a scan.
struct CameraFrames {
  std::string name;             // "left", "centre", "right" (= the rig's camera name)
  std::vector<cv::Mat> frames;  // one per pattern, in pattern order: CV_8UC1 (8-bit) or CV_16UC1 (10-bit data)
  cv::Mat texture;              // the white-light texture frame: CV_8UC3 RGB, or CV_8UC1 from a mono sensor
};

struct CaptureSet {
  std::string source;             // "simulated booth" or the booth's serial
  calib::Rig rig;                 // calibration used (the simulator's TRUE values for simulated scans)
  sl::PatternSet patterns;        // what was projected, frame by frame
  std::vector<CameraFrames> cameras;  // in the rig's camera order
  nlohmann::json metadata = nlohmann::json::object();  // sequencer report, scan timing, simulator parameters, ...
};

// Folder layout (all paths relative, recorded in manifest.json):
//   manifest.json                      format "facebooth-capture" version 1: source, patterns (set name,
//                                      parameters, per frame name/kind/axis/bit/step/file), cameras (name,
//                                      frame files, texture file, bit depth), metadata
//   rig.json                           the rig (calibration/rig.hpp schema)
//   patterns/NN_<name>.png             the projector images
//   cameras/<camera>/NN_<name>.png     one frame per pattern
//   cameras/<camera>/texture.png       the texture frame
// Checks the set (one frame per pattern per camera, equal sizes, cameras named as in the rig).
// \throw InvalidInputError naming the camera/frame at fault.
void validate(const CaptureSet& set);

// Writes the set to `dir` ATOMICALLY: everything goes to a staging folder beside `dir`; `extra` (may be empty)
// can add files to the staging folder (e.g. the simulator's truth/); only then is the folder renamed into
// place. A failure leaves no partial `dir` and an existing `dir` untouched. An existing non-empty `dir` is
// replaced only with `overwrite` (else FileError "exists").
// \throw FileError / InvalidInputError.
void writeCaptureSet(const CaptureSet& set, const std::filesystem::path& dir, bool overwrite,
                     const std::function<void(const std::filesystem::path& staging)>& extra = {});

// Reads a capture folder written by writeCaptureSet (or by a real booth in the same layout).
// \throw FileError naming the file and the problem (missing manifest, missing frame, size mismatch).
CaptureSet readCaptureSet(const std::filesystem::path& dir);

}  // namespace facebooth::capture
