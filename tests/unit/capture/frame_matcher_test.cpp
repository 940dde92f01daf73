#include "facebooth/capture/frame_matcher.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace facebooth::capture {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::vector<TriggerEvent> triggers(int n) {
  std::vector<TriggerEvent> t;
  for (int i = 0; i < n; ++i) t.push_back({i, 1'000 * kMs + i * 16 * kMs});
  return t;
}

std::vector<Frame> framesFor(const std::vector<TriggerEvent>& t, std::int64_t latency, std::uint64_t firstSeq) {
  std::vector<Frame> f;
  for (const auto& e : t) {
    Frame fr;
    fr.sequence = firstSeq + f.size();
    fr.timestampNs = e.timeNs + latency;
    fr.image = cv::Mat(1, 1, CV_8UC1, cv::Scalar(e.index));
    f.push_back(fr);
  }
  return f;
}

TEST(FrameMatcher, ReturnsFramesInTriggerOrderWhateverTheDeliveryOrder) {
  const auto t = triggers(41);
  auto frames = framesFor(t, 50'000, 1000);
  std::shuffle(frames.begin(), frames.end(), std::mt19937(7));
  MatchParams p;
  p.latencyNs = 50'000;
  auto r = matchFrames(t, frames, p, "left");
  ASSERT_TRUE(r.ok()) << r.error().what();
  ASSERT_EQ(r->size(), 41u);
  for (int i = 0; i < 41; ++i) EXPECT_EQ((*r)[i].image.at<unsigned char>(0, 0), i);
}

TEST(FrameMatcher, AMissingFrameIsNamedByTriggerIndex) {
  const auto t = triggers(10);
  auto frames = framesFor(t, 0, 0);
  frames.erase(frames.begin() + 4);
  auto r = matchFrames(t, frames, {}, "centre");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, Errc::Timeout);
  EXPECT_NE(r.error().message.find("camera centre: no frame for trigger 4"), std::string::npos) << r.error().message;
}

TEST(FrameMatcher, AFrameNoTriggerExplainsIsRefused) {
  const auto t = triggers(5);
  auto frames = framesFor(t, 0, 0);
  frames[2].timestampNs += 8 * kMs;  // half a period late: belongs to no trigger
  auto r = matchFrames(t, frames, {}, "right");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("matches no trigger"), std::string::npos) << r.error().message;
}

TEST(FrameMatcher, TwoFramesForOneTriggerAndSequenceGapsAreErrors) {
  const auto t = triggers(5);
  auto frames = framesFor(t, 0, 0);
  frames[3].timestampNs = frames[2].timestampNs + 100'000;
  auto r = matchFrames(t, frames, {}, "left");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("two frames"), std::string::npos) << r.error().message;

  frames = framesFor(t, 0, 0);
  for (std::size_t i = 3; i < frames.size(); ++i) frames[i].sequence += 1;  // sensor skipped a frame
  r = matchFrames(t, frames, {}, "left");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("dropped"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace facebooth::capture
