// SimParams: every physical parameter of the simulated booth (sensor, optics, light, scene), with
// units and defaults; read from / written to a JSON config (comments allowed).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace facebooth::sim {

// Radiometric units: "white" = the irradiance the projector's full white (pattern value 1) gives
// on a surface facing it at the reference distance (projector centre -> seat point). Camera
// signal = albedo · irradiance[white] · exposureElectrons (electrons), then noise, gain, clipping.
// THE DEFAULTS ARE THE PRODUCT'S PROMISE: accuracy targets are measured at them. Each is at least
// as hard as a real IMX296 + DLP booth (see appliance/simulator/README.md).
struct SimParams {
  // --- determinism and sampling
  std::uint64_t seed = 1;  // noise, jitter and head-motion seed; same seed -> identical images
  int supersampling = 3;   // n: n×n stratified jittered rays per camera pixel (1..8)

  // --- camera sensor (IMX296-like global shutter)
  double fullWellElectrons = 10000.0;  // e⁻ at full scale (analog gain 1)
  bool autoExposure = true;            // meter each camera once (like the booth's preflight): its
                                       // exposure puts the 99th percentile of the face under
                                       // projector white (texture: under the LED, brightest
                                       // channel) at autoExposureTarget; replaces the two
                                       // exposures below (scanned textures are not calibrated
                                       // albedo: fran's is dark, lee's bright)
  double autoExposureTarget = 0.88;    // fraction of full scale (0.5..1): the texture frame, and the
                                       // patterns of a calibration (calibrationPreflight below)
  double patternExposureTarget = 1.76;  // the face scan's patterns: the face's 99th percentile under
                                       // projector white at this multiple of full scale (0.5..2).
                                       // Above 1 the brightest skin clips at the fringe peaks, which
                                       // the decoder reads from the other phase steps
                                       // (sl::DecodeParams::fitClippedPhase, ≥ 5 of 8 unclipped up
                                       // to ~2× full scale); twice the exposure is twice the signal
                                       // on the darkest skin (fran: 94 % -> 99 % of the face)
  double exposureElectrons = 8200.0;   // e⁻ of albedo 1 under projector white at the seat, image
                                       // centre (used when autoExposure is off)
  double readNoiseFraction = 0.016;    // read-noise σ as a fraction of full scale (≥ 0.015)
  bool shotNoise = true;               // Poisson shot noise (Gaussian approximation, σ = √e⁻)
  bool readNoise = true;               // switch the read noise off (analytic tests only)
  int bitDepth = 8;                    // 8 -> CV_8UC1 (0..255); 10 -> CV_16UC1 (0..1023)
  bool vignetting = true;              // cos⁴ natural vignetting of the camera lens
  double pixelPitchMm = 0.00345;       // mm, sensor pixel pitch (with K's fx gives the focal length)

  // --- camera optics (thin-lens defocus)
  bool cameraBlur = true;                // defocus + lens blur (off for analytic tests)
  double cameraBlurSigmaPx = 0.8;        // px, Gaussian σ at the focus distance (lens, diffraction)
  double cameraFNumber = 2.8;            // f-number N (aperture diameter = f / N)
  double cameraFocusDistanceMm = 520.0;  // mm along each camera's optical axis (mid-face)

  // --- projector (DLP-like, 1280×800)
  double projectorGamma = 2.2;               // pattern value v ∈ [0,1] -> radiance v^γ (uncorrected)
  double projectorBlackLevel = 1.0 / 800.0;  // radiance of v = 0 relative to white (contrast 800:1)
  bool projectorBlur = true;                 // projector lens defocus (off for analytic tests)
  double projectorBlurSigmaPx = 0.5;         // projector px, Gaussian σ at the projector's focus distance
  double projectorFNumber = 2.0;             // f-number of the projection lens
  double projectorPixelPitchMm = 0.0054;     // mm, DMD mirror pitch (with K's fx gives the focal length)
  double projectorFocusDistanceMm = 510.0;   // mm from the projector along its axis

  // --- light
  double ambient = 0.06;                            // ambient (room) irradiance, fraction of white (≥ 0.05),
                                                    // uniform and unshadowed
  double ledIrradiance = 1.0;                       // texture LED irradiance at the seat, fraction of white
  Eigen::Vector3d ledPositionMm{0.0, -70.0, 0.0};   // rig frame, mm: LED ring above the centre camera
  double textureExposureElectrons = 8200.0;         // e⁻ of albedo 1 under the LED at the seat (RGB frame;
                                                    // used when autoExposure is off)
  Eigen::Vector3d defaultAlbedo{0.50, 0.36, 0.29};  // linear RGB skin albedo for meshes without colour

  // --- scene
  double seatDistanceMm = 500.0;       // mm, seat point = (0, 0, seatDistanceMm) in the rig frame;
                                       // the projector's irradiance is normalised there (1/d² law)
  double backdropDistanceMm = 1200.0;  // mm, a matte wall z = const in the rig frame; 0 = no wall
  double backdropAlbedo = 0.08;        // grey albedo of the wall

  // --- head motion between frames (rigid random walk around the seat point). OFF by default:
  //     the accuracy targets are specified for a still head; turn on for robustness testing (each
  //     frame is then re-traced, ~10x slower).
  bool headMotion = false;
  double motionStepMm = 0.1;    // mm, σ of the per-frame translation step
  double motionStepDeg = 0.05;  // degrees, σ of the per-frame rotation step
};

// The calibration's preflight: the board is exposed so that nothing clips (its binary codes and
// corner neighbourhoods are read from unclipped frames): patternExposureTarget = autoExposureTarget.
SimParams calibrationPreflight(SimParams params);

// Checks ranges (positive distances, 1 ≤ supersampling ≤ 8, bitDepth 8 or 10, fractions in [0,1]
// ...). \throw InvalidInputError naming the field.
void validate(const SimParams& params);

// JSON config: an object whose keys are the field names above (vectors as [x, y, z]); missing keys
// keep their default, unknown keys and wrong types are errors; // comments are allowed.
// \throw FileError(sourceName, "<key>: <problem>").
SimParams parseSimParams(std::string_view jsonText, const std::filesystem::path& sourceName);
std::string formatSimParams(const SimParams& params);  // every field, full precision
SimParams readSimParams(const std::filesystem::path& file);
void writeSimParams(const SimParams& params, const std::filesystem::path& file);

}  // namespace facebooth::sim
