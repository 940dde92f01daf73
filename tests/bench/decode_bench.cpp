// Structured-light decoding: ours (facebooth::sl::decode) against OpenCV contrib's
// structured_light::GrayCodePattern on the same real Gray-code frames (capture_0 of the shared chessboard captures:
// 1280x1024 camera, 1024x768 projector, 40 Gray frames + white + black), in one run.
// BM_OpenCvDecodeOneView = what GrayCodePattern::decode does per camera (the shadow mask from white/black with its
// blackThreshold, then getProjPixel for every lit pixel); BM_OpenCvDecodeTwoViews = GrayCodePattern::decode itself
// (it needs two cameras: capture_0 and capture_1 here, and adds its disparity map); ours decodes the same view(s).
// The speedup counters = OpenCV's mean time / ours (run the OpenCV benchmarks first: registration order does that).
// Run: build/tests/bench/decode_bench [--benchmark_format=json]
#include "facebooth/structured_light/decode.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/structured_light.hpp>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace {
using namespace facebooth;

constexpr int kProjW = 1024, kProjH = 768;
constexpr int kBlackThreshold = 10;  // = DecodeParams::minContrast
constexpr int kWhiteThreshold = 2;   // = DecodeParams::minBitContrast

const std::vector<cv::Mat>& capture(int index) {
  static std::vector<cv::Mat> frames[2];
  if (frames[index].empty()) {
    const std::string dir = std::string(FACEBOOTH_DATA_DIR) +
                            "/structured_light/procam_calibration_chessboard/capture_" + std::to_string(index) + "/";
    for (int i = 0; i < 42; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "graycode_%02d.png", i);
      cv::Mat f = cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
      if (f.empty()) throw std::runtime_error("decode_bench: cannot read " + dir + name);
      frames[index].push_back(f);
    }
  }
  return frames[index];
}

double opencvOneViewNs = 0, opencvTwoViewsNs = 0;

cv::Ptr<cv::structured_light::GrayCodePattern> opencvPattern() {
  cv::structured_light::GrayCodePattern::Params p;
  p.width = kProjW;
  p.height = kProjH;
  auto g = cv::structured_light::GrayCodePattern::create(p);
  g->setBlackThreshold(kBlackThreshold);
  g->setWhiteThreshold(kWhiteThreshold);
  return g;
}

sl::DecodeParams ourParams() {
  sl::DecodeParams p;
  p.minContrast = kBlackThreshold;
  p.minBitContrast = kWhiteThreshold;
  return p;
}

// Mean wall time per iteration of the benchmark loop just finished (ns).
template <typename Fn>
double timeLoop(benchmark::State& state, Fn&& fn) {
  double total = 0;
  long n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    total += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    ++n;
  }
  return n ? total / double(n) : 0.0;
}

void BM_OpenCvDecodeOneView(benchmark::State& state) {
  const auto& f = capture(0);
  const std::vector<cv::Mat> gray(f.begin(), f.begin() + 40);
  const auto g = opencvPattern();
  long valid = 0;
  opencvOneViewNs = timeLoop(state, [&] {
    valid = 0;
    cv::Mat proj(f[0].size(), CV_32FC2, cv::Scalar::all(-1));
    for (int y = 0; y < f[0].rows; ++y)
      for (int x = 0; x < f[0].cols; ++x) {
        if (int(f[40].at<uchar>(y, x)) - int(f[41].at<uchar>(y, x)) <= kBlackThreshold) continue;
        cv::Point p;
        if (!g->getProjPixel(gray, x, y, p)) {  // OpenCV: true = error
          proj.at<cv::Vec2f>(y, x) = cv::Vec2f(float(p.x), float(p.y));
          ++valid;
        }
      }
    benchmark::DoNotOptimize(proj.data);
  });
  state.counters["valid_pixels"] = double(valid);
}

void BM_OursDecodeOneView(benchmark::State& state) {
  const auto& f = capture(0);
  const sl::PatternSet set = sl::grayCodePatterns(kProjW, kProjH);
  const sl::DecodeParams params = ourParams();
  int valid = 0;
  const double ns = timeLoop(state, [&] {
    const sl::DecodedView d = sl::decode(set, f, params);
    valid = d.count(sl::PixelStatus::Valid);
    benchmark::DoNotOptimize(d.col.data);
  });
  state.counters["valid_pixels"] = valid;
  if (opencvOneViewNs > 0 && ns > 0) state.counters["speedup_vs_opencv"] = opencvOneViewNs / ns;
}

void BM_OpenCvDecodeTwoViews(benchmark::State& state) {
  std::vector<std::vector<cv::Mat>> patterns(2);
  std::vector<cv::Mat> whites, blacks;
  for (int c = 0; c < 2; ++c) {
    const auto& f = capture(c);
    patterns[c].assign(f.begin(), f.begin() + 40);
    whites.push_back(f[40]);
    blacks.push_back(f[41]);
  }
  const auto g = opencvPattern();
  opencvTwoViewsNs = timeLoop(state, [&] {
    cv::Mat disparity;
    g->decode(patterns, disparity, blacks, whites, cv::structured_light::DECODE_3D_UNDERWORLD);
    benchmark::DoNotOptimize(disparity.data);
  });
}

void BM_OursDecodeTwoViews(benchmark::State& state) {
  const sl::PatternSet set = sl::grayCodePatterns(kProjW, kProjH);
  const sl::DecodeParams params = ourParams();
  const double ns = timeLoop(state, [&] {
    for (int c = 0; c < 2; ++c) {
      const sl::DecodedView d = sl::decode(set, capture(c), params);
      benchmark::DoNotOptimize(d.col.data);
    }
  });
  if (opencvTwoViewsNs > 0 && ns > 0) state.counters["speedup_vs_opencv"] = opencvTwoViewsNs / ns;
}

// Our gray-phase decode at the booth cameras' resolution (1456x1088): 26 frames (white, black, 8 Gray pairs, 8 phase
// steps, period 16 px), the frames being the pattern images themselves (the work does not depend on the content).
void BM_OursDecodeGrayPhaseBoothSize(benchmark::State& state) {
  sl::PatternParams p;
  p.width = 1456;
  p.height = 1088;
  const sl::PatternSet set = sl::grayPhasePatterns(p);
  int valid = 0;
  timeLoop(state, [&] {
    const sl::DecodedView d = sl::decode(set, set.images);
    valid = d.count(sl::PixelStatus::Valid);
    benchmark::DoNotOptimize(d.col.data);
  });
  state.counters["frames"] = double(set.size());
  state.counters["valid_pixels"] = valid;
}

BENCHMARK(BM_OpenCvDecodeOneView)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_OursDecodeOneView)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_OpenCvDecodeTwoViews)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_OursDecodeTwoViews)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_OursDecodeGrayPhaseBoothSize)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
