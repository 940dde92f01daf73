// buildTextureAtlas: visibility per view, view-angle/edge-feathered blending in linear light with per-view
// exposure gains, charts by best view, shelf packing, per-texel blending at the texel's 3D point, padding.
#include "facebooth/texture/texture_atlas.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "view_raster.hpp"

#include <Eigen/Dense>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>

namespace facebooth::texture {
namespace {

using detail::ProjectedVertices;
using detail::ViewCamera;

constexpr float kInf = std::numeric_limits<float>::infinity();
// Weight of the interpolated vertex colours in a texel's blend (a view seen head-on, far from any edge,
// weighs 1): negligible where a view sees the surface well, decisive where all views fade out.
constexpr float kFillWeight = 0.02f;

// sRGB <-> linear light (IEC 61966-2-1).
double srgbToLinear(double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); }
double linearToSrgb(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }

struct SrgbTables {
  std::array<float, 256> decode{};
  static constexpr int kEncodeSize = 4096;
  std::array<std::uint8_t, kEncodeSize + 1> encode{};
  SrgbTables() {
    for (int i = 0; i < 256; ++i) decode[static_cast<std::size_t>(i)] = static_cast<float>(srgbToLinear(i / 255.0));
    for (int i = 0; i <= kEncodeSize; ++i)
      encode[static_cast<std::size_t>(i)] =
          static_cast<std::uint8_t>(std::lround(std::clamp(linearToSrgb(double(i) / kEncodeSize), 0.0, 1.0) * 255));
  }
  std::uint8_t toSrgb8(float linear) const {
    // Linear interpolation in the table would be finer; 4096 steps are below one 8-bit level above 0.003.
    const int i = static_cast<int>(std::lround(std::clamp(linear, 0.0f, 1.0f) * kEncodeSize));
    return encode[static_cast<std::size_t>(i)];
  }
};
const SrgbTables& srgb() {
  static const SrgbTables tables;
  return tables;
}

// Everything one view needs to answer "weight and colour at a surface point".
struct ViewData {
  explicit ViewData(const calib::DeviceModel& d) : camera(d) {}
  ViewCamera camera;
  ProjectedVertices projected;  // every vertex in this view
  cv::Mat depth;                // CV_32FC1 z-buffer (mm), +inf = no surface
  cv::Mat feather;              // CV_32FC1 in [0,1]: smoothstep of the distance to border / silhouette / depth edge
  cv::Mat linear;               // CV_32FC3 the image in linear light (RGB)
  cv::Rect roi;                 // where feather and linear are stored (their (0,0) is roi.tl()); feather = 0 elsewhere
  Eigen::Vector3f gain = Eigen::Vector3f::Ones();
};

struct BlendConstants {
  double cosMax;
  double invAngleRange;
  double power;
  double tolerance;
};

// Weight of a view at rig point p (mm) with unit normal n, and its (ungained, linear) colour there.
float viewWeight(const ViewData& vd, const BlendConstants& k, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                 Eigen::Vector3f* colour) {
  const Eigen::Vector3d toCam = vd.camera.centre() - p;
  const double cosT = n.dot(toCam) / toCam.norm();
  if (cosT <= k.cosMax) return 0;
  double u = 0, v = 0, z = 0;
  if (!vd.camera.project(p, u, v, z)) return 0;
  const int W = vd.camera.width(), H = vd.camera.height();
  if (!(u >= 0 && v >= 0 && u <= W - 1 && v <= H - 1)) return 0;
  const int xi = static_cast<int>(u + 0.5), yi = static_cast<int>(v + 0.5);
  if (z > vd.depth.at<float>(yi, xi) + k.tolerance) return 0;  // occluded
  // The bilinear taps (x0..x0+1, y0..y0+1) inside the stored region (it has a 2-pixel margin round the mesh).
  const int x0 = std::min(static_cast<int>(u), W - 2), y0 = std::min(static_cast<int>(v), H - 2);
  const int rx = x0 - vd.roi.x, ry = y0 - vd.roi.y;
  if (rx < 0 || ry < 0 || rx + 1 >= vd.roi.width || ry + 1 >= vd.roi.height) return 0;
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const float* f0 = vd.feather.ptr<float>(ry) + rx;
  const float* f1 = vd.feather.ptr<float>(ry + 1) + rx;
  const float feather = (f0[0] * (1 - fx) + f0[1] * fx) * (1 - fy) + (f1[0] * (1 - fx) + f1[1] * fx) * fy;
  if (feather <= 0) return 0;
  const double a = std::min(1.0, (cosT - k.cosMax) * k.invAngleRange);
  const float w = static_cast<float>(k.power == 0 ? 1.0 : k.power == 2 ? a * a : std::pow(a, k.power)) * feather;
  if (w <= 0) return 0;
  if (colour) {
    const auto* c0 = vd.linear.ptr<cv::Vec3f>(ry) + rx;
    const auto* c1 = vd.linear.ptr<cv::Vec3f>(ry + 1) + rx;
    const cv::Vec3f c = (c0[0] * (1 - fx) + c0[1] * fx) * (1 - fy) + (c1[0] * (1 - fx) + c1[1] * fx) * fy;
    *colour = {c[0], c[1], c[2]};
  }
  return w;
}

// Weighted sum of the gained linear colours of every view at p (sum) and the total weight (returned).
float blend(const std::vector<ViewData>& views, const BlendConstants& k, const Eigen::Vector3d& p,
            const Eigen::Vector3d& n, Eigen::Vector3f& sum) {
  float total = 0;
  sum.setZero();
  for (const ViewData& vd : views) {
    Eigen::Vector3f c;
    const float w = viewWeight(vd, k, p, n, &c);
    if (w <= 0) continue;
    total += w;
    sum += w * c.cwiseProduct(vd.gain);
  }
  return total;
}

void checkInputs(const Mesh& mesh, std::span<const TextureView> views, const AtlasParams& p) {
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0)
    throw InvalidInputError("buildTextureAtlas: the mesh is empty (" + std::to_string(mesh.V.rows()) + " vertices, " +
                            std::to_string(mesh.F.rows()) + " faces)");
  validate(mesh);
  if (views.empty()) throw InvalidInputError("buildTextureAtlas: no views to texture from");
  for (const TextureView& v : views) {
    calib::validate(v.camera);
    const std::string who = "buildTextureAtlas: view '" + v.name + "'";
    if (v.image.empty()) throw InvalidInputError(who + ": empty image");
    if (v.image.type() != CV_8UC3 && v.image.type() != CV_8UC1)
      throw InvalidInputError(who + ": image type must be CV_8UC3 (RGB) or CV_8UC1, got " +
                              cv::typeToString(v.image.type()));
    if (v.image.cols != v.camera.width || v.image.rows != v.camera.height)
      throw InvalidInputError(who + ": image is " + std::to_string(v.image.cols) + "x" + std::to_string(v.image.rows) +
                              " but the camera is " + std::to_string(v.camera.width) + "x" +
                              std::to_string(v.camera.height));
    if (v.camera.width < 2 || v.camera.height < 2) throw InvalidInputError(who + ": image smaller than 2x2");
  }
  auto bad = [](const std::string& what) { throw InvalidInputError("buildTextureAtlas: AtlasParams::" + what); };
  if (p.atlasSize < 64 || p.atlasSize > 16384) bad("atlasSize must be in 64..16384");
  if (!(p.texelMm >= 0) || !std::isfinite(p.texelMm)) bad("texelMm must be >= 0 (0 = finest that fits)");
  if (!(p.maxTexelsPerPixel > 0) || !std::isfinite(p.maxTexelsPerPixel)) bad("maxTexelsPerPixel must be > 0");
  if (p.paddingTexels < 0 || p.paddingTexels > 64) bad("paddingTexels must be in 0..64");
  if (!(p.maxViewAngleDeg > 0 && p.maxViewAngleDeg <= 90)) bad("maxViewAngleDeg must be in (0, 90]");
  if (!(p.occlusionToleranceMm > 0) || !std::isfinite(p.occlusionToleranceMm)) bad("occlusionToleranceMm must be > 0");
  if (!(p.viewAnglePower >= 0) || !std::isfinite(p.viewAnglePower)) bad("viewAnglePower must be >= 0");
  if (!(p.edgeFeatherPx > 0) || !std::isfinite(p.edgeFeatherPx)) bad("edgeFeatherPx must be > 0");
  if (!(p.depthEdgeMm > p.occlusionToleranceMm) || !std::isfinite(p.depthEdgeMm))
    bad("depthEdgeMm must be > occlusionToleranceMm");
}

// z-buffer, feather map and linear image of one view.
void prepareView(ViewData& vd, const TextureView& view, const MatX3d& V, const MatX3i& F, const AtlasParams& p) {
  vd.projected = detail::projectVertices(vd.camera, V);
  const ProjectedVertices& pv = vd.projected;
  const int W = view.camera.width, H = view.camera.height;
  detail::rasterizeDepth(pv, F, W, H, vd.depth, nullptr);

  // Everything below only matters where the mesh projects: the bounding box of the projected vertices
  // plus a 2-pixel margin (the bilinear taps), clipped to the image.
  float u0 = kInf, v0 = kInf, u1 = -kInf, v1 = -kInf;
  for (std::size_t i = 0; i < pv.z.size(); ++i)
    if (pv.z[i] > 0) {
      u0 = std::min(u0, pv.u[i]);
      u1 = std::max(u1, pv.u[i]);
      v0 = std::min(v0, pv.v[i]);
      v1 = std::max(v1, pv.v[i]);
    }
  vd.roi = cv::Rect();
  if (!(u0 <= u1) || u1 < 0 || v1 < 0 || u0 > W - 1 || v0 > H - 1) return;  // the mesh is not in view
  const int x0 = std::max(0, static_cast<int>(std::floor(u0)) - 2),
            x1 = std::min(W - 1, static_cast<int>(std::ceil(u1)) + 2);
  const int y0 = std::max(0, static_cast<int>(std::floor(v0)) - 2),
            y1 = std::min(H - 1, static_cast<int>(std::ceil(v1)) + 2);
  const cv::Rect roi(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  vd.roi = roi;
  vd.feather.create(roi.height, roi.width, CV_32FC1);
  vd.linear.create(roi.height, roi.width, CV_32FC3);

  // Mask of interior surface pixels: covered, not on the image border, no neighbour uncovered or more
  // than depthEdgeMm away in depth. The distance to the nearest non-interior pixel is the feather.
  cv::Mat mask(roi.height, roi.width, CV_8UC1, cv::Scalar(0));
  const float edge = static_cast<float>(p.depthEdgeMm);
  const float invFeather = static_cast<float>(1.0 / p.edgeFeatherPx);
  cv::parallel_for_(cv::Range(std::max(y0, 1), std::min(y1 + 1, H - 1)), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) {
      const float* up = vd.depth.ptr<float>(y - 1);
      const float* d = vd.depth.ptr<float>(y);
      const float* dn = vd.depth.ptr<float>(y + 1);
      auto* m = mask.ptr<std::uint8_t>(y - y0) - x0;
      for (int x = std::max(x0, 1); x <= std::min(x1, W - 2); ++x) {
        const float z = d[x];
        if (z == kInf) continue;
        // |z - inf| = inf > edge, so uncovered neighbours count as edges too.
        if (std::abs(d[x - 1] - z) > edge || std::abs(d[x + 1] - z) > edge || std::abs(up[x] - z) > edge ||
            std::abs(dn[x] - z) > edge)
          continue;
        m[x] = 255;
      }
    }
  });
  cv::Mat dist;
  cv::distanceTransform(mask, dist, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  const auto& dec = srgb().decode;
  const bool mono = view.image.type() == CV_8UC1;
  cv::parallel_for_(cv::Range(y0, y1 + 1), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) {
      const float* s = dist.ptr<float>(y - y0);
      float* f = vd.feather.ptr<float>(y - y0) - x0;
      const auto* src = view.image.ptr<std::uint8_t>(y);
      auto* dst = vd.linear.ptr<cv::Vec3f>(y - y0) - x0;
      for (int x = x0; x <= x1; ++x) {
        const float t = std::min(1.0f, s[x - x0] * invFeather);
        f[x] = t * t * (3 - 2 * t);
        if (mono) {
          const float g = dec[src[x]];
          dst[x] = {g, g, g};
        } else {
          dst[x] = {dec[src[3 * x]], dec[src[3 * x + 1]], dec[src[3 * x + 2]]};
        }
      }
    }
  });
}

// Per-view RGB gains minimising Σ ω (g_i c_i − g_j c_j)² over vertex samples seen in two views, with the
// reference view's gain fixed at 1 (linear least squares per channel). ω = min(w_i, w_j).
void estimateGains(std::vector<ViewData>& views, int reference, const std::vector<float>& w,
                   const std::vector<Eigen::Vector3f>& c, std::size_t nVertices) {
  const int n = static_cast<int>(views.size());
  if (n < 2) return;
  std::array<Eigen::MatrixXd, 3> Hm;
  for (auto& h : Hm) h = Eigen::MatrixXd::Zero(n, n);
  std::vector<int> pairs(static_cast<std::size_t>(n), 0);
  constexpr float kDark = 0.004f, kBright = 0.93f;  // linear; ~8/255 and ~248/255 in sRGB
  for (std::size_t v = 0; v < nVertices; ++v) {
    for (int i = 0; i < n; ++i) {
      const float wi = w[v * n + i];
      if (wi <= 0) continue;
      const Eigen::Vector3f& ci = c[v * n + i];
      if (ci.minCoeff() < kDark || ci.maxCoeff() > kBright) continue;
      for (int j = i + 1; j < n; ++j) {
        const float wj = w[v * n + j];
        if (wj <= 0) continue;
        const Eigen::Vector3f& cj = c[v * n + j];
        if (cj.minCoeff() < kDark || cj.maxCoeff() > kBright) continue;
        const double om = std::min(wi, wj);
        for (int ch = 0; ch < 3; ++ch) {
          Hm[ch](i, i) += om * ci[ch] * ci[ch];
          Hm[ch](j, j) += om * cj[ch] * cj[ch];
          Hm[ch](i, j) -= om * ci[ch] * cj[ch];
          Hm[ch](j, i) -= om * ci[ch] * cj[ch];
        }
        ++pairs[static_cast<std::size_t>(i)];
        ++pairs[static_cast<std::size_t>(j)];
      }
    }
  }
  // Views with too few shared samples keep gain 1 and are left out of the system.
  constexpr int kMinPairs = 50;
  std::vector<int> unknown;
  for (int i = 0; i < n; ++i)
    if (i != reference && pairs[static_cast<std::size_t>(i)] >= kMinPairs) unknown.push_back(i);
  if (unknown.empty() || pairs[static_cast<std::size_t>(reference)] < kMinPairs) return;
  const int m = static_cast<int>(unknown.size());
  for (int ch = 0; ch < 3; ++ch) {
    Eigen::MatrixXd A(m, m);
    Eigen::VectorXd b(m);
    for (int a = 0; a < m; ++a) {
      b(a) = -Hm[ch](unknown[a], reference);
      for (int bb = 0; bb < m; ++bb) A(a, bb) = Hm[ch](unknown[a], unknown[bb]);
    }
    const Eigen::VectorXd g = A.ldlt().solve(b);
    for (int a = 0; a < m; ++a) {
      // A gain outside 0.25..4 is no exposure difference but a failed estimate (e.g. a chain of views
      // that only overlap in shadow): keep the image as it is.
      if (std::isfinite(g(a)) && g(a) > 0.25 && g(a) < 4.0)
        views[static_cast<std::size_t>(unknown[a])].gain[ch] = static_cast<float>(g(a));
      else
        logger("texture")->warn("texture: view {} channel {}: gain estimate {} rejected, kept 1", unknown[a], ch, g(a));
    }
  }
}

// One chart: faces of one label, connected; UVs in base units (view charts: image pixels of its view;
// planar charts: mm in the plane of its axis).
struct Chart {
  int label = 0;
  std::vector<int> faces;
  std::vector<int> vertices;          // mesh vertex of each chart corner
  std::vector<Eigen::Vector2d> base;  // base-unit coordinates of each chart corner
  Eigen::Vector2d lo, hi;             // bounding box of base
  double mmPerBase = 1;               // view charts: mean depth / fx (mm per pixel); planar: 1
  double scale = 1;                   // texels per base unit (set by the packing)
  int x = 0, y = 0, w = 0, h = 0;     // atlas box (texels)
};

// Shelf packing by decreasing height. Returns false when the boxes do not fit the square atlas.
bool packShelves(std::vector<Chart>& charts, int size, int pad) {
  std::vector<std::size_t> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  for (Chart& c : charts) {
    c.w = static_cast<int>(std::ceil((c.hi.x() - c.lo.x()) * c.scale)) + 2 * pad + 2;
    c.h = static_cast<int>(std::ceil((c.hi.y() - c.lo.y()) * c.scale)) + 2 * pad + 2;
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return charts[a].h != charts[b].h ? charts[a].h > charts[b].h : a < b;
  });
  int x = 0, y = 0, shelf = 0;
  for (std::size_t i : order) {
    Chart& c = charts[i];
    if (c.w > size) return false;
    if (x + c.w > size) {
      y += shelf;
      x = 0;
      shelf = 0;
    }
    if (y + c.h > size) return false;
    c.x = x;
    c.y = y;
    x += c.w;
    shelf = std::max(shelf, c.h);
  }
  return true;
}

struct TexelTask {
  int x, y, face;
  float b1, b2;  // barycentrics of corners 1 and 2 (corner 0: 1 − b1 − b2)
};

}  // namespace

void buildTextureAtlas(Mesh& mesh, std::span<const TextureView> views, const AtlasParams& params, AtlasReport* report) {
  const auto start = std::chrono::steady_clock::now();
  checkInputs(mesh, views, params);
  auto log = logger("texture");
  auto lap = [&, last = start](const char* stage) mutable {
    const auto now = std::chrono::steady_clock::now();
    log->debug("texture: {} {:.1f} ms", stage, std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
  };
  const MatX3d& V = mesh.V;
  const MatX3i& F = mesh.F;
  const auto nV = static_cast<std::size_t>(V.rows());
  const auto nF = static_cast<std::size_t>(F.rows());
  const int nViews = static_cast<int>(views.size());
  const auto nVs = static_cast<std::size_t>(nViews);
  const MatX3d N = vertexNormals(mesh);

  // 1. Visibility and feather maps, one view per task.
  std::vector<ViewData> vds;
  vds.reserve(nVs);
  for (const TextureView& v : views) vds.emplace_back(v.camera);
  for (std::size_t k = 0; k < nVs; ++k) prepareView(vds[k], views[k], V, F, params);  // parallel inside
  const double cosMax = std::cos(params.maxViewAngleDeg * std::numbers::pi / 180.0);
  const BlendConstants bk{cosMax, 1.0 / (1.0 - cosMax), params.viewAnglePower, params.occlusionToleranceMm};

  lap("views");
  // 2. Per-vertex weights and raw colours, then the exposure gains.
  std::vector<float> vw(nV * nVs, 0.0f);
  std::vector<Eigen::Vector3f> vc(nV * nVs, Eigen::Vector3f::Zero());
  cv::parallel_for_(cv::Range(0, static_cast<int>(nV)), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const Eigen::Vector3d p = V.row(i).transpose(), n = N.row(i).transpose();
      for (std::size_t k = 0; k < nVs; ++k)
        vw[static_cast<std::size_t>(i) * nVs + k] =
            viewWeight(vds[k], bk, p, n, &vc[static_cast<std::size_t>(i) * nVs + k]);
    }
  });
  int reference = 0;
  for (int k = 0; k < nViews; ++k)
    if (views[static_cast<std::size_t>(k)].name == "centre") reference = k;
  if (params.equalizeExposure) estimateGains(vds, reference, vw, vc, nV);

  lap("vertex weights and gains");
  // 3. Vertex colours (linear): the blend where seen, else filled breadth-first from seen neighbours.
  std::vector<int> vfStart(nV + 1, 0), vfList(nF * 3);
  for (std::size_t f = 0; f < nF; ++f)
    for (int j = 0; j < 3; ++j) ++vfStart[static_cast<std::size_t>(F(static_cast<Eigen::Index>(f), j)) + 1];
  for (std::size_t i = 0; i < nV; ++i) vfStart[i + 1] += vfStart[i];
  {
    std::vector<int> fill(vfStart.begin(), vfStart.end() - 1);
    for (std::size_t f = 0; f < nF; ++f)
      for (int j = 0; j < 3; ++j)
        vfList[static_cast<std::size_t>(fill[static_cast<std::size_t>(F(static_cast<Eigen::Index>(f), j))]++)] =
            static_cast<int>(f);
  }
  std::vector<Eigen::Vector3f> vcol(nV, Eigen::Vector3f::Zero());
  std::vector<char> vseen(nV, 0);
  std::vector<int> queue;
  for (std::size_t i = 0; i < nV; ++i) {
    float total = 0;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (std::size_t k = 0; k < nVs; ++k) {
      const float w = vw[i * nVs + k];
      if (w <= 0) continue;
      total += w;
      sum += w * vc[i * nVs + k].cwiseProduct(vds[k].gain);
    }
    if (total > 0) {
      vcol[i] = sum / total;
      vseen[i] = 1;
      queue.push_back(static_cast<int>(i));
    }
  }
  {
    // Breadth-first rings: each unseen vertex takes the mean of its already coloured neighbours.
    std::vector<char> done(vseen);
    std::size_t head = 0;
    while (head < queue.size()) {
      const std::size_t ringEnd = queue.size();
      std::vector<int> next;
      for (; head < ringEnd; ++head) {
        const int v = queue[head];
        for (int e = vfStart[static_cast<std::size_t>(v)]; e < vfStart[static_cast<std::size_t>(v) + 1]; ++e)
          for (int j = 0; j < 3; ++j) {
            const int u = F(vfList[static_cast<std::size_t>(e)], j);
            if (!done[static_cast<std::size_t>(u)]) {
              done[static_cast<std::size_t>(u)] = 2;
              next.push_back(u);
            }
          }
      }
      for (int u : next) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int count = 0;
        for (int e = vfStart[static_cast<std::size_t>(u)]; e < vfStart[static_cast<std::size_t>(u) + 1]; ++e)
          for (int j = 0; j < 3; ++j) {
            const int q = F(vfList[static_cast<std::size_t>(e)], j);
            if (done[static_cast<std::size_t>(q)] == 1) {
              sum += vcol[static_cast<std::size_t>(q)];
              ++count;
            }
          }
        vcol[static_cast<std::size_t>(u)] = sum / static_cast<float>(std::max(count, 1));
      }
      for (int u : next) {
        done[static_cast<std::size_t>(u)] = 1;
        queue.push_back(u);
      }
    }
    // Components no view sees at all: mid grey rather than black (reported as untextured).
    const float grey = static_cast<float>(srgbToLinear(0.5));
    for (std::size_t i = 0; i < nV; ++i)
      if (!done[i]) vcol[i].setConstant(grey);
  }

  lap("vertex colours");
  // 4. Face labels: the view of largest weight at the centroid, where the whole face projects into that
  //    view and faces it (so that a chart's projection does not fold); unseen faces: a planar chart along
  //    the dominant axis of their normal.
  std::vector<float> fw(nF * nVs, 0.0f);
  std::vector<Eigen::Vector3d> fn(nF);
  std::vector<double> farea(nF);
  cv::parallel_for_(cv::Range(0, static_cast<int>(nF)), [&](const cv::Range& r) {
    for (int f = r.start; f < r.end; ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                            c = V.row(F(f, 2)).transpose();
      const Eigen::Vector3d cr = (b - a).cross(c - a);
      const auto fi = static_cast<std::size_t>(f);
      farea[fi] = 0.5 * cr.norm();
      fn[fi] = farea[fi] > 0 ? Eigen::Vector3d(cr.normalized()) : Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d centroid = (a + b + c) / 3.0;
      Eigen::Vector3d n = N.row(F(f, 0)) + N.row(F(f, 1)) + N.row(F(f, 2));
      n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : fn[fi];
      for (std::size_t k = 0; k < nVs; ++k) {
        const ViewCamera& cam = vds[k].camera;
        if (fn[fi].dot(cam.centre() - centroid) <= 0) continue;
        bool inside = true;
        const ProjectedVertices& pv = vds[k].projected;
        for (int j = 0; j < 3 && inside; ++j) {
          const auto vi = static_cast<std::size_t>(F(f, j));
          inside = pv.z[vi] > 0 && pv.u[vi] > -0.5f && pv.v[vi] > -0.5f && pv.u[vi] < cam.width() - 0.5f &&
                   pv.v[vi] < cam.height() - 0.5f;
        }
        if (inside) fw[fi * nVs + k] = viewWeight(vds[k], bk, centroid, n, nullptr);
      }
    }
  });
  std::vector<int> label(nF, -1);
  std::vector<double> share(nVs, 0.0);
  double totalArea = 0, unseenArea = 0;
  for (std::size_t f = 0; f < nF; ++f) {
    totalArea += farea[f];
    float best = 0;
    for (std::size_t k = 0; k < nVs; ++k)
      if (fw[f * nVs + k] > best) {
        best = fw[f * nVs + k];
        label[f] = static_cast<int>(k);
      }
    if (label[f] >= 0) {
      share[static_cast<std::size_t>(label[f])] += farea[f];
    } else {
      unseenArea += farea[f];
      int axis = 0;
      fn[f].cwiseAbs().maxCoeff(&axis);
      label[f] = nViews + 2 * axis + (fn[f][axis] < 0 ? 1 : 0);
    }
  }
  // Face adjacency across edges (first other face on each edge).
  std::vector<std::array<int, 3>> adj(nF, {-1, -1, -1});
  cv::parallel_for_(cv::Range(0, static_cast<int>(nF)), [&](const cv::Range& r) {
    for (int f = r.start; f < r.end; ++f)
      for (int j = 0; j < 3; ++j) {
        const int a = F(f, j), b = F(f, (j + 1) % 3);
        for (int e = vfStart[static_cast<std::size_t>(a)]; e < vfStart[static_cast<std::size_t>(a) + 1]; ++e) {
          const int g = vfList[static_cast<std::size_t>(e)];
          if (g != f && (F(g, 0) == b || F(g, 1) == b || F(g, 2) == b)) {
            adj[static_cast<std::size_t>(f)][static_cast<std::size_t>(j)] = g;
            break;
          }
        }
      }
  });
  // Smooth the view labels: a face whose neighbours mostly chose another view it also sees well joins
  // them (fewer, rounder charts; the colour does not depend on the label).
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<int> next(label);
    for (std::size_t f = 0; f < nF; ++f) {
      const int l = label[f];
      if (l >= nViews) continue;
      for (int j = 0; j < 3; ++j) {
        const int g = adj[f][static_cast<std::size_t>(j)];
        if (g < 0) continue;
        const int m = label[static_cast<std::size_t>(g)];
        if (m == l || m >= nViews) continue;
        int votes = 0;
        for (int q : adj[f])
          if (q >= 0 && label[static_cast<std::size_t>(q)] == m) ++votes;
        if (votes >= 2 &&
            fw[f * nVs + static_cast<std::size_t>(m)] >= 0.5f * fw[f * nVs + static_cast<std::size_t>(l)]) {
          next[f] = m;
          break;
        }
      }
    }
    label.swap(next);
  }
  // Islands: a connected region of one view label with fewer than kMinChartFaces faces joins the view
  // label it borders most, when all its faces are valid in that view (a noisy scan otherwise leaves
  // thousands of tiny charts, each paying its padding).
  {
    constexpr std::size_t kMinChartFaces = 24;
    std::vector<int> region(nF, -1), members;
    int regions = 0;
    for (std::size_t seed = 0; seed < nF; ++seed) {
      if (region[seed] >= 0 || label[seed] >= nViews) continue;
      const int l = label[seed];
      members.assign(1, static_cast<int>(seed));
      region[seed] = regions;
      std::vector<int> contacts(nVs, 0);
      for (std::size_t head = 0; head < members.size() && members.size() <= kMinChartFaces; ++head)
        for (int g : adj[static_cast<std::size_t>(members[head])]) {
          if (g < 0) continue;
          const int m = label[static_cast<std::size_t>(g)];
          if (m == l && region[static_cast<std::size_t>(g)] < 0) {
            region[static_cast<std::size_t>(g)] = regions;
            members.push_back(g);
          } else if (m != l && m < nViews) {
            ++contacts[static_cast<std::size_t>(m)];
          }
        }
      ++regions;
      if (members.size() >= kMinChartFaces) continue;  // large (its BFS stopped early: not an island)
      const auto best = static_cast<std::size_t>(std::max_element(contacts.begin(), contacts.end()) - contacts.begin());
      if (contacts[best] == 0) continue;
      bool valid = true;
      for (int f : members) valid = valid && fw[static_cast<std::size_t>(f) * nVs + best] > 0;
      if (valid)
        for (int f : members) label[static_cast<std::size_t>(f)] = static_cast<int>(best);
    }
  }

  lap("labels");
  // 5. Charts = connected regions of equal label, with their base-unit UVs. A view chart is a whole
  //    component (its faces are visible and front-facing in that view, so the projection does not fold);
  //    a planar chart grows only within kPlanarChartRadius of its seed, because an orthographic
  //    projection of a larger curved region (an ear) can overlap itself.
  double edgeSum = 0;
  for (std::size_t f = 0; f < nF; ++f)
    for (int j = 0; j < 3; ++j)
      edgeSum +=
          (V.row(F(static_cast<Eigen::Index>(f), j)) - V.row(F(static_cast<Eigen::Index>(f), (j + 1) % 3))).norm();
  const double meanEdge = edgeSum / (3.0 * static_cast<double>(nF));
  const double planarRadius = std::max(12.0, 4 * meanEdge);  // mm
  std::vector<int> chartOf(nF, -1);
  std::vector<Chart> charts;
  {
    std::vector<int> bfs;
    for (std::size_t seed = 0; seed < nF; ++seed) {
      if (chartOf[seed] >= 0) continue;
      const int id = static_cast<int>(charts.size());
      charts.emplace_back();
      Chart& c = charts.back();
      c.label = label[seed];
      const bool planar = c.label >= nViews;
      const auto centroid = [&](std::size_t f) {
        const auto fi = static_cast<Eigen::Index>(f);
        return Eigen::Vector3d((V.row(F(fi, 0)) + V.row(F(fi, 1)) + V.row(F(fi, 2))).transpose() / 3.0);
      };
      const Eigen::Vector3d origin = centroid(seed);
      bfs.assign(1, static_cast<int>(seed));
      chartOf[seed] = id;
      for (std::size_t head = 0; head < bfs.size(); ++head) {
        const int f = bfs[head];
        c.faces.push_back(f);
        for (int g : adj[static_cast<std::size_t>(f)]) {
          if (g < 0 || chartOf[static_cast<std::size_t>(g)] >= 0 || label[static_cast<std::size_t>(g)] != c.label)
            continue;
          if (planar && (centroid(static_cast<std::size_t>(g)) - origin).norm() > planarRadius) continue;
          chartOf[static_cast<std::size_t>(g)] = id;
          bfs.push_back(g);
        }
      }
    }
  }
  std::vector<int> corner(nV, -1);  // chart-local index of a vertex (reset per chart)
  mesh.FTC.resize(F.rows(), 3);
  int tcCount = 0;
  for (Chart& c : charts) {
    for (int f : c.faces)
      for (int j = 0; j < 3; ++j) {
        const int v = F(f, j);
        if (corner[static_cast<std::size_t>(v)] < 0) {
          corner[static_cast<std::size_t>(v)] = static_cast<int>(c.vertices.size());
          c.vertices.push_back(v);
        }
        mesh.FTC(f, j) = tcCount + corner[static_cast<std::size_t>(v)];
      }
    tcCount += static_cast<int>(c.vertices.size());
    c.base.resize(c.vertices.size());
    if (c.label < nViews) {
      const ViewCamera& cam = vds[static_cast<std::size_t>(c.label)].camera;
      double zSum = 0;
      for (std::size_t i = 0; i < c.vertices.size(); ++i) {
        double u = 0, v = 0, z = 0;
        cam.project(V.row(c.vertices[i]).transpose(), u, v, z);  // projectable: checked by the labelling
        c.base[i] = {u, v};
        zSum += z;
      }
      c.mmPerBase = zSum / static_cast<double>(c.vertices.size()) / cam.fx();
    } else {
      const int axis = (c.label - nViews) / 2;
      const bool negative = (c.label - nViews) % 2 == 1;
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      for (std::size_t i = 0; i < c.vertices.size(); ++i) {
        const Eigen::Vector3d p = V.row(c.vertices[i]).transpose();
        c.base[i] = {negative ? -p[a1] : p[a1], -p[a2]};  // seen from outside along the axis
      }
    }
    c.lo = c.base[0];
    c.hi = c.base[0];
    for (const auto& b : c.base) {
      c.lo = c.lo.cwiseMin(b);
      c.hi = c.hi.cwiseMax(b);
    }
    for (int v : c.vertices) corner[static_cast<std::size_t>(v)] = -1;
  }

  lap("charts");
  // 6. Texel size and packing: start at the finest useful size (maxTexelsPerPixel in every view chart)
  //    or the requested one, coarsen by 5 % until the shelves fit.
  const int S = params.atlasSize, pad = params.paddingTexels;
  double finest = std::numeric_limits<double>::infinity();
  for (const Chart& c : charts)
    if (c.label < nViews) finest = std::min(finest, c.mmPerBase / params.maxTexelsPerPixel);
  if (!std::isfinite(finest)) finest = std::sqrt(totalArea / (0.5 * double(S) * S));  // nothing seen
  // Planar (unseen) charts only interpolate vertex colours: a texel of a quarter of the mean edge length
  // resolves that (coarser texels blur the piecewise-linear fill across faces and show at the chart
  // border) and keeps a mostly unseen mesh (a whole head) from filling the atlas with them.
  const double planarTexel = std::max(finest, 0.25 * meanEdge);
  double texel = params.texelMm > 0 ? params.texelMm : finest;
  bool packed = false;
  for (int attempt = 0; attempt < 400 && !packed; ++attempt) {
    for (Chart& c : charts)
      c.scale = c.label < nViews ? std::min(params.maxTexelsPerPixel, c.mmPerBase / texel)
                                 : 1.0 / std::max(texel, planarTexel);
    packed = packShelves(charts, S, pad);
    if (!packed) texel *= 1.05;
  }
  if (!packed)
    throw InvalidInputError("buildTextureAtlas: " + std::to_string(charts.size()) + " charts do not fit a " +
                            std::to_string(S) + "² atlas with " + std::to_string(pad) +
                            " texels of padding; use a larger atlasSize");
  if (params.texelMm > 0 && texel > params.texelMm * 1.0001)
    log->warn("texture: texelMm {} does not fit the {}² atlas; coarsened to {:.4f} mm", params.texelMm, S, texel);

  // Atlas coordinates (texels, x right, y down from the top-left corner) of each chart corner -> TC.
  std::vector<Eigen::Vector2f> atlasXY(static_cast<std::size_t>(tcCount));
  mesh.TC.resize(tcCount, 2);
  {
    int base = 0;
    for (const Chart& c : charts) {
      for (std::size_t i = 0; i < c.vertices.size(); ++i) {
        const double X = c.x + pad + 1 + (c.base[i].x() - c.lo.x()) * c.scale;
        const double Y = c.y + pad + 1 + (c.base[i].y() - c.lo.y()) * c.scale;
        atlasXY[static_cast<std::size_t>(base) + i] = {static_cast<float>(X), static_cast<float>(Y)};
        mesh.TC(base + static_cast<int>(i), 0) = X / S;
        mesh.TC(base + static_cast<int>(i), 1) = 1.0 - Y / S;
      }
      base += static_cast<int>(c.vertices.size());
    }
  }

  lap("packing");
  // 7. Texels: rasterise every face at texel centres (first face wins), then blend at the 3D points.
  int usedRows = 1;
  for (const Chart& c : charts) usedRows = std::max(usedRows, std::min(S, c.y + c.h));
  cv::Mat owner(usedRows, S, CV_8UC1, cv::Scalar(0));  // 0 free, 1 coloured, 2 in the ring being grown
  std::vector<TexelTask> tasks;
  {
    std::size_t boxes = 0;  // an upper bound of the texels, so that the list never reallocates
    for (const Chart& c : charts) boxes += static_cast<std::size_t>(c.w) * static_cast<std::size_t>(c.h);
    tasks.reserve(boxes);
  }
  auto corners = [&](int f, Eigen::Vector2f& p0, Eigen::Vector2f& p1, Eigen::Vector2f& p2) {
    p0 = atlasXY[static_cast<std::size_t>(mesh.FTC(f, 0))];
    p1 = atlasXY[static_cast<std::size_t>(mesh.FTC(f, 1))];
    p2 = atlasXY[static_cast<std::size_t>(mesh.FTC(f, 2))];
    return (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
  };
  for (std::size_t f = 0; f < nF; ++f) {
    Eigen::Vector2f p0, p1, p2;
    const float area = corners(static_cast<int>(f), p0, p1, p2);
    if (!(std::abs(area) > 1e-9f)) continue;
    const float inv = 1.0f / area;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x(), p1.x(), p2.x()}) - 0.5f)));
    const int x1 = std::min(S - 1, static_cast<int>(std::ceil(std::max({p0.x(), p1.x(), p2.x()}) - 0.5f)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p0.y(), p1.y(), p2.y()}) - 0.5f)));
    const int y1 = std::min(usedRows - 1, static_cast<int>(std::ceil(std::max({p0.y(), p1.y(), p2.y()}) - 0.5f)));
    int claimed = 0;
    for (int y = y0; y <= y1; ++y) {
      auto* own = owner.ptr<std::uint8_t>(y);
      const float py = y + 0.5f;
      for (int x = x0; x <= x1; ++x) {
        if (own[x]) continue;
        const float px = x + 0.5f;
        const float b1 = ((px - p0.x()) * (p2.y() - p0.y()) - (py - p0.y()) * (p2.x() - p0.x())) * inv;
        const float b2 = ((p1.x() - p0.x()) * (py - p0.y()) - (p1.y() - p0.y()) * (px - p0.x())) * inv;
        constexpr float kEps = -1e-4f;
        if (b1 < kEps || b2 < kEps || 1 - b1 - b2 < kEps) continue;
        own[x] = 1;
        tasks.push_back({x, y, static_cast<int>(f), b1, b2});
        ++claimed;
      }
    }
    if (claimed == 0) {
      // A face smaller than a texel that holds no texel centre: it takes the texel under its centroid
      // (extrapolated barycentrics), so that a chart of such faces is seeded and padded like any other.
      const Eigen::Vector2f m = (p0 + p1 + p2) / 3.0f;
      const int x = std::clamp(static_cast<int>(m.x()), 0, S - 1),
                y = std::clamp(static_cast<int>(m.y()), 0, usedRows - 1);
      auto& o = owner.at<std::uint8_t>(y, x);
      if (o == 0) {
        const float px = x + 0.5f, py = y + 0.5f;
        const float b1 = ((px - p0.x()) * (p2.y() - p0.y()) - (py - p0.y()) * (p2.x() - p0.x())) * inv;
        const float b2 = ((p1.x() - p0.x()) * (py - p0.y()) - (p1.y() - p0.y()) * (px - p0.x())) * inv;
        o = 1;
        tasks.push_back({x, y, static_cast<int>(f), b1, b2});
      }
    }
  }
  // Linear colour at barycentrics (b1, b2) of a face (may lie outside the face: padding texels continue
  // its plane, so that bilinear lookups across a chart border read the surface's colour, not a copy).
  mesh.texture = cv::Mat(S, S, CV_8UC3, cv::Scalar::all(0));
  const SrgbTables& tables = srgb();
  auto shade = [&](const TexelTask& task) {
    const float b0 = 1 - task.b1 - task.b2;
    const int a = F(task.face, 0), b = F(task.face, 1), c = F(task.face, 2);
    const Eigen::Vector3d p = b0 * V.row(a) + task.b1 * V.row(b) + task.b2 * V.row(c);
    Eigen::Vector3d n = b0 * N.row(a) + task.b1 * N.row(b) + task.b2 * N.row(c);
    n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : fn[static_cast<std::size_t>(task.face)];
    // The vertex colours interpolated (extrapolated on padding texels: linear, so bilinear lookups stay
    // exact up to the chart border) enter the blend with a small fixed weight: where the views' weights
    // fade out toward unseen surface, the colour goes over to the vertex fill continuously.
    const Eigen::Vector3f fill = b0 * vcol[static_cast<std::size_t>(a)] + task.b1 * vcol[static_cast<std::size_t>(b)] +
                                 task.b2 * vcol[static_cast<std::size_t>(c)];
    Eigen::Vector3f colour = fill;
    if (label[static_cast<std::size_t>(task.face)] < nViews) {
      Eigen::Vector3f sum;
      const float total = blend(vds, bk, p, n, sum);
      if (total > 0) colour = (sum + kFillWeight * fill) / (total + kFillWeight);
    }
    auto* px = mesh.texture.ptr<std::uint8_t>(task.y) + 3 * task.x;
    for (int ch = 0; ch < 3; ++ch) px[ch] = tables.toSrgb8(colour[ch]);
  };
  auto shadeAll = [&](const std::vector<TexelTask>& list) {
    cv::parallel_for_(cv::Range(0, static_cast<int>(list.size())), [&](const cv::Range& r) {
      for (int t = r.start; t < r.end; ++t) shade(list[static_cast<std::size_t>(t)]);
    });
  };
  shadeAll(tasks);

  lap("texels");
  // 8. Padding: grow every chart by one texel ring per step; a ring texel continues the plane of a
  //    coloured neighbour's face and is blended there like any texel. The chart boxes keep pad + 1
  //    texels free on each side, so charts never bleed into each other.
  std::size_t used = tasks.size();
  {
    std::vector<TexelTask> frontier = std::move(tasks);
    for (int step = 0; step < pad; ++step) {
      std::vector<TexelTask> ring;
      for (const TexelTask& t : frontier)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = t.x + dx, yy = t.y + dy;
            if (xx < 0 || yy < 0 || xx >= S || yy >= usedRows) continue;
            auto& o = owner.at<std::uint8_t>(yy, xx);
            if (o != 0) continue;
            o = 2;
            Eigen::Vector2f p0, p1, p2;
            const float area = corners(t.face, p0, p1, p2);
            if (!(std::abs(area) > 1e-9f)) {
              o = 0;
              continue;
            }
            const float px = xx + 0.5f, py = yy + 0.5f;
            const float b1 = ((px - p0.x()) * (p2.y() - p0.y()) - (py - p0.y()) * (p2.x() - p0.x())) / area;
            const float b2 = ((p1.x() - p0.x()) * (py - p0.y()) - (p1.y() - p0.y()) * (px - p0.x())) / area;
            ring.push_back({xx, yy, t.face, b1, b2});
          }
      shadeAll(ring);
      for (const TexelTask& t : ring) owner.at<std::uint8_t>(t.y, t.x) = 1;
      used += ring.size();
      frontier.swap(ring);
    }
  }
  lap("padding");
  mesh.textureName = "texture.png";
  mesh.C.resize(V.rows(), 3);
  for (std::size_t i = 0; i < nV; ++i)
    for (int ch = 0; ch < 3; ++ch) mesh.C(static_cast<Eigen::Index>(i), ch) = tables.toSrgb8(vcol[i][ch]);

  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (report) {
    report->charts = static_cast<int>(charts.size());
    report->texelMm = texel;
    report->atlasFill = static_cast<double>(used) / (double(S) * S);
    report->viewShare.assign(nVs, 0.0);
    report->viewGain.assign(nVs, {1.0, 1.0, 1.0});
    for (std::size_t k = 0; k < nVs; ++k) {
      report->viewShare[k] = totalArea > 0 ? share[k] / totalArea : 0;
      for (int ch = 0; ch < 3; ++ch) report->viewGain[k][static_cast<std::size_t>(ch)] = vds[k].gain[ch];
    }
    report->untexturedFraction = totalArea > 0 ? unseenArea / totalArea : 0;
    report->ms = ms;
  }
  std::ostringstream gains;
  for (std::size_t k = 0; k < nVs; ++k) gains << (k ? ", " : "") << views[k].name << " " << vds[k].gain.transpose();
  log->info("texture: {} charts, texel {:.3f} mm, {:.1f}% unseen, gains [{}], {:.0f} ms", charts.size(), texel,
            100.0 * (totalArea > 0 ? unseenArea / totalArea : 0), gains.str(), ms);
}

}  // namespace facebooth::texture
