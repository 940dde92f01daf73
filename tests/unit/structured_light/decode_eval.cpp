// Development measurement (not a test): reconstructs a capture set folder with chosen decoder thresholds and prints
// what the decoder rejected per camera (inside the subject's image box), for tuning against the simulator's truth
// with `facebooth compare`.
//   decode_eval CAPTURE_DIR --out SCAN_DIR [--min-modulation GL] [--min-rel-modulation F] [--max-phase-noise PX]
//               [--bit-fraction F] [--min-bit-contrast GL] [--bit-sigmas K]
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>

using namespace facebooth;

int main(int argc, char** argv) {
  CLI::App app("decode_eval");
  std::string capture, out;
  reconstruct::ReconstructParams params;
  app.add_option("capture", capture)->required();
  app.add_option("--out", out)->required();
  app.add_option("--min-modulation", params.decode.minModulation);
  app.add_option("--min-contrast", params.decode.minContrast);
  app.add_option("--max-phase-noise", params.decode.maxPhaseNoisePx);
  app.add_option("--average", params.decode.averageLowSignal);
  app.add_option("--min-rel-modulation", params.decode.minRelativeModulation);
  app.add_option("--bit-fraction", params.decode.bitContrastFraction);
  app.add_option("--min-bit-contrast", params.decode.minBitContrast);
  CLI11_PARSE(app, argc, argv);
  try {
    const capture::CaptureSet set = capture::readCaptureSet(capture);
    const reconstruct::Scan scan = reconstruct::reconstruct(set, params);
    for (const auto& v : scan.report.views) {
      std::printf("%-7s lit %7d:", v.name.c_str(), v.subjectLitPixels);
      for (int s = 0; s < sl::kPixelStatusCount; ++s)
        if (s != int(sl::PixelStatus::Shadow))
          std::printf(" %s %.2f%%", sl::statusName(sl::PixelStatus(s)), 100.0 * v.subjectCounts[s] / v.subjectLitPixels);
      std::printf(" points %zu\n", v.points);
    }
    for (const auto& w : scan.report.warnings) std::printf("warning %s %s: %s\n", w.code.c_str(), w.camera.c_str(), w.message.c_str());
    reconstruct::writeScan(scan, out, true);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decode_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
