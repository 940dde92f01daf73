// The motion check on synthetic captures: a textured plane under the gray-phase patterns, still or drifting across
// the image frame by frame; the estimated shift must be the drift, and zero (within the noise) for a still subject.
#include "facebooth/structured_light/motion.hpp"
#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <vector>

namespace facebooth::sl {
namespace {

// Frame i shows the pattern on a textured surface moved by i·step px: value = albedo(x - i·step) · (pattern +
// ambient), with Gaussian noise of `noise` grey levels. The projector's columns map 1:1 to camera columns.
std::vector<cv::Mat> renderDrift(const PatternSet& set, cv::Point2d step, double noise, int seed) {
  cv::RNG rng(seed);
  cv::Mat albedo(96, 320, CV_32F);
  rng.fill(albedo, cv::RNG::UNIFORM, 0.2, 1.0);
  cv::GaussianBlur(albedo, albedo, cv::Size(0, 0), 2.5);  // skin-like texture with gradients a few px wide
  std::vector<cv::Mat> frames;
  for (std::size_t i = 0; i < set.size(); ++i) {
    cv::Mat moved;
    const cv::Mat T = (cv::Mat_<double>(2, 3) << 1, 0, step.x * double(i), 0, 1, step.y * double(i));
    cv::warpAffine(albedo, moved, T, albedo.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
    cv::Mat pattern;
    set.images[i](cv::Rect(0, 0, albedo.cols, albedo.rows)).convertTo(pattern, CV_32F, 1.0 / 255);
    cv::Mat f = 230.0 * moved.mul(pattern + 0.06);
    cv::Mat n(f.size(), CV_32F);
    rng.fill(n, cv::RNG::NORMAL, 0, noise);
    cv::Mat out;
    cv::Mat(f + n).convertTo(out, CV_8U);
    frames.push_back(out);
  }
  return frames;
}

PatternSet smallSet() {
  PatternParams p;
  p.width = 320;
  p.height = 96;
  return grayPhasePatterns(p);
}

std::size_t grayPairs(const PatternSet& set) {
  std::size_t n = 0;
  for (const auto& i : set.info) n += i.kind == PatternKind::Gray;
  return n;
}

TEST(Motion, PatternSetRepeatsItsWhiteFrameLast) {
  const PatternSet set = smallSet();
  ASSERT_GT(set.size(), 2u);
  EXPECT_EQ(set.info.front().kind, PatternKind::White);
  EXPECT_EQ(set.info.back().kind, PatternKind::White);
  EXPECT_EQ(set.info.back().name, "white_end");
}

TEST(Motion, StillSubjectGivesNoShift) {
  const PatternSet set = smallSet();
  for (int seed : {1, 2, 3}) {
    const auto frames = renderDrift(set, {0, 0}, 4.0, seed);
    const MotionEstimate m = estimateMotion(set, frames);
    EXPECT_TRUE(m.spansSequence);
    ASSERT_EQ(m.checkpoints.size(), grayPairs(set) + 1);  // every Gray pair + the repeated white
    std::printf("still, seed %d: max shift %.4f ± %.4f px\n", seed, m.maxShiftPx, m.maxShiftErrorPx);
    EXPECT_LT(m.maxShiftPx, 0.08);  // noise σ 4 grey levels on a faint texture: a few hundredths of a px
    EXPECT_LT(m.maxShiftPx, 5.0 * m.maxShiftErrorPx) << "the standard error must cover the noise";
    EXPECT_GT(m.maxShiftErrorPx, 0.0);
  }
}

TEST(Motion, DriftIsMeasuredAtEveryCheckpoint) {
  const PatternSet set = smallSet();
  const cv::Point2d step(0.04, -0.025);  // px per frame: 1.0 px / 0.65 px over the 26 frames after the first
  const auto frames = renderDrift(set, step, 4.0, 5);
  const MotionEstimate m = estimateMotion(set, frames);
  ASSERT_EQ(m.checkpoints.size(), grayPairs(set) + 1);
  for (const MotionCheckpoint& c : m.checkpoints) {
    // A pair's sum is the average of its two frames' positions (frame - 1 and frame).
    const double t = set.info[c.frame].kind == PatternKind::White ? c.frame : c.frame - 0.5;
    EXPECT_NEAR(c.shiftPx.x, step.x * t, 0.1) << "frame " << c.frame;
    EXPECT_NEAR(c.shiftPx.y, step.y * t, 0.1) << "frame " << c.frame;
  }
  EXPECT_EQ(m.maxShiftFrame, int(set.size()) - 1);
  EXPECT_NEAR(m.maxShiftPx, std::hypot(step.x, step.y) * double(set.size() - 1), 0.08);
  EXPECT_LT(m.maxShiftErrorPx, 0.05);
}

TEST(Motion, MaskRestrictsTheComparisonAndOldLayoutsUseThePairsOnly) {
  PatternSet set = smallSet();
  auto frames = renderDrift(set, {0.05, 0.0}, 3.0, 9);
  // A capture of the older layout: no white_end frame.
  set.info.pop_back();
  set.images.pop_back();
  frames.pop_back();
  cv::Mat mask = cv::Mat::zeros(frames[0].size(), CV_8UC1);
  mask(cv::Rect(100, 20, 150, 60)).setTo(255);
  const MotionEstimate m = estimateMotion(set, frames, mask);
  EXPECT_FALSE(m.spansSequence);
  ASSERT_EQ(m.checkpoints.size(), grayPairs(set));
  EXPECT_NEAR(m.checkpoints.back().shiftPx.x, 0.05 * (m.checkpoints.back().frame - 0.5), 0.08);
  EXPECT_LE(m.checkpoints.back().pixels, 150 * 60);
  // Nothing to compare: an empty mask gives no checkpoints, not an error.
  EXPECT_TRUE(estimateMotion(set, frames, cv::Mat::zeros(frames[0].size(), CV_8UC1)).checkpoints.empty());
}

TEST(Motion, BadInputIsNamed) {
  const PatternSet set = smallSet();
  auto frames = renderDrift(set, {0, 0}, 1.0, 1);
  EXPECT_THROW(estimateMotion(set, std::span<const cv::Mat>(frames.data(), frames.size() - 1)), InvalidInputError);
  EXPECT_THROW(estimateMotion(set, frames, cv::Mat::zeros(3, 3, CV_8UC1)), InvalidInputError);
  frames[4] = cv::Mat::zeros(10, 10, CV_8UC1);
  EXPECT_THROW(estimateMotion(set, frames), InvalidInputError);
}

}  // namespace
}  // namespace facebooth::sl
