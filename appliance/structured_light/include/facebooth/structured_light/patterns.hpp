// The projector pattern sets: what the booth projects, frame by frame, and what each frame means.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace facebooth::sl {

enum class PatternKind {
  White,        // all pixels on: texture/albedo reference and the decoding's upper bound
  Black,        // all pixels off: ambient + projector black level, shadow mask
  Gray,         // one bit of the Gray code of the stripe index (bit set = white)
  GrayInverse,  // the same bit inverted (complementary pair: robust thresholding without a global level)
  Phase,        // one step of an N-step sinusoidal phase shift
  Image,        // an image loaded from a folder (meaning unknown to the booth)
};

enum class PatternAxis { None, Columns, Rows };

// What one projected frame encodes.
struct PatternInfo {
  std::string name;  // unique, file-name safe: "white", "col_gray_03", "col_gray_03_inv", "col_phase_5"
  PatternKind kind = PatternKind::Image;
  PatternAxis axis = PatternAxis::None;
  int bit = -1;   // Gray: bit number, 0 = most significant (coarsest)
  int step = -1;  // Phase: step k of N (phase offset 2πk/N)
};

struct PatternParams {
  int width = 1280;    // projector columns (pixels)
  int height = 800;    // projector rows (pixels)
  int periodPx = 16;   // phase-shift period in projector pixels (even)
  int phaseSteps = 8;  // N ≥ 4 phase steps
  bool rows = false;   // also encode rows (calibration needs both axes; face scans need columns only)
  // The Gray code encodes the half-period index floor(x / (periodPx/2)): its finest bit switches in the middle of
  // each phase period, which lets the decoder correct period-edge errors of the unwrapping (complementary Gray code).
};

struct PatternSet {
  std::string name;               // "gray-phase", "gray-phase-rows", "graycode", or the folder's name
  PatternParams params;           // meaningful for generated sets
  std::vector<PatternInfo> info;  // one per frame, in projection order
  std::vector<cv::Mat> images;    // CV_8UC1, params.height × params.width, one per frame
  std::size_t size() const { return images.size(); }
};

// Number of Gray-code bits for `count` stripes (ceil(log2(count)), at least 1).
int grayBits(int count);

// Gray code of n, and its inverse.
unsigned grayEncode(unsigned n);
unsigned grayDecode(unsigned g);

// White, black, then for each axis: complementary Gray-code pairs (coarse to fine) and the N phase steps
// I_k(x) = 0.5 + 0.5·cos(2π·x/period − 2π·k/N), quantised to 8 bits (values are what the projector is SENT;
// its gamma is not pre-corrected), then white again ("white_end": the motion check of motion.hpp compares it with
// the first; the decoder uses the first white). Sets recorded before the repeat (without "white_end") decode the
// same. \throw InvalidInputError for a bad size, odd period or N < 4.
PatternSet grayPhasePatterns(const PatternParams& params);

// Plain Gray code of every column and row with inverses, then white and black — the layout of OpenCV's
// structured_light::GrayCodePattern and of the real captures in shared/data/structured_light.
PatternSet grayCodePatterns(int width, int height);

// A named set: "gray-phase" (columns), "gray-phase-rows" (columns and rows), "graycode"; or the path of a folder
// of 8-bit PNG images (projected in file-name order, resized never: they must match width × height).
// \throw InvalidInputError for an unknown name, FileError for an unreadable folder or image.
PatternSet patternSet(const std::string& nameOrFolder, int width, int height);

}  // namespace facebooth::sl
