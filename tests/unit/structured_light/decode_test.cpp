// Decoding: round trips (projector image = camera image), degraded round trips, the real Gray-code captures, bad input.
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

namespace facebooth::sl {
namespace {

TEST(DecodeGrayCode, RoundTripIsTheExactIdentity) {
  const PatternSet set = grayCodePatterns(200, 120);
  const DecodedView d = decode(set, set.images);
  ASSERT_EQ(d.col.size(), cv::Size(200, 120));
  ASSERT_FALSE(d.row.empty());
  EXPECT_EQ(d.count(PixelStatus::Valid), 200 * 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 200; ++x) {
      ASSERT_EQ(d.col.at<float>(y, x), static_cast<float>(x)) << "at " << x << "," << y;
      ASSERT_EQ(d.row.at<float>(y, x), static_cast<float>(y)) << "at " << x << "," << y;
    }
}

TEST(DecodeGrayCode, NonPowerOfTwoSizeAndShuffledFrameOrder) {
  PatternSet set = grayCodePatterns(1024, 768);
  // Reverse the frame order: the decoder goes by each frame's meaning, not by its position.
  std::reverse(set.info.begin(), set.info.end());
  std::reverse(set.images.begin(), set.images.end());
  const DecodedView d = decode(set, set.images);
  EXPECT_EQ(d.count(PixelStatus::Valid), 1024 * 768);
  EXPECT_EQ(d.col.at<float>(500, 1023), 1023.0f);
  EXPECT_EQ(d.row.at<float>(767, 3), 767.0f);
}

// 10-bit frames (CV_16UC1, 0..1023, the booth's format) decode the same; a code beyond the projector is flagged.
TEST(DecodeGrayCode, TenBitFramesAndCodesOutsideTheProjector) {
  const PatternSet set = grayCodePatterns(200, 40);
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f;
    img.convertTo(f, CV_16U, 1000.0 / 255);
    frames.push_back(f);
  }
  // Pixel (5, 5) shows the code of column 250, which the 200-column projector does not have.
  const PatternSet wide = grayCodePatterns(256, 40);
  for (std::size_t i = 0; i < set.size(); ++i)
    if (set.info[i].axis == PatternAxis::Columns) {
      for (std::size_t j = 0; j < wide.size(); ++j)
        if (wide.info[j].name == set.info[i].name)
          frames[i].at<uint16_t>(5, 5) = wide.images[j].at<uint8_t>(5, 250) ? 1000 : 0;
    }
  const DecodedView d = decode(set, frames);
  EXPECT_EQ(d.status.at<uint8_t>(5, 5), uint8_t(PixelStatus::OutOfRange));
  EXPECT_EQ(d.count(PixelStatus::Valid), 200 * 40 - 1);
  EXPECT_EQ(d.col.at<float>(20, 123), 123.0f);
  EXPECT_EQ(d.row.at<float>(33, 7), 33.0f);
}

TEST(DecodeGrayPhase, RoundTripIsTheIdentityToAFewHundredthsOfAPixel) {
  PatternParams p;
  p.width = 640;
  p.height = 400;
  p.rows = true;
  const PatternSet set = grayPhasePatterns(p);
  const DecodedView d = decode(set, set.images);
  EXPECT_EQ(d.count(PixelStatus::Valid), p.width * p.height);
  double worst = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      worst = std::max(worst, std::abs(double(d.col.at<float>(y, x)) - x));
      worst = std::max(worst, std::abs(double(d.row.at<float>(y, x)) - y));
    }
  EXPECT_LT(worst, 0.05);
}

// The camera sees the projector through a blur, sensor noise and a gamma: errors stay small, and no pixel lands in a
// wrong period (an error of a period or more would be a gross depth spike).
TEST(DecodeGrayPhase, BlurNoiseAndGammaGiveSmallErrorsAndNoWrongPeriods) {
  PatternParams p;
  p.width = 512;
  p.height = 64;
  p.periodPx = 16;
  p.phaseSteps = 8;
  const PatternSet set = grayPhasePatterns(p);
  cv::RNG rng(7);
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f;
    img.convertTo(f, CV_32F, 1.0 / 255);
    cv::GaussianBlur(f, f, cv::Size(0, 0), 1.2);
    cv::pow(f, 2.2, f);  // the projector's gamma (the patterns are not pre-corrected)
    f = 20 + 200 * f;    // ambient + albedo
    cv::Mat noise(f.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
    f += noise;
    cv::Mat out;
    f.convertTo(out, CV_8U);
    frames.push_back(out);
  }
  const DecodedView d = decode(set, frames);
  std::vector<double> err;
  int gross = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 8; x < p.width - 8; ++x) {  // the blur has nothing to mix with beyond the projector's edges
      const float u = d.col.at<float>(y, x);
      if (std::isnan(u)) continue;
      const double e = std::abs(double(u) - x);
      err.push_back(e);
      if (e > 1.0) ++gross;
    }
  ASSERT_GT(err.size(), 0.99 * p.height * (p.width - 16));
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2], p99 = err[err.size() * 99 / 100];
  std::printf("blur+noise+gamma round trip: median %.4f px, p99 %.4f px, max %.4f px\n", median, p99, err.back());
  EXPECT_LT(median, 0.1);  // the gamma distorts the sinusoid: a small systematic ripple, not a period error
  EXPECT_LT(p99, 0.4);
  EXPECT_EQ(gross, 0);
}

// The mean of the evenly lit frames: white, every Gray pair, every complete phase set; flat light on the scene
// (through the projector's blur and gamma) with one frame's noise over sqrt(frames).
TEST(EvenlyLitMean, IsTheSceneUnderFlatLightWithLessNoise) {
  PatternParams p;
  p.width = 256;
  p.height = 64;
  p.periodPx = 16;
  p.phaseSteps = 8;
  p.rows = true;
  const PatternSet set = grayPhasePatterns(p);
  cv::Mat albedo(p.height, p.width, CV_32F);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) albedo.at<float>(y, x) = ((x / 32 + y / 32) % 2) ? 0.9f : 0.3f;
  cv::RNG rng(5);
  const double sigma = 2.0;
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f;
    img.convertTo(f, CV_32F, 1.0 / 255);
    cv::pow(f, 2.2, f);  // the projector's gamma, then its blur (linear light)
    cv::GaussianBlur(f, f, cv::Size(0, 0), 1.0);
    f = 10 + 200 * f.mul(albedo);
    cv::Mat noise(f.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
    cv::Mat out;
    cv::Mat(f + noise).convertTo(out, CV_8U);
    frames.push_back(out);
  }
  const EvenLight even = evenlyLitMean(set, frames);
  int whites = 0, pairs = 0, phases = 0;
  for (const PatternInfo& i : set.info) {
    whites += i.kind == PatternKind::White;
    pairs += i.kind == PatternKind::Gray;
    phases += i.kind == PatternKind::Phase;
  }
  EXPECT_EQ(phases, 2 * p.phaseSteps);
  EXPECT_EQ(even.frames, whites + 2 * pairs + phases);  // the pairs, both axes' steps; no black
  ASSERT_EQ(even.image.type(), CV_32FC1);
  // Flat: the mean over the scene's light level, away from the projector's edges (the blur), is the albedo times
  // one level; its pixel noise is far below one frame's.
  const cv::Rect inner(8, 8, p.width - 16, p.height - 16);
  cv::Mat ratio = (even.image(inner) - 10.0) / albedo(inner);
  cv::Scalar m, sd;
  cv::meanStdDev(ratio, m, sd);
  std::printf("even light: %d frames, level %.2f, relative SD %.4f\n", even.frames, m[0], sd[0] / m[0]);
  EXPECT_LT(sd[0] / m[0], 0.02);
  // The noise: against the noise-free mean of the same frames.
  cv::Mat white = (even.image(inner) - 10.0);
  cv::Mat resid = white - m[0] * albedo(inner);
  cv::meanStdDev(resid, m, sd);
  EXPECT_LT(sd[0], 2.5 * sigma / std::sqrt(static_cast<double>(even.frames)) + 0.3);  // + quantisation of 8 bits
  // An incomplete phase set is left out; a wrong frame count or size is an error.
  PatternSet partial = set;
  std::vector<cv::Mat> partialFrames = frames;
  for (std::size_t k = 0; k < partial.info.size(); ++k)
    if (partial.info[k].kind == PatternKind::Phase && partial.info[k].axis == PatternAxis::Rows) {
      partial.info.erase(partial.info.begin() + static_cast<std::ptrdiff_t>(k));
      partial.images.erase(partial.images.begin() + static_cast<std::ptrdiff_t>(k));
      partialFrames.erase(partialFrames.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    }
  EXPECT_EQ(evenlyLitMean(partial, partialFrames).frames, even.frames - p.phaseSteps);
  std::vector<cv::Mat> fewer(frames.begin(), frames.end() - 1);
  EXPECT_THROW(evenlyLitMean(set, fewer), InvalidInputError);
  std::vector<cv::Mat> resized = frames;
  resized[3] = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(evenlyLitMean(set, resized), InvalidInputError);
}

// Frames of a gray-phase set through blur, gamma and gain: white = `gain` × 255 + 20 before clipping at 255.
// fullWellFirst: the signal clips at 255 before the noise is added (a sensor's full well, then its read noise).
std::vector<cv::Mat> clippedFrames(const PatternSet& set, double gain, double noiseSigma, int seed,
                                   bool fullWellFirst = false) {
  cv::RNG rng(seed);
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f;
    img.convertTo(f, CV_32F, 1.0 / 255);
    cv::GaussianBlur(f, f, cv::Size(0, 0), 1.2);
    cv::pow(f, 2.2, f);
    f = 20 + gain * 255 * f;
    if (fullWellFirst) f = cv::min(f, 255.0);
    if (noiseSigma > 0) {
      cv::Mat noise(f.size(), CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0, noiseSigma);
      f += noise;
    }
    cv::Mat out;
    f.convertTo(out, CV_8U);  // saturates at 255
    frames.push_back(out);
  }
  return frames;
}

struct ColumnErrors {
  std::vector<double> err;  // sorted
  int gross = 0;
  double median() const { return err[err.size() / 2]; }
  double p99() const { return err[err.size() * 99 / 100]; }
};

ColumnErrors columnErrors(const DecodedView& d, int margin) {
  ColumnErrors e;
  for (int y = 0; y < d.col.rows; ++y)
    for (int x = margin; x < d.col.cols - margin; ++x) {
      const float u = d.col.at<float>(y, x);
      if (std::isnan(u)) continue;
      const double v = std::abs(double(u) - x);
      e.err.push_back(v);
      if (v > 1.0) ++e.gross;
    }
  std::sort(e.err.begin(), e.err.end());
  return e;
}

// Exposed for dark skin, a bright pixel clips at the fringe's peak: fitClippedPhase reads it from the other samples
// (with the gamma's second harmonic fitted: a one-harmonic fit would be off by up to 0.2 px), never in a wrong period.
TEST(DecodeGrayPhase, ClippedPhaseSamplesAreReadFromTheOthers) {
  PatternParams p;
  p.width = 512;
  p.height = 48;
  const PatternSet set = grayPhasePatterns(p);
  const int inner = p.height * (p.width - 16);
  DecodeParams fit;
  fit.fitClippedPhase = true;
  for (double gain : {1.5, 2.0}) {
    SCOPED_TRACE(gain);
    const std::vector<cv::Mat> clean = clippedFrames(set, gain, 0.0, 1);
    EXPECT_GT(decode(set, clean).count(PixelStatus::Saturated), p.width * p.height / 2);  // the default: no value
    const DecodedView d = decode(set, clean, fit);
    EXPECT_GT(d.clippedFits, p.width * p.height / 2);
    const ColumnErrors e = columnErrors(d, 8);
    ASSERT_GT(e.err.size(), 0.99 * inner);
    std::printf("clipped at gain %.1f, no noise: median %.4f px, p99 %.4f px, max %.4f px\n", gain, e.median(),
                e.p99(), e.err.back());
    EXPECT_LT(e.err.back(), 0.06);

    fit.maxPhaseNoisePx = 1.0;  // the precision test with the fit's noise gain
    const DecodedView n = decode(set, clippedFrames(set, gain, 1.5, 7), fit);
    fit.maxPhaseNoisePx = 0.0;
    const ColumnErrors en = columnErrors(n, 8);
    ASSERT_GT(en.err.size(), 0.99 * inner);
    std::printf("clipped at gain %.1f, noise 1.5: median %.4f px, p99 %.4f px, max %.4f px\n", gain, en.median(),
                en.p99(), en.err.back());
    EXPECT_LT(en.median(), 0.1);
    EXPECT_LT(en.p99(), 0.4);
    EXPECT_EQ(en.gross, 0);
  }
}

// A sensor clips at full well *before* its read noise: a clipped sample then reads 255 minus |noise| as often as 255.
// Taken at its value, such a sample pulls the fitted peak down and the truly clipped ones look inconsistent (the
// pixel is lost); within clipNoiseMargin σ₀ of 255 (σ₀ measured on the frames) it counts as clipped instead.
TEST(DecodeGrayPhase, SamplesClippedBeforeTheReadNoiseStillCountAsClipped) {
  PatternParams p;
  p.width = 512;
  p.height = 48;
  const PatternSet set = grayPhasePatterns(p);
  const int inner = p.height * (p.width - 16);
  const std::vector<cv::Mat> frames = clippedFrames(set, 2.0, 4.0, 11, true);
  DecodeParams fit;
  fit.fitClippedPhase = true;
  fit.maxPhaseNoisePx = 1.0;
  fit.clipNoiseMargin = 0.0;
  const DecodedView atLevel = decode(set, frames, fit);
  fit.clipNoiseMargin = 3.0;
  const DecodedView d = decode(set, frames, fit);
  std::printf("clipped before read noise: saturated %d (margin 0) -> %d (margin 3 sigma, sigma %.2f)\n",
              atLevel.count(PixelStatus::Saturated), d.count(PixelStatus::Saturated), d.noiseSigma);
  // σ₀ reads low (~3): where the fringe's peak clips, half of the noise is cut off by the 8-bit range.
  EXPECT_GT(d.noiseSigma, 2.0);
  EXPECT_LT(d.noiseSigma, 5.0);
  EXPECT_GT(atLevel.count(PixelStatus::Saturated), inner / 20);
  EXPECT_LT(d.count(PixelStatus::Saturated), atLevel.count(PixelStatus::Saturated) / 4);
  const ColumnErrors e = columnErrors(d, 8);
  ASSERT_GT(e.err.size(), 0.97 * inner);
  std::printf("  margin 3 sigma: median %.4f px, p99 %.4f px, max %.4f px\n", e.median(), e.p99(), e.err.back());
  EXPECT_LT(e.median(), 0.1);
  EXPECT_LT(e.p99(), 0.4);
  EXPECT_EQ(e.gross, 0);
}

// Beyond what the fit can carry (fewer than 5 unclipped samples of 8), or a clipped sample where the fringe is dark
// (not light, e.g. a specular flash or a moved head), the pixel is Saturated, not a guess.
TEST(DecodeGrayPhase, TooManyOrImplausiblyClippedSamplesStaySaturated) {
  PatternParams p;
  p.width = 256;
  p.height = 16;
  const PatternSet set = grayPhasePatterns(p);
  DecodeParams fit;
  fit.fitClippedPhase = true;
  const DecodedView over = decode(set, clippedFrames(set, 12.0, 0.0, 1), fit);
  EXPECT_GT(over.count(PixelStatus::Saturated), 0.9 * p.width * p.height);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      if (over.status.at<uint8_t>(y, x) == uint8_t(PixelStatus::Saturated)) {
        ASSERT_TRUE(std::isnan(over.col.at<float>(y, x)));
      }

  std::vector<cv::Mat> frames = clippedFrames(set, 0.8, 0.0, 1);  // nothing clips
  const DecodedView ok = decode(set, frames, fit);
  EXPECT_EQ(ok.clippedFits, 0);
  const int x = 100, y = 8;
  ASSERT_EQ(ok.status.at<uint8_t>(y, x), uint8_t(PixelStatus::Valid));
  // Clip the step where the pixel is darkest.
  int darkest = -1, value = 256;
  for (std::size_t i = 0; i < set.size(); ++i)
    if (set.info[i].kind == PatternKind::Phase && frames[i].at<uint8_t>(y, x) < value) {
      value = frames[i].at<uint8_t>(y, x);
      darkest = static_cast<int>(i);
    }
  ASSERT_GE(darkest, 0);
  frames[darkest].at<uint8_t>(y, x) = 255;
  const DecodedView bad = decode(set, frames, fit);
  EXPECT_EQ(bad.status.at<uint8_t>(y, x), uint8_t(PixelStatus::Saturated));
  EXPECT_TRUE(std::isnan(bad.col.at<float>(y, x)));
  EXPECT_EQ(bad.count(PixelStatus::Valid), ok.count(PixelStatus::Valid) - 1);
}

TEST(Decode, QualityCodesFlagShadowSaturationAndLowModulation) {
  PatternParams p;
  p.width = 128;
  p.height = 32;
  const PatternSet set = grayPhasePatterns(p);
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f = img.clone();
    f(cv::Rect(0, 0, 32, 32)).setTo(3);  // shadow: nothing reaches these pixels
    if (set.info[&img - set.images.data()].kind == PatternKind::Phase)
      f(cv::Rect(32, 0, 32, 32)).setTo(128);  // the sinusoid is washed out (defocus), white and black are fine
    cv::Mat sat = f(cv::Rect(64, 0, 32, 32));
    sat = sat * 2;  // clipped at 255
    frames.push_back(f);
  }
  const DecodedView d = decode(set, frames);
  EXPECT_EQ(d.status.at<uint8_t>(10, 10), uint8_t(PixelStatus::Shadow));
  EXPECT_EQ(d.status.at<uint8_t>(10, 40), uint8_t(PixelStatus::LowModulation));
  EXPECT_EQ(d.status.at<uint8_t>(10, 70), uint8_t(PixelStatus::Saturated));
  EXPECT_EQ(d.status.at<uint8_t>(10, 110), uint8_t(PixelStatus::Valid));
  for (int x = 0; x < 96; ++x) EXPECT_TRUE(std::isnan(d.col.at<float>(5, x))) << x;
  EXPECT_EQ(d.count(PixelStatus::Shadow), 32 * 32);
  EXPECT_NEAR(d.col.at<float>(10, 110), 110.0f, 0.05f);
}

TEST(Decode, BlackFramesAreAllShadowNotGarbage) {
  const PatternSet set = grayCodePatterns(64, 32);
  std::vector<cv::Mat> frames(set.size(), cv::Mat(32, 64, CV_8UC1, cv::Scalar(2)));
  const DecodedView d = decode(set, frames);
  EXPECT_EQ(d.count(PixelStatus::Shadow), 64 * 32);
  EXPECT_EQ(cv::countNonZero(d.col == d.col), 0);  // all NaN
}

TEST(Decode, InconsistentCodeIsFlagged) {
  PatternParams p;
  p.width = 128;
  p.height = 16;
  const PatternSet set = grayPhasePatterns(p);
  std::vector<cv::Mat> frames;
  for (std::size_t i = 0; i < set.size(); ++i) {
    cv::Mat f = set.images[i].clone();
    // Flip the finest Gray bit over the half period 40..47 (second half of period 2): where the coarse bits decide
    // (mid-period) the phase overrules it (x 40, 41 stay right); where the phase lies more than codeTolerance·period
    // (2 px) outside the stripe the code names, the pixel is flagged (x 42..45). x 46, 47 lie within 2 px of the
    // stripe the flipped code names and are indistinguishable from a blurred period edge: the test does not judge them.
    const int bits = grayBits(p.width / (p.periodPx / 2));
    if ((set.info[i].kind == PatternKind::Gray || set.info[i].kind == PatternKind::GrayInverse) &&
        set.info[i].bit == bits - 1)
      f(cv::Rect(40, 0, 8, 16)) = 255 - f(cv::Rect(40, 0, 8, 16));
    frames.push_back(f);
  }
  const DecodedView d = decode(set, frames);
  for (int x = 40; x < 42; ++x) EXPECT_NEAR(d.col.at<float>(8, x), float(x), 0.05f) << x;
  for (int x = 42; x < 46; ++x) EXPECT_EQ(d.status.at<uint8_t>(8, x), uint8_t(PixelStatus::InconsistentCode)) << x;
  EXPECT_NEAR(d.col.at<float>(8, 100), 100.0f, 0.05f);
}

TEST(Decode, BadInputNamesTheFrame) {
  const PatternSet set = grayCodePatterns(64, 32);
  std::vector<cv::Mat> frames = set.images;
  frames.pop_back();
  EXPECT_THROW(decode(set, frames), InvalidInputError);
  frames = set.images;
  frames[5] = cv::Mat(16, 16, CV_8UC1, cv::Scalar(0));
  try {
    decode(set, frames);
    FAIL() << "no error for a frame of the wrong size";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 5"), std::string::npos) << e.what();
  }
  frames = set.images;
  frames[3] = cv::Mat(32, 64, CV_32FC1, cv::Scalar(0));
  EXPECT_THROW(decode(set, frames), InvalidInputError);
  frames[0] = cv::Mat();
  EXPECT_THROW(decode(set, frames), InvalidInputError);
}

// The real captures: a chessboard under OpenCV's 1024x768 Gray-code sequence, seen by a 1280x1024 camera.
TEST(DecodeRealCaptures, ChessboardCaptureDecodesOverMostOfTheBoard) {
  const std::filesystem::path dir =
      std::filesystem::path(FACEBOOTH_DATA_DIR) / "structured_light/procam_calibration_chessboard/capture_0";
  ASSERT_TRUE(std::filesystem::exists(dir / "graycode_41.png")) << "real captures missing in " << dir;
  const PatternSet set = grayCodePatterns(1024, 768);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 42; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "graycode_%02d.png", i);
    frames.push_back(cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE));
    ASSERT_FALSE(frames.back().empty()) << name;
  }
  const DecodedView d = decode(set, frames);
  std::printf("real capture_0: valid %.3f, shadow %d, low-mod %d, saturated %d, out-of-range %d\n", d.validFraction(),
              d.count(PixelStatus::Shadow), d.count(PixelStatus::LowModulation), d.count(PixelStatus::Saturated),
              d.count(PixelStatus::OutOfRange));
  // The board fills the middle of the image: most of the centre region decodes.
  const cv::Rect centre(frames[0].cols / 4, frames[0].rows / 4, frames[0].cols / 2, frames[0].rows / 2);
  const double centreValid = cv::countNonZero(d.status(centre) == 0) / double(centre.area());
  std::printf("real capture_0: centre valid %.3f\n", centreValid);
  EXPECT_GT(centreValid, 0.6);
  double minC, maxC, minR, maxR;
  cv::Mat valid = d.status == 0;
  cv::minMaxLoc(d.col, &minC, &maxC, nullptr, nullptr, valid);
  cv::minMaxLoc(d.row, &minR, &maxR, nullptr, nullptr, valid);
  EXPECT_GE(minC, 0);
  EXPECT_LE(maxC, 1023);
  EXPECT_GE(minR, 0);
  EXPECT_LE(maxR, 767);
  // Neighbouring camera pixels see neighbouring projector pixels: the decoded map is smooth almost everywhere.
  int rough = 0, pairs = 0;
  for (int y = centre.y; y < centre.br().y; ++y)
    for (int x = centre.x; x + 1 < centre.br().x; ++x) {
      const float a = d.col.at<float>(y, x), b = d.col.at<float>(y, x + 1);
      if (std::isnan(a) || std::isnan(b)) continue;
      ++pairs;
      if (std::abs(a - b) > 4) ++rough;
    }
  ASSERT_GT(pairs, 0);
  EXPECT_LT(rough, 0.01 * pairs);

  // The finest stripes (one projector pixel, about 1.25 camera pixels) are blurred to a few grey levels on the black
  // squares; reading every bit regardless of its contrast still gives a smooth map over nearly the whole board.
  DecodeParams all;
  all.minBitContrast = 0;
  const DecodedView e = decode(set, frames, all);
  const double centreAll = cv::countNonZero(e.status(centre) == 0) / double(centre.area());
  rough = pairs = 0;
  for (int y = centre.y; y < centre.br().y; ++y)
    for (int x = centre.x; x + 1 < centre.br().x; ++x) {
      const float a = e.col.at<float>(y, x), b = e.col.at<float>(y, x + 1);
      if (std::isnan(a) || std::isnan(b)) continue;
      ++pairs;
      if (std::abs(a - b) > 4) ++rough;
    }
  std::printf("real capture_0, all bits read: centre valid %.3f, rough pairs %.4f\n", centreAll, rough / double(pairs));
  EXPECT_GT(centreAll, 0.9);
  EXPECT_LT(rough, 0.01 * pairs);
}

}  // namespace
}  // namespace facebooth::sl

namespace facebooth::sl {
namespace {

// Dark, noisy frames (albedo 0.06 of a 255-level white, noise σ 4 grey levels like the simulated booth): the phase
// precision test measures the noise from the frames themselves and rejects the pixels whose column would be too
// noisy; the 3×3 fallback recovers most of them at an accuracy that stays well under a projector pixel.
TEST(DecodeGrayPhase, PhasePrecisionTestMeasuresTheNoiseAndTheFallbackAveragesDarkPixels) {
  PatternParams p;
  p.width = 512;
  p.height = 64;
  const PatternSet set = grayPhasePatterns(p);
  cv::RNG rng(11);
  std::vector<cv::Mat> frames;
  for (const cv::Mat& img : set.images) {
    cv::Mat f;
    img.convertTo(f, CV_32F, 1.0 / 255);
    f = 3 + 15 * f;  // ambient + a dark albedo: white - black = 15 grey levels
    cv::Mat noise(f.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, 4.0);
    f += noise;
    cv::Mat out;
    f.convertTo(out, CV_8U);
    frames.push_back(out);
  }
  DecodeParams dp;
  dp.minModulation = 3.0;
  dp.minContrast = 5.0;
  dp.maxPhaseNoisePx = 1.0;
  const DecodedView alone = decode(set, frames, dp);
  EXPECT_NEAR(alone.noiseSigma, 4.0, 0.8) << "the read noise is measured from the pair sums";
  dp.averageLowSignal = true;
  const DecodedView averaged = decode(set, frames, dp);
  EXPECT_GT(averaged.averaged, 0);
  EXPECT_EQ(averaged.count(PixelStatus::Valid), alone.count(PixelStatus::Valid) + averaged.averaged);
  EXPECT_GT(averaged.validFraction(), alone.validFraction() + 0.1);
  std::vector<double> err;
  for (int y = 2; y < p.height - 2; ++y)
    for (int x = 8; x < p.width - 8; ++x) {
      const float u = averaged.col.at<float>(y, x);
      if (!std::isnan(u)) err.push_back(std::abs(double(u) - x));
    }
  std::sort(err.begin(), err.end());
  ASSERT_FALSE(err.empty());
  std::printf("dark frames: valid %.3f alone, %.3f with the 3x3 fallback; median error %.3f px, p99 %.3f px\n",
              alone.validFraction(), averaged.validFraction(), err[err.size() / 2], err[err.size() * 99 / 100]);
  EXPECT_LT(err[err.size() / 2], 0.5);
  EXPECT_LT(err[err.size() * 99 / 100], 2.0);
}

}  // namespace
}  // namespace facebooth::sl
