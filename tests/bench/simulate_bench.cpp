// Benchmarks of the simulated booth on the largest shared scan (fran's 360° head, 224k triangles):
// scene preparation (ray casting), one frame, and a whole 3-camera × 40-frame scan through the real sequencer and
// capture orchestration. Run: build/release/tests/bench/simulate_bench [--benchmark_format=json]
#include "facebooth/capture/scan.hpp"
#include "facebooth/capture/simulated_booth.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <benchmark/benchmark.h>

#include <thread>

namespace {
using namespace facebooth;

const Mesh& seatedHead() {
  static const Mesh mesh = [] {
    io::ReadOptions ro;
    ro.units = io::Units::Auto;
    return sim::placeAtSeat(io::readMesh(std::string(FACEBOOTH_DATA_DIR) + "/scans/fran/DERIVED_fran_head_360.ply", ro),
                            sim::SeatParams{});
  }();
  return mesh;
}

// 40 projector frames: white, black, 8 complementary Gray bits (16), 22 phase steps.
sl::PatternSet fortyPatterns(const calib::Rig& rig) {
  sl::PatternParams p;
  p.width = rig.projector.width;
  p.height = rig.projector.height;
  p.phaseSteps = 22;
  return sl::grayPhasePatterns(p);
}

void prepareAll(const sim::BoothRenderer& r) {
  std::vector<std::thread> threads;
  for (int c = 0; c < r.cameraCount(); ++c) threads.emplace_back([&, c] { r.prepare(c); });
  for (auto& t : threads) t.join();
}

void BM_PrepareThreeCameras(benchmark::State& state) {
  const calib::Rig rig = sim::defaultRig();
  for (auto _ : state) {
    sim::BoothRenderer r(rig, seatedHead(), {});
    prepareAll(r);
  }
  state.counters["triangles"] = static_cast<double>(seatedHead().faceCount());
}
BENCHMARK(BM_PrepareThreeCameras)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_RenderOneFrame(benchmark::State& state) {
  const calib::Rig rig = sim::defaultRig();
  sim::BoothRenderer r(rig, seatedHead(), {});
  r.prepare(1);
  const sl::PatternSet patterns = fortyPatterns(rig);
  int frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(r.renderPattern(1, patterns.images[20], frame++));
}
BENCHMARK(BM_RenderOneFrame)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();

// Everything `facebooth simulate` does after reading the mesh, except writing PNGs.
void BM_Scan3x40(benchmark::State& state) {
  const calib::Rig rig = sim::defaultRig();
  const sl::PatternSet patterns = fortyPatterns(rig);
  for (auto _ : state) {
    auto renderer = std::make_shared<sim::BoothRenderer>(rig, seatedHead(), sim::SimParams{});
    prepareAll(*renderer);
    capture::SimulatedBooth booth(renderer, patterns);
    capture::ScanRequest req;
    req.board = booth.board();
    req.patterns = patterns;
    req.rig = rig;
    for (const auto& c : rig.cameras) req.cameraIds.push_back("sim:" + c.name);
    req.match.latencyNs = booth.cameraParams().latencyNs;
    req.frameTimeout = std::chrono::milliseconds(60000);
    auto set = capture::scan(booth.gpio(), booth, req);
    if (!set) state.SkipWithError(set.error().what().c_str());
  }
  state.counters["frames"] = 3.0 * 41;
}
BENCHMARK(BM_Scan3x40)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
