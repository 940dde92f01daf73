// The motion check on the simulated booth: Lee's head at the seat, the centre camera at half resolution, default
// realistic noise; still (headMotion off) and moving (headMotion on at the default motionStepMm / motionStepDeg)
// for a few seeds. The decision is reconstruct's: shift (mm at the subject's depth) > 0.05 mm and > 5 σ.
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"
#include "facebooth/structured_light/motion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

namespace facebooth::sl {
namespace {

constexpr double kMaxMotionMm = 0.05;  // = ReconstructParams::maxMotionMm
constexpr double kSigmas = 5.0;        // = ReconstructParams::motionSigmas

struct Result {
  double shiftPx = 0, errorPx = 0, shiftMm = 0;
  double trueMm = 0;  // the head's largest displacement of the nose tip during the sequence (mm)
  bool flagged() const { return shiftMm > kMaxMotionMm && shiftPx > kSigmas * errorPx; }
};

Result run(const Mesh& head, bool moving, std::uint64_t seed, int factor) {
  calib::Rig rig = sim::defaultRig();
  for (auto& c : rig.cameras) {
    c.width /= factor;
    c.height /= factor;
    c.K.row(0) /= factor;
    c.K.row(1) /= factor;
  }
  sim::SimParams sp;
  sp.seed = seed;
  sp.supersampling = 1;  // every moving frame is re-traced: one ray per pixel keeps this quick
  sp.headMotion = moving;
  PatternParams pp;
  pp.width = rig.projector.width;
  pp.height = rig.projector.height;
  const PatternSet set = grayPhasePatterns(pp);
  const sim::BoothRenderer r(rig, head, sp);
  const int cam = calib::kCentreCamera;
  std::vector<cv::Mat> frames;
  for (std::size_t i = 0; i < set.size(); ++i) frames.push_back(r.renderPattern(cam, set.images[i], int(i)));
  const sim::GroundTruth gt = r.groundTruth(cam);
  const MotionEstimate m = estimateMotion(set, frames, gt.onMesh);
  std::vector<float> depth;
  for (int y = 0; y < gt.depth.rows; y += 4)
    for (int x = 0; x < gt.depth.cols; x += 4)
      if (gt.onMesh.at<uint8_t>(y, x)) depth.push_back(gt.depth.at<float>(y, x));
  std::nth_element(depth.begin(), depth.begin() + long(depth.size() / 2), depth.end());
  Result res;
  res.shiftPx = m.maxShiftPx;
  res.errorPx = m.maxShiftErrorPx;
  res.shiftMm = m.maxShiftPx * depth[depth.size() / 2] / rig.cameras[cam].K(0, 0);
  const Eigen::Vector3d tip(0, 0, sp.seatDistanceMm);
  for (std::size_t i = 0; i < set.size(); ++i) res.trueMm = std::max(res.trueMm, (r.headPose(int(i)) * tip - tip).norm());
  return res;
}

Mesh seatedLee() {
  io::ReadOptions ro;
  ro.units = io::Units::Auto;
  return sim::placeAtSeat(
      io::readMesh(std::filesystem::path(FACEBOOTH_DATA_DIR) / "scans/lee_perry_smith/LeePerrySmith.obj", ro),
      sim::SeatParams{});
}

// FACEBOOTH_MOTION_SEEDS=N runs N seeds each (the README's rates); the test runs 3.
TEST(SimulatedMotion, StillHeadsRaiseNoAlarmAndMovingHeadsAreDetected) {
  const Mesh head = seatedLee();
  const char* env = std::getenv("FACEBOOTH_MOTION_SEEDS");
  const int seeds = env ? std::max(1, std::atoi(env)) : 3;
  int falseAlarms = 0, detected = 0;
  for (int s = 1; s <= seeds; ++s) {
    const Result still = run(head, false, std::uint64_t(s), 2);
    const Result moving = run(head, true, std::uint64_t(s), 2);
    std::printf("seed %d: still %.3f ± %.3f px (%.4f mm)%s; moving %.3f ± %.3f px (%.4f mm, nose tip moved up to "
                "%.3f mm)%s\n",
                s, still.shiftPx, still.errorPx, still.shiftMm, still.flagged() ? " FALSE ALARM" : "",
                moving.shiftPx, moving.errorPx, moving.shiftMm, moving.trueMm, moving.flagged() ? "" : " MISSED");
    falseAlarms += still.flagged();
    detected += moving.flagged();
    EXPECT_FALSE(still.flagged()) << "seed " << s;
    EXPECT_TRUE(moving.flagged()) << "seed " << s;
  }
  std::printf("false alarms %d / %d, detected %d / %d\n", falseAlarms, seeds, detected, seeds);
}

}  // namespace
}  // namespace facebooth::sl
