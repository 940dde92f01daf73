// calibration_eval SIM_CALIBRATION_DIR: what limits the simulated booth's calibration. A development tool (not a test,
// not built by default): reads `facebooth simulate-calibration` output (pose_NN with their true board poses in the
// metadata, true_rig.json), calibrates it, then prints
//   1. the observations against the truth: per device the mean (bias) and RMS of (detected − true projection) of the
//      camera corners and of the projector corners from the local homographies;
//   2. the rig errors of the pairwise and of the joint refinement, with k3 fixed and free;
//   3. the joint refinement without the projector's corners, and without those decoded by each camera in turn;
//   4. the joint refinement started from the TRUE rig and board poses with the observations replaced by their true
//      projections plus noise of the measured RMS (what the pose count and geometry alone allow), once and as the RMS
//      over 12 noise draws;
//   5. the same draws with each projector corner repeating its camera corner's error through the camera → projector
//      Jacobian (the local homography is evaluated at the camera corner), the rest of its variance independent.
// FB_RESID=FILE also writes every observation's residual against the true projection, one line per corner:
// "device[source] pose u v du dv" (pixels), for trend fits across the image.
#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/calibration/rig_refinement.hpp"
#include "facebooth/capture/capture_set.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

namespace fc = facebooth::calib;
namespace fs = std::filesystem;

namespace {

void printErrors(const char* what, const fc::Rig& rig, const fc::Rig& truth) {
  std::printf("%s\n", what);
  const auto errors = fc::rigErrors(rig, truth);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    const auto& e = errors[i];
    const fc::DeviceModel& a = i == 0 ? rig.projector : rig.cameras[i - 1];
    const fc::DeviceModel& b = i == 0 ? truth.projector : truth.cameras[i - 1];
    const Eigen::Vector3d dt = a.t - b.t;  // in the device frame
    std::printf("  %-9s fx %.4f %% fy %.4f %% cx %.2f cy %.2f px  t %.4f mm (%+.3f %+.3f %+.3f)  R %.4f deg\n",
                e.device.c_str(), e.fxPercent, e.fyPercent, e.cxPx, e.cyPx, e.translationMm, dt.x(), dt.y(), dt.z(),
                e.rotationDeg);
    std::printf("            dist %+.4f %+.4f %+.5f %+.5f %+.4f (true %+.4f %+.4f %+.5f %+.5f %+.4f)\n", a.dist[0],
                a.dist[1], a.dist[2], a.dist[3], a.dist[4], b.dist[0], b.dist[1], b.dist[2], b.dist[3], b.dist[4]);
  }
}

Eigen::Isometry3d boardPose(const fs::path& dir) {
  std::ifstream in(dir / "manifest.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  const auto& v = m.at("metadata").at("board_pose").at("board_to_rig");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = v.at(static_cast<std::size_t>(4 * r + c)).get<double>();
  return T;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: calibration_eval SIM_CALIBRATION_DIR [POSES]\n");
    return 2;
  }
  const fs::path root(argv[1]);
  const fc::Rig truth = fc::readRig(root / "true_rig.json");
  const std::vector<fs::path> arg{root};
  std::vector<fs::path> dirs = fc::expandCaptureFolders(arg);
  if (argc == 3) dirs.resize(std::min(dirs.size(), static_cast<std::size_t>(std::stoi(argv[2]))));
  std::vector<Eigen::Isometry3d> trueBoards;
  for (const auto& d : dirs) trueBoards.push_back(boardPose(d));

  fc::CalibrateOptions options;
  options.jointRefinement = true;
  // FB_HWIN=N: the local homographies' half window (camera pixels; default 20).
  if (const char* h = std::getenv("FB_HWIN")) options.procam.homography.windowHalfPx = std::atoi(h);
  const fc::CaptureCalibration cal = fc::calibrateFromCaptures(dirs, options);

  // 1. Observations against the truth.
  std::printf("observations - true projections (px): device[source] points mean(x) mean(y) rms\n");
  std::map<std::string, std::array<double, 4>> acc;  // sum dx, sum dy, sum d², n
  for (const fc::BoardObservation& o : cal.observations) {
    const fc::DeviceModel& d = o.device == fc::kProjectorDevice ? truth.projector
                                                                : truth.cameras[static_cast<std::size_t>(o.device)];
    const std::string key = d.name + (o.source >= 0 ? "[" + truth.cameras[static_cast<std::size_t>(o.source)].name + "]"
                                                    : std::string());
    auto& a = acc[key];
    // The corners' order along the grid is the detector's (either way round); compare in the order that fits.
    float w = 0.0f, h = 0.0f;
    for (const cv::Point3f& X : o.boardPoints) w = std::max(w, X.x), h = std::max(h, X.y);
    std::array<double, 3> s[2] = {};
    for (int turn = 0; turn < 2; ++turn)
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& X = o.boardPoints[i];
        const Eigen::Vector3d Xb = turn ? Eigen::Vector3d(w - X.x, h - X.y, X.z) : Eigen::Vector3d(X.x, X.y, X.z);
        const Eigen::Vector2d px = fc::project(d, trueBoards[static_cast<std::size_t>(o.pose)] * Xb);
        const double dx = o.pixels[i].x - px.x(), dy = o.pixels[i].y - px.y();
        s[turn][0] += dx;
        s[turn][1] += dy;
        s[turn][2] += dx * dx + dy * dy;
      }
    const int best = s[1][2] < s[0][2] ? 1 : 0;
    if (std::getenv("FB_RESID")) {
      static FILE* f = std::fopen(std::getenv("FB_RESID"), "w");
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& X = o.boardPoints[i];
        const Eigen::Vector3d Xb = best ? Eigen::Vector3d(w - X.x, h - X.y, X.z) : Eigen::Vector3d(X.x, X.y, X.z);
        const Eigen::Vector2d px = fc::project(d, trueBoards[static_cast<std::size_t>(o.pose)] * Xb);
        std::fprintf(f, "%s %d %.3f %.3f %.5f %.5f\n", key.c_str(), o.pose, px.x(), px.y(), o.pixels[i].x - px.x(),
                     o.pixels[i].y - px.y());
      }
      std::fflush(f);
    }
    for (int k = 0; k < 3; ++k) a[k] += s[best][k];
    a[3] += static_cast<double>(o.pixels.size());
  }
  for (const auto& [k, a] : acc)
    std::printf("  %-18s %5.0f  %+.4f %+.4f  %.4f\n", k.c_str(), a[3], a[0] / a[3], a[1] / a[3], std::sqrt(a[2] / a[3]));

  // 2. Rig errors.
  printErrors("pairwise (camera-projector per camera, assembled):", cal.pairwiseRig, truth);
  printErrors("joint refinement, k3 fixed at 0:", cal.rig, truth);
  for (const auto& d : cal.joint->devices)
    std::printf("  RMS %-9s %.4f -> %.4f px (%d points)\n", d.device.c_str(), d.rmsBefore, d.rmsAfter, d.points);
  fc::RigRefinementParams freeK3;
  freeK3.fixK3 = false;
  const fc::RigRefinement withK3 = fc::refineRig(cal.pairwiseRig, cal.observations, freeK3);
  printErrors("joint refinement, k3 free:", withK3.rig, truth);
  std::printf("  RMS %.4f px; k3 cameras %.4f %.4f %.4f (true %.4f %.4f %.4f), projector %.4f (true %.4f)\n",
              withK3.rmsAfter, withK3.rig.cameras[0].dist[4], withK3.rig.cameras[1].dist[4],
              withK3.rig.cameras[2].dist[4], truth.cameras[0].dist[4], truth.cameras[1].dist[4],
              truth.cameras[2].dist[4], withK3.rig.projector.dist[4], truth.projector.dist[4]);
  fc::Rig trueK3Start = cal.pairwiseRig;
  for (std::size_t c = 0; c < 3; ++c) trueK3Start.cameras[c].dist[4] = truth.cameras[c].dist[4];
  const fc::RigRefinement trueK3 = fc::refineRig(trueK3Start, cal.observations);
  printErrors("joint refinement, k3 fixed at the TRUE value:", trueK3.rig, truth);

  for (int drop = -1; drop < 3; ++drop) {
    std::vector<fc::BoardObservation> some;
    for (const fc::BoardObservation& o : cal.observations)
      if (!(drop >= 0 ? o.device == fc::kProjectorDevice && o.source == drop : o.device == fc::kProjectorDevice))
        some.push_back(o);
    const std::string what = drop < 0 ? std::string("cameras only (no projector corners)")
                                      : "without projector[" + truth.cameras[static_cast<std::size_t>(drop)].name + "]";
    printErrors(("joint refinement " + what + ":").c_str(), fc::refineRig(cal.pairwiseRig, some).rig, truth);
  }

  // Leave one pose out: does one view carry the error?
  for (int leave = 0; leave < static_cast<int>(dirs.size()); ++leave) {
    std::vector<fc::BoardObservation> some;
    for (fc::BoardObservation o : cal.observations) {
      if (o.pose == leave) continue;
      if (o.pose > leave) --o.pose;
      some.push_back(std::move(o));
    }
    const auto e = fc::rigErrors(fc::refineRig(cal.pairwiseRig, some).rig, truth);
    std::printf("  joint without pose %2d: |dt| projector %.4f left %.4f right %.4f mm\n", leave, e[0].translationMm,
                e[1].translationMm, e[3].translationMm);
  }

  // 3. The same observations' count and geometry, exact projections plus noise of the measured RMS per device.
  std::mt19937 rng(1);
  std::vector<fc::BoardObservation> ideal = cal.observations;
  // Every observation replaced by its true projections plus unbiased noise of the RMS measured for its device.
  const auto drawIndependent = [&] {
    for (fc::BoardObservation& o : ideal) {
      const fc::DeviceModel& d = o.device == fc::kProjectorDevice ? truth.projector
                                                                  : truth.cameras[static_cast<std::size_t>(o.device)];
      const std::string key =
          d.name + (o.source >= 0 ? "[" + truth.cameras[static_cast<std::size_t>(o.source)].name + "]" : std::string());
      const auto& a = acc[key];
      std::normal_distribution<double> noise(0.0, std::sqrt(a[2] / a[3] / 2.0));
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& X = o.boardPoints[i];
        const Eigen::Vector2d px =
            fc::project(d, trueBoards[static_cast<std::size_t>(o.pose)] * Eigen::Vector3d(X.x, X.y, X.z));
        o.pixels[i] = cv::Point2f(static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)));
      }
    }
  };
  drawIndependent();
  const fc::RigRefinement idealFit = fc::refineRig(trueK3Start, ideal);
  printErrors("joint refinement of true projections + unbiased noise of the measured RMS (k3 true):", idealFit.rig,
              truth);
  const int draws = 12;
  std::vector<double> sumT(4, 0.0), sumR(4, 0.0);
  const auto addDraw = [&](const fc::Rig& rig) {
    const auto e = fc::rigErrors(rig, truth);
    for (std::size_t i = 0; i < e.size(); ++i) {
      sumT[i] += e[i].translationMm * e[i].translationMm;
      sumR[i] += e[i].rotationDeg * e[i].rotationDeg;
    }
  };
  // Prints the RMS errors over the draws and starts the sums anew.
  const auto printDraws = [&](const char* what) {
    for (std::size_t i = 0; i < 4 && draws > 0; ++i)
      std::printf("  %s over %d draws: %-9s RMS |dt| %.4f mm, RMS R %.4f deg\n", what, draws,
                  i == 0 ? "projector" : truth.cameras[i - 1].name.c_str(), std::sqrt(sumT[i] / draws),
                  std::sqrt(sumR[i] / draws));
    std::fill(sumT.begin(), sumT.end(), 0.0);
    std::fill(sumR.begin(), sumR.end(), 0.0);
  };
  for (int dr = 0; dr < draws; ++dr) {
    drawIndependent();
    addDraw(fc::refineRig(trueK3Start, ideal).rig);
  }
  printDraws("ideal");

  // 5. The same, with each projector corner repeating its camera corner's error (it is the local homography evaluated
  // at the camera corner): projector noise = J · (camera corner noise) + the rest, J = d(projector px)/d(camera px)
  // through the board plane, the rest's variance = the measured projector variance - the propagated part.
  const auto keyOf = [](int pose, int cam, const cv::Point3f& X) {
    return (static_cast<long long>(pose) * 8 + cam) * 1000000LL + static_cast<long long>(std::lround(X.x * 10)) * 1000 +
           static_cast<long long>(std::lround(X.y * 10));
  };
  const auto pxOf = [&](const fc::DeviceModel& d, int pose, double x, double y) {
    return fc::project(d, trueBoards[static_cast<std::size_t>(pose)] * Eigen::Vector3d(x, y, 0));
  };
  for (int dr = 0; dr < draws; ++dr) {
    std::map<long long, Eigen::Vector2d> camNoise;
    for (fc::BoardObservation& o : ideal) {
      if (o.device == fc::kProjectorDevice) continue;
      const fc::DeviceModel& d = truth.cameras[static_cast<std::size_t>(o.device)];
      std::normal_distribution<double> noise(0.0, std::sqrt(acc[d.name][2] / acc[d.name][3] / 2.0));
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& X = o.boardPoints[i];
        const Eigen::Vector2d n(noise(rng), noise(rng));
        camNoise[keyOf(o.pose, o.device, X)] = n;
        const Eigen::Vector2d px = pxOf(d, o.pose, X.x, X.y);
        o.pixels[i] = cv::Point2f(static_cast<float>(px.x() + n.x()), static_cast<float>(px.y() + n.y()));
      }
    }
    for (fc::BoardObservation& o : ideal) {
      if (o.device != fc::kProjectorDevice) continue;
      const fc::DeviceModel& cam = truth.cameras[static_cast<std::size_t>(o.source)];
      const std::string key = "projector[" + cam.name + "]";
      const double varP = acc[key][2] / acc[key][3] / 2.0;
      for (std::size_t i = 0; i < o.pixels.size(); ++i) {
        const cv::Point3f& X = o.boardPoints[i];
        Eigen::Matrix2d Dc, Dp;
        const double h = 0.01;
        Dc.col(0) = (pxOf(cam, o.pose, X.x + h, X.y) - pxOf(cam, o.pose, X.x - h, X.y)) / (2 * h);
        Dc.col(1) = (pxOf(cam, o.pose, X.x, X.y + h) - pxOf(cam, o.pose, X.x, X.y - h)) / (2 * h);
        Dp.col(0) = (pxOf(truth.projector, o.pose, X.x + h, X.y) - pxOf(truth.projector, o.pose, X.x - h, X.y)) / (2 * h);
        Dp.col(1) = (pxOf(truth.projector, o.pose, X.x, X.y + h) - pxOf(truth.projector, o.pose, X.x, X.y - h)) / (2 * h);
        const Eigen::Matrix2d J = Dp * Dc.inverse();
        const auto it = camNoise.find(keyOf(o.pose, o.source, X));
        const Eigen::Vector2d carried = it != camNoise.end() ? Eigen::Vector2d(J * it->second) : Eigen::Vector2d::Zero();
        const double varCam = acc[cam.name][2] / acc[cam.name][3] / 2.0;
        const double rest = std::sqrt(std::max(0.0, varP - varCam * J.squaredNorm() / 2.0));
        std::normal_distribution<double> noise(0.0, rest);
        const Eigen::Vector2d px = pxOf(truth.projector, o.pose, X.x, X.y) + carried;
        o.pixels[i] = cv::Point2f(static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)));
      }
    }
    addDraw(fc::refineRig(trueK3Start, ideal).rig);
  }
  printDraws("correlated");
  return 0;
}
