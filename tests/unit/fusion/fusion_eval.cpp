// Development measurement (not a test): a capture set folder -> decode, triangulate (cached in /tmp/fusion-dev),
// register, fuse; prints per-stage times and the fused mesh's distance to the folder's truth/mesh.ply over the
// frontal face (|x|, |y| within 70 mm of the truth's nose tip, truth triangles facing the centre camera).
//   fusion_eval CAPTURE_DIR [--voxel MM] [--no-icp] [--normals] [--out MESH.ply]
#include "mesh_distance.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/fusion/mesh_cleanup.hpp"
#include "facebooth/fusion/registration.hpp"
#include "facebooth/fusion/surface.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/measure/surface_comparison.hpp"
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/structured_light/triangulate.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

using namespace facebooth;
namespace fs = std::filesystem;

namespace {

template <class T>
void writeVec(std::ofstream& f, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}
template <class T>
void readVec(std::ifstream& f, std::vector<T>& v) {
  std::uint64_t n = 0;
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  v.resize(n);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
}

struct Pts {
  std::vector<Eigen::Vector3f> p;
  std::size_t kdtree_get_point_count() const { return p.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][Eigen::Index(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

double cpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

double ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fusion_eval CAPTURE_DIR [--voxel MM] [--no-icp] [--normals] [--out MESH.ply]\n");
    return 2;
  }
  const fs::path dir = argv[1];
  double voxel = 0, holes = 12, minWeight = -1, sigma = -1, trunc = 0, minComponent = 1.0;
  bool icp = true, normals = false, diag = false;
  std::string out;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--voxel") && i + 1 < argc)
      voxel = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-icp"))
      icp = false;
    else if (!std::strcmp(argv[i], "--diag"))
      diag = true;
    else if (!std::strcmp(argv[i], "--normals"))
      normals = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
    else if (!std::strcmp(argv[i], "--holes") && i + 1 < argc)
      holes = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--min-weight") && i + 1 < argc)
      minWeight = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--sigma") && i + 1 < argc)
      sigma = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--trunc") && i + 1 < argc)
      trunc = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--min-component") && i + 1 < argc)
      minComponent = std::atof(argv[++i]);
  }
  const calib::Rig rig = calib::readRig(dir / "rig.json");
  std::vector<sl::PointCloud> clouds(rig.cameras.size());
  const fs::path cache = fs::path("/tmp/fusion-dev") / dir.filename();
  fs::create_directories(cache);
  bool cached = true;
  for (const auto& cam : rig.cameras) cached = cached && fs::exists(cache / (cam.name + ".bin"));
  if (!cached) {
    const capture::CaptureSet set = capture::readCaptureSet(dir);
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      const auto& frames = set.cameras[c].frames;
      sl::DecodeParams dp;
      const sl::DecodedView view = sl::decode(set.patterns, frames, dp);
      sl::TriangulateParams tp;
      tp.bitDepth = frames[0].type() == CV_16UC1 ? 10 : 8;
      sl::PointCloud pc = sl::triangulate(view, rig.cameras[c], rig.projector, tp);
      // The pipeline's working volume (reconstruct.hpp): 280 mm around (0, 0, 560).
      sl::PointCloud kept;
      for (std::size_t i = 0; i < pc.size(); ++i) {
        if ((pc.points[i] - Eigen::Vector3f(0, 0, 560)).norm() > 280) continue;
        kept.points.push_back(pc.points[i]);
        kept.normals.push_back(pc.normals[i]);
        kept.confidence.push_back(pc.confidence[i]);
        kept.pixel.push_back(pc.pixel[i]);
      }
      std::ofstream f(cache / (rig.cameras[c].name + ".bin"), std::ios::binary);
      writeVec(f, kept.points);
      writeVec(f, kept.normals);
      writeVec(f, kept.confidence);
      writeVec(f, kept.pixel);
    }
  }
  std::size_t total = 0;
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    std::ifstream f(cache / (rig.cameras[c].name + ".bin"), std::ios::binary);
    readVec(f, clouds[c].points);
    readVec(f, clouds[c].normals);
    readVec(f, clouds[c].confidence);
    readVec(f, clouds[c].pixel);
    total += clouds[c].size();
  }
  std::printf("%s: %zu points (%zu / %zu / %zu)\n", dir.filename().c_str(), total, clouds[0].size(), clouds[1].size(),
              clouds[2].size());

  const double cpu0 = cpuMs();
  auto t0 = std::chrono::steady_clock::now();
  if (normals)
    for (auto& c : clouds) fusion::estimateNormals(c);
  const double normalsMs = ms(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector3d> centres;
  for (const auto& cam : rig.cameras) centres.push_back(calib::deviceCentre(cam));
  if (icp)
    for (std::size_t c = 0; c < clouds.size(); ++c) {
      if (int(c) == calib::kCentreCamera) continue;
      const fusion::IcpResult r = fusion::alignPointToPlane(clouds[c], clouds[calib::kCentreCamera]);
      std::printf("ICP %s: %.4f mm %.4f deg, rms %.4f -> %.4f mm, %zu pairs, %d iterations, converged %d\n",
                  rig.cameras[c].name.c_str(), r.translationMm, r.rotationDeg, r.rmsBeforeMm, r.rmsAfterMm, r.pairs,
                  r.iterations, int(r.converged));
      if (r.converged) {
        fusion::transformCloud(clouds[c], r.transform);
        centres[c] = r.transform * centres[c];
      }
    }
  const double icpMs = ms(t0), icpCpu = cpuMs() - cpu0;
  t0 = std::chrono::steady_clock::now();
  fusion::SurfaceParams sp;
  sp.voxelMm = voxel;
  sp.maxHoleDiameterMm = holes;
  sp.truncationMm = trunc;
  sp.minComponentFraction = minComponent;
  if (minWeight >= 0) sp.minNodeWeight = minWeight;
  if (sigma > 0) sp.kernelSigmaVoxels = sigma;
  fusion::SurfaceReport rep;
  const Mesh mesh = fusion::fuseSurface(clouds, centres, sp, &rep);
  const double fuseMs = ms(t0), fuseCpu = cpuMs() - cpu0 - icpCpu;
  std::printf("CPU time (all threads): normals+ICP %.0f ms, fuse %.0f ms\n", icpCpu, fuseCpu);
  std::printf(
      "normals %.0f ms, ICP %.0f ms, fuse %.0f ms (integrate %.0f, extract %.0f, cleanup %.0f): total %.0f ms\n",
      normalsMs, icpMs, fuseMs, rep.integrateMs, rep.extractMs, rep.cleanupMs, normalsMs + icpMs + fuseMs);
  const fusion::MeshTopology topo = fusion::topology(mesh);
  std::printf(
      "voxel %.3f mm, %zu blocks, %zu nodes, %ld vertices, %ld faces, dropped %zu components, split %zu, "
      "filled %zu, open loops %zu; edges: boundary %zu non-manifold %zu inconsistent %zu, nm vertices %zu\n",
      rep.voxelMm, rep.blocks, rep.voxels, long(mesh.V.rows()), long(mesh.F.rows()), rep.removedComponents,
      rep.splitVertices, rep.filledHoles, rep.openBoundaries, topo.boundaryEdges, topo.nonManifoldEdges,
      topo.inconsistentEdges, topo.nonManifoldVertices);
  if (!out.empty()) io::writeMesh(out, mesh);

  const Mesh truth = io::readMesh(dir / "truth" / "mesh.ply", {.loadTexture = false});
  Eigen::Index tip = 0;
  for (Eigen::Index v = 0; v < truth.V.rows(); ++v)
    if (truth.V(v, 2) < truth.V(tip, 2) && (truth.V.row(v) - Eigen::RowVector3d(0, 0, 560)).norm() < 280) tip = v;
  const Eigen::Vector3d nose = truth.V.row(tip).transpose();
  auto inFace = [&](const Eigen::Vector3d& p) {
    return std::abs(p.x() - nose.x()) <= 70 && std::abs(p.y() - nose.y()) <= 70 && p.z() < nose.z() + 150;
  };
  const fusion::testing::MeshDistance toTruth(truth), toScan(mesh);
  std::vector<double> d;
  double sq = 0;
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    const Eigen::Vector3d p = mesh.V.row(v).transpose();
    if (!inFace(p)) continue;
    d.push_back(toTruth(p));
    sq += d.back() * d.back();
  }
  std::sort(d.begin(), d.end());
  double area = 0, covered = 0;
  const Eigen::Vector3d cam = calib::deviceCentre(rig.cameras[calib::kCentreCamera]);
  // The truth's winding: the one that makes the area around the nose tip face the camera.
  double facing = 0;
  for (Eigen::Index f = 0; f < truth.F.rows(); ++f) {
    const Eigen::Vector3d a = truth.V.row(truth.F(f, 0)).transpose(), b = truth.V.row(truth.F(f, 1)).transpose(),
                          c = truth.V.row(truth.F(f, 2)).transpose();
    if (((a + b + c) / 3.0 - nose).norm() < 30) facing += (b - a).cross(c - a).dot(cam - a);
  }
  const double sign = facing >= 0 ? 1.0 : -1.0;
  std::vector<double> worst;
  for (Eigen::Index f = 0; f < truth.F.rows(); ++f) {
    const Eigen::Vector3d a = truth.V.row(truth.F(f, 0)).transpose(), b = truth.V.row(truth.F(f, 1)).transpose(),
                          c = truth.V.row(truth.F(f, 2)).transpose();
    const Eigen::Vector3d m = (a + b + c) / 3.0, n = (b - a).cross(c - a);
    if (!inFace(m) || sign * n.dot(cam - m) < 0.2 * n.norm() * (cam - m).norm()) continue;
    // Facing the centre camera, at least 11.5° off grazing (occlusion is not tested: the frontal face has little).
    const double ar = 0.5 * n.norm();
    area += ar;
    if (toScan(m) <= 1.0) covered += ar;
  }
  if (diag) {
    const auto loops = fusion::boundaryLoops(mesh);
    std::map<int, int> bySize;
    int shown = 0;
    for (const auto& l : loops) {
      ++bySize[int(std::min<std::size_t>(l.size(), 50))];
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int v : l) c += mesh.V.row(v).transpose();
      c /= double(l.size());
      if (l.size() >= 6 && l.size() < 200 && shown++ < 25)
        std::printf("loop %zu at %.1f %.1f %.1f\n", l.size(), c.x(), c.y(), c.z());
    }
    for (auto [k, n] : bySize) std::printf("[%d]=%d ", k, n);
    std::printf("\n");
    // Where the uncovered truth area is (10 mm cells around the nose tip), and whether points were there.
    Pts pts;
    for (const auto& c : clouds)
      for (std::size_t i = 0; i < c.size(); i += 2) pts.p.push_back(c.points[i]);
    using T = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Pts>, Pts, 3>;
    T tree(3, pts, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    double noData = 0, withData = 0;
    std::map<std::pair<int, int>, double> missing;
    for (Eigen::Index f = 0; f < truth.F.rows(); ++f) {
      const Eigen::Vector3d a = truth.V.row(truth.F(f, 0)).transpose(), b = truth.V.row(truth.F(f, 1)).transpose(),
                            c = truth.V.row(truth.F(f, 2)).transpose();
      const Eigen::Vector3d m = (a + b + c) / 3.0, n = (b - a).cross(c - a);
      if (!inFace(m) || sign * n.dot(cam - m) < 0.2 * n.norm() * (cam - m).norm()) continue;
      if (toScan(m) <= 1.0) continue;
      const Eigen::Vector3f q = m.cast<float>();
      std::uint32_t idx;
      float d2;
      tree.knnSearch(q.data(), 1, &idx, &d2);
      (d2 < 1.0f ? withData : noData) += 0.5 * n.norm();
      missing[{int(std::floor((m.x() - nose.x()) / 10)), int(std::floor((m.y() - nose.y()) / 10))}] += 0.5 * n.norm();
    }
    std::printf("uncovered: %.0f mm^2 with points within 1 mm, %.0f mm^2 without\n", withData, noData);
    for (int y = -7; y < 7; ++y) {
      for (int x = -7; x < 7; ++x) std::printf("%5.0f", missing[{x, y}]);
      std::printf("\n");
    }
  }
  std::printf("face: %zu vertices, RMS %.4f mm, p95 %.4f mm, max %.3f mm; completeness %.2f %% of %.0f mm^2\n",
              d.size(), std::sqrt(sq / double(std::max<std::size_t>(1, d.size()))),
              d.empty() ? 0.0 : d[d.size() * 95 / 100], d.empty() ? 0.0 : d.back(), 100.0 * covered / area, area);
  const measure::SurfaceComparison cmp = measure::compareSurfaces(truth, mesh);
  std::printf("measure::compareSurfaces: RMS %.4f mm, p95 %.4f mm, max %.3f mm, completeness %.2f %% of %.0f mm^2\n",
              cmp.rmsMm, cmp.p95Mm, cmp.maxMm, 100 * cmp.completeness, cmp.regionAreaMm2);
  return 0;
}
