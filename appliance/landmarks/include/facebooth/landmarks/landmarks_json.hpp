// landmarks.json: a scan's landmarks and face frame on disk (written by `facebooth reconstruct` and
// `facebooth landmarks SCAN_DIR`, read by the editing and measurement code).
#pragma once

#include "facebooth/landmarks/landmark_set.hpp"

#include <filesystem>
#include <string>
#include <string_view>

namespace facebooth::landmarks {

// Schema (format "facebooth-landmarks", version 1; every length in mm):
// {
//   "format": "facebooth-landmarks", "version": 1, "units": "mm",
//   "rig_frame": "<calib::kRigFrameName>",
//   "face_frame": {                                    // null when the set has no frame (hasFrame false)
//     "definition": "<one line: origin and axes, see fitFaceFrame>",
//     "rig_to_face": {"R": [9 row-major], "t": [3]},     // face = R·rig + t
//     "face_to_rig": {"R": [9 row-major], "t": [3]}      // rig = Rᵀ·face - Rᵀ·t (the inverse, for convenience)
//   },
//   "points": [                                        // all kPointCount entries in index order
//     {"index": 0..75, "id": paper id 0..73, "name": "nasion", "side": "right"|"left"|null (bilateral extras),
//      "source": "detected"|"estimated"|"manual"|"missing", "confidence": 0..1,
//      "xyz_mm": [x,y,z] rig frame | null when missing, "face_xyz_mm": [x,y,z] face frame | null (missing / no
//      frame), "views": ["centre", ...], "flags": ["silhouette", ...]}
//   ],
//   "warnings": [{"code": "eyes-closed", "message": "..."}]
// }
// Reading checks format, version, units, every key, type and range, that index/id/name/side agree with the point
// table, that each index occurs once and all are present, that R is a rotation and face_to_rig its inverse, and
// that face_xyz_mm agrees with xyz_mm through the frame (0.01 mm).
std::string formatLandmarks(const LandmarkSet& set);  // pretty JSON text (full precision)
// \throw FileError(sourceName, "<json path>: <problem>"), e.g. "landmarks.json: points[27].name: \"nasio\" is not
// the name of index 27 (nasion)".
LandmarkSet parseLandmarks(std::string_view jsonText, const std::filesystem::path& sourceName);

// Writes atomically (a temporary beside the file, then rename). \throw FileError.
void writeLandmarks(const LandmarkSet& set, const std::filesystem::path& file);
// \throw FileError (cannot open, malformed: as parseLandmarks).
LandmarkSet readLandmarks(const std::filesystem::path& file);

std::string_view sourceName(Source source);  // "detected", "estimated", "manual", "missing"

}  // namespace facebooth::landmarks
