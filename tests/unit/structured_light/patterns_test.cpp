#include "facebooth/core/error.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <numbers>
#include <set>

namespace facebooth::sl {
namespace {

TEST(Gray, EncodeDecodeRoundTripAndAdjacentCodesDifferInOneBit) {
  for (unsigned n = 0; n < 5000; ++n) {
    EXPECT_EQ(grayDecode(grayEncode(n)), n);
    EXPECT_EQ(__builtin_popcount(grayEncode(n) ^ grayEncode(n + 1)), 1);
  }
  EXPECT_EQ(grayBits(1), 1);
  EXPECT_EQ(grayBits(160), 8);
  EXPECT_EQ(grayBits(1024), 10);
}

// Reading the Gray bits of every column back gives the half-period stripe index: the pattern set encodes what it says.
TEST(GrayPhase, ColumnCodesDecodeToTheStripeIndex) {
  PatternParams p;
  const PatternSet set = grayPhasePatterns(p);
  const int bits = grayBits(p.width / (p.periodPx / 2));
  ASSERT_EQ(set.size(), 2u + 2u * bits + p.phaseSteps + 1u);  // + white_end (the motion check)
  std::set<std::string> names;
  for (const auto& i : set.info) EXPECT_TRUE(names.insert(i.name).second) << "duplicate " << i.name;
  for (int x = 0; x < p.width; ++x) {
    unsigned g = 0;
    for (std::size_t f = 0; f < set.size(); ++f) {
      if (set.info[f].kind != PatternKind::Gray) continue;
      const bool on = set.images[f].at<unsigned char>(17, x) > 127;
      const bool onInv = set.images[f + 1].at<unsigned char>(17, x) > 127;
      ASSERT_EQ(set.info[f + 1].kind, PatternKind::GrayInverse);
      ASSERT_NE(on, onInv);
      g = (g << 1) | (on ? 1U : 0U);
    }
    ASSERT_EQ(grayDecode(g), static_cast<unsigned>(x / (p.periodPx / 2))) << "column " << x;
  }
}

TEST(GrayPhase, PhaseStepsRecoverTheColumnPhase) {
  PatternParams p;
  const PatternSet set = grayPhasePatterns(p);
  for (int x = 0; x < p.width; x += 7) {
    double s = 0, c = 0;
    for (std::size_t f = 0; f < set.size(); ++f) {
      if (set.info[f].kind != PatternKind::Phase) continue;
      const double a = 2 * std::numbers::pi * set.info[f].step / p.phaseSteps;
      const double v = set.images[f].at<unsigned char>(0, x);
      s += v * std::sin(a);
      c += v * std::cos(a);
    }
    double phase = std::atan2(s, c);  // = 2π x / period (mod 2π)
    double expected = std::fmod(2 * std::numbers::pi * (x + 0.5) / p.periodPx, 2 * std::numbers::pi);
    double diff = std::remainder(phase - expected, 2 * std::numbers::pi);
    EXPECT_NEAR(diff, 0.0, 0.01) << "column " << x;
  }
}

TEST(GrayPhase, RowsAreAddedOnRequestAndBadParametersAreRefused) {
  PatternParams p;
  p.rows = true;
  const PatternSet set = grayPhasePatterns(p);
  EXPECT_EQ(set.name, "gray-phase-rows");
  int rows = 0;
  for (const auto& i : set.info) rows += i.axis == PatternAxis::Rows;
  EXPECT_EQ(rows, 2 * grayBits(p.height / (p.periodPx / 2)) + p.phaseSteps);
  p.periodPx = 15;
  EXPECT_THROW(grayPhasePatterns(p), InvalidInputError);
  p.periodPx = 16;
  p.phaseSteps = 3;
  EXPECT_THROW(grayPhasePatterns(p), InvalidInputError);
  EXPECT_THROW(patternSet("no-such-set", 1280, 800), InvalidInputError);
}

TEST(GrayCode, MatchesOpenCvLayoutForTheRealCaptures) {
  const PatternSet set = grayCodePatterns(1024, 768);
  ASSERT_EQ(set.size(), 42u);  // 10 column bits + 10 row bits, each with its inverse, then white and black
  EXPECT_EQ(set.info[40].kind, PatternKind::White);
  EXPECT_EQ(set.info[41].kind, PatternKind::Black);
}

}  // namespace
}  // namespace facebooth::sl

namespace facebooth::sl {
namespace {

// The real captures' projector images (shared/data) were made by OpenCV's GrayCodePattern: ours must be identical,
// so the same decoder serves both.
TEST(GrayCode, IsPixelIdenticalToTheRealCapturesProjectorImages) {
  const std::string dir = std::string(FACEBOOTH_DATA_DIR) + "/structured_light/procam_calibration_chessboard/graycode_pattern";
  const PatternSet set = grayCodePatterns(1024, 768);
  for (std::size_t i = 0; i < set.size(); ++i) {
    const std::string file = dir + "/pattern_" + (i < 10 ? "0" : "") + std::to_string(i) + ".png";
    const cv::Mat ref = cv::imread(file, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(ref.empty()) << file;
    ASSERT_EQ(cv::countNonZero(ref != set.images[i]), 0) << set.info[i].name << " differs from " << file;
  }
}

}  // namespace
}  // namespace facebooth::sl
