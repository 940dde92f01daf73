#include "facebooth/structured_light/motion.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <string>

namespace facebooth::sl {
namespace {

// One level of the pyramid: float images of the crop, and the pixels that may be used.
struct Level {
  cv::Mat ref, cur;  // CV_32FC1
  cv::Mat valid;     // CV_8UC1
};

// 2x2 box average; a pixel is valid when its four children are.
Level halve(const Level& in) {
  Level out;
  const int w = in.ref.cols / 2, h = in.ref.rows / 2;
  out.ref.create(h, w, CV_32FC1);
  out.cur.create(h, w, CV_32FC1);
  out.valid.create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    const float* r0 = in.ref.ptr<float>(2 * y);
    const float* r1 = in.ref.ptr<float>(2 * y + 1);
    const float* c0 = in.cur.ptr<float>(2 * y);
    const float* c1 = in.cur.ptr<float>(2 * y + 1);
    const uint8_t* v0 = in.valid.ptr<uint8_t>(2 * y);
    const uint8_t* v1 = in.valid.ptr<uint8_t>(2 * y + 1);
    float* ro = out.ref.ptr<float>(y);
    float* co = out.cur.ptr<float>(y);
    uint8_t* vo = out.valid.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      ro[x] = 0.25f * (r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1]);
      co[x] = 0.25f * (c0[2 * x] + c0[2 * x + 1] + c1[2 * x] + c1[2 * x + 1]);
      vo[x] = (v0[2 * x] && v0[2 * x + 1] && v1[2 * x] && v1[2 * x + 1]) ? 1 : 0;
    }
  }
  return out;
}

struct Fit {
  Eigen::Vector4d p{0.0, 0.0, 1.0, 0.0};  // shift x, shift y (px of the level), gain, offset
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  double sigma = 0;  // RMS residual
  int pixels = 0;
};

// Gauss-Newton fit of cur(x + d) = gain · ref(x) + offset over the valid pixels, Huber-weighted after the first
// iteration (specular or occluded spots do not drag the shift).
void align(const Level& L, Fit& fit, const MotionParams& params) {
  const int w = L.ref.cols, h = L.ref.rows;
  double huber = 0;  // 0 = unweighted (first iteration)
  for (int it = 0; it < params.maxIterations; ++it) {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    double r2 = 0;
    int n = 0;
    const double dx = fit.p[0], dy = fit.p[1], gain = fit.p[2], offset = fit.p[3];
    const int ix = static_cast<int>(std::floor(dx)), iy = static_cast<int>(std::floor(dy));
    const float fx = static_cast<float>(dx - ix), fy = static_cast<float>(dy - iy);
    const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
    for (int y = 1; y < h - 1; ++y) {
      const int sy = y + iy;
      if (sy < 0 || sy + 1 >= h) continue;
      const float* rm = L.ref.ptr<float>(y - 1);
      const float* r = L.ref.ptr<float>(y);
      const float* rp = L.ref.ptr<float>(y + 1);
      const uint8_t* v = L.valid.ptr<uint8_t>(y);
      const float* c0 = L.cur.ptr<float>(sy);
      const float* c1 = L.cur.ptr<float>(sy + 1);
      for (int x = 1; x < w - 1; ++x) {
        if (!v[x]) continue;
        const int sx = x + ix;
        if (sx < 0 || sx + 1 >= w) continue;
        const double sample = w00 * c0[sx] + w10 * c0[sx + 1] + w01 * c1[sx] + w11 * c1[sx + 1];
        const double res = sample - gain * r[x] - offset;
        const double gx = 0.5 * (r[x + 1] - r[x - 1]), gy = 0.5 * (rp[x] - rm[x]);
        const Eigen::Vector4d j(gain * gx, gain * gy, -r[x], -1.0);
        const double a = std::abs(res);
        const double wt = huber > 0 && a > huber ? huber / a : 1.0;
        A.noalias() += wt * j * j.transpose();
        g.noalias() += wt * j * res;
        r2 += wt * res * res;
        ++n;
      }
    }
    if (n < 16) {
      fit.pixels = n;
      return;
    }
    fit.normal = A;
    fit.pixels = n;
    fit.sigma = std::sqrt(r2 / std::max(1, n - 4));
    huber = 2.0 * fit.sigma;
    const Eigen::Vector4d step = A.ldlt().solve(-g);
    if (!step.allFinite()) return;
    fit.p += step;
    if (std::hypot(step[0], step[1]) < params.convergencePx && it > 0) return;
  }
}

// Separable binomial [1 4 6 4 1]/16 smoothing (σ = 1 px), borders replicated. Without it the bilinear sampling of
// a noisy image lowers the residual at fractional shifts and pulls the estimate toward half pixels.
cv::Mat smooth(const cv::Mat& in) {
  static constexpr float k[5] = {1 / 16.f, 4 / 16.f, 6 / 16.f, 4 / 16.f, 1 / 16.f};
  const int w = in.cols, h = in.rows;
  cv::Mat tmp(h, w, CV_32FC1), out(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    const float* r = in.ptr<float>(y);
    float* t = tmp.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      float a = 0;
      for (int j = -2; j <= 2; ++j) a += k[j + 2] * r[std::clamp(x + j, 0, w - 1)];
      t[x] = a;
    }
  }
  for (int y = 0; y < h; ++y) {
    float* o = out.ptr<float>(y);
    const float* rows[5];
    for (int j = -2; j <= 2; ++j) rows[j + 2] = tmp.ptr<float>(std::clamp(y + j, 0, h - 1));
    for (int x = 0; x < w; ++x)
      o[x] = k[0] * rows[0][x] + k[1] * rows[1][x] + k[2] * rows[2][x] + k[3] * rows[3][x] + k[4] * rows[4][x];
  }
  return out;
}

// The crop's level-0 images: reference and checkpoint as float (smoothed), valid = mask and not clipped in any
// frame used.
Level makeLevel(const cv::Mat& ref, const cv::Mat& cur, const cv::Mat& valid) {
  Level L;
  cv::Mat r, c;
  ref.convertTo(r, CV_32FC1);
  cur.convertTo(c, CV_32FC1);
  L.ref = smooth(r);
  L.cur = smooth(c);
  L.valid = valid.clone();
  return L;
}

MotionCheckpoint compare(const cv::Mat& ref, const cv::Mat& cur, const cv::Mat& valid, int frame,
                         const MotionParams& params) {
  std::vector<Level> pyramid{makeLevel(ref, cur, valid)};
  for (int l = 1; l < params.levels && pyramid.back().ref.cols >= 64 && pyramid.back().ref.rows >= 64; ++l)
    pyramid.push_back(halve(pyramid.back()));
  Fit fit;
  for (int l = static_cast<int>(pyramid.size()) - 1; l >= 0; --l) {
    align(pyramid[l], fit, params);
    if (l > 0) fit.p.head<2>() *= 2.0;
  }
  MotionCheckpoint c;
  c.frame = frame;
  c.shiftPx = {fit.p[0], fit.p[1]};
  c.residual = fit.sigma;
  c.pixels = fit.pixels;
  if (fit.pixels >= 16) {
    // The smoothing correlates neighbouring residuals: n pixels carry n / 13.4 independent ones (the binomial
    // kernel's noise-equivalent area, 1 / Σk² = 256² / 70²).
    constexpr double kCorrelatedPixels = 256.0 * 256.0 / (70.0 * 70.0);
    const Eigen::Matrix4d cov = kCorrelatedPixels * fit.sigma * fit.sigma * fit.normal.inverse();
    const Eigen::Vector2d d(fit.p[0], fit.p[1]);
    const double len = d.norm();
    const Eigen::Matrix2d cd = cov.topLeftCorner<2, 2>();
    c.shiftErrorPx = len > 1e-9 ? std::sqrt(std::max(0.0, (d / len).dot(cd * (d / len))))
                                : std::sqrt(std::max(0.0, 0.5 * cd.trace()));
  }
  return c;
}

}  // namespace

MotionEstimate estimateMotion(const PatternSet& patterns, std::span<const cv::Mat> frames, const cv::Mat& mask,
                              const MotionParams& params) {
  if (frames.size() != patterns.info.size())
    throw InvalidInputError("motion: " + std::to_string(frames.size()) + " frames for the " +
                            std::to_string(patterns.info.size()) + " patterns of set '" + patterns.name + "'");
  MotionEstimate out;
  if (frames.empty()) return out;
  const cv::Mat& first = frames[0];
  if (first.empty() || first.channels() != 1 || (first.depth() != CV_8U && first.depth() != CV_16U))
    throw InvalidInputError("motion: frame 0 must be a non-empty CV_8UC1 or CV_16UC1 image");
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].type() != first.type() || frames[i].size() != first.size())
      throw InvalidInputError("motion: frame " + std::to_string(i) + " (" + patterns.info[i].name +
                              ") differs in size or type from frame 0");
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != first.size()))
    throw InvalidInputError("motion: the mask must be CV_8UC1 of the frames' size");

  // The frames by meaning: whites in projection order, the black frame, and the Gray pairs.
  std::vector<int> whites;
  int black = -1;
  std::vector<std::pair<int, int>> pairs;  // (frame, inverse)
  for (std::size_t i = 0; i < patterns.info.size(); ++i) {
    const PatternInfo& p = patterns.info[i];
    if (p.kind == PatternKind::White) whites.push_back(static_cast<int>(i));
    if (p.kind == PatternKind::Black && black < 0) black = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < patterns.info.size(); ++i) {
    const PatternInfo& p = patterns.info[i];
    if (p.kind != PatternKind::Gray) continue;
    for (std::size_t j = 0; j < patterns.info.size(); ++j)
      if (patterns.info[j].kind == PatternKind::GrayInverse && patterns.info[j].axis == p.axis &&
          patterns.info[j].bit == p.bit)
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  }
  if (whites.empty()) return out;
  out.spansSequence = whites.size() > 1 && whites.back() == static_cast<int>(frames.size()) - 1;

  // The crop: the mask's bounding box with a margin for the gradients and the shift.
  cv::Rect box(0, 0, first.cols, first.rows);
  if (!mask.empty()) {
    int x0 = mask.cols, x1 = -1, y0 = mask.rows, y1 = -1;
    for (int y = 0; y < mask.rows; ++y) {
      const uint8_t* m = mask.ptr<uint8_t>(y);
      for (int x = 0; x < mask.cols; ++x)
        if (m[x]) {
          x0 = std::min(x0, x);
          x1 = std::max(x1, x);
          y0 = std::min(y0, y);
          y1 = std::max(y1, y);
        }
    }
    if (x1 < 0) return out;
    const cv::Rect b(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    const int margin = 8;
    box = cv::Rect(b.x - margin, b.y - margin, b.width + 2 * margin, b.height + 2 * margin) &
          cv::Rect(0, 0, first.cols, first.rows);
  }
  const bool deep = first.depth() == CV_16U;
  const int bitDepth = params.bitDepth > 0 ? params.bitDepth : (deep ? 10 : 8);
  const double saturation = std::ldexp(1.0, bitDepth) - 1.0;
  auto unclipped = [&](std::initializer_list<int> idx) {
    cv::Mat ok = mask.empty() ? cv::Mat(box.size(), CV_8UC1, cv::Scalar(1)) : (mask(box) != 0) / 255;
    for (int i : idx) ok &= (frames[i](box) < saturation) / 255;
    return ok;
  };
  auto sum = [&](int a, int b) {
    cv::Mat fa, fb;
    frames[a](box).convertTo(fa, CV_32FC1);
    frames[b](box).convertTo(fb, CV_32FC1);
    return cv::Mat(fa + fb);
  };

  const int w0 = whites.front();
  std::vector<std::pair<int, MotionCheckpoint>> found;
  if (black >= 0) {
    const cv::Mat ref = sum(w0, black);
    for (const auto& [g, inv] : pairs)
      found.emplace_back(std::max(g, inv), compare(ref, sum(g, inv), unclipped({w0, black, g, inv}),
                                                   std::max(g, inv), params));
  }
  for (std::size_t k = 1; k < whites.size(); ++k)
    found.emplace_back(whites[k], compare(frames[w0](box), frames[whites[k]](box), unclipped({w0, whites[k]}),
                                          whites[k], params));
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [frame, c] : found) {
    const double len = std::hypot(c.shiftPx.x, c.shiftPx.y);
    if (c.pixels >= 16 && len >= out.maxShiftPx) {
      out.maxShiftPx = len;
      out.maxShiftErrorPx = c.shiftErrorPx;
      out.maxShiftFrame = frame;
    }
    out.checkpoints.push_back(c);
  }
  return out;
}

}  // namespace facebooth::sl
