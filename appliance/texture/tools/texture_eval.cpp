// texture_eval: textures a capture set's mesh (default: its truth/mesh.ply) from the capture's texture
// frames and prints the figures of README.md (time, head-on colour error, seam metric); writes the atlas,
// renders of the textured mesh from every camera and side-by-side comparisons with the camera images.
#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/texture/texture_atlas.hpp"
#include "view_raster.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <vector>

namespace fs = std::filesystem;
using namespace facebooth;

namespace {

// Midpoint subdivision (1 → 4 triangles), to reach the vertex count of a reconstructed scan.
Mesh subdivide(const Mesh& in) {
  Mesh out;
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::Vector3d> V;
  for (Eigen::Index i = 0; i < in.V.rows(); ++i) V.push_back(in.V.row(i).transpose());
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    V.push_back(0.5 * (V[static_cast<std::size_t>(a)] + V[static_cast<std::size_t>(b)]));
    mid[key] = static_cast<int>(V.size()) - 1;
    return static_cast<int>(V.size()) - 1;
  };
  std::vector<Eigen::Vector3i> F;
  for (Eigen::Index f = 0; f < in.F.rows(); ++f) {
    const int a = in.F(f, 0), b = in.F(f, 1), c = in.F(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    F.push_back({a, ab, ca});
    F.push_back({ab, b, bc});
    F.push_back({ca, bc, c});
    F.push_back({ab, bc, ca});
  }
  out.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) out.V.row(static_cast<Eigen::Index>(i)) = V[i].transpose();
  out.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i) out.F.row(static_cast<Eigen::Index>(i)) = F[i].transpose();
  return out;
}

cv::Vec3f sampleAtlas(const cv::Mat& atlas, const Eigen::Vector2d& uv) {
  const double x = uv.x() * atlas.cols - 0.5, y = (1.0 - uv.y()) * atlas.rows - 0.5;
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, atlas.cols - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, atlas.rows - 2);
  const float fx = static_cast<float>(std::clamp(x - x0, 0.0, 1.0)),
              fy = static_cast<float>(std::clamp(y - y0, 0.0, 1.0));
  auto at = [&](int yy, int xx) {
    const auto& p = atlas.at<cv::Vec3b>(yy, xx);
    return cv::Vec3f(p[0], p[1], p[2]);
  };
  return (at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx) * (1 - fy) +
         (at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx) * fy;
}

Eigen::Vector2d uvAt(const Mesh& m, Eigen::Index f, double b1, double b2) {
  return (1 - b1 - b2) * m.TC.row(m.FTC(f, 0)).transpose() + b1 * m.TC.row(m.FTC(f, 1)).transpose() +
         b2 * m.TC.row(m.FTC(f, 2)).transpose();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"texture_eval: texture a capture's mesh and measure the result"};
  std::string capDir, meshPath, outDir = "/work/tmp/texture";
  int subdivisions = 0, repeat = 1;
  double frontMm = 0;
  bool seenOnly = false;
  app.add_option("capture", capDir, "capture set folder (rig.json, cameras/<name>/texture.png)")->required();
  app.add_option("--mesh", meshPath, "mesh in the rig frame (default: <capture>/truth/mesh.ply)");
  app.add_option("--out", outDir, "output folder");
  app.add_option("--subdivide", subdivisions, "midpoint subdivisions of the mesh (timing at scan density)");
  app.add_option("--front-mm", frontMm, "keep only faces within this depth (mm) of the nearest point");
  app.add_flag("--seen-only", seenOnly, "keep only the faces some camera sees (like a reconstructed scan)");
  app.add_option("--repeat", repeat, "runs (the last one's time is reported with the others)");
  bool verbose = false;
  std::vector<int> crop;
  app.add_flag("--verbose", verbose, "stage times of the atlas build (debug log)");
  app.add_option("--crop", crop, "x y w h: also write this region of every render and image, 3x enlarged")->expected(4);
  CLI11_PARSE(app, argc, argv);
  if (verbose) setLogLevel(spdlog::level::debug);
  if (meshPath.empty()) meshPath = (fs::path(capDir) / "truth" / "mesh.ply").string();
  fs::create_directories(outDir);
  const std::string tag = fs::path(capDir).filename().string();

  const calib::Rig rig = calib::readRig(fs::path(capDir) / "rig.json");
  std::vector<texture::TextureView> views;
  for (const auto& cam : rig.cameras)
    views.push_back({cam.name, cam, io::readImage(fs::path(capDir) / "cameras" / cam.name / "texture.png")});
  io::ReadOptions ro;
  ro.loadTexture = false;
  Mesh source = io::readMesh(meshPath, ro);
  Mesh mesh;
  mesh.V = source.V;
  mesh.F = source.F;
  if (frontMm > 0) {  // keep the front of the head only, like a scan (faces within frontMm of the nearest z)
    const double zMin = mesh.V.col(2).minCoeff();
    std::vector<int> keep;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      bool front = true;
      for (int j = 0; j < 3; ++j) front = front && mesh.V(mesh.F(f, j), 2) < zMin + frontMm;
      if (front) keep.push_back(static_cast<int>(f));
    }
    std::vector<int> remap(static_cast<std::size_t>(mesh.V.rows()), -1);
    Mesh cut;
    cut.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
    int nv = 0;
    for (std::size_t i = 0; i < keep.size(); ++i)
      for (int j = 0; j < 3; ++j) {
        int& r = remap[static_cast<std::size_t>(mesh.F(keep[i], j))];
        if (r < 0) r = nv++;
        cut.F(static_cast<Eigen::Index>(i), j) = r;
      }
    cut.V.resize(nv, 3);
    for (std::size_t v = 0; v < remap.size(); ++v)
      if (remap[v] >= 0) cut.V.row(remap[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
    mesh = std::move(cut);
  }
  if (seenOnly) {  // keep the faces some camera sees (what a reconstruction keeps)
    std::vector<char> seen(static_cast<std::size_t>(mesh.F.rows()), 0);
    for (const auto& v : views) {
      const texture::detail::ViewCamera vc(v.camera);
      cv::Mat depth, faceId;
      texture::detail::rasterizeDepth(texture::detail::projectVertices(vc, mesh.V), mesh.F, v.camera.width,
                                      v.camera.height, depth, &faceId);
      for (int y = 0; y < faceId.rows; ++y)
        for (int x = 0; x < faceId.cols; ++x)
          if (faceId.at<int>(y, x) >= 0) seen[static_cast<std::size_t>(faceId.at<int>(y, x))] = 1;
    }
    Mesh cut;
    std::vector<int> remap(static_cast<std::size_t>(mesh.V.rows()), -1);
    std::vector<Eigen::Vector3i> faces;
    int nv = 0;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      if (!seen[static_cast<std::size_t>(f)]) continue;
      Eigen::Vector3i tri;
      for (int j = 0; j < 3; ++j) {
        int& r = remap[static_cast<std::size_t>(mesh.F(f, j))];
        if (r < 0) r = nv++;
        tri[j] = r;
      }
      faces.push_back(tri);
    }
    cut.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
    for (std::size_t i = 0; i < faces.size(); ++i) cut.F.row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
    cut.V.resize(nv, 3);
    for (std::size_t v = 0; v < remap.size(); ++v)
      if (remap[v] >= 0) cut.V.row(remap[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
    mesh = std::move(cut);
  }
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);

  texture::AtlasReport rep;
  for (int r = 0; r < repeat; ++r) {
    Mesh m;
    m.V = mesh.V;
    m.F = mesh.F;
    const std::clock_t c0 = std::clock();
    texture::buildTextureAtlas(m, views, {}, &rep);
    const double cpuMs = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    std::printf("run %d: %.1f ms wall, %.1f ms CPU (all threads)\n", r, rep.ms, cpuMs);
    if (r + 1 == repeat) mesh = std::move(m);
  }
  std::printf("%s: %ld vertices, %ld faces, %d charts, texel %.3f mm, fill %.3f, untextured %.3f, %.1f ms\n",
              tag.c_str(), static_cast<long>(mesh.V.rows()), static_cast<long>(mesh.F.rows()), rep.charts, rep.texelMm,
              rep.atlasFill, rep.untexturedFraction, rep.ms);
  for (std::size_t k = 0; k < views.size(); ++k)
    std::printf("  view %s: share %.3f gain %.3f %.3f %.3f\n", views[k].name.c_str(), rep.viewShare[k],
                rep.viewGain[k][0], rep.viewGain[k][1], rep.viewGain[k][2]);
  io::writeImage(fs::path(outDir) / (tag + "_atlas.png"), mesh.texture);

  // Renders from every camera (z-buffer + atlas lookup) and the colour error where the camera sees the
  // surface head-on (angle < 30°, away from silhouettes).
  const MatX3d N = vertexNormals(mesh);
  std::vector<char> inView(static_cast<std::size_t>(mesh.F.rows()), 0);  // face covers a pixel of some camera
  for (std::size_t k = 0; k < views.size(); ++k) {
    const auto& cam = views[k].camera;
    const texture::detail::ViewCamera vc(cam);
    const auto pv = texture::detail::projectVertices(vc, mesh.V);
    cv::Mat depth, faceId;
    texture::detail::rasterizeDepth(pv, mesh.F, cam.width, cam.height, depth, &faceId);
    cv::Mat render(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0));
    std::vector<double> err;
    for (int y = 1; y < cam.height - 1; ++y)
      for (int x = 1; x < cam.width - 1; ++x) {
        const int f = faceId.at<int>(y, x);
        if (f < 0) continue;
        inView[static_cast<std::size_t>(f)] = 1;
        const auto a = static_cast<std::size_t>(mesh.F(f, 0)), b = static_cast<std::size_t>(mesh.F(f, 1)),
                   c = static_cast<std::size_t>(mesh.F(f, 2));
        const double area = (pv.u[b] - pv.u[a]) * (pv.v[c] - pv.v[a]) - (pv.v[b] - pv.v[a]) * (pv.u[c] - pv.u[a]);
        const double b1 = ((x - pv.u[a]) * (pv.v[c] - pv.v[a]) - (y - pv.v[a]) * (pv.u[c] - pv.u[a])) / area;
        const double b2 = ((pv.u[b] - pv.u[a]) * (y - pv.v[a]) - (pv.v[b] - pv.v[a]) * (x - pv.u[a])) / area;
        const cv::Vec3f col = sampleAtlas(mesh.texture, uvAt(mesh, f, b1, b2));
        render.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(col[0]), cv::saturate_cast<uchar>(col[1]),
                                               cv::saturate_cast<uchar>(col[2]));
        bool interior = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (std::abs(depth.at<float>(y + dy, x + dx) - depth.at<float>(y, x)) > 2.0f) interior = false;
        const Eigen::Vector3d p = (1 - b1 - b2) * mesh.V.row(static_cast<Eigen::Index>(a)) +
                                  b1 * mesh.V.row(static_cast<Eigen::Index>(b)) +
                                  b2 * mesh.V.row(static_cast<Eigen::Index>(c));
        const Eigen::Vector3d n = ((1 - b1 - b2) * N.row(static_cast<Eigen::Index>(a)) +
                                   b1 * N.row(static_cast<Eigen::Index>(b)) + b2 * N.row(static_cast<Eigen::Index>(c)))
                                      .normalized();
        if (interior && n.dot((vc.centre() - p).normalized()) > std::cos(30.0 * M_PI / 180.0)) {
          const auto& o = views[k].image.at<cv::Vec3b>(y, x);
          err.push_back((std::abs(col[0] - o[0]) + std::abs(col[1] - o[1]) + std::abs(col[2] - o[2])) / 3.0);
        }
      }
    std::sort(err.begin(), err.end());
    double mean = 0;
    for (double e : err) mean += e;
    mean /= std::max<std::size_t>(err.size(), 1);
    std::printf("  %s head-on (<30 deg) |atlas - image|: mean %.2f, median %.2f, p95 %.2f (8-bit levels, %zu px)\n",
                views[k].name.c_str(), mean, err.empty() ? 0 : err[err.size() / 2],
                err.empty() ? 0 : err[err.size() * 95 / 100], err.size());
    io::writeImage(fs::path(outDir) / (tag + "_render_" + cam.name + ".png"), render);
    cv::Mat both;
    cv::hconcat(views[k].image, render, both);
    if (crop.size() == 4) {
      const cv::Rect roi(crop[0], crop[1], crop[2], crop[3]);
      cv::Mat pair, big;
      cv::hconcat(views[k].image(roi), render(roi), pair);
      cv::resize(pair, big, {}, 3, 3, cv::INTER_NEAREST);
      io::writeImage(fs::path(outDir) / (tag + "_crop_" + cam.name + ".png"), big);
    }
    io::writeImage(fs::path(outDir) / (tag + "_compare_" + cam.name + ".png"), both);
  }

  // Seam metric: colour difference between the centroids of two faces sharing an edge, for edges on a
  // chart boundary (different TC corners) against ordinary edges; and the jump at a boundary edge's
  // midpoint looked up through either face's UVs.
  std::map<std::pair<int, int>, std::pair<int, int>> edgeFace;  // edge -> (face, corner index)
  double seamSum = 0, plainSum = 0, jumpSum = 0;
  long seamN = 0, plainN = 0;
  double jumpKind[3] = {0, 0, 0};
  long jumpKindN[3] = {0, 0, 0};
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int j = 0; j < 3; ++j) {
      const int a = mesh.F(f, j), b = mesh.F(f, (j + 1) % 3);
      const auto key = std::minmax(a, b);
      auto it = edgeFace.find(key);
      if (it == edgeFace.end()) {
        edgeFace[key] = {static_cast<int>(f), j};
        continue;
      }
      const int g = it->second.first, jg = it->second.second;
      const cv::Vec3f cf = sampleAtlas(mesh.texture, uvAt(mesh, f, 1.0 / 3, 1.0 / 3));
      const cv::Vec3f cg = sampleAtlas(mesh.texture, uvAt(mesh, g, 1.0 / 3, 1.0 / 3));
      const double d = (std::abs(cf[0] - cg[0]) + std::abs(cf[1] - cg[1]) + std::abs(cf[2] - cg[2])) / 3.0;
      // Same chart iff the edge's corners share their TC indices.
      const int tfa = mesh.FTC(f, j), tfb = mesh.FTC(f, (j + 1) % 3);
      const int tga = mesh.FTC(g, jg), tgb = mesh.FTC(g, (jg + 1) % 3);
      const bool sameChart = (tfa == tga && tfb == tgb) || (tfa == tgb && tfb == tga);
      if (sameChart) {
        plainSum += d;
        ++plainN;
      } else {
        seamSum += d;
        ++seamN;
        const Eigen::Vector2d mf = 0.5 * (mesh.TC.row(tfa) + mesh.TC.row(tfb)).transpose();
        const Eigen::Vector2d mg = 0.5 * (mesh.TC.row(tga) + mesh.TC.row(tgb)).transpose();
        const cv::Vec3f jf = sampleAtlas(mesh.texture, mf), jg2 = sampleAtlas(mesh.texture, mg);
        const double jump = (std::abs(jf[0] - jg2[0]) + std::abs(jf[1] - jg2[1]) + std::abs(jf[2] - jg2[2])) / 3.0;
        jumpSum += jump;
        const int kind = inView[static_cast<std::size_t>(f)] + inView[static_cast<std::size_t>(g)];
        jumpKind[kind] += jump;
        ++jumpKindN[kind];
      }
    }
  std::printf(
      "  seam metric: centroid-to-centroid |dc| across chart borders %.2f (%ld edges), across ordinary "
      "edges %.2f (%ld); jump at border midpoints %.2f levels\n",
      seamN ? seamSum / seamN : 0, seamN, plainN ? plainSum / plainN : 0, plainN, seamN ? jumpSum / seamN : 0);
  std::printf("  jump at border midpoints by faces in view: both %.2f (%ld), one %.2f (%ld), none %.2f (%ld)\n",
              jumpKindN[2] ? jumpKind[2] / jumpKindN[2] : 0, jumpKindN[2],
              jumpKindN[1] ? jumpKind[1] / jumpKindN[1] : 0, jumpKindN[1],
              jumpKindN[0] ? jumpKind[0] / jumpKindN[0] : 0, jumpKindN[0]);
  return 0;
}
