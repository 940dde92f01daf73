// The Laplacian deformer on a ~100k-vertex face (fran_cut_full midpoint-subdivided once: 105k vertices) against
// CGAL's Surface_mesh_deformation (SRE_ARAP, 5 iterations) on the same regions and the same handle targets.
// Regions of the paper's sizes around points found by geometry in the face frame (origin nose tip, +z front, +y up):
//   forehead  core 60 × 35 mm box centred 45 mm above the tip, band 15 mm (the largest region; its band reaches the
//             scan's top edge, 78 mm above the tip, where it is free)
//   nose_tip  core geodesic disc r 6 mm around the tip, band 10 mm
//   cheek     core geodesic disc r 12 mm around the surface point 38 mm right and 10 mm up of the tip, band 12 mm
// Handle targets: the core moved 2 mm along its mean normal ("fuller"), the slider ticks alternate 2.0 / 2.1 mm.
// Per region: the factorization (setPartition), the per-tick solveBand and apply (median, p95 over single-tick
// repetitions), CGAL's preprocess and per-tick deform, and as counters the seam smoothness (maxDihedralChangeDeg over
// the inner and outer rings of the core and of the region) of the biharmonic, harmonic and ARAP results and the
// per-tick ratios (CGAL's deform against solveBand, and against the edit layer's tick: the prefactored response to
// the unit core field, scaled; BM_TickByBasis). Run: build/release/tests/bench/deform_bench [--benchmark_format=json]
#include "facebooth/deform/deformer.hpp"
#include "facebooth/deform/quality.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/simulator/placement.hpp"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_deformation.h>
#include "facebooth/test_support/subdivide.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <queue>
#include <string>
#include <vector>

namespace {
using namespace facebooth;
using Clock = std::chrono::steady_clock;

using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Arap = CGAL::Surface_mesh_deformation<SurfaceMesh, CGAL::Default, CGAL::Default, CGAL::SRE_ARAP>;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }


// The face in its frame: origin nose tip, +z front, +y up (the scan is y-up).
struct Face {
  Mesh mesh;
  MatX3d normals;
  std::vector<std::vector<std::pair<int, double>>> adj;  // neighbour, edge length
};

const Face& face() {
  static const Face f = [] {
    io::ReadOptions ro;
    ro.units = io::Units::Auto;
    ro.loadTexture = false;
    Mesh m = io::readMesh(std::string(FACEBOOTH_DATA_DIR) + "/scans/fran/fran_cut_full.vtk", ro);
    const Eigen::Vector3d front = sim::detectFront(m);
    const Eigen::Vector3d tip = sim::noseTip(m, front);
    Eigen::Matrix3d R;
    const Eigen::Vector3d z = front.normalized();
    const Eigen::Vector3d y = (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z) * z).normalized();
    R.row(0) = y.cross(z);
    R.row(1) = y;
    R.row(2) = z;
    Face out;
    Mesh plain;
    plain.V = ((m.V.rowwise() - tip.transpose()) * R.transpose()).eval();
    plain.F = m.F;
    out.mesh = test_support::subdivideMidpoint(plain);
    out.normals = vertexNormals(out.mesh);
    out.adj.resize(static_cast<std::size_t>(out.mesh.vertexCount()));
    for (Eigen::Index t = 0; t < out.mesh.faceCount(); ++t)
      for (int i = 0; i < 3; ++i) {
        const int a = out.mesh.F(t, i), b = out.mesh.F(t, (i + 1) % 3);
        const double l = (out.mesh.V.row(a) - out.mesh.V.row(b)).norm();
        out.adj[a].emplace_back(b, l);
        out.adj[b].emplace_back(a, l);
      }
    for (auto& nb : out.adj) {
      std::sort(nb.begin(), nb.end());
      nb.erase(std::unique(nb.begin(), nb.end(), [](auto& p, auto& q) { return p.first == q.first; }), nb.end());
    }
    return out;
  }();
  return f;
}

// Multi-source Dijkstra (mm along edges), up to maxDist.
std::vector<double> geodesic(const Face& f, const std::vector<int>& sources, double maxDist) {
  std::vector<double> d(f.adj.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  for (int s : sources) {
    d[s] = 0;
    q.emplace(0.0, s);
  }
  while (!q.empty()) {
    const auto [dist, v] = q.top();
    q.pop();
    if (dist > d[v]) continue;
    for (const auto& [w, l] : f.adj[v]) {
      const double nd = dist + l;
      if (nd < d[w] && nd <= maxDist) {
        d[w] = nd;
        q.emplace(nd, w);
      }
    }
  }
  return d;
}

// The front-facing vertex nearest to (x, y) in the face frame's xy plane.
int surfacePoint(const Face& f, double x, double y) {
  int best = -1;
  double bestD = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < f.mesh.V.rows(); ++v) {
    if (f.normals(v, 2) < 0.3) continue;
    const double d = std::hypot(f.mesh.V(v, 0) - x, f.mesh.V(v, 1) - y);
    if (d < bestD) {
      bestD = d;
      best = static_cast<int>(v);
    }
  }
  return best;
}

deform::Partition withBand(const Face& f, std::vector<int> core, double bandMm) {
  std::sort(core.begin(), core.end());
  const std::vector<double> d = geodesic(f, core, bandMm);
  deform::Partition p;
  p.core = core;
  for (std::size_t v = 0; v < d.size(); ++v)
    if (d[v] > 0 && d[v] <= bandMm) p.band.push_back(static_cast<int>(v));
  return p;
}

deform::Partition discRegion(const Face& f, int centre, double radiusMm, double bandMm) {
  const std::vector<double> d = geodesic(f, {centre}, radiusMm);
  std::vector<int> core;
  for (std::size_t v = 0; v < d.size(); ++v)
    if (d[v] <= radiusMm) core.push_back(static_cast<int>(v));
  return withBand(f, core, bandMm);
}

// The connected part of the box |x - cx| < hx, |y - cy| < hy (front-facing) that holds the seed.
deform::Partition boxRegion(const Face& f, double cx, double cy, double hx, double hy, double bandMm) {
  auto inBox = [&](int v) {
    return std::abs(f.mesh.V(v, 0) - cx) < hx && std::abs(f.mesh.V(v, 1) - cy) < hy && f.normals(v, 2) > 0.2;
  };
  const int seed = surfacePoint(f, cx, cy);
  std::vector<char> seen(f.adj.size(), 0);
  std::vector<int> core, stack{seed};
  seen[seed] = 1;
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    core.push_back(v);
    for (const auto& [w, l] : f.adj[v])
      if (!seen[w] && inBox(w)) {
        seen[w] = 1;
        stack.push_back(w);
      }
  }
  return withBand(f, core, bandMm);
}

struct Region {
  std::string name;
  deform::Partition partition;
};

const std::vector<Region>& regions() {
  static const std::vector<Region> r = [] {
    const Face& f = face();
    return std::vector<Region>{{"forehead", boxRegion(f, 0, 45, 30, 17.5, 15)},
                               {"nose_tip", discRegion(f, surfacePoint(f, 0, 0), 6, 10)},
                               {"cheek", discRegion(f, surfacePoint(f, 38, 10), 12, 12)}};
  }();
  return r;
}

// The core translated by `mm` along its mean normal (a rigid move of the core: no fold inside it; per-vertex normals
// of the raw scan are noisy enough at 0.6 mm spacing that pushing each vertex along its own normal folds ~400 faces of
// the forehead core before any solver runs).
MatX3d handleTargets(const deform::Partition& p, double mm) {
  Eigen::RowVector3d n = Eigen::RowVector3d::Zero();
  for (const int v : p.core) n += face().normals.row(v);
  MatX3d d(static_cast<Eigen::Index>(p.core.size()), 3);
  d.rowwise() = mm * n.normalized();
  return d;
}

std::vector<int> seamVertices(const deform::Partition& p) {
  const Mesh& m = face().mesh;
  std::vector<int> roi = p.core;
  roi.insert(roi.end(), p.band.begin(), p.band.end());
  std::sort(roi.begin(), roi.end());
  std::vector<int> s;
  for (const auto& part : {deform::innerBorder(m, p.core), deform::outerBorder(m, p.core), deform::innerBorder(m, roi),
                           deform::outerBorder(m, roi)})
    s.insert(s.end(), part.begin(), part.end());
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

deform::Deformer& deformer(int order) {
  static std::map<int, std::unique_ptr<deform::Deformer>> d;
  auto& p = d[order];
  if (!p) p = std::make_unique<deform::Deformer>(face().mesh, deform::DeformParams{.order = order, .cacheSize = 4});
  return *p;
}

double p95(const std::vector<double>& v) {
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  return s[static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(s.size()))) - 1];
}
double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void addRegionCounters(benchmark::State& state, const Region& r) {
  state.counters["vertices"] = static_cast<double>(face().mesh.vertexCount());
  state.counters["core"] = static_cast<double>(r.partition.core.size());
  state.counters["band"] = static_cast<double>(r.partition.band.size());
}

void BM_Factor(benchmark::State& state, int regionIndex) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  // cacheSize 1 and a tiny partition in between, so every setPartition of the region really factors.
  static deform::Deformer fresh(face().mesh, deform::DeformParams{.order = 2, .cacheSize = 1});
  const deform::Partition tiny{{r.partition.core[0]}, {}};
  for (auto _ : state) {
    fresh.setPartition(tiny);
    fresh.setPartition(r.partition);
    state.SetIterationTime(fresh.lastFactorMs() / 1000.0);
  }
  addRegionCounters(state, r);
}

void BM_SolveBand(benchmark::State& state, int regionIndex, int order) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  deform::Deformer& def = deformer(order);
  def.setPartition(r.partition);
  const MatX3d d0 = handleTargets(r.partition, 2.0), d1 = handleTargets(r.partition, 2.1);
  int tick = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    MatX3d band = def.solveBand((tick++ & 1) ? d1 : d0);
    benchmark::DoNotOptimize(band.data());
    state.SetIterationTime(msSince(t0) / 1000.0);
  }
  addRegionCounters(state, r);
}

void BM_Apply(benchmark::State& state, int regionIndex) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  deform::Deformer& def = deformer(2);
  def.setPartition(r.partition);
  const MatX3d d0 = handleTargets(r.partition, 2.0), d1 = handleTargets(r.partition, 2.1);
  int tick = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    MatX3d P = def.apply((tick++ & 1) ? d1 : d0);
    benchmark::DoNotOptimize(P.data());
    state.SetIterationTime(msSince(t0) / 1000.0);
  }
  addRegionCounters(state, r);
}

// One slider tick as the edit layer does it: the band's response to the unit core field is solved once per partition
// (solveBand is linear), a tick scales it and writes core and band rows of the edited mesh's position buffer (fixed
// rows were copied once and are never touched).
struct BasisTick {
  MatX3d unitCore, unitBand, P;
  const deform::Partition* p = nullptr;
  void prepare(deform::Deformer& def, const deform::Partition& part) {
    def.setPartition(part);
    p = &part;
    unitCore = handleTargets(part, 1.0);
    unitBand = def.solveBand(unitCore);
    P = face().mesh.V;
  }
  void tick(double mm) {
    const MatX3d& V = face().mesh.V;
    for (std::size_t i = 0; i < p->core.size(); ++i)
      P.row(p->core[i]) = V.row(p->core[i]) + mm * unitCore.row(static_cast<Eigen::Index>(i));
    for (std::size_t i = 0; i < p->band.size(); ++i)
      P.row(p->band[i]) = V.row(p->band[i]) + mm * unitBand.row(static_cast<Eigen::Index>(i));
  }
};

void BM_TickByBasis(benchmark::State& state, int regionIndex) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  BasisTick b;
  b.prepare(deformer(2), r.partition);
  int tick = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    b.tick((tick++ & 1) ? 2.1 : 2.0);
    benchmark::DoNotOptimize(b.P.data());
    state.SetIterationTime(msSince(t0) / 1000.0);
  }
  // The basis tick equals a full solve of the same targets (linearity), to rounding.
  const MatX3d full = deformer(2).apply(handleTargets(r.partition, (tick & 1) ? 2.0 : 2.1));
  state.counters["max_diff_vs_solve_mm"] = (full - b.P).cwiseAbs().maxCoeff();
  addRegionCounters(state, r);
}

struct CgalSetup {
  SurfaceMesh sm;
  std::unique_ptr<Arap> arap;
  std::vector<SurfaceMesh::Vertex_index> vd;
  double preprocessMs = 0;
};

std::unique_ptr<CgalSetup> cgalSetup(const Region& r) {
  auto s = std::make_unique<CgalSetup>();
  const Mesh& m = face().mesh;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) s->vd.push_back(s->sm.add_vertex({m.V(v, 0), m.V(v, 1), m.V(v, 2)}));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    if (s->sm.add_face(s->vd[m.F(f, 0)], s->vd[m.F(f, 1)], s->vd[m.F(f, 2)]) == SurfaceMesh::null_face())
      throw std::runtime_error("deform_bench: CGAL Surface_mesh refused face " + std::to_string(f));
  s->arap = std::make_unique<Arap>(s->sm);
  for (int v : r.partition.core) s->arap->insert_roi_vertex(s->vd[v]);
  for (int v : r.partition.band) s->arap->insert_roi_vertex(s->vd[v]);
  for (int v : r.partition.core) s->arap->insert_control_vertex(s->vd[v]);
  const auto t0 = Clock::now();
  if (!s->arap->preprocess()) throw std::runtime_error("deform_bench: CGAL preprocess failed");
  s->preprocessMs = msSince(t0);
  return s;
}

void setTargets(CgalSetup& s, const Region& r, const MatX3d& d) {
  const Mesh& m = face().mesh;
  for (std::size_t i = 0; i < r.partition.core.size(); ++i) {
    const int v = r.partition.core[i];
    const auto k = static_cast<Eigen::Index>(i);
    s.arap->set_target_position(s.vd[v],
                                Kernel::Point_3(m.V(v, 0) + d(k, 0), m.V(v, 1) + d(k, 1), m.V(v, 2) + d(k, 2)));
  }
}

MatX3d cgalPositions(const CgalSetup& s) {
  MatX3d P(static_cast<Eigen::Index>(s.vd.size()), 3);
  for (std::size_t i = 0; i < s.vd.size(); ++i) {
    const auto& p = s.sm.point(s.vd[i]);
    P.row(static_cast<Eigen::Index>(i)) << p.x(), p.y(), p.z();
  }
  return P;
}

void BM_CgalPreprocess(benchmark::State& state, int regionIndex) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  for (auto _ : state) {
    auto s = cgalSetup(r);
    state.SetIterationTime(s->preprocessMs / 1000.0);
  }
  addRegionCounters(state, r);
}

// CGAL's per-tick deform (5 ARAP iterations from the previous tick's result), with the same run's deformer figures
// beside it: the per-tick ratio and both seams at the same 2 mm targets.
void BM_CgalDeform(benchmark::State& state, int regionIndex) {
  const Region& r = regions()[static_cast<std::size_t>(regionIndex)];
  auto s = cgalSetup(r);
  const MatX3d d0 = handleTargets(r.partition, 2.0), d1 = handleTargets(r.partition, 2.1);
  int tick = 0;
  std::vector<double> cgalMs;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    setTargets(*s, r, (tick++ & 1) ? d1 : d0);
    s->arap->deform(5, 0.0);
    cgalMs.push_back(msSince(t0));
    state.SetIterationTime(cgalMs.back() / 1000.0);
  }
  // Seams at the 2 mm targets (from the rest state, 5 iterations, as a single slider move would).
  s->arap->reset();
  setTargets(*s, r, d0);
  s->arap->deform(5, 0.0);
  const std::vector<int> seam = seamVertices(r.partition);
  const Mesh& m = face().mesh;
  const MatX3d Pc = cgalPositions(*s);
  deform::Deformer& bi = deformer(2);
  deform::Deformer& harm = deformer(1);
  bi.setPartition(r.partition);
  harm.setPartition(r.partition);
  std::vector<double> oursMs;
  for (int i = 0; i < 101; ++i) {
    const auto t0 = Clock::now();
    MatX3d band = bi.solveBand((i & 1) ? d1 : d0);
    benchmark::DoNotOptimize(band.data());
    oursMs.push_back(msSince(t0));
  }
  BasisTick basis;
  basis.prepare(bi, r.partition);
  std::vector<double> tickMs;
  for (int i = 0; i < 101; ++i) {
    const auto t0 = Clock::now();
    basis.tick((i & 1) ? 2.1 : 2.0);
    benchmark::DoNotOptimize(basis.P.data());
    tickMs.push_back(msSince(t0));
  }
  const MatX3d Pb = bi.apply(d0), Ph = harm.apply(d0);
  addRegionCounters(state, r);
  state.counters["cgal_tick_median_ms"] = median(cgalMs);
  state.counters["cgal_tick_p95_ms"] = p95(cgalMs);
  state.counters["solve_median_ms"] = median(oursMs);
  state.counters["tick_median_ms"] = median(tickMs);
  state.counters["ratio_solve"] = median(cgalMs) / median(oursMs);
  state.counters["ratio_tick"] = median(cgalMs) / median(tickMs);
  state.counters["seam_arap_deg"] = deform::maxDihedralChangeDeg(m, Pc, seam);
  state.counters["seam_biharm_deg"] = deform::maxDihedralChangeDeg(m, Pb, seam);
  state.counters["seam_harm_deg"] = deform::maxDihedralChangeDeg(m, Ph, seam);
  state.counters["folds_arap"] = static_cast<double>(deform::foldedFaces(m, Pc).size());
  state.counters["folds_biharm"] = static_cast<double>(deform::foldedFaces(m, Pb).size());
}

double p95Stat(const std::vector<double>& v) { return p95(v); }

void registerAll() {
  const char* names[] = {"forehead", "nose_tip", "cheek"};
  for (int i = 0; i < 3; ++i) {
    const std::string n = names[i];
    benchmark::RegisterBenchmark(("BM_Factor/" + n).c_str(), BM_Factor, i)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1)
        ->Repetitions(15)
        ->ComputeStatistics("p95", p95Stat)
        ->ReportAggregatesOnly(true);
    for (const int order : {2, 1, 3})
      benchmark::RegisterBenchmark(("BM_SolveBand/" + n + "/order" + std::to_string(order)).c_str(), BM_SolveBand, i,
                                   order)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime()
          ->Iterations(1)
          ->Repetitions(300)
          ->ComputeStatistics("p95", p95Stat)
          ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark(("BM_Apply/" + n).c_str(), BM_Apply, i)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1)
        ->Repetitions(100)
        ->ComputeStatistics("p95", p95Stat)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark(("BM_TickByBasis/" + n).c_str(), BM_TickByBasis, i)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1)
        ->Repetitions(300)
        ->ComputeStatistics("p95", p95Stat)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark(("BM_CgalPreprocess/" + n).c_str(), BM_CgalPreprocess, i)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1)
        ->Repetitions(3)
        ->ComputeStatistics("p95", p95Stat)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark(("BM_CgalDeform/" + n).c_str(), BM_CgalDeform, i)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(10);
  }
}

}  // namespace

int main(int argc, char** argv) {
  registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
