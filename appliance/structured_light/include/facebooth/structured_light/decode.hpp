// Structured-light decoding: camera frames of a pattern set -> projector column (and row) per camera pixel, with a
// per-pixel quality status so that no invalid pixel carries a silent wrong value.
#pragma once

#include "facebooth/structured_light/patterns.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <span>

namespace facebooth::sl {

// Thresholds of the decoder. Grey levels are given on the 8-bit scale (0..255) and scaled by 2^(bitDepth-8) for
// deeper frames, so the same params serve 8-bit and 10-bit cameras.
struct DecodeParams {
  // Significant bits of the frame values: 0 = automatic (8 for CV_8UC1, 10 for CV_16UC1, the booth sensors' format).
  int bitDepth = 0;
  // Saturation level in frame units; 0 = automatic (2^bitDepth - 1). A phase frame at this level, or both frames
  // of a Gray pair at it, makes the pixel Saturated (the value is clipped, the code is unknowable), unless
  // fitClippedPhase decodes it from its other phase samples.
  int saturationLevel = 0;
  // Shadow: white - black below this (grey levels, 8-bit scale) = the projector does not reach the pixel.
  // OpenCV's GrayCodePattern calls it blackThreshold.
  double minContrast = 10.0;
  // Gray code bit: |frame - inverse| below this (grey levels, 8-bit scale) means the bit is unreadable.
  // For "graycode" sets such a pixel is LowModulation (OpenCV's whiteThreshold, default 5 there; lower here because
  // the finest one-pixel stripes blur to a few grey levels on dark surfaces; 0 reads every bit). For "gray-phase"
  // sets a bit is readable when |frame - inverse| ≥ max(minBitContrast, bitContrastFraction · (white - black));
  // mid-period every coarse bit must be readable, near a period edge the finest bit and all coarse bits but one (the
  // one that switches there), else LowModulation.
  double minBitContrast = 2.0;
  double bitContrastFraction = 0.2;
  // Phase modulation B of I = A + B cos(φ - 2πk/N): LowModulation when B is below this (grey levels, 8-bit scale)
  // or below minRelativeModulation · (white - black) (an ideal projector gives B = (white - black) / 2).
  double minModulation = 8.0;
  double minRelativeModulation = 0.15;
  // Phase precision (gray-phase sets): LowModulation also when the decoded column's standard deviation from the
  // frame noise, σ_u = P/(2π)·√(2/N)·σ_I/B projector px, exceeds this. σ_I² = σ₀² + I/g (read + shot noise at the
  // pixel's mean level I) is measured on the capture itself (see DecodedView::noiseSigma). 0 = off.
  double maxPhaseNoisePx = 0.0;
  // With the phase precision test on: a pixel that fails it alone is decoded again from the 3×3 sums of its
  // neighbourhood (9× the signal, 3× the noise; 0.65 mm at the booth's seat, finer than the fused surface's voxel)
  // and kept when that passes every test (and no pixel of the 3×3 is saturated).
  bool averageLowSignal = false;
  // Gray-phase sets: a pixel with some clipped phase samples is decoded from the others instead of being Saturated.
  // I = A + B cos(φ - θ) + the second harmonic that the projector's uncorrected gamma puts into the fringe is fitted
  // by least squares to the unclipped samples (the N-step sums reject that harmonic only over all N samples; from a
  // subset a one-harmonic fit is biased by up to 0.2 px at twice full scale, the two-harmonic one by ≤ 0.02 px). Needs
  // N ≥ 6, at least 5 unclipped samples and N ≤ 12 (the pseudo-inverses of every clip pattern are precomputed); each
  // clipped sample must be where the fit says the fringe is bright (≥ saturation - B/4), else the pixel is Saturated.
  // The phase precision test uses the fit's own noise gain. Lets the booth expose for dark skin without losing the
  // brightest (see README: exposure).
  bool fitClippedPhase = false;
  // With fitClippedPhase and the phase precision test (the noise measured): a phase sample within this many read-noise
  // σ₀ of the saturation level counts as clipped. A sensor clips at full well before its read noise is added, so a
  // clipped sample reads full scale minus |noise| as often as full scale; taken at its value it pulls the fitted
  // fringe's peak down and the truly clipped samples then look inconsistent (on Fran, 7.6 % of the centre camera's
  // lit pixels were lost so at 0; 0.9 % at 3). 0 = only samples at the saturation level.
  double clipNoiseMargin = 3.0;
  // Gray-phase consistency: the unwrapped position may lie outside the half-period stripe named by the Gray code by
  // at most this fraction of the period; beyond it the pixel is InconsistentCode (phase and code disagree).
  double codeTolerance = 0.125;
};

enum class PixelStatus : uint8_t {
  Valid = 0,
  Shadow,            // white - black < minContrast: projector shadow, outside its field, or a black (failed) frame
  LowModulation,     // phase amplitude or a Gray bit's contrast too low to read reliably
  Saturated,         // clipped frames: the values do not encode the pattern
  InconsistentCode,  // phase and Gray code disagree beyond the period-edge correction
  OutOfRange,        // the decoded coordinate lies outside the projector
};
inline constexpr int kPixelStatusCount = 6;

// Name of a status ("valid", "shadow", "low-modulation", "saturated", "inconsistent-code", "out-of-range").
const char* statusName(PixelStatus status);

struct DecodedView {
  // Projector coordinates in OpenCV's pixel convention: the centre of projector column c is at u = c, the column
  // covers [c - 0.5, c + 0.5). Sub-pixel for gray-phase sets, integer for graycode sets. NaN where status != Valid.
  cv::Mat col;             // CV_32FC1, camera size
  cv::Mat row;             // CV_32FC1 projector row, or empty when the set encodes no rows; NaN invalid
  cv::Mat status;          // CV_8UC1 PixelStatus
  cv::Mat modulation;      // CV_32FC1 (grey levels of the frames, not rescaled): the phase amplitude B for phase sets
                           // (the smaller of the two axes), the smallest |bit - inverse| for graycode sets
  cv::Mat contrast;        // CV_32FC1 white - black (grey levels of the frames): the albedo-like reference
  // The frame noise measured on the capture (gray-phase sets with maxPhaseNoisePx > 0, else 0): σ_I² = noiseSigma² +
  // noiseSlope · I for a frame value I (grey levels of the frames): read noise and shot noise.
  double noiseSigma = 0;
  double noiseSlope = 0;
  int averaged = 0;  // Valid pixels decoded from their 3×3 neighbourhood (DecodeParams::averageLowSignal)
  int clippedFits = 0;  // Valid pixels decoded from their unclipped phase samples (DecodeParams::fitClippedPhase)
  int projectorWidth = 0;  // the pattern set's size, i.e. the range of col / row
  int projectorHeight = 0;
  std::array<int, kPixelStatusCount> counts{};  // pixels per PixelStatus (index = the enum value)
  int count(PixelStatus s) const { return counts[static_cast<int>(s)]; }
  double validFraction() const;  // Valid pixels / all pixels
};

// Decodes one camera's frames. patterns = the set that was projected; frames[i] = the camera frame taken while
// pattern i was shown (CV_8UC1 or CV_16UC1, all of one size and type). Supported sets: white + black plus, per axis,
// complementary Gray pairs, optionally with N ≥ 3 phase steps (the "gray-phase", "gray-phase-rows" and "graycode"
// sets of patterns.hpp, in any frame order). Gray-phase: wrapped phase φ = atan2(Σ I_k sin(2πk/N), Σ I_k cos(2πk/N)),
// temporal unwrapping with period-edge correction from the half-period Gray code (see README). Parallel over rows.
// \throw InvalidInputError on a frame count, size or type mismatch (naming the frame) or a set it cannot decode.
DecodedView decode(const PatternSet& patterns, std::span<const cv::Mat> frames, const DecodeParams& params = {});

// The scene under even projector light, from every frame of a capture whose patterns add up to it: the white
// frames, each Gray bit with its inverse (pattern + inverse = white + black in linear light, the optics' blur being
// linear) and each complete set of phase steps of an axis (the N shifted sinusoids sum to a constant; a gamma adds
// harmonics that cancel up to order N - 1). Used where one frame's noise matters, e.g. chessboard corners: its
// noise is one frame's over sqrt(frames). Black frames and unpaired patterns are left out.
struct EvenLight {
  cv::Mat image;   // CV_32FC1, the mean of the frames used, in the frames' grey levels; empty when frames == 0
  int frames = 0;  // how many frames it averages
};
// \throw InvalidInputError when frames and patterns differ in count, or the frames in size or type.
EvenLight evenlyLitMean(const PatternSet& patterns, std::span<const cv::Mat> frames);

}  // namespace facebooth::sl
