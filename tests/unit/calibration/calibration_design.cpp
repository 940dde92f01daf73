// calibration_design [POSES] [DRAWS]: how well the simulated booth's calibration scene (sim::calibrationBoard in the
// first POSES of sim::calibrationPoses) can determine the rig, before anything is rendered. A development tool (not a
// test, not built by default). Per pose it checks what the renders need (ChessboardScene test: the whole card in
// every camera 10 px clear of the border, at most 62° off its normal; every inner corner 20 px inside the
// projector), then refines the rig jointly (refineRig) from a perturbed start on the true projections plus Gaussian
// noise of the measured corner scatter (0.045 px per axis: appliance/calibration/README.md), DRAWS times, and prints
// the RMS over the draws of each device's errors against the true rig.
#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/calibration/rig_refinement.hpp"
#include "facebooth/simulator/chessboard_scene.hpp"
#include "facebooth/simulator/default_rig.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>

namespace fc = facebooth::calib;
namespace sim = facebooth::sim;

int main(int argc, char** argv) {
  const int poses = argc > 1 ? std::stoi(argv[1]) : sim::kMaxCalibrationPoses;
  const int draws = argc > 2 ? std::stoi(argv[2]) : 8;
  const fc::Rig truth = sim::defaultRig();
  const fc::BoardSpec board = sim::calibrationBoard();
  const auto all = sim::calibrationPoses(poses);
  const std::vector<cv::Point3f> corners = fc::boardCorners(board);
  std::printf("board %dx%d inner corners of %.1f mm, %d poses\n", board.innerCorners.width, board.innerCorners.height,
              board.squareMm, poses);

  // 1. What the renders need, per pose: the tightest margins.
  bool ok = true;
  for (int p = 0; p < poses; ++p) {
    const Eigen::Isometry3d T = sim::boardToRig(board, all[static_cast<std::size_t>(p)]);
    const double sq = board.squareMm, lo = -1.5 * sq;
    const double hx = (board.innerCorners.width + 0.5) * sq, hy = (board.innerCorners.height + 0.5) * sq;
    const Eigen::Vector3d outline[4] = {{lo, lo, 0}, {hx, lo, 0}, {hx, hy, 0}, {lo, hy, 0}};
    const Eigen::Vector3d normal = T.linear() * Eigen::Vector3d::UnitZ();
    std::printf("pose %2d (%+5.1f°, %+5.1f°, %4.0f,%4.0f,%4.0f):", p, all[p].tiltXDeg, all[p].tiltYDeg,
                all[p].centreMm.x(), all[p].centreMm.y(), all[p].centreMm.z());
    for (const fc::DeviceModel& cam : truth.cameras) {
      double margin = 1e9, spanX = 0;
      double x0 = 1e9, x1 = -1e9;
      for (const Eigen::Vector3d& q : outline) {
        const Eigen::Vector2d px = fc::project(cam, T * q);
        margin = std::min({margin, px.x(), px.y(), cam.width - 1 - px.x(), cam.height - 1 - px.y()});
        x0 = std::min(x0, px.x());
        x1 = std::max(x1, px.x());
      }
      spanX = (x1 - x0) / cam.width;
      const Eigen::Vector3d toCam = (fc::deviceCentre(cam) - T.translation()).normalized();
      const double angle = std::acos(std::clamp(-normal.dot(toCam), -1.0, 1.0)) * 180.0 / M_PI;
      const bool good = margin > 10 && angle < 62;
      ok = ok && good;
      std::printf("  %s m%4.0f px w%3.0f%% %2.0f°%s", cam.name.c_str(), margin, 100 * spanX, angle, good ? "" : " BAD");
    }
    double pm = 1e9;
    for (const cv::Point3f& c : corners) {
      const Eigen::Vector2d px = fc::project(truth.projector, T * Eigen::Vector3d(c.x, c.y, c.z));
      pm = std::min({pm, px.x(), px.y(), truth.projector.width - 1 - px.x(), truth.projector.height - 1 - px.y()});
    }
    ok = ok && pm > 20;
    std::printf("  projector m%4.0f px%s\n", pm, pm > 20 ? "" : " BAD");
  }
  std::printf("render constraints: %s\n", ok ? "all met" : "NOT MET");

  // 2. Joint refinement on noisy true projections.
  std::map<std::string, std::pair<double, double>> sum;  // device -> (Σ|Δt|², Σ R²)
  std::map<std::string, double> sumF;
  for (int k = 0; k < draws; ++k) {
    std::mt19937 rng(1000 + k);
    std::normal_distribution<double> noise(0.0, 0.045);
    std::vector<fc::BoardObservation> obs;
    for (int p = 0; p < poses; ++p) {
      const Eigen::Isometry3d T = sim::boardToRig(board, all[static_cast<std::size_t>(p)]);
      auto observe = [&](const fc::DeviceModel& d, int device, int source) {
        fc::BoardObservation o;
        o.pose = p;
        o.device = device;
        o.source = source;
        o.boardPoints = corners;
        for (const cv::Point3f& c : corners) {
          const Eigen::Vector2d px = fc::project(d, T * Eigen::Vector3d(c.x, c.y, c.z));
          o.pixels.emplace_back(static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)));
        }
        obs.push_back(std::move(o));
      };
      for (int c = 0; c < static_cast<int>(truth.cameras.size()); ++c) {
        observe(truth.cameras[static_cast<std::size_t>(c)], c, -1);
        observe(truth.projector, fc::kProjectorDevice, c);
      }
    }
    const fc::RigRefinement r = fc::refineRig(truth, obs);
    for (const auto& e : fc::rigErrors(r.rig, truth)) {
      sum[e.device].first += e.translationMm * e.translationMm / draws;
      sum[e.device].second += e.rotationDeg * e.rotationDeg / draws;
      sumF[e.device] += std::pow(std::max(e.fxPercent, e.fyPercent), 2) / draws;
    }
  }
  std::printf("joint refinement, noise 0.045 px, RMS over %d draws:\n", draws);
  for (const auto& [device, s] : sum)
    std::printf("  %-9s |dt| %.4f mm  R %.4f deg  f %.4f %%\n", device.c_str(), std::sqrt(s.first),
                std::sqrt(s.second), std::sqrt(sumF[device]));
  return 0;
}
