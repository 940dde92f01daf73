// Head motion during a scan: the subject's image shift between frames of one camera that must look alike when the
// subject keeps still (the first and the repeated white frame; white + black and each complementary Gray pair).
#pragma once

#include "facebooth/structured_light/patterns.hpp"

#include <opencv2/core.hpp>

#include <span>
#include <vector>

namespace facebooth::sl {

struct MotionParams {
  // Significant bits of the frames: 0 = automatic (8 for CV_8UC1, 10 for CV_16UC1). Pixels at the saturation level
  // (2^bitDepth - 1) in any frame of a comparison are not used (clipped values do not move with the subject).
  int bitDepth = 0;
  // Gauss-Newton iterations per pyramid level, and the step (px) below which an estimate has converged.
  int maxIterations = 15;
  double convergencePx = 1e-3;
  // Coarsest level of the estimate's pyramid: 2^levels - 1 ... 0 (each level halves the image); shifts up to about
  // 2^levels px are found.
  int levels = 3;
};

// One comparison of a later frame (or frame pair) with the same light at the start of the sequence.
struct MotionCheckpoint {
  int frame = -1;              // index (projection order) of the latest frame of the comparison
  cv::Point2d shiftPx;         // image shift of the subject since the start (camera px; + = right / down)
  double shiftErrorPx = 0;     // standard error of |shift| from the residual image noise (px)
  double residual = 0;         // RMS residual after the alignment (frame units)
  int pixels = 0;              // pixels compared
};

struct MotionEstimate {
  std::vector<MotionCheckpoint> checkpoints;  // in projection order (empty: nothing to compare)
  double maxShiftPx = 0;                      // the largest |shift| of the checkpoints
  double maxShiftErrorPx = 0;                 // its standard error
  int maxShiftFrame = -1;                     // the frame where it was found
  // The set repeats its white frame at the end ("white_end"), so the comparisons span the whole sequence; without
  // it (capture sets of the older 26-frame layout) only the Gray pairs' time span is checked.
  bool spansSequence = false;
};

// Estimates how far the subject moved in the image during the sequence. References: the first White frame, and
// white + black (the first two frames). Checkpoints: every later White frame against the first white, and every
// complementary Gray pair's sum against white + black: a pair lights each surface point exactly once, so for a still
// subject frame + inverse = white + black (both frames of the pair lit plus both ambient), whatever the stripes.
// Each checkpoint's shift (and a gain and offset, for a drifting light level) is fitted by Gauss-Newton on the
// reference's image gradients (Lucas-Kanade translation, coarse to fine) over the pixels of `mask` (CV_8UC1 of
// the frames' size, non-zero = the subject; empty = every pixel). Noise alone gives shifts of a few hundredths of
// a pixel; a head moving 0.1 mm is ~0.5 px at the booth's seat. Complexity O(mask pixels · checkpoints).
// \throw InvalidInputError on a frame count, size or type mismatch or a mask of the wrong size/type.
MotionEstimate estimateMotion(const PatternSet& patterns, std::span<const cv::Mat> frames, const cv::Mat& mask = {},
                              const MotionParams& params = {});

}  // namespace facebooth::sl
