// refineRig (the joint bundle adjustment) on exact and noisy synthetic corners of the booth's board in its
// calibration poses: recovers the rig from a perturbed start, keeps the rig frame, rejects bad observations.
#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/calibration/rig_refinement.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/simulator/chessboard_scene.hpp"
#include "facebooth/simulator/default_rig.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

namespace fc = facebooth::calib;
namespace sim = facebooth::sim;

namespace {

// Every corner of the booth's board in its first `poses` calibration poses, in every camera and (once per camera,
// as each camera's decoded coordinates give them) in the projector, with Gaussian pixel noise of sigma px.
std::vector<fc::BoardObservation> synthetic(const fc::Rig& rig, int poses, double sigma, unsigned seed) {
  const fc::BoardSpec board = sim::calibrationBoard();
  const std::vector<cv::Point3f> corners = fc::boardCorners(board);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<fc::BoardObservation> out;
  const auto all = sim::calibrationPoses(poses);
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
      out.push_back(std::move(o));
    };
    for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
      observe(rig.cameras[static_cast<std::size_t>(c)], c, -1);
      observe(rig.projector, fc::kProjectorDevice, c);
    }
  }
  return out;
}

// The rig with every calibrated quantity off by about what the pairwise calibration misses, and more: focal lengths
// 0.3 %, principal points 2 px, k1 0.005, rotations 0.1°, translations 1 mm (the reference camera stays the frame).
fc::Rig perturbed(fc::Rig rig) {
  auto shake = [](fc::DeviceModel& d, double sign, bool pose) {
    d.K(0, 0) *= 1.0 + 0.003 * sign;
    d.K(1, 1) *= 1.0 - 0.002 * sign;
    d.K(0, 2) += 2.0 * sign;
    d.K(1, 2) -= 1.5 * sign;
    d.dist[0] += 0.005 * sign;
    if (!pose) return;
    d.R = Eigen::AngleAxisd(0.1 * M_PI / 180.0, Eigen::Vector3d(1, sign, 0.5).normalized()).toRotationMatrix() * d.R;
    d.t += Eigen::Vector3d(1.0, -0.5 * sign, 0.7);
  };
  shake(rig.projector, 1.0, true);
  for (std::size_t c = 0; c < rig.cameras.size(); ++c)
    shake(rig.cameras[c], c % 2 ? -1.0 : 1.0, c != (rig.cameras.size() == 3 ? fc::kCentreCamera : 0));
  return rig;
}

double worst(const std::vector<fc::DeviceError>& e, double fc::DeviceError::*field) {
  double m = 0.0;
  for (const auto& d : e) m = std::max(m, d.*field);
  return m;
}

template <typename F>
std::string invalidInput(F&& f) {
  try {
    f();
  } catch (const facebooth::InvalidInputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InvalidInputError";
  return {};
}

}  // namespace

TEST(RigRefinement, ExactCornersGiveTheExactRigFromAPerturbedStart) {
  const fc::Rig truth = sim::defaultRig();
  const auto obs = synthetic(truth, 6, 0.0, 1);
  const fc::RigRefinement r = fc::refineRig(perturbed(truth), obs);
  const auto e = fc::rigErrors(r.rig, truth);
  // "Exact" up to the observations' float pixels (1456 px in a float: ~6e-5 px steps).
  EXPECT_LT(worst(e, &fc::DeviceError::fxPercent), 1e-4);
  EXPECT_LT(worst(e, &fc::DeviceError::cxPx), 3e-3);
  EXPECT_LT(worst(e, &fc::DeviceError::translationMm), 1e-3);
  EXPECT_LT(worst(e, &fc::DeviceError::rotationDeg), 1e-4);
  EXPECT_LT(r.rmsAfter, 1e-4);
  EXPECT_GT(r.rmsBefore, 1.0);  // the perturbed rig does not fit, whatever the board poses
  for (std::size_t p = 0; p < r.boardToRig.size(); ++p) {
    const Eigen::Isometry3d T = sim::boardToRig(sim::calibrationBoard(), sim::calibrationPoses(6)[p]);
    EXPECT_LT((r.boardToRig[p].translation() - T.translation()).norm(), 1e-3) << p;
  }
  // The rig frame stays the centre camera's, exactly.
  EXPECT_EQ(r.rig.cameras[fc::kCentreCamera].t.norm(), 0.0);
  EXPECT_EQ((r.rig.cameras[fc::kCentreCamera].R - Eigen::Matrix3d::Identity()).norm(), 0.0);
  ASSERT_EQ(r.devices.size(), 4u);
  EXPECT_EQ(r.devices[0].device, "projector");
  const int corners = sim::calibrationBoard().innerCorners.area();
  EXPECT_EQ(r.devices[0].points, 6 * 3 * corners);
  EXPECT_EQ(r.devices[2].device, "centre");
  EXPECT_EQ(r.residuals, 2 * 6 * 6 * corners);
  EXPECT_EQ(r.parameters, 4 * 8 + 3 * 6 + 6 * 6);  // k3 fixed
}

TEST(RigRefinement, NoisyCornersGiveTheRigWithinWhatTheirNoiseAllows) {
  // 0.04 px of corner noise per axis, unbiased: what the rendered booth's corners show against the truth (0.055 px
  // RMS per point, mean below 0.003 px). With 9 poses of the former 9×6 board the geometry alone left the side
  // cameras about 0.2 mm / 0.035° of error (RMS over noise draws, measured with 12 draws; this draw: as printed),
  // so the bounds here are those of a correct solver at this noise, not the 0.1 mm.
  const fc::Rig truth = sim::defaultRig();
  const auto obs = synthetic(truth, 9, 0.04, 2);
  const fc::RigRefinement r = fc::refineRig(perturbed(truth), obs);
  const auto e = fc::rigErrors(r.rig, truth);
  for (const auto& d : e)
    std::printf("%-9s fx %.4f %% cx %.3f px t %.4f mm R %.4f deg\n", d.device.c_str(), d.fxPercent, d.cxPx,
                d.translationMm, d.rotationDeg);
  EXPECT_LT(worst(e, &fc::DeviceError::fxPercent), 0.1);
  EXPECT_LT(worst(e, &fc::DeviceError::fyPercent), 0.1);
  EXPECT_LT(worst(e, &fc::DeviceError::translationMm), 0.5);
  EXPECT_LT(worst(e, &fc::DeviceError::rotationDeg), 0.1);
  // Per point the distance RMS of 2-D noise of sigma per axis is sigma·√2 (less the fitted parameters' share).
  EXPECT_NEAR(r.rmsAfter, 0.04 * std::sqrt(2.0), 0.006);
  for (const auto& d : r.devices) EXPECT_LT(d.rmsAfter, d.rmsBefore) << d.device;
}

TEST(RigRefinement, OneCameraRigKeepsItsCameraAsTheFrame) {
  fc::Rig truth = sim::defaultRig();
  truth.cameras = {truth.cameras[fc::kCentreCamera]};
  const auto obs = synthetic(truth, 5, 0.0, 3);
  const fc::RigRefinement r = fc::refineRig(perturbed(truth), obs);
  const auto e = fc::rigErrors(r.rig, truth);
  EXPECT_LT(worst(e, &fc::DeviceError::translationMm), 1e-3);
  EXPECT_LT(worst(e, &fc::DeviceError::fxPercent), 1e-4);
  EXPECT_EQ(r.rig.cameras[0].t.norm(), 0.0);
}

TEST(RigRefinement, K3HeldAtZeroIsAbsorbedByTheOtherLensTerms) {
  // The booth's lenses have k3 ≈ -0.01; the board's corners reach r ≈ 0.3 (normalised), where k1 and k2 absorb r⁶
  // to float precision. Held at 0 (the default), k3's absence costs neither RMS nor extrinsics.
  const fc::Rig truth = sim::defaultRig();
  fc::Rig start = perturbed(truth);
  for (auto& c : start.cameras) c.dist[4] = 0.0;
  const auto obs = synthetic(truth, 9, 0.0, 4);
  const fc::RigRefinement fixed = fc::refineRig(start, obs);
  fc::RigRefinementParams freeK3;
  freeK3.fixK3 = false;
  const fc::RigRefinement free = fc::refineRig(start, obs, freeK3);
  EXPECT_EQ(free.parameters, fixed.parameters + 4);
  for (const fc::RigRefinement* r : {&fixed, &free}) {
    EXPECT_LT(r->rmsAfter, 1e-4);
    const auto e = fc::rigErrors(r->rig, truth);
    for (const auto& d : e)
      std::printf("k3 %s: %-9s fx %.5f %% t %.5f mm R %.5f deg\n", r == &fixed ? "fixed" : "free", d.device.c_str(),
                  d.fxPercent, d.translationMm, d.rotationDeg);
    EXPECT_LT(worst(e, &fc::DeviceError::translationMm), 0.01);
    EXPECT_LT(worst(e, &fc::DeviceError::rotationDeg), 0.002);
  }
  for (const auto& c : fixed.rig.cameras) EXPECT_EQ(c.dist[4], 0.0) << c.name;
}

TEST(RigRefinement, BadObservationsAreRefused) {
  const fc::Rig truth = sim::defaultRig();
  auto obs = synthetic(truth, 3, 0.0, 5);
  auto bad = obs;
  bad[0].device = 3;
  EXPECT_NE(invalidInput([&] { fc::refineRig(truth, bad); }).find("device 3"), std::string::npos);
  bad = obs;
  bad[1].pixels.pop_back();
  const int corners = sim::calibrationBoard().innerCorners.area();
  EXPECT_NE(invalidInput([&] { fc::refineRig(truth, bad); })
                .find(std::to_string(corners) + " board points but " + std::to_string(corners - 1) + " pixels"),
            std::string::npos);
  bad = obs;
  bad[2].pixels[3].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(invalidInput([&] { fc::refineRig(truth, bad); }).find("non-finite"), std::string::npos);
  bad = obs;
  for (auto& o : bad)
    if (o.pose == 1) o.pose = 3;  // poses 0, 2, 3: pose 1 is missing
  EXPECT_NE(invalidInput([&] { fc::refineRig(truth, bad); }).find("board pose 1"), std::string::npos);
  const std::vector<fc::BoardObservation> none;
  EXPECT_NE(invalidInput([&] { fc::refineRig(truth, none); }).find("no observations"), std::string::npos);
}

