// landmarks.json: formatting, strict parsing and atomic writing of a LandmarkSet.
#include "facebooth/landmarks/landmarks_json.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/error.hpp"

#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

namespace facebooth::landmarks {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "facebooth-landmarks";
constexpr int kVersion = 1;
constexpr const char* kFaceFrameDefinition =
    "origin = nasion (27) projected onto the mid-sagittal plane; x = that plane's normal, subject's right -> left; "
    "y = up along nasion - subnasale; z = x cross y, out of the face; right-handed, mm; face = R rig + t";

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json mat(const Eigen::Matrix3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}

std::string_view sideName(Side s) { return s == Side::Right ? "right" : s == Side::Left ? "left" : ""; }

bool bilateralExtra(const PointInfo& info) { return info.side != Side::None; }

// Strict accessors: every problem is a FileError naming the JSON path.
class Reader {
 public:
  explicit Reader(std::filesystem::path file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw FileError(file_, where + ": " + problem);
  }
  const json& key(const json& obj, const std::string& where, const char* k) const {
    if (!obj.is_object()) fail(where, "not an object");
    auto it = obj.find(k);
    if (it == obj.end()) fail(where, std::string("missing key \"") + k + "\"");
    return *it;
  }
  std::string str(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "not a string");
    return j.get<std::string>();
  }
  double num(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "not a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "not finite");
    return v;
  }
  int integer(const json& j, const std::string& where) const {
    if (!j.is_number_integer()) fail(where, "not an integer");
    return j.get<int>();
  }
  Eigen::Vector3d vec3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "not an array of 3 numbers");
    return {num(j[0], where + "[0]"), num(j[1], where + "[1]"), num(j[2], where + "[2]")};
  }
  Eigen::Matrix3d mat3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 9) fail(where, "not an array of 9 numbers (row-major 3x3)");
    Eigen::Matrix3d m;
    for (int k = 0; k < 9; ++k)
      m(k / 3, k % 3) = num(j[static_cast<std::size_t>(k)], where + "[" + std::to_string(k) + "]");
    return m;
  }
  std::vector<std::string> strings(const json& j, const std::string& where) const {
    if (!j.is_array()) fail(where, "not an array of strings");
    std::vector<std::string> out;
    for (std::size_t k = 0; k < j.size(); ++k) out.push_back(str(j[k], where + "[" + std::to_string(k) + "]"));
    return out;
  }

 private:
  std::filesystem::path file_;
};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

std::string_view sourceName(Source source) {
  switch (source) {
    case Source::Detected:
      return "detected";
    case Source::Estimated:
      return "estimated";
    case Source::Manual:
      return "manual";
    case Source::Missing:
      break;
  }
  return "missing";
}

std::string formatLandmarks(const LandmarkSet& set) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["units"] = "mm";
  j["rig_frame"] = std::string(calib::kRigFrameName);
  if (set.hasFrame) {
    j["face_frame"] = {
        {"definition", kFaceFrameDefinition},
        {"rig_to_face", {{"R", mat(set.frame.R)}, {"t", vec(set.frame.t)}}},
        {"face_to_rig", {{"R", mat(set.frame.R.transpose())}, {"t", vec(-set.frame.R.transpose() * set.frame.t)}}}};
  } else {
    j["face_frame"] = nullptr;
  }
  json points = json::array();
  for (const PointInfo& info : pointTable()) {
    const Landmark& lm = set[info.index];
    const bool has = lm.source != Source::Missing && lm.rigMm.allFinite();
    json p;
    p["index"] = info.index;
    p["id"] = info.paperId;
    p["name"] = info.name;
    p["side"] = bilateralExtra(info) ? json(sideName(info.side)) : json(nullptr);
    p["source"] = sourceName(has ? lm.source : Source::Missing);
    p["confidence"] = has ? lm.confidence : 0.0;
    p["xyz_mm"] = has ? vec(lm.rigMm) : json(nullptr);
    p["face_xyz_mm"] = has && set.hasFrame ? vec(set.frame.toFace(lm.rigMm)) : json(nullptr);
    p["views"] = lm.views;
    p["flags"] = lm.flags;
    points.push_back(std::move(p));
  }
  j["points"] = std::move(points);
  json warnings = json::array();
  for (const auto& w : set.warnings) warnings.push_back({{"code", w.code}, {"message", w.message}});
  j["warnings"] = std::move(warnings);
  return j.dump(2) + "\n";
}

LandmarkSet parseLandmarks(std::string_view jsonText, const std::filesystem::path& sourceName) {
  const Reader r(sourceName);
  json j;
  try {
    j = json::parse(jsonText.begin(), jsonText.end());
  } catch (const json::parse_error& e) {
    r.fail("(document)", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) r.fail("(document)", "not a JSON object");
  if (r.str(r.key(j, "(document)", "format"), "format") != kFormat) {
    r.fail("format", std::string("not \"") + kFormat + "\"");
  }
  if (const int v = r.integer(r.key(j, "(document)", "version"), "version"); v != kVersion) {
    r.fail("version", std::to_string(v) + " is not supported (expected " + std::to_string(kVersion) + ")");
  }
  if (r.str(r.key(j, "(document)", "units"), "units") != "mm") r.fail("units", "not \"mm\"");
  (void)r.str(r.key(j, "(document)", "rig_frame"), "rig_frame");

  LandmarkSet set;
  const json& ff = r.key(j, "(document)", "face_frame");
  if (!ff.is_null()) {
    const json& rf = r.key(ff, "face_frame", "rig_to_face");
    const Eigen::Matrix3d R = r.mat3(r.key(rf, "face_frame.rig_to_face", "R"), "face_frame.rig_to_face.R");
    const Eigen::Vector3d t = r.vec3(r.key(rf, "face_frame.rig_to_face", "t"), "face_frame.rig_to_face.t");
    const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-6 || R.determinant() < 0) {
      r.fail("face_frame.rig_to_face.R",
             "not a rotation (|RᵀR - I| = " + fmt(orth) + ", det " + fmt(R.determinant()) + ")");
    }
    const json& fr = r.key(ff, "face_frame", "face_to_rig");
    const Eigen::Matrix3d Ri = r.mat3(r.key(fr, "face_frame.face_to_rig", "R"), "face_frame.face_to_rig.R");
    const Eigen::Vector3d ti = r.vec3(r.key(fr, "face_frame.face_to_rig", "t"), "face_frame.face_to_rig.t");
    if ((Ri - R.transpose()).norm() > 1e-6 || (ti + R.transpose() * t).norm() > 1e-6) {
      r.fail("face_frame.face_to_rig", "not the inverse of rig_to_face");
    }
    set.frame.R = R;
    set.frame.t = t;
    set.hasFrame = true;
  }

  const json& points = r.key(j, "(document)", "points");
  if (!points.is_array()) r.fail("points", "not an array");
  if (points.size() != static_cast<std::size_t>(kPointCount)) {
    r.fail("points", std::to_string(points.size()) + " entries, expected " + std::to_string(kPointCount));
  }
  std::array<bool, kPointCount> seen{};
  for (std::size_t k = 0; k < points.size(); ++k) {
    const json& p = points[k];
    const std::string w = "points[" + std::to_string(k) + "]";
    const int index = r.integer(r.key(p, w, "index"), w + ".index");
    if (index < 0 || index >= kPointCount) r.fail(w + ".index", std::to_string(index) + " is outside 0..75");
    if (seen[static_cast<std::size_t>(index)]) r.fail(w + ".index", std::to_string(index) + " occurs twice");
    seen[static_cast<std::size_t>(index)] = true;
    const PointInfo& info = pointInfo(index);
    if (const int id = r.integer(r.key(p, w, "id"), w + ".id"); id != info.paperId) {
      r.fail(w + ".id", std::to_string(id) + " is not the paper id of index " + std::to_string(index) + " (" +
                            std::to_string(info.paperId) + ")");
    }
    if (const std::string name = r.str(r.key(p, w, "name"), w + ".name"); name != info.name) {
      r.fail(w + ".name", "\"" + name + "\" is not the name of index " + std::to_string(index) + " (" +
                              std::string(info.name) + ")");
    }
    const json& side = r.key(p, w, "side");
    if (bilateralExtra(info)) {
      if (r.str(side, w + ".side") != sideName(info.side)) {
        r.fail(w + ".side", "expected \"" + std::string(sideName(info.side)) + "\" for " + std::string(info.name));
      }
    } else if (!side.is_null()) {
      r.fail(w + ".side", "must be null for " + std::string(info.name) + " (its name carries the side)");
    }
    Landmark& lm = set[index];
    const std::string source = r.str(r.key(p, w, "source"), w + ".source");
    if (source == "detected")
      lm.source = Source::Detected;
    else if (source == "estimated")
      lm.source = Source::Estimated;
    else if (source == "manual")
      lm.source = Source::Manual;
    else if (source == "missing")
      lm.source = Source::Missing;
    else
      r.fail(w + ".source", "\"" + source + "\" is not detected, estimated, manual or missing");
    lm.confidence = r.num(r.key(p, w, "confidence"), w + ".confidence");
    if (lm.confidence < 0 || lm.confidence > 1) r.fail(w + ".confidence", fmt(lm.confidence) + " is outside 0..1");
    const json& xyz = r.key(p, w, "xyz_mm");
    const json& fxyz = r.key(p, w, "face_xyz_mm");
    if (lm.source == Source::Missing) {
      if (!xyz.is_null()) r.fail(w + ".xyz_mm", "must be null for a missing point");
      if (!fxyz.is_null()) r.fail(w + ".face_xyz_mm", "must be null for a missing point");
    } else {
      lm.rigMm = r.vec3(xyz, w + ".xyz_mm");
      if (set.hasFrame) {
        const Eigen::Vector3d face = r.vec3(fxyz, w + ".face_xyz_mm");
        const double err = (face - set.frame.toFace(lm.rigMm)).norm();
        if (err > 0.01) {
          r.fail(w + ".face_xyz_mm", "disagrees with xyz_mm through the face frame by " + fmt(err) + " mm");
        }
      } else if (!fxyz.is_null()) {
        r.fail(w + ".face_xyz_mm", "must be null when face_frame is null");
      }
    }
    lm.views = r.strings(r.key(p, w, "views"), w + ".views");
    lm.flags = r.strings(r.key(p, w, "flags"), w + ".flags");
  }

  const json& warnings = r.key(j, "(document)", "warnings");
  if (!warnings.is_array()) r.fail("warnings", "not an array");
  for (std::size_t k = 0; k < warnings.size(); ++k) {
    const std::string w = "warnings[" + std::to_string(k) + "]";
    set.warnings.push_back(
        {r.str(r.key(warnings[k], w, "code"), w + ".code"), r.str(r.key(warnings[k], w, "message"), w + ".message")});
  }
  return set;
}

void writeLandmarks(const LandmarkSet& set, const std::filesystem::path& file) {
  const std::string text = formatLandmarks(set);
  // Atomic replacement (the io module's writeFileAtomically links VTK, which this algorithm target may not reach):
  // a temporary in the same folder, flushed and closed, then renamed over the target.
  const std::filesystem::path dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  if (!std::filesystem::is_directory(dir)) throw FileError(file, "cannot write: the folder does not exist");
  const std::filesystem::path tmp = dir / ("." + file.filename().string() + ".tmp-" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(file, "cannot write: cannot create " + tmp.filename().string());
    out << text;
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw FileError(file, "cannot write (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw FileError(file, "cannot replace: " + ec.message());
  }
}

LandmarkSet readLandmarks(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file, "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseLandmarks(ss.str(), file);
}

}  // namespace facebooth::landmarks
