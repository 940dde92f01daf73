// SimParams: validation and the JSON config file.
#include "facebooth/simulator/sim_params.hpp"

#include "facebooth/core/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace facebooth::sim {
namespace {

using nlohmann::json;

// One list of (key, field) for parsing and formatting, so they cannot drift apart.
template <class P, class F>
void forEachField(P& p, F&& f) {
  f("seed", p.seed);
  f("supersampling", p.supersampling);
  f("fullWellElectrons", p.fullWellElectrons);
  f("autoExposure", p.autoExposure);
  f("autoExposureTarget", p.autoExposureTarget);
  f("patternExposureTarget", p.patternExposureTarget);
  f("exposureElectrons", p.exposureElectrons);
  f("readNoiseFraction", p.readNoiseFraction);
  f("shotNoise", p.shotNoise);
  f("readNoise", p.readNoise);
  f("bitDepth", p.bitDepth);
  f("vignetting", p.vignetting);
  f("pixelPitchMm", p.pixelPitchMm);
  f("cameraBlur", p.cameraBlur);
  f("cameraBlurSigmaPx", p.cameraBlurSigmaPx);
  f("cameraFNumber", p.cameraFNumber);
  f("cameraFocusDistanceMm", p.cameraFocusDistanceMm);
  f("projectorGamma", p.projectorGamma);
  f("projectorBlackLevel", p.projectorBlackLevel);
  f("projectorBlur", p.projectorBlur);
  f("projectorBlurSigmaPx", p.projectorBlurSigmaPx);
  f("projectorFNumber", p.projectorFNumber);
  f("projectorPixelPitchMm", p.projectorPixelPitchMm);
  f("projectorFocusDistanceMm", p.projectorFocusDistanceMm);
  f("ambient", p.ambient);
  f("ledIrradiance", p.ledIrradiance);
  f("ledPositionMm", p.ledPositionMm);
  f("textureExposureElectrons", p.textureExposureElectrons);
  f("defaultAlbedo", p.defaultAlbedo);
  f("seatDistanceMm", p.seatDistanceMm);
  f("backdropDistanceMm", p.backdropDistanceMm);
  f("backdropAlbedo", p.backdropAlbedo);
  f("headMotion", p.headMotion);
  f("motionStepMm", p.motionStepMm);
  f("motionStepDeg", p.motionStepDeg);
}

struct KeyError {
  std::string key;
  std::string problem;
};

void read(const json& v, const char* key, std::uint64_t& out) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
    throw KeyError{key, "expected a non-negative integer"};
  out = v.get<std::uint64_t>();
}
void read(const json& v, const char* key, int& out) {
  if (!v.is_number_integer()) throw KeyError{key, "expected an integer"};
  out = v.get<int>();
}
void read(const json& v, const char* key, double& out) {
  if (!v.is_number()) throw KeyError{key, "expected a number"};
  out = v.get<double>();
}
void read(const json& v, const char* key, bool& out) {
  if (!v.is_boolean()) throw KeyError{key, "expected true or false"};
  out = v.get<bool>();
}
void read(const json& v, const char* key, Eigen::Vector3d& out) {
  if (!v.is_array() || v.size() != 3) throw KeyError{key, "expected an array of 3 numbers"};
  for (int i = 0; i < 3; ++i) {
    if (!v[static_cast<std::size_t>(i)].is_number()) throw KeyError{key, "expected an array of 3 numbers"};
    out(i) = v[static_cast<std::size_t>(i)].get<double>();
  }
}

json toJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
template <class T>
json toJson(const T& v) {
  return json(v);
}

void require(bool ok, const char* field, const std::string& problem) {
  if (!ok) throw InvalidInputError(std::string("SimParams.") + field + ": " + problem);
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }
bool finite(double v) { return std::isfinite(v); }

}  // namespace

SimParams calibrationPreflight(SimParams params) {
  params.patternExposureTarget = params.autoExposureTarget;
  return params;
}

void validate(const SimParams& p) {
  require(p.supersampling >= 1 && p.supersampling <= 8, "supersampling", "must be 1..8");
  require(finite(p.fullWellElectrons) && p.fullWellElectrons >= 100, "fullWellElectrons", "must be >= 100 e-");
  require(finite(p.exposureElectrons) && p.exposureElectrons > 0, "exposureElectrons", "must be > 0");
  require(finite(p.autoExposureTarget) && p.autoExposureTarget >= 0.5 && p.autoExposureTarget <= 1.0,
          "autoExposureTarget", "must be in [0.5, 1]");
  require(finite(p.patternExposureTarget) && p.patternExposureTarget >= 0.5 && p.patternExposureTarget <= 2.0,
          "patternExposureTarget", "must be in [0.5, 2]");
  require(finite(p.readNoiseFraction) && p.readNoiseFraction >= 0 && p.readNoiseFraction <= 1, "readNoiseFraction",
          "must be in [0, 1]");
  require(p.bitDepth == 8 || p.bitDepth == 10, "bitDepth", "must be 8 or 10");
  require(finite(p.pixelPitchMm) && p.pixelPitchMm > 0, "pixelPitchMm", "must be > 0");
  require(finite(p.cameraBlurSigmaPx) && p.cameraBlurSigmaPx >= 0 && p.cameraBlurSigmaPx <= 20, "cameraBlurSigmaPx",
          "must be in [0, 20] px");
  require(finite(p.cameraFNumber) && p.cameraFNumber >= 0.5, "cameraFNumber", "must be >= 0.5");
  require(finite(p.cameraFocusDistanceMm) && p.cameraFocusDistanceMm > 50, "cameraFocusDistanceMm", "must be > 50 mm");
  require(finite(p.projectorGamma) && p.projectorGamma > 0 && p.projectorGamma <= 5, "projectorGamma",
          "must be in (0, 5]");
  require(finite(p.projectorBlackLevel) && p.projectorBlackLevel >= 0 && p.projectorBlackLevel < 1,
          "projectorBlackLevel", "must be in [0, 1)");
  require(finite(p.projectorBlurSigmaPx) && p.projectorBlurSigmaPx >= 0 && p.projectorBlurSigmaPx <= 20,
          "projectorBlurSigmaPx", "must be in [0, 20] px");
  require(finite(p.projectorFNumber) && p.projectorFNumber >= 0.5, "projectorFNumber", "must be >= 0.5");
  require(finite(p.projectorPixelPitchMm) && p.projectorPixelPitchMm > 0, "projectorPixelPitchMm", "must be > 0");
  require(finite(p.projectorFocusDistanceMm) && p.projectorFocusDistanceMm > 50, "projectorFocusDistanceMm",
          "must be > 50 mm");
  require(finite(p.ambient) && p.ambient >= 0, "ambient", "must be >= 0");
  require(finite(p.ledIrradiance) && p.ledIrradiance >= 0, "ledIrradiance", "must be >= 0");
  require(finite(p.ledPositionMm), "ledPositionMm", "must be finite");
  require(finite(p.textureExposureElectrons) && p.textureExposureElectrons > 0, "textureExposureElectrons",
          "must be > 0");
  require(finite(p.defaultAlbedo) && p.defaultAlbedo.minCoeff() >= 0 && p.defaultAlbedo.maxCoeff() <= 1,
          "defaultAlbedo", "must be in [0, 1]");
  require(finite(p.seatDistanceMm) && p.seatDistanceMm > 50, "seatDistanceMm", "must be > 50 mm");
  require(finite(p.backdropDistanceMm) && (p.backdropDistanceMm == 0 || p.backdropDistanceMm > p.seatDistanceMm),
          "backdropDistanceMm", "must be 0 (none) or beyond the seat");
  require(finite(p.backdropAlbedo) && p.backdropAlbedo >= 0 && p.backdropAlbedo <= 1, "backdropAlbedo",
          "must be in [0, 1]");
  require(finite(p.motionStepMm) && p.motionStepMm >= 0 && p.motionStepMm <= 10, "motionStepMm", "must be in [0, 10]");
  require(finite(p.motionStepDeg) && p.motionStepDeg >= 0 && p.motionStepDeg <= 5, "motionStepDeg",
          "must be in [0, 5]");
}

SimParams parseSimParams(std::string_view jsonText, const std::filesystem::path& sourceName) {
  json root;
  try {
    root = json::parse(jsonText.begin(), jsonText.end(), nullptr, /*allow_exceptions=*/true,
                       /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    throw FileError(sourceName, std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) throw FileError(sourceName, "expected a JSON object of simulator parameters");
  SimParams p;
  std::set<std::string> known;
  try {
    forEachField(p, [&](const char* key, auto& field) {
      known.insert(key);
      auto it = root.find(key);
      if (it != root.end()) read(*it, key, field);
    });
  } catch (const KeyError& e) {
    throw FileError(sourceName, e.key + ": " + e.problem);
  }
  for (auto it = root.begin(); it != root.end(); ++it)
    if (!known.count(it.key())) throw FileError(sourceName, it.key() + ": unknown simulator parameter");
  try {
    validate(p);
  } catch (const InvalidInputError& e) {
    throw FileError(sourceName, e.what());
  }
  return p;
}

std::string formatSimParams(const SimParams& params) {
  json root = json::object();
  forEachField(params, [&](const char* key, const auto& field) { root[key] = toJson(field); });
  return root.dump(2) + "\n";
}

SimParams readSimParams(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file, "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parseSimParams(text.str(), file);
}

void writeSimParams(const SimParams& params, const std::filesystem::path& file) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw FileError(file, "cannot open for writing");
  out << formatSimParams(params);
  out.flush();
  if (!out) throw FileError(file, "write error");
}

}  // namespace facebooth::sim
