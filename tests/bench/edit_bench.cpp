// The editing engine per control on a ~105k-vertex face: the ICT FaceKit neutral head (tests/support, with its
// annotated landmarks) midpoint-subdivided once. For each control:
//   BM_EditPartition/<control>  a partition change: the control's first apply on an editor that has not seen it
//                               (region selection, operator fields, the band factorization, one solve per field);
//                               the editor's construction (face context, Laplacian of the whole mesh) is not timed.
//   BM_EditTick/<control>       a slider tick on the cached partition (Editor::tick: recombine the cached field
//                               responses, the fold check, the partition's rows of the live positions written in
//                               place) — the "per slider tick".
//   BM_EditApply/<control>      the same ticks through Editor::apply (a fresh copy of every position per call).
// Ticks are single-threaded: on a loaded machine their CPU time is the wall time they take on an idle core.
// Counters: core and band vertex counts, the field count. Run with --benchmark_repetitions=N for median/p95.
#include "facebooth/edit/controls.hpp"
#include "facebooth/edit/editor.hpp"
#include "facebooth/test_support/face_fixture.hpp"
#include "facebooth/test_support/subdivide.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace facebooth;

const test_support::FaceFixture& bigFace() {
  static const test_support::FaceFixture face = [] {
    test_support::FaceFixture f = test_support::ictFace();
    f.mesh = test_support::subdivideMidpoint(f.mesh);
    return f;
  }();
  return face;
}

// A value two thirds toward the slider's larger end (and a slightly different one for the next tick).
double tickValue(const edit::SliderSpec& s, int tick) {
  const double end = std::abs(s.max) >= std::abs(s.min) ? s.max : s.min;
  return end * (tick % 2 == 0 ? 0.66 : 0.6);
}

edit::EditList settingsFor(const edit::ControlSpec& c, int tick) {
  edit::EditList list;
  for (const edit::SliderSpec& s : c.sliders)
    if (!s.geometry) list.push_back({c.name, s.name, tickValue(s, tick)});
  return list;
}

void partitionChange(benchmark::State& state, const edit::ControlSpec* c) {
  const test_support::FaceFixture& face = bigFace();
  std::size_t core = 0, band = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto editor = std::make_unique<edit::Editor>(face.mesh, face.landmarks);
    state.ResumeTiming();
    const edit::EditOutcome o = editor->apply(settingsFor(*c, 0));
    benchmark::DoNotOptimize(o.V.data());
    core = o.core.size();
    band = o.band.size();
    state.PauseTiming();
    editor.reset();
    state.ResumeTiming();
  }
  state.counters["core"] = static_cast<double>(core);
  state.counters["band"] = static_cast<double>(band);
  state.counters["vertices"] = static_cast<double>(face.mesh.vertexCount());
}

void tick(benchmark::State& state, const edit::ControlSpec* c) {
  const test_support::FaceFixture& face = bigFace();
  static std::unique_ptr<edit::Editor> editor;  // one editor for every control: partitions are cached per control
  if (!editor) editor = std::make_unique<edit::Editor>(face.mesh, face.landmarks);
  const edit::EditTick first = editor->tick(settingsFor(*c, 0));  // the partition, outside the timing
  int t = 1;
  for (auto _ : state) {
    const edit::EditTick o = editor->tick(settingsFor(*c, t++));
    benchmark::DoNotOptimize(editor->livePositions().data());
    benchmark::DoNotOptimize(o.coreCount);
  }
  state.counters["core"] = static_cast<double>(first.coreCount);
  state.counters["band"] = static_cast<double>(first.bandCount);
}

// The same ticks through Editor::apply (a fresh copy of every position per call): what tick() saves.
void applyTick(benchmark::State& state, const edit::ControlSpec* c) {
  const test_support::FaceFixture& face = bigFace();
  static std::unique_ptr<edit::Editor> editor;
  if (!editor) editor = std::make_unique<edit::Editor>(face.mesh, face.landmarks);
  editor->apply(settingsFor(*c, 0));
  int t = 1;
  for (auto _ : state) {
    const edit::EditOutcome o = editor->apply(settingsFor(*c, t++));
    benchmark::DoNotOptimize(o.V.data());
  }
}

const bool registered = [] {
  for (const edit::ControlSpec& c : edit::controls()) {
    benchmark::RegisterBenchmark(("BM_EditPartition/" + c.name).c_str(), partitionChange, &c)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_EditTick/" + c.name).c_str(), tick, &c)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_EditApply/" + c.name).c_str(), applyTick, &c)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
