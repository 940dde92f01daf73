// Helpers every command shares: progress of long steps on stderr, the --scale option of mesh inputs.
#include "commands.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace facebooth::cli {

ProgressFn stderrProgress(bool quiet) {
  if (quiet) return {};
  auto state = std::make_shared<std::pair<std::mutex, std::map<std::string, int>>>();
  return [state](std::string_view stage, double f) {
    std::lock_guard lock(state->first);
    const int decile = static_cast<int>(f * 10 + 1e-9);
    auto [it, inserted] = state->second.emplace(std::string(stage), -1);
    if (decile == it->second) return;
    it->second = decile;
    std::cerr << "  " << stage << ": " << decile * 10 << " %\n";
  };
}

void applyScale(const std::string& scale, std::string_view flag, io::ReadOptions& ro) {
  if (scale == "auto")
    ro.units = io::Units::Auto;
  else if (scale == "mm")
    ro.units = io::Units::Millimetres;
  else if (scale == "cm")
    ro.units = io::Units::Centimetres;
  else if (scale == "m")
    ro.units = io::Units::Metres;
  else if (scale == "inch" || scale == "in")
    ro.units = io::Units::Inches;
  else {
    char* end = nullptr;
    const double v = std::strtod(scale.c_str(), &end);
    if (end == scale.c_str() || *end != '\0' || !(v > 0) || !std::isfinite(v))
      throw InvalidInputError(std::string(flag) +
                              " must be auto, mm, cm, m, inch or a positive number of mm per unit, "
                              "not '" +
                              scale + "'");
    ro.mmPerUnit = v;
  }
}

Mesh readUpright(const std::filesystem::path& file, io::ReadOptions& ro, const std::string& up,
                 sim::FrontAxis frontInFile, io::ReadReport* report, sim::UpChoice* choice) {
  const sim::UpChoice chosen = sim::chooseUpAxis(sim::parseUpAxis(up), frontInFile, [&](const Eigen::Matrix3d& toYUp) {
    io::ReadOptions probe = ro;
    probe.loadTexture = false;
    probe.toYUp = toYUp;
    return io::readMesh(file, probe);
  });
  ro.toYUp = sim::rotationToYUp(chosen.axis);
  Mesh mesh = io::readMesh(file, ro, report);
  logger("sim")->info("{}: up axis {} by {}", file.string(), sim::upAxisName(chosen.axis), chosen.method);
  if (choice) *choice = chosen;
  return mesh;
}

}  // namespace facebooth::cli
