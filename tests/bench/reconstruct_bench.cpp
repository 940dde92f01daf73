// Benchmarks of the reconstruction on a 3-camera 1456×1088 capture set of the simulated booth (default realistic
// noise): each stage alone and the whole `Reconstructor` call (frames in memory, as on the booth, where they come
// from the cameras), plus the accuracy of the result against the simulator's truth, as counters.
// The landmark stage (dlib detection, lifting, face frame, extra points) is measured on the reconstructed scan.
// Run: build/release/tests/bench/reconstruct_bench [--benchmark_format=json] [--benchmark_repetitions=5]
// The capture is rendered once per run from the shared Lee Perry-Smith head (seed 7), or read from the folder
// named by $FACEBOOTH_BENCH_CAPTURE (any capture folder, e.g. one written by `facebooth simulate`).
#include "facebooth/capture/scan.hpp"
#include "facebooth/capture/simulated_booth.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/measure/surface_comparison.hpp"
#include "facebooth/reconstruct/landmark_stage.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <thread>

namespace {
using namespace facebooth;

struct Fixture {
  capture::CaptureSet set;
  Mesh truth;  // rig frame, mm
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    if (const char* dir = std::getenv("FACEBOOTH_BENCH_CAPTURE")) {
      out.set = capture::readCaptureSet(dir);
      out.truth = io::readMesh(std::string(dir) + "/truth/mesh.ply", {.units = io::Units::Millimetres});
      return out;
    }
    io::ReadOptions ro;
    ro.units = io::Units::Auto;
    out.truth = sim::placeAtSeat(
        io::readMesh(std::string(FACEBOOTH_DATA_DIR) + "/scans/lee_perry_smith/LeePerrySmith.obj", ro), {});
    const calib::Rig rig = sim::defaultRig();
    sl::PatternParams pp;
    pp.width = rig.projector.width;
    pp.height = rig.projector.height;
    const sl::PatternSet patterns = sl::grayPhasePatterns(pp);
    sim::SimParams sp;
    sp.seed = 7;
    auto renderer = std::make_shared<sim::BoothRenderer>(rig, out.truth, sp);
    std::vector<std::thread> threads;
    for (int c = 0; c < renderer->cameraCount(); ++c) threads.emplace_back([&, c] { renderer->prepare(c); });
    for (auto& t : threads) t.join();
    capture::SimulatedBooth booth(renderer, patterns);
    capture::ScanRequest req;
    req.board = booth.board();
    req.patterns = patterns;
    req.rig = rig;
    for (const auto& c : rig.cameras) req.cameraIds.push_back("sim:" + c.name);
    req.match.latencyNs = booth.cameraParams().latencyNs;
    req.frameTimeout = std::chrono::milliseconds(120000);
    auto set = capture::scan(booth.gpio(), booth, req);
    if (!set) throw std::runtime_error("simulated scan failed: " + set.error().what());
    out.set = std::move(*set);
    return out;
  }();
  return f;
}

void BM_DecodeOneCamera(benchmark::State& state) {
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(sl::decode(f.set.patterns, f.set.cameras[1].frames));
  state.counters["pixels"] = double(f.set.cameras[1].frames.front().total());
}
BENCHMARK(BM_DecodeOneCamera)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

void BM_TriangulateOneCamera(benchmark::State& state) {
  const auto& f = fixture();
  const sl::DecodedView view = sl::decode(f.set.patterns, f.set.cameras[1].frames);
  const sl::Triangulator tri(f.set.rig.cameras[1], f.set.rig.projector);
  std::size_t points = 0;
  for (auto _ : state) points = tri(view).size();
  state.counters["points"] = double(points);
}
BENCHMARK(BM_TriangulateOneCamera)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

// The calibration-dependent tables (once per rig on the booth; every run of the `reconstruct` command).
void BM_PrecomputeRig(benchmark::State& state) {
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(reconstruct::Reconstructor(f.set.rig));
}
BENCHMARK(BM_PrecomputeRig)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// The whole reconstruction of one capture set (decode, triangulate, ICP, surface, texture atlas), tables reused.
void BM_Reconstruct(benchmark::State& state) {
  const auto& f = fixture();
  const reconstruct::Reconstructor recon(f.set.rig);
  reconstruct::Scan scan;
  for (auto _ : state) scan = recon(f.set);
  const auto& r = scan.report;
  state.counters["decode_ms"] = r.decodeMs;
  state.counters["triangulate_ms"] = r.triangulateMs;
  state.counters["register_ms"] = r.registerMs;
  state.counters["surface_ms"] = r.surfaceMs;
  state.counters["texture_ms"] = r.textureMs;
  state.counters["vertices"] = double(r.vertices);
  const measure::SurfaceComparison c = measure::compareSurfaces(f.truth, scan.mesh);
  state.counters["face_rms_mm"] = c.rmsMm;
  state.counters["face_p95_mm"] = c.p95Mm;
  state.counters["face_max_mm"] = c.maxMm;
  state.counters["completeness"] = c.completeness;
}
BENCHMARK(BM_Reconstruct)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// The same with the tables built inside, as `facebooth reconstruct` runs it.
void BM_ReconstructCold(benchmark::State& state) {
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(reconstruct::reconstruct(f.set));
}
BENCHMARK(BM_ReconstructCold)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

// ---- the landmark stage (issue 4's budget: detection + lifting ≤ 300 ms per scan on 2 cores). CPU = both threads
// summed (MeasureProcessCPUTime): on a shared machine the wall time is mostly waiting; CPU / 2 bounds the idle wall.

// The scan the landmark benchmarks work on (reconstructed once) and the dlib detector (its model loaded once, as
// the booth's service does at start-up).
struct LandmarkFixture {
  reconstruct::Scan scan;
  std::vector<landmarks::CameraImage> images;
  std::unique_ptr<landmarks::DlibFaceDetector> detector;
  std::unique_ptr<landmarks::DlibFaceDetector> singleBox;  // one prediction in the detector's box (the former way)
  std::unique_ptr<measure::ClosestPointQuery> tree;
};
const LandmarkFixture& landmarkFixture() {
  static const LandmarkFixture f = [] {
    LandmarkFixture out;
    out.scan = reconstruct::Reconstructor(fixture().set.rig)(fixture().set);
    for (const auto& v : out.scan.views) out.images.push_back({v.name, v.image});
    out.detector = std::make_unique<landmarks::DlibFaceDetector>();
    landmarks::DlibDetectorParams single;
    single.shapeBoxes = 1;
    single.refitBox = false;
    out.singleBox = std::make_unique<landmarks::DlibFaceDetector>(single);
    out.tree = std::make_unique<measure::ClosestPointQuery>(out.scan.mesh);
    return out;
  }();
  return f;
}

// dlib's face detector on the centre camera's white-light image (downscaled inside), and the 68-point shape.
void BM_LandmarksDetectCentre(benchmark::State& state) {
  const auto& f = landmarkFixture();
  std::size_t faces = 0;
  for (auto _ : state) faces = f.detector->detect(f.images[1].image).size();
  state.counters["faces"] = double(faces);
}
BENCHMARK(BM_LandmarksDetectCentre)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime()->MeasureProcessCPUTime();

// The ray-cast tree of the scan (built once per scan, shared by lifting, extra points and editing).
void BM_LandmarksBuildTree(benchmark::State& state) {
  const auto& f = landmarkFixture();
  for (auto _ : state) benchmark::DoNotOptimize(measure::ClosestPointQuery(f.scan.mesh));
  state.counters["triangles"] = double(f.scan.mesh.faceCount());
}
BENCHMARK(BM_LandmarksBuildTree)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime()->MeasureProcessCPUTime();

// The surface the landmarks are lifted onto: the scan copied, its outer border smoothed (reconstruct::landmarkSurface).
void BM_LandmarkSurface(benchmark::State& state) {
  const auto& f = landmarkFixture();
  for (auto _ : state) benchmark::DoNotOptimize(reconstruct::landmarkSurface(f.scan.mesh));
  state.counters["vertices"] = double(f.scan.mesh.vertexCount());
}
BENCHMARK(BM_LandmarkSurface)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime()->MeasureProcessCPUTime();

// Detection in the centre view + the shape in the side views + lifting + combination + face frame (tree prebuilt).
void BM_LandmarksFind(benchmark::State& state) {
  const auto& f = landmarkFixture();
  int usable = 0;
  for (auto _ : state) {
    const landmarks::LandmarkSet set = landmarks::findLandmarks(*f.tree, f.scan.rig, f.images, *f.detector);
    usable = 0;
    for (const auto& p : set.points) usable += p.usable() ? 1 : 0;
  }
  state.counters["points"] = usable;
}
BENCHMARK(BM_LandmarksFind)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime()->MeasureProcessCPUTime();

// The same with one shape prediction per view in the detector's (or the carried-over) box, no averaging, no refit:
// what the 9-box mean and the refit cost.
void BM_LandmarksFindSingleBox(benchmark::State& state) {
  const auto& f = landmarkFixture();
  for (auto _ : state)
    benchmark::DoNotOptimize(landmarks::findLandmarks(*f.tree, f.scan.rig, f.images, *f.singleBox));
}
BENCHMARK(BM_LandmarksFindSingleBox)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime()->MeasureProcessCPUTime();

// The whole landmark stage as the Reconstructor runs it: surface + tree + find + the extra points 68-73.
void BM_LandmarkStage(benchmark::State& state) {
  const auto& f = landmarkFixture();
  for (auto _ : state)
    benchmark::DoNotOptimize(reconstruct::locateLandmarks(f.scan.mesh, f.scan.rig, f.scan.views, *f.detector));
}
BENCHMARK(BM_LandmarkStage)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
