// Development measurement (not a test): decodes a capture set folder with chosen thresholds and counts the decode
// status at the camera pixels of the frontal face of the folder's truth/mesh.ply (vertices facing the camera, within
// 70 mm of the truth's nose tip in x and y), with the modulation distribution of the rejected ones.
//   decode_stats CAPTURE_DIR [--min-modulation GL] [--min-rel-modulation F] [--bit-fraction F] [--min-bit-contrast GL]
#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/structured_light/decode.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>

using namespace facebooth;

int main(int argc, char** argv) {
  CLI::App app("decode_stats");
  std::string capture;
  sl::DecodeParams dp;
  app.add_option("capture", capture)->required();
  app.add_option("--min-modulation", dp.minModulation);
  app.add_option("--min-contrast", dp.minContrast);
  app.add_option("--max-phase-noise", dp.maxPhaseNoisePx);
  app.add_option("--min-rel-modulation", dp.minRelativeModulation);
  app.add_option("--bit-fraction", dp.bitContrastFraction);
  app.add_option("--min-bit-contrast", dp.minBitContrast);
  CLI11_PARSE(app, argc, argv);
  try {
    const capture::CaptureSet set = capture::readCaptureSet(capture);
    const Mesh truth = io::readMesh(std::filesystem::path(capture) / "truth/mesh.ply");
    Eigen::Index nose = 0;
    truth.V.col(2).minCoeff(&nose);
    const Eigen::Vector3d tip = truth.V.row(nose).transpose();
    const Eigen::MatrixXd N = vertexNormals(truth);
    for (std::size_t c = 0; c < set.cameras.size(); ++c) {
      const auto& dev = set.rig.cameras[c];
      const sl::DecodedView v = sl::decode(set.patterns, set.cameras[c].frames, dp);
      const Eigen::Vector3d centre = calib::deviceCentre(dev);
      std::array<int, sl::kPixelStatusCount> counts{};
      std::vector<float> lowMod, lowContrast, allContrast;
      for (Eigen::Index i = 0; i < truth.V.rows(); ++i) {
        const Eigen::Vector3d p = truth.V.row(i).transpose();
        if (std::abs(p.x() - tip.x()) > 70 || std::abs(p.y() - tip.y()) > 70) continue;
        if (N.row(i).dot((centre - p).normalized()) < 0.2) continue;
        const Eigen::Vector2d px = calib::project(dev, p);
        const int x = int(std::lround(px.x())), y = int(std::lround(px.y()));
        if (x < 0 || y < 0 || x >= dev.width || y >= dev.height) continue;
        const int s = v.status.at<uint8_t>(y, x);
        allContrast.push_back(v.contrast.at<float>(y, x));
        ++counts[s];
        if (s == int(sl::PixelStatus::LowModulation)) {
          lowMod.push_back(v.modulation.at<float>(y, x));
          lowContrast.push_back(v.contrast.at<float>(y, x));
        }
      }
      int total = 0;
      for (int k : counts) total += k;
      std::printf("%-7s noise %.2f + %.4f I, face samples %6d:", dev.name.c_str(), v.noiseSigma, v.noiseSlope, total);
      for (int s = 0; s < sl::kPixelStatusCount; ++s)
        std::printf(" %s %.2f%%", sl::statusName(sl::PixelStatus(s)), 100.0 * counts[s] / std::max(1, total));
      std::printf("\n");
      auto pct = [](std::vector<float> q, double f) {
        if (q.empty()) return 0.0f;
        std::sort(q.begin(), q.end());
        return q[std::size_t(f * double(q.size() - 1))];
      };
      std::printf("        low-mod modulation p10/50/90 %.1f %.1f %.1f, contrast p10/50/90 %.1f %.1f %.1f\n",
                  pct(lowMod, 0.1), pct(lowMod, 0.5), pct(lowMod, 0.9), pct(lowContrast, 0.1), pct(lowContrast, 0.5),
                  pct(lowContrast, 0.9));
      std::printf("        face contrast p5/10/25/50/90/99 %.1f %.1f %.1f %.1f %.1f %.1f\n", pct(allContrast, 0.05),
                  pct(allContrast, 0.1), pct(allContrast, 0.25), pct(allContrast, 0.5), pct(allContrast, 0.9),
                  pct(allContrast, 0.99));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decode_stats: %s\n", e.what());
    return 1;
  }
  return 0;
}
