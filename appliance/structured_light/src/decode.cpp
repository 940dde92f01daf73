#include "facebooth/structured_light/decode.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace facebooth::sl {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Where each meaning sits in the frame list, for one axis.
struct AxisLayout {
  bool present = false;
  std::vector<int> gray;     // frame index of Gray bit b (0 = most significant)
  std::vector<int> inverse;  // frame index of its inverse
  std::vector<int> phase;    // frame index of phase step k
  int stripeWidth = 1;       // projector pixels per Gray code value
  int extent = 0;            // projector columns (or rows)
  int period = 0;            // phase period (pixels), 0 = no phase
};

struct Layout {
  int white = -1;
  int black = -1;
  AxisLayout axes[2];  // columns, rows
};

std::string frameName(const PatternSet& set, std::size_t i) {
  return "frame " + std::to_string(i) + " (" + (i < set.info.size() ? set.info[i].name : std::string("?")) + ")";
}

Layout layoutOf(const PatternSet& set) {
  if (set.info.size() != set.images.size() && !set.images.empty())
    throw InvalidInputError("pattern set '" + set.name + "': " + std::to_string(set.info.size()) +
                            " descriptions for " + std::to_string(set.images.size()) + " images");
  Layout L;
  for (std::size_t i = 0; i < set.info.size(); ++i) {
    const PatternInfo& p = set.info[i];
    const int idx = static_cast<int>(i);
    if (p.kind == PatternKind::White) {
      if (L.white < 0) L.white = idx;  // the first white is the reference; a repeat at the end is the motion check's
      continue;
    }
    if (p.kind == PatternKind::Black) {
      L.black = idx;
      continue;
    }
    if (p.kind == PatternKind::Image)
      throw InvalidInputError("pattern set '" + set.name + "': " + frameName(set, i) +
                              " is an image of unknown meaning; only generated sets can be decoded");
    if (p.axis != PatternAxis::Columns && p.axis != PatternAxis::Rows)
      throw InvalidInputError("pattern set '" + set.name + "': " + frameName(set, i) + " has no axis");
    AxisLayout& a = L.axes[p.axis == PatternAxis::Columns ? 0 : 1];
    a.present = true;
    const int n = p.kind == PatternKind::Phase ? p.step : p.bit;
    if (n < 0 || n > 63)
      throw InvalidInputError("pattern set '" + set.name + "': " + frameName(set, i) + " has a bad bit/step number");
    std::vector<int>& list = p.kind == PatternKind::Gray          ? a.gray
                             : p.kind == PatternKind::GrayInverse ? a.inverse
                                                                  : a.phase;
    if (static_cast<int>(list.size()) <= n) list.resize(n + 1, -1);
    if (list[n] >= 0)
      throw InvalidInputError("pattern set '" + set.name + "': " + frameName(set, i) + " duplicates frame " +
                              std::to_string(list[n]));
    list[n] = idx;
  }
  if (L.white < 0 || L.black < 0)
    throw InvalidInputError("pattern set '" + set.name + "' has no white and black frames: cannot decode");
  if (!L.axes[0].present && !L.axes[1].present)
    throw InvalidInputError("pattern set '" + set.name + "' encodes neither columns nor rows");
  for (int ax = 0; ax < 2; ++ax) {
    AxisLayout& a = L.axes[ax];
    if (!a.present) continue;
    const char* axisName = ax == 0 ? "columns" : "rows";
    a.extent = ax == 0 ? set.params.width : set.params.height;
    if (a.gray.empty() || a.gray.size() != a.inverse.size() ||
        std::any_of(a.gray.begin(), a.gray.end(), [](int v) { return v < 0; }) ||
        std::any_of(a.inverse.begin(), a.inverse.end(), [](int v) { return v < 0; }))
      throw InvalidInputError("pattern set '" + set.name + "': the " + axisName +
                              " need complementary Gray pairs for every bit");
    if (a.gray.size() > 30)
      throw InvalidInputError("pattern set '" + set.name + "': too many Gray bits for the " + axisName);
    if (std::any_of(a.phase.begin(), a.phase.end(), [](int v) { return v < 0; }))
      throw InvalidInputError("pattern set '" + set.name + "': a phase step of the " + axisName + " is missing");
    if (!a.phase.empty()) {
      if (a.phase.size() < 3)
        throw InvalidInputError("pattern set '" + set.name + "': at least 3 phase steps are needed");
      if (set.params.periodPx < 4 || set.params.periodPx % 2 != 0)
        throw InvalidInputError("pattern set '" + set.name + "': phase frames need an even period >= 4, got " +
                                std::to_string(set.params.periodPx));
      a.period = set.params.periodPx;
      a.stripeWidth = a.period / 2;
    }
    if (a.extent <= 0)
      throw InvalidInputError("pattern set '" + set.name + "': projector size " + std::to_string(set.params.width) +
                              "x" + std::to_string(set.params.height) + " is not positive");
    if ((static_cast<long long>(a.extent) + a.stripeWidth - 1) / a.stripeWidth > (1LL << a.gray.size()))
      throw InvalidInputError("pattern set '" + set.name + "': " + std::to_string(a.gray.size()) +
                              " Gray bits cannot encode " + std::to_string(a.extent) + " " + axisName);
  }
  return L;
}

// The least-squares fit of I_k = A + a cos θ_k + b sin θ_k + a₂ cos 2θ_k + b₂ sin 2θ_k (θ_k = 2πk/N) to the unclipped
// samples of one clip pattern: coefficient j = Σ_k pinv[j·N + k] · I_k (zero weight on clipped k), and the noise
// gains of (a, b): var(a) = σ²·gaa, cov = σ²·gab, var(b) = σ²·gbb.
struct ClipFit {
  bool usable = false;
  std::vector<float> pinv;  // 5 × N
  float gaa = 0, gab = 0, gbb = 0;
};
constexpr int kClipFitTerms = 5;
constexpr int kClipFitMaxSteps = 12;

std::vector<ClipFit> clipFits(int steps) {
  std::vector<ClipFit> fits(std::size_t{1} << steps);
  for (std::size_t mask = 1; mask < fits.size(); ++mask) {
    std::vector<int> kept;
    for (int k = 0; k < steps; ++k)
      if (!(mask & (std::size_t{1} << k))) kept.push_back(k);
    if (static_cast<int>(kept.size()) < kClipFitTerms) continue;
    cv::Mat M(static_cast<int>(kept.size()), kClipFitTerms, CV_64FC1);
    for (int i = 0; i < M.rows; ++i) {
      const double t = kTwoPi * kept[i] / steps;
      const double row[kClipFitTerms] = {1.0, std::cos(t), std::sin(t), std::cos(2 * t), std::sin(2 * t)};
      for (int j = 0; j < kClipFitTerms; ++j) M.at<double>(i, j) = row[j];
    }
    cv::Mat P;  // kClipFitTerms × kept
    if (cv::invert(M, P, cv::DECOMP_SVD) <= 0) continue;
    // Trigonometric polynomials of degree 2 have at most 4 roots: any 5 distinct angles give full rank.
    ClipFit& f = fits[mask];
    f.usable = true;
    f.pinv.assign(static_cast<std::size_t>(kClipFitTerms) * steps, 0.0f);
    for (int j = 0; j < kClipFitTerms; ++j)
      for (int i = 0; i < P.cols; ++i) f.pinv[j * steps + kept[i]] = static_cast<float>(P.at<double>(j, i));
    for (int i = 0; i < P.cols; ++i) {
      const double ra = P.at<double>(1, i), rb = P.at<double>(2, i);
      f.gaa += static_cast<float>(ra * ra);
      f.gab += static_cast<float>(ra * rb);
      f.gbb += static_cast<float>(rb * rb);
    }
  }
  return fits;
}

// Per-axis constants of the inner loop.
struct AxisPlan {
  float phaseNoiseFactor = 0.0f;  // (P/(2π))² · (2/N) / maxPhaseNoisePx²
  std::vector<ClipFit> clipFits;  // per clip pattern (bit k = sample k clipped); empty = clipped pixels are Saturated
  bool present = false;
  int bits = 0;
  int steps = 0;
  int stripeWidth = 1;
  int extent = 0;
  float period = 0.0f;
  std::vector<float> cosK, sinK;
};

struct Plan {
  float minContrast, minBitContrast, bitContrastFraction, minModulation, minRelModulation, codeTolerance;
  int saturation;
  int clipLevel;  // a phase sample at or above this counts as clipped (≤ saturation; DecodeParams::clipNoiseMargin)
  // Phase precision test: LowModulation when σ_I² · phaseNoiseFactor[axis] > B², i.e. when the column's standard
  // deviation P/(2π)·√(2/N)·σ_I/B exceeds maxPhaseNoisePx; σ_I² = noiseVar0 + noiseSlope · (mean phase frame level).
  bool phaseNoiseTest = false;
  float noiseVar0 = 0.0f, noiseSlope = 0.0f;
  AxisPlan axes[2];
};

// Decodes the Gray code of one pixel: returns the code value and the smallest pair contrast; sets `saturated` when a
// pair is clipped on both frames.
template <typename T>
inline unsigned readGray(const T* const* g, const T* const* inv, int bits, int x, int saturation, float& minPair,
                         bool& saturated) {
  unsigned code = 0;
  for (int b = 0; b < bits; ++b) {
    const int p = g[b][x], q = inv[b][x];
    code = (code << 1) | (p > q ? 1U : 0U);
    const float d = static_cast<float>(p > q ? p - q : q - p);
    minPair = std::min(minPair, d);
    if (p >= saturation && q >= saturation) saturated = true;
  }
  return code;
}

// `clipped` (CV_8UC1, may be null): set to 1 where a phase sample was clipped, whatever the outcome.
template <typename T>
void decodeRows(const Plan& plan, const std::vector<const cv::Mat*>& fr, const Layout& L, DecodedView& out,
                const cv::Range& range, std::array<std::atomic<int>, kPixelStatusCount>& counts, cv::Mat* clipped,
                std::atomic<int>* clippedFits) {
  const int width = fr[0]->cols;
  std::array<int, kPixelStatusCount> local{};
  int localFits = 0;
  std::vector<const T*> gray[2], inverse[2], phase[2];
  for (int y = range.start; y < range.end; ++y) {
    const T* white = fr[L.white]->ptr<T>(y);
    const T* black = fr[L.black]->ptr<T>(y);
    for (int ax = 0; ax < 2; ++ax) {
      const AxisLayout& a = L.axes[ax];
      gray[ax].clear();
      inverse[ax].clear();
      phase[ax].clear();
      for (int i : a.gray) gray[ax].push_back(fr[i]->ptr<T>(y));
      for (int i : a.inverse) inverse[ax].push_back(fr[i]->ptr<T>(y));
      for (int i : a.phase) phase[ax].push_back(fr[i]->ptr<T>(y));
    }
    float* outCoord[2] = {out.col.ptr<float>(y), out.row.empty() ? nullptr : out.row.ptr<float>(y)};
    uint8_t* status = out.status.ptr<uint8_t>(y);
    float* modulation = out.modulation.ptr<float>(y);
    float* contrastOut = out.contrast.ptr<float>(y);
    uint8_t* clippedRow = clipped ? clipped->ptr<uint8_t>(y) : nullptr;
    for (int x = 0; x < width; ++x) {
      const float contrast = static_cast<float>(white[x]) - static_cast<float>(black[x]);
      contrastOut[x] = contrast;
      PixelStatus st = PixelStatus::Valid;
      float coord[2] = {kNaN, kNaN};
      float mod = std::numeric_limits<float>::infinity();
      bool fitted = false;
      if (clippedRow) clippedRow[x] = 0;
      if (contrast < plan.minContrast) st = PixelStatus::Shadow;
      for (int ax = 0; ax < 2 && st == PixelStatus::Valid; ++ax) {
        const AxisPlan& a = plan.axes[ax];
        if (!a.present) continue;
        float minPair = std::numeric_limits<float>::infinity();
        bool saturated = false;
        if (a.steps == 0) {
          const unsigned code =
              readGray<T>(gray[ax].data(), inverse[ax].data(), a.bits, x, plan.saturation, minPair, saturated);
          // Plain Gray code: every bit must be readable.
          mod = std::min(mod, minPair);
          if (saturated) {
            st = PixelStatus::Saturated;
          } else if (minPair < plan.minBitContrast) {
            st = PixelStatus::LowModulation;
          } else {
            const unsigned n = grayDecode(code);
            if (n >= static_cast<unsigned>(a.extent))
              st = PixelStatus::OutOfRange;
            else
              coord[ax] = static_cast<float>(n);
          }
          continue;
        }
        // Phase: I_k = A + B cos(φ - 2πk/N)  =>  Σ I_k cos = (N/2) B cos φ, Σ I_k sin = (N/2) B sin φ.
        float s = 0.0f, c = 0.0f, level = 0.0f;
        unsigned clipMask = 0;
        for (int k = 0; k < a.steps; ++k) {
          const int v = phase[ax][k][x];
          if (v >= plan.clipLevel) clipMask |= 1U << k;
          s += static_cast<float>(v) * a.sinK[k];
          c += static_cast<float>(v) * a.cosK[k];
          level += static_cast<float>(v);
        }
        float noiseGain = 1.0f;  // the phase variance relative to the N-step sums' σ²·2/(N·B²)
        if (clipMask != 0) {
          if (clippedRow) clippedRow[x] = 1;
          const ClipFit* f = a.clipFits.empty() ? nullptr : &a.clipFits[clipMask];
          if (!f || !f->usable) {
            st = PixelStatus::Saturated;
            continue;
          }
          float coef[kClipFitTerms] = {};
          for (int k = 0; k < a.steps; ++k) {
            const float v = static_cast<float>(phase[ax][k][x]);
            for (int j = 0; j < kClipFitTerms; ++j) coef[j] += f->pinv[j * a.steps + k] * v;
          }
          const float amp = std::hypot(coef[1], coef[2]);
          // A clipped sample must be where the fitted fringe is bright.
          bool consistent = amp > 0.0f;
          for (int k = 0; k < a.steps && consistent; ++k) {
            if (!(clipMask & (1U << k))) continue;
            const float c2 = a.cosK[k] * a.cosK[k] - a.sinK[k] * a.sinK[k], s2 = 2.0f * a.sinK[k] * a.cosK[k];
            const float model = coef[0] + coef[1] * a.cosK[k] + coef[2] * a.sinK[k] + coef[3] * c2 + coef[4] * s2;
            consistent = model >= static_cast<float>(plan.clipLevel) - 0.25f * amp;
          }
          if (!consistent) {
            st = PixelStatus::Saturated;
            continue;
          }
          const float half = 0.5f * static_cast<float>(a.steps);
          c = coef[1] * half;
          s = coef[2] * half;
          level = coef[0] * static_cast<float>(a.steps);
          noiseGain = (coef[2] * coef[2] * f->gaa - 2.0f * coef[1] * coef[2] * f->gab + coef[1] * coef[1] * f->gbb) /
                      (amp * amp) * half;
          fitted = true;
        }
        const float B = 2.0f / static_cast<float>(a.steps) * std::sqrt(s * s + c * c);
        mod = std::min(mod, B);
        if (B < plan.minModulation || B < plan.minRelModulation * contrast) {
          st = PixelStatus::LowModulation;
          continue;
        }
        if (plan.phaseNoiseTest) {
          const float var = plan.noiseVar0 + plan.noiseSlope * level / static_cast<float>(a.steps);
          if (var * a.phaseNoiseFactor * noiseGain > B * B) {
            st = PixelStatus::LowModulation;
            continue;
          }
        }
        float phi = std::atan2(s, c);
        if (phi < 0.0f) phi += static_cast<float>(kTwoPi);
        const float frac = phi / static_cast<float>(kTwoPi);  // position within the period, [0, 1)
        // Gray bits, with their reliability: a bit is weak when |frame - inverse| is below the bit threshold.
        const float strong = std::max(plan.minBitContrast, plan.bitContrastFraction * contrast);
        unsigned code = 0;
        int weakCoarse = 0;
        bool weakFine = false;
        for (int b = 0; b < a.bits; ++b) {
          const int pv = gray[ax][b][x], qv = inverse[ax][b][x];
          code = (code << 1) | (pv > qv ? 1U : 0U);
          const bool weak = static_cast<float>(pv > qv ? pv - qv : qv - pv) < strong;
          if (b + 1 < a.bits)
            weakCoarse += weak ? 1 : 0;
          else
            weakFine = weak;
          if (pv >= plan.saturation && qv >= plan.saturation) saturated = true;
        }
        if (saturated) {
          st = PixelStatus::Saturated;
          continue;
        }
        // The coarse bits switch only at period edges (frac near 0 or 1), the finest one only mid-period. Mid-period
        // every coarse bit must be readable; near an edge one coarse bit may be blurred (Gray code: only one bit
        // switches there) but the finest must be readable. Anything else is noise, not pattern: no value.
        const bool edgeZone = frac < 0.25f || frac > 0.75f;
        if (edgeZone ? (weakFine || weakCoarse > 1) : weakCoarse > 0) {
          st = PixelStatus::LowModulation;
          continue;
        }
        const int n = static_cast<int>(grayDecode(code));        // half-period index (all bits)
        const int k1 = static_cast<int>(grayDecode(code >> 1));  // period index (coarse bits only)
        // Period-edge correction: the coarse bits switch at period edges, exactly where the phase wraps, so there
        // the period comes from the finest bit (it switches mid-period, where it is unambiguous).
        int k;
        if (frac < 0.25f)
          k = (n + 1) >> 1;
        else if (frac > 0.75f)
          k = ((n + 1) >> 1) - 1;
        else
          k = k1;
        const float xs = (frac + static_cast<float>(k)) * a.period;  // = u + 0.5
        const float lo = static_cast<float>(n * a.stripeWidth), hi = lo + static_cast<float>(a.stripeWidth);
        const float outside = std::max({0.0f, lo - xs, xs - hi});
        const float u = xs - 0.5f;
        if (n * a.stripeWidth >= a.extent || u < -0.5f || u >= static_cast<float>(a.extent) - 0.5f)
          st = PixelStatus::OutOfRange;
        else if (outside > plan.codeTolerance * a.period)
          st = PixelStatus::InconsistentCode;
        else
          coord[ax] = u;
      }
      status[x] = static_cast<uint8_t>(st);
      ++local[static_cast<int>(st)];
      modulation[x] = std::isfinite(mod) ? mod : 0.0f;
      const bool ok = st == PixelStatus::Valid;
      localFits += ok && fitted ? 1 : 0;
      outCoord[0][x] = ok ? coord[0] : kNaN;
      if (outCoord[1]) outCoord[1][x] = ok ? coord[1] : kNaN;
    }
  }
  for (int i = 0; i < kPixelStatusCount; ++i) counts[i] += local[i];
  if (clippedFits) *clippedFits += localFits;
}

// Pure Gray-code sets (no phase): bit planes are combined a whole row at a time, which the compiler vectorises.
template <typename T>
void decodeGrayRows(const Plan& plan, const std::vector<const cv::Mat*>& fr, const Layout& L, DecodedView& out,
                    const cv::Range& range, std::array<std::atomic<int>, kPixelStatusCount>& counts) {
  const int width = fr[0]->cols;
  std::array<int, kPixelStatusCount> local{};
  std::vector<uint32_t> code[2] = {std::vector<uint32_t>(width), std::vector<uint32_t>(width)};
  std::vector<int> minPair(width);
  std::vector<uint8_t> saturated(width);
  const int sat = plan.saturation;
  for (int y = range.start; y < range.end; ++y) {
    std::fill(minPair.begin(), minPair.end(), std::numeric_limits<int>::max());
    std::fill(saturated.begin(), saturated.end(), uint8_t(0));
    for (int ax = 0; ax < 2; ++ax) {
      const AxisLayout& a = L.axes[ax];
      if (!a.present) continue;
      uint32_t* c = code[ax].data();
      std::fill(code[ax].begin(), code[ax].end(), 0U);
      for (std::size_t b = 0; b < a.gray.size(); ++b) {
        const T* p = fr[a.gray[b]]->ptr<T>(y);
        const T* q = fr[a.inverse[b]]->ptr<T>(y);
        int* m = minPair.data();
        uint8_t* s = saturated.data();
        for (int x = 0; x < width; ++x) {
          const int d = int(p[x]) - int(q[x]);
          c[x] = (c[x] << 1) | uint32_t(d > 0);
          const int ad = d < 0 ? -d : d;
          m[x] = ad < m[x] ? ad : m[x];
          s[x] |= uint8_t((int(p[x]) >= sat) & (int(q[x]) >= sat));
        }
      }
    }
    const T* white = fr[L.white]->ptr<T>(y);
    const T* black = fr[L.black]->ptr<T>(y);
    float* outCoord[2] = {out.col.ptr<float>(y), out.row.empty() ? nullptr : out.row.ptr<float>(y)};
    uint8_t* status = out.status.ptr<uint8_t>(y);
    float* modulation = out.modulation.ptr<float>(y);
    float* contrastOut = out.contrast.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const float contrast = float(white[x]) - float(black[x]);
      contrastOut[x] = contrast;
      modulation[x] = float(minPair[x]);
      PixelStatus st = PixelStatus::Valid;
      float coord[2] = {kNaN, kNaN};
      if (contrast < plan.minContrast)
        st = PixelStatus::Shadow;
      else if (saturated[x])
        st = PixelStatus::Saturated;
      else if (float(minPair[x]) < plan.minBitContrast)
        st = PixelStatus::LowModulation;
      else
        for (int ax = 0; ax < 2; ++ax) {
          if (!plan.axes[ax].present) continue;
          const unsigned n = grayDecode(code[ax][x]);
          if (n >= unsigned(plan.axes[ax].extent)) {
            st = PixelStatus::OutOfRange;
            break;
          }
          coord[ax] = float(n);
        }
      status[x] = uint8_t(st);
      ++local[int(st)];
      const bool ok = st == PixelStatus::Valid;
      outCoord[0][x] = ok ? coord[0] : kNaN;
      if (outCoord[1]) outCoord[1][x] = ok ? coord[1] : kNaN;
    }
  }
  for (int i = 0; i < kPixelStatusCount; ++i) counts[i] += local[i];
}

// The frames' noise, measured on the capture itself: for a still subject a complementary pair's sum equals white +
// black (each point is lit by exactly one frame of the pair), so r = frame + inverse - white - black is the noise
// of four frames, var(r) = 4·σ₀² + 2·(white + black)/g for read noise σ₀ and shot noise of gain g (e⁻ per grey
// level). Fitted as var(r) = α + β·(white + black) on the medians of r² in bands of white + black (the median
// ignores the few pixels that moved or clip); returns the per-frame variance σ_I² = α/4 + (β/2)·I as (α/4, β/2).
// Subsamples ~60k pixels of the coarsest pair of the first axis.
template <typename T>
std::pair<double, double> measureNoise(const std::vector<const cv::Mat*>& fr, const Layout& L, int saturation) {
  const AxisLayout& a = L.axes[0].present ? L.axes[0] : L.axes[1];
  const cv::Mat& w = *fr[L.white];
  const int step = std::max(1, static_cast<int>(std::sqrt(double(w.total()) / 60000.0)));
  constexpr int kBands = 16;
  std::vector<std::vector<float>> r2(kBands);
  std::vector<double> levelSum(kBands, 0.0);
  const double bandWidth = 2.0 * saturation / kBands;
  for (int y = 0; y < w.rows; y += step) {
    const T* W = fr[L.white]->ptr<T>(y);
    const T* K = fr[L.black]->ptr<T>(y);
    const T* P = fr[a.gray[0]]->ptr<T>(y);
    const T* Q = fr[a.inverse[0]]->ptr<T>(y);
    for (int x = 0; x < w.cols; x += step) {
      if (W[x] >= saturation || P[x] >= saturation || Q[x] >= saturation) continue;
      const double sum = double(W[x]) + double(K[x]);
      const double r = double(P[x]) + double(Q[x]) - sum;
      const int band = std::min(kBands - 1, static_cast<int>(sum / bandWidth));
      r2[band].push_back(static_cast<float>(r * r));
      levelSum[band] += sum;
    }
  }
  // Weighted least squares of the band medians (median of χ²₁ = 0.4549 σ²), weight = samples in the band.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int b = 0; b < kBands; ++b) {
    const std::size_t n = r2[b].size();
    if (n < 200) continue;
    auto mid = r2[b].begin() + static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(r2[b].begin(), mid, r2[b].end());
    const double var = *mid / 0.4549, level = levelSum[b] / double(n), wt = double(n);
    sw += wt;
    sx += wt * level;
    sy += wt * var;
    sxx += wt * level * level;
    sxy += wt * level * var;
  }
  if (sw <= 0) return {0.0, 0.0};
  // A slope only from levels spread over a tenth of the range at least (a dark, uniform scene gives one level: a
  // line through it would be arbitrary); otherwise, or when the line would cross zero, one variance for all.
  const double det = sw * sxx - sx * sx;
  double alpha = sy / sw, beta = 0.0;
  const double spread = std::sqrt(std::max(0.0, det) / (sw * sw));
  if (spread > 0.1 * saturation) {
    const double b = std::max(0.0, (sw * sxy - sx * sy) / det);
    const double a = (sy - b * sx) / sw;
    if (a >= 0) {
      alpha = a;
      beta = b;
    }
  }
  return {alpha / 4.0, beta / 2.0};
}

// 3×3 sums of a frame (borders replicated), CV_16UC1: 9 · 1023 fits.
template <typename T>
cv::Mat boxSum3(const cv::Mat& f) {
  const int w = f.cols, h = f.rows;
  cv::Mat rows(h, w, CV_16UC1), out(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y) {
    const T* r = f.ptr<T>(y);
    uint16_t* o = rows.ptr<uint16_t>(y);
    for (int x = 0; x < w; ++x)
      o[x] = static_cast<uint16_t>(r[std::max(0, x - 1)] + r[x] + r[std::min(w - 1, x + 1)]);
  }
  for (int y = 0; y < h; ++y) {
    const uint16_t* a = rows.ptr<uint16_t>(std::max(0, y - 1));
    const uint16_t* b = rows.ptr<uint16_t>(y);
    const uint16_t* c = rows.ptr<uint16_t>(std::min(h - 1, y + 1));
    uint16_t* o = out.ptr<uint16_t>(y);
    for (int x = 0; x < w; ++x) o[x] = static_cast<uint16_t>(a[x] + b[x] + c[x]);
  }
  return out;
}

}  // namespace

const char* statusName(PixelStatus status) {
  switch (status) {
    case PixelStatus::Valid:
      return "valid";
    case PixelStatus::Shadow:
      return "shadow";
    case PixelStatus::LowModulation:
      return "low-modulation";
    case PixelStatus::Saturated:
      return "saturated";
    case PixelStatus::InconsistentCode:
      return "inconsistent-code";
    case PixelStatus::OutOfRange:
      return "out-of-range";
  }
  return "unknown";
}

double DecodedView::validFraction() const {
  long long total = 0;
  for (int c : counts) total += c;
  return total > 0 ? static_cast<double>(count(PixelStatus::Valid)) / static_cast<double>(total) : 0.0;
}

namespace {

// One frame per pattern, all CV_8UC1 or all CV_16UC1 of one size. \throw InvalidInputError naming the frame.
void checkFrames(const PatternSet& patterns, std::span<const cv::Mat> frames, const char* what) {
  if (frames.size() != patterns.info.size())
    throw InvalidInputError(std::string(what) + ": " + std::to_string(frames.size()) + " frames for the " +
                            std::to_string(patterns.info.size()) + " patterns of set '" + patterns.name + "'");
  const cv::Mat& first = frames[0];
  if (first.empty() || first.channels() != 1 || (first.depth() != CV_8U && first.depth() != CV_16U))
    throw InvalidInputError(std::string(what) + ": " + frameName(patterns, 0) +
                            " must be a non-empty CV_8UC1 or CV_16UC1 image");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const cv::Mat& f = frames[i];
    if (f.type() != first.type())
      throw InvalidInputError(std::string(what) + ": " + frameName(patterns, i) + " has another pixel type than frame 0");
    if (f.size() != first.size())
      throw InvalidInputError(std::string(what) + ": " + frameName(patterns, i) + " is " + std::to_string(f.cols) +
                              "x" + std::to_string(f.rows) + ", frame 0 is " + std::to_string(first.cols) + "x" +
                              std::to_string(first.rows));
  }
}

}  // namespace

DecodedView decode(const PatternSet& patterns, std::span<const cv::Mat> frames, const DecodeParams& params) {
  const Layout L = layoutOf(patterns);
  checkFrames(patterns, frames, "decode");
  const cv::Mat& first = frames[0];
  std::vector<const cv::Mat*> fr;
  for (const cv::Mat& f : frames) fr.push_back(&f);
  const bool deep = first.depth() == CV_16U;
  const int bitDepth = params.bitDepth > 0 ? params.bitDepth : (deep ? 10 : 8);
  if (bitDepth > (deep ? 16 : 8))
    throw InvalidInputError("decode: bit depth " + std::to_string(bitDepth) + " does not fit the frames' type");
  const float scale = std::ldexp(1.0f, bitDepth - 8);
  Plan plan;
  plan.minContrast = static_cast<float>(params.minContrast) * scale;
  plan.minBitContrast = static_cast<float>(params.minBitContrast) * scale;
  plan.bitContrastFraction = static_cast<float>(params.bitContrastFraction);
  plan.minModulation = static_cast<float>(params.minModulation) * scale;
  plan.minRelModulation = static_cast<float>(params.minRelativeModulation);
  plan.codeTolerance = static_cast<float>(params.codeTolerance);
  plan.saturation = params.saturationLevel > 0 ? params.saturationLevel : (1 << bitDepth) - 1;
  plan.clipLevel = plan.saturation;
  for (int ax = 0; ax < 2; ++ax) {
    const AxisLayout& a = L.axes[ax];
    AxisPlan& p = plan.axes[ax];
    p.present = a.present;
    p.bits = static_cast<int>(a.gray.size());
    p.steps = static_cast<int>(a.phase.size());
    p.stripeWidth = a.stripeWidth;
    p.extent = a.extent;
    p.period = static_cast<float>(a.period);
    for (int k = 0; k < p.steps; ++k) {
      p.cosK.push_back(static_cast<float>(std::cos(kTwoPi * k / p.steps)));
      p.sinK.push_back(static_cast<float>(std::sin(kTwoPi * k / p.steps)));
    }
    if (params.fitClippedPhase && p.steps >= 6 && p.steps <= kClipFitMaxSteps) p.clipFits = clipFits(p.steps);
    if (p.steps > 0 && params.maxPhaseNoisePx > 0) {
      const double f = p.period / kTwoPi;
      p.phaseNoiseFactor = static_cast<float>(f * f * 2.0 / p.steps / (params.maxPhaseNoisePx * params.maxPhaseNoisePx));
    }
  }
  DecodedView out;
  if (params.maxPhaseNoisePx > 0 && (plan.axes[0].steps > 0 || plan.axes[1].steps > 0)) {
    const auto [var0, slope] =
        deep ? measureNoise<uint16_t>(fr, L, plan.saturation) : measureNoise<uint8_t>(fr, L, plan.saturation);
    plan.phaseNoiseTest = true;
    plan.noiseVar0 = static_cast<float>(var0);
    plan.noiseSlope = static_cast<float>(slope);
    out.noiseSigma = std::sqrt(var0);
    out.noiseSlope = slope;
  }
  // A sensor clips at full well before its read noise is added: a clipped sample reads full scale minus |read noise|
  // as often as full scale. Within clipNoiseMargin σ₀ of saturation a sample may be such a one; fitted from the
  // others it costs a little noise, taken at its value it biases the fit (the fringe's peak reads low).
  if (plan.phaseNoiseTest && params.fitClippedPhase && params.clipNoiseMargin > 0) {
    const int margin = static_cast<int>(std::ceil(params.clipNoiseMargin * std::sqrt(plan.noiseVar0)));
    plan.clipLevel = std::max(plan.saturation / 2, plan.saturation - margin);
  }

  out.projectorWidth = patterns.params.width;
  out.projectorHeight = patterns.params.height;
  out.col.create(first.size(), CV_32FC1);
  if (L.axes[1].present) out.row.create(first.size(), CV_32FC1);
  out.status.create(first.size(), CV_8UC1);
  out.modulation.create(first.size(), CV_32FC1);
  out.contrast.create(first.size(), CV_32FC1);
  std::array<std::atomic<int>, kPixelStatusCount> counts{};
  for (auto& c : counts) c = 0;
  std::atomic<int> fits{0};
  const bool grayOnly = plan.axes[0].steps == 0 && plan.axes[1].steps == 0;
  // Where a phase sample clipped (the 3×3 fallback must not sum such a neighbourhood).
  cv::Mat clipped;
  if (!grayOnly) clipped.create(first.size(), CV_8UC1);
  cv::parallel_for_(cv::Range(0, first.rows), [&](const cv::Range& r) {
    if (grayOnly && deep)
      decodeGrayRows<uint16_t>(plan, fr, L, out, r, counts);
    else if (grayOnly)
      decodeGrayRows<uint8_t>(plan, fr, L, out, r, counts);
    else if (deep)
      decodeRows<uint16_t>(plan, fr, L, out, r, counts, &clipped, &fits);
    else
      decodeRows<uint8_t>(plan, fr, L, out, r, counts, &clipped, &fits);
  });
  for (int i = 0; i < kPixelStatusCount; ++i) out.counts[i] = counts[i];
  out.clippedFits = fits;

  // Too noisy alone: decode the pixel again from the 3×3 sums of its neighbourhood (9× the signal, 3× the noise).
  if (params.averageLowSignal && plan.phaseNoiseTest && !grayOnly) {
    std::vector<cv::Mat> sums(fr.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(fr.size())), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) sums[i] = deep ? boxSum3<uint16_t>(*fr[i]) : boxSum3<uint8_t>(*fr[i]);
    });
    std::vector<const cv::Mat*> sp;
    for (const cv::Mat& m : sums) sp.push_back(&m);
    Plan p9 = plan;
    p9.minContrast *= 9.0f;
    p9.minBitContrast *= 9.0f;
    p9.minModulation *= 9.0f;
    p9.noiseVar0 *= 9.0f;  // var of a sum of 9 = 9 σ₀² + (sum level)/g: the slope per grey level is unchanged
    p9.saturation = 9 * plan.saturation;
    p9.clipLevel = 9 * plan.clipLevel;
    for (AxisPlan& axis : p9.axes) axis.clipFits.clear();  // a clipped neighbourhood is never summed (below)
    DecodedView avg;
    avg.col.create(first.size(), CV_32FC1);
    if (L.axes[1].present) avg.row.create(first.size(), CV_32FC1);
    avg.status.create(first.size(), CV_8UC1);
    avg.modulation.create(first.size(), CV_32FC1);
    avg.contrast.create(first.size(), CV_32FC1);
    std::array<std::atomic<int>, kPixelStatusCount> unused{};
    cv::parallel_for_(cv::Range(0, first.rows),
                      [&](const cv::Range& r) { decodeRows<uint16_t>(p9, sp, L, avg, r, unused, nullptr, nullptr); });
    const auto sat = static_cast<uint8_t>(PixelStatus::Saturated);
    for (int y = 0; y < first.rows; ++y) {
      uint8_t* st = out.status.ptr<uint8_t>(y);
      const uint8_t* up = out.status.ptr<uint8_t>(std::max(0, y - 1));
      const uint8_t* dn = out.status.ptr<uint8_t>(std::min(first.rows - 1, y + 1));
      const uint8_t* cu = clipped.ptr<uint8_t>(std::max(0, y - 1));
      const uint8_t* cm = clipped.ptr<uint8_t>(y);
      const uint8_t* cd = clipped.ptr<uint8_t>(std::min(first.rows - 1, y + 1));
      const uint8_t* as = avg.status.ptr<uint8_t>(y);
      for (int x = 0; x < first.cols; ++x) {
        if (st[x] != static_cast<uint8_t>(PixelStatus::LowModulation) || as[x] != 0) continue;
        bool clip = false;  // a clipped neighbour would bias the sums
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, first.cols - 1);
          clip |= up[xx] == sat || st[xx] == sat || dn[xx] == sat || cu[xx] || cm[xx] || cd[xx];
        }
        if (clip) continue;
        st[x] = 0;
        out.col.at<float>(y, x) = avg.col.at<float>(y, x);
        if (!out.row.empty()) out.row.at<float>(y, x) = avg.row.at<float>(y, x);
        out.modulation.at<float>(y, x) = avg.modulation.at<float>(y, x) / 9.0f;
        --out.counts[static_cast<int>(PixelStatus::LowModulation)];
        ++out.counts[0];
        ++out.averaged;
      }
    }
  }
  return out;
}

EvenLight evenlyLitMean(const PatternSet& patterns, std::span<const cv::Mat> frames) {
  checkFrames(patterns, frames, "even light");
  const auto& info = patterns.info;
  std::vector<std::size_t> take;
  for (std::size_t k = 0; k < info.size(); ++k) {
    if (info[k].kind == PatternKind::White) take.push_back(k);
    if (info[k].kind != PatternKind::Gray) continue;
    for (std::size_t j = 0; j < info.size(); ++j)
      if (info[j].kind == PatternKind::GrayInverse && info[j].axis == info[k].axis && info[j].bit == info[k].bit) {
        take.push_back(k);
        take.push_back(j);
        break;
      }
  }
  for (const PatternAxis axis : {PatternAxis::Columns, PatternAxis::Rows}) {
    std::vector<int> steps;  // each step 0..N-1 once, else the set is incomplete and left out
    std::vector<std::size_t> stepFrames;
    for (std::size_t k = 0; k < info.size(); ++k)
      if (info[k].kind == PatternKind::Phase && info[k].axis == axis) {
        steps.push_back(info[k].step);
        stepFrames.push_back(k);
      }
    std::sort(steps.begin(), steps.end());
    bool complete = patterns.params.phaseSteps >= 3 && static_cast<int>(steps.size()) == patterns.params.phaseSteps;
    for (std::size_t i = 0; complete && i < steps.size(); ++i) complete = steps[i] == static_cast<int>(i);
    if (complete) take.insert(take.end(), stepFrames.begin(), stepFrames.end());
  }
  EvenLight out;
  out.frames = static_cast<int>(take.size());
  if (take.empty()) return out;
  out.image = cv::Mat::zeros(frames[take.front()].size(), CV_32FC1);
  for (const std::size_t k : take) cv::accumulate(frames[k], out.image);
  out.image /= static_cast<double>(take.size());
  return out;
}

}  // namespace facebooth::sl
