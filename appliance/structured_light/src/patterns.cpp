#include "facebooth/structured_light/patterns.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace facebooth::sl {
namespace {

std::string twoDigits(int v) { return (v < 10 ? "0" : "") + std::to_string(v); }

const char* axisPrefix(PatternAxis axis) { return axis == PatternAxis::Columns ? "col" : "row"; }

void addConstant(PatternSet& set, PatternKind kind, const char* name, unsigned char value) {
  set.info.push_back({name, kind, PatternAxis::None, -1, -1});
  set.images.emplace_back(set.params.height, set.params.width, CV_8UC1, cv::Scalar(value));
}

// Gray bits of floor(coord / stripeWidth), coordinate along `axis`.
void addGrayCode(PatternSet& set, PatternAxis axis, int stripeWidth, bool withInverse) {
  const int w = set.params.width, h = set.params.height;
  const int extent = axis == PatternAxis::Columns ? w : h;
  const int bits = grayBits((extent + stripeWidth - 1) / stripeWidth);
  for (int b = 0; b < bits; ++b) {
    cv::Mat img(h, w, CV_8UC1), inv(h, w, CV_8UC1);
    const int shift = bits - 1 - b;
    for (int y = 0; y < h; ++y) {
      auto* row = img.ptr<unsigned char>(y);
      auto* rowInv = inv.ptr<unsigned char>(y);
      for (int x = 0; x < w; ++x) {
        const int c = axis == PatternAxis::Columns ? x : y;
        const bool on = (grayEncode(static_cast<unsigned>(c / stripeWidth)) >> shift) & 1U;
        row[x] = on ? 255 : 0;
        rowInv[x] = on ? 0 : 255;
      }
    }
    const std::string base = std::string(axisPrefix(axis)) + "_gray_" + twoDigits(b);
    set.info.push_back({base, PatternKind::Gray, axis, b, -1});
    set.images.push_back(img);
    if (withInverse) {
      set.info.push_back({base + "_inv", PatternKind::GrayInverse, axis, b, -1});
      set.images.push_back(inv);
    }
  }
}

void addPhase(PatternSet& set, PatternAxis axis) {
  const auto& p = set.params;
  for (int k = 0; k < p.phaseSteps; ++k) {
    cv::Mat img(p.height, p.width, CV_8UC1);
    for (int y = 0; y < p.height; ++y) {
      auto* row = img.ptr<unsigned char>(y);
      for (int x = 0; x < p.width; ++x) {
        // Phase at the pixel centre, so that a pixel's value is the pattern integrated at its middle.
        const double c = (axis == PatternAxis::Columns ? x : y) + 0.5;
        const double v = 0.5 + 0.5 * std::cos(2 * std::numbers::pi * (c / p.periodPx - double(k) / p.phaseSteps));
        row[x] = static_cast<unsigned char>(std::lround(v * 255.0));
      }
    }
    set.info.push_back({std::string(axisPrefix(axis)) + "_phase_" + twoDigits(k), PatternKind::Phase, axis, -1, k});
    set.images.push_back(img);
  }
}

}  // namespace

int grayBits(int count) {
  int bits = 1;
  while ((1 << bits) < count) ++bits;
  return bits;
}

unsigned grayEncode(unsigned n) { return n ^ (n >> 1); }

unsigned grayDecode(unsigned g) {
  unsigned n = g;
  for (unsigned shift = 1; shift < 32; shift <<= 1) n ^= n >> shift;
  return n;
}

PatternSet grayPhasePatterns(const PatternParams& params) {
  if (params.width < 16 || params.height < 16 || params.width > 16384 || params.height > 16384)
    throw InvalidInputError("pattern size " + std::to_string(params.width) + "x" + std::to_string(params.height) +
                            " is outside 16..16384");
  if (params.periodPx < 4 || params.periodPx % 2 != 0)
    throw InvalidInputError("phase period must be an even number of pixels >= 4, got " +
                            std::to_string(params.periodPx));
  if (params.phaseSteps < 4 || params.phaseSteps > 64)
    throw InvalidInputError("phase steps must be 4..64, got " + std::to_string(params.phaseSteps));
  PatternSet set;
  set.name = params.rows ? "gray-phase-rows" : "gray-phase";
  set.params = params;
  addConstant(set, PatternKind::White, "white", 255);
  addConstant(set, PatternKind::Black, "black", 0);
  for (PatternAxis axis : {PatternAxis::Columns, PatternAxis::Rows}) {
    if (axis == PatternAxis::Rows && !params.rows) continue;
    addGrayCode(set, axis, params.periodPx / 2, true);
    addPhase(set, axis);
  }
  // The white frame again, last: compared with the first it shows whether the subject moved during the sequence.
  addConstant(set, PatternKind::White, "white_end", 255);
  return set;
}

PatternSet grayCodePatterns(int width, int height) {
  if (width < 2 || height < 2) throw InvalidInputError("pattern size must be at least 2x2");
  PatternSet set;
  set.name = "graycode";
  set.params.width = width;
  set.params.height = height;
  set.params.phaseSteps = 0;
  set.params.periodPx = 0;
  set.params.rows = true;
  addGrayCode(set, PatternAxis::Columns, 1, true);
  addGrayCode(set, PatternAxis::Rows, 1, true);
  addConstant(set, PatternKind::White, "white", 255);
  addConstant(set, PatternKind::Black, "black", 0);
  return set;
}

PatternSet patternSet(const std::string& nameOrFolder, int width, int height) {
  PatternParams params;
  params.width = width;
  params.height = height;
  if (nameOrFolder == "gray-phase") return grayPhasePatterns(params);
  if (nameOrFolder == "gray-phase-rows") {
    params.rows = true;
    return grayPhasePatterns(params);
  }
  if (nameOrFolder == "graycode") return grayCodePatterns(width, height);

  const std::filesystem::path dir(nameOrFolder);
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InvalidInputError("unknown pattern set '" + nameOrFolder +
                            "': use gray-phase, gray-phase-rows, graycode or a folder of PNG images");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".png") files.push_back(entry.path());
  if (ec) throw FileError(dir, "cannot list the folder: " + ec.message());
  if (files.empty()) throw FileError(dir, "the pattern folder holds no .png images");
  std::sort(files.begin(), files.end());
  PatternSet set;
  set.name = dir.filename().string();
  set.params.width = width;
  set.params.height = height;
  set.params.phaseSteps = 0;
  set.params.periodPx = 0;
  for (const auto& f : files) {
    cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw FileError(f, "not a readable PNG image");
    if (img.cols != width || img.rows != height)
      throw FileError(f, "pattern is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                             ", the projector is " + std::to_string(width) + "x" + std::to_string(height));
    set.info.push_back({f.stem().string(), PatternKind::Image, PatternAxis::None, -1, -1});
    set.images.push_back(img);
  }
  return set;
}

}  // namespace facebooth::sl
