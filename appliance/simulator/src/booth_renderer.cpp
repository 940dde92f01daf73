// BoothRenderer: per-camera precompute (rays, hits, projector coordinates, visibility, shading)
// and per-frame pattern lookup, defocus blur, sensor noise. Model: appliance/simulator/README.md.
#include "facebooth/simulator/booth_renderer.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "ray_caster.hpp"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

namespace facebooth::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kShadowEpsMm = 0.02;  // shadow-ray start offset along the normal (mm)

// --- deterministic counter-based random numbers (independent of thread scheduling)
inline std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
inline std::uint64_t streamKey(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return splitmix(splitmix(splitmix(splitmix(seed) ^ a) ^ b) ^ c);
}
inline double uniform01(std::uint64_t h) { return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53; }
// Two independent standard normals from one key (Box-Muller).
inline void gaussPair(std::uint64_t key, double& g1, double& g2) {
  const double u1 = uniform01(splitmix(key));
  const double u2 = uniform01(splitmix(key ^ 0xD1B54A32D192ED03ull));
  const double r = std::sqrt(-2.0 * std::log(u1));
  g1 = r * std::cos(2.0 * std::numbers::pi * u2);
  g2 = r * std::sin(2.0 * std::numbers::pi * u2);
}

// Standard-normal quantiles at the midpoints of 2^16 equal-probability bins: a table lookup per
// random number (the distribution is exact up to its 1/65536 quantisation; tails end at ±4.3σ).
const std::vector<float>& gaussTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(1 << 16);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double pr = (static_cast<double>(i) + 0.5) / static_cast<double>(t.size());
      // Inverse normal CDF by Newton on erfc (converges from 0 in a few steps for these p).
      double x = 0.0;
      for (int it = 0; it < 60; ++it) {
        const double cdf = 0.5 * std::erfc(-x / std::numbers::sqrt2);
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
        const double step = (cdf - pr) / std::max(pdf, 1e-300);
        x -= std::clamp(step, -1.0, 1.0);
        if (std::abs(step) < 1e-13) break;
      }
      t[i] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

enum Stream : std::uint64_t { kJitter = 1, kPatternNoise = 2, kTextureNoise = 3, kMotion = 4 };

double srgbToLinear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double linearToSrgb(double c) {
  c = std::clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}
inline double luminance(const Eigen::Vector3d& rgb) { return 0.2126 * rgb.x() + 0.7152 * rgb.y() + 0.0722 * rgb.z(); }

// Undistortion without exceptions for the hot loop (Newton, as calib::undistortNormalized).
bool undistortFast(const calib::DeviceModel& d, const Eigen::Vector2d& xd, Eigen::Vector2d& xu) {
  xu = xd;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = calib::distortNormalized(d, xu) - xd;
    if (r.squaredNorm() < 1e-26) return true;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (calib::distortNormalized(d, xu + Eigen::Vector2d(h, 0)) - calib::distortNormalized(d, xu)) / h;
    J.col(1) = (calib::distortNormalized(d, xu + Eigen::Vector2d(0, h)) - calib::distortNormalized(d, xu)) / h;
    xu -= J.inverse() * r;
    if (!xu.allFinite()) return false;
  }
  return (calib::distortNormalized(d, xu) - xd).norm() < 1e-10;
}

// Gaussian σ (px) of a thin lens focused at focusMm seeing an object at distanceMm: the circle of
// confusion c = A·|d - s|/d · f/(s - f) (A = f/N aperture, f focal length) on the sensor, a
// uniform disc of radius c/2 has σ = c/4, added in quadrature to the in-focus blur.
double defocusSigmaPx(double distanceMm, double focusMm, double focalMm, double fNumber, double pitchMm,
                      double baseSigmaPx) {
  const double aperture = focalMm / fNumber;
  const double c = aperture * std::abs(distanceMm - focusMm) / distanceMm * focalMm / (focusMm - focalMm);
  const double s = c / 4.0 / pitchMm;
  return std::sqrt(baseSigmaPx * baseSigmaPx + s * s);
}

// A set of pre-blurred levels σ_k = σ_0·√2^k; a per-pixel σ becomes a level coordinate k + f
// (blend linear in variance between neighbouring levels).
struct BlurLevels {
  std::vector<double> sigma;
  float coordinate(double s) const {
    if (sigma.size() < 2 || s <= sigma.front()) return 0.0f;
    for (std::size_t k = 0; k + 1 < sigma.size(); ++k) {
      if (s <= sigma[k + 1]) {
        const double a = sigma[k] * sigma[k], b = sigma[k + 1] * sigma[k + 1];
        return static_cast<float>(k + (s * s - a) / (b - a));
      }
    }
    return static_cast<float>(sigma.size() - 1);
  }
};

BlurLevels makeLevels(double minSigma, double maxSigma) {
  BlurLevels L;
  const double s0 = std::max(minSigma, 0.25);
  L.sigma.push_back(s0);
  while (L.sigma.back() < maxSigma && L.sigma.size() < 12) L.sigma.push_back(L.sigma.back() * std::numbers::sqrt2);
  return L;
}

// Blurs img at every level; img is CV_32FC1 or CV_32FC3.
std::vector<cv::Mat> blurStack(const cv::Mat& img, const BlurLevels& L) {
  std::vector<cv::Mat> out(L.sigma.size());
  for (std::size_t k = 0; k < L.sigma.size(); ++k)
    cv::GaussianBlur(img, out[k], cv::Size(0, 0), L.sigma[k], L.sigma[k], cv::BORDER_REFLECT);
  return out;
}

// Per-pixel blend of a blur stack by a level-coordinate image.
cv::Mat blendStack(const std::vector<cv::Mat>& stack, const cv::Mat& level) {
  cv::Mat out(stack[0].size(), stack[0].type());
  const int ch = stack[0].channels();
  const int last = static_cast<int>(stack.size()) - 1;
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* lv = level.ptr<float>(y);
      float* o = out.ptr<float>(y);
      for (int x = 0; x < out.cols; ++x) {
        const int k0 = std::min(static_cast<int>(lv[x]), last);
        const int k1 = std::min(k0 + 1, last);
        const float f = lv[x] - static_cast<float>(k0);
        const float* a = stack[static_cast<std::size_t>(k0)].ptr<float>(y) + x * ch;
        const float* b = stack[static_cast<std::size_t>(k1)].ptr<float>(y) + x * ch;
        for (int c = 0; c < ch; ++c) o[x * ch + c] = a[c] + f * (b[c] - a[c]);
      }
    }
  });
  return out;
}

// One camera sub-pixel sample lit by the projector: projector pixel and weight
// (albedo · cosθ_p · (d_ref/d_p)² · vignetting / samples).
struct Sample {
  std::uint32_t index;  // projector pixel (x0, y0) = top-left of the bilinear cell, y0·W + x0
  float fx, fy;         // position inside the cell (0..1)
  float w;
};

// Bilinear lookup prepared at precompute time (clamped to the projector image).
inline Sample makeSample(float u, float v, float w, int width, int height) {
  u = std::clamp(u, 0.0f, static_cast<float>(width - 1));
  v = std::clamp(v, 0.0f, static_cast<float>(height - 1));
  const int x0 = std::min(static_cast<int>(u), std::max(width - 2, 0));
  const int y0 = std::min(static_cast<int>(v), std::max(height - 2, 0));
  return Sample{static_cast<std::uint32_t>(y0 * width + x0), u - static_cast<float>(x0), v - static_cast<float>(y0), w};
}

inline float lookup(const float* img, int width, const Sample& s) {
  const float* r0 = img + s.index;
  const float* r1 = r0 + width;
  const float top = r0[0] + s.fx * (r0[1] - r0[0]);
  const float bot = r1[0] + s.fx * (r1[1] - r1[0]);
  return top + s.fy * (bot - top);
}

// Everything frame-independent of one camera (at one head pose).
struct CameraGeometry {
  int width = 0, height = 0;
  std::vector<std::uint32_t> start;  // samples of pixel i: [start[i], start[i+1])
  std::vector<Sample> samples;
  cv::Mat ambient;         // CV_32FC1 Σ albedo·ambient·vignetting / samples (white units)
  cv::Mat projectorLevel;  // CV_32FC1 projector-blur level coordinate per pixel
  cv::Mat cameraLevel;     // CV_32FC1 camera-blur level coordinate per pixel
  BlurLevels projectorLevels, cameraLevels;
  cv::Mat textureRadiance;       // CV_32FC3 linear RGB under LED + ambient + projector black, blurred
  double patternExposure = 0.0;  // e⁻ per white unit (metered or configured)
  double textureExposure = 0.0;
};

// The value below which `fraction` of the values lie (values is reordered).
double percentile(std::vector<float>& values, double fraction) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

struct BoothRenderer::Impl {
  calib::Rig rig;
  SimParams params;
  Mesh mesh;
  MatX3d normals;                             // per-vertex shading normals
  cv::Mat textureLinear;                      // CV_32FC3 linear RGB, empty if none
  std::vector<Eigen::Vector3d> vertexAlbedo;  // linear RGB per vertex when the mesh has colours
  std::unique_ptr<RayCaster> caster;
  Eigen::Vector3d projectorCentre;
  double projectorRefDistance = 0.0;             // projector centre -> seat point (mm)
  double ledRefDistance = 0.0;                   // LED -> seat point (mm)
  mutable std::vector<Eigen::Isometry3d> poses;  // head motion, grown on demand (guarded by poseMutex)
  mutable std::mutex poseMutex;

  mutable std::array<std::once_flag, 3> geometryOnce;
  mutable std::array<CameraGeometry, 3> geometry;
  mutable std::array<std::once_flag, 3> truthOnce;
  mutable std::array<GroundTruth, 3> truth;

  void checkCamera(int camera) const {
    if (camera < 0 || camera >= static_cast<int>(rig.cameras.size()))
      throw InvalidInputError("simulator: camera index " + std::to_string(camera) + " out of range 0.." +
                              std::to_string(rig.cameras.size() - 1));
  }

  Eigen::Vector3d albedoAt(const RayCaster::Hit& hit) const;
  Eigen::Vector3d shadingNormal(const RayCaster::Hit& hit) const;
  // Traces one ray in the rig frame with the head at pose T; returns the first surface.
  struct Surface {
    bool hit = false;
    bool onMesh = false;
    Eigen::Vector3d p, ng, ns, albedo;  // rig frame
  };
  // A head pose with its inverse precomputed (identity = the still head, the fast path).
  struct Pose {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d Tinv = Eigen::Isometry3d::Identity();
    bool identity = true;
    explicit Pose(const Eigen::Isometry3d& t)
        : T(t), Tinv(t.inverse()), identity(t.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {}
  };
  Surface trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Pose& T) const;
  bool occludedTo(const Eigen::Vector3d& p, const Eigen::Vector3d& ng, const Eigen::Vector3d& target,
                  const Pose& T) const;
  // Projector pixel of a rig point; false if behind or outside its image.
  bool projectorPixel(const Eigen::Vector3d& p, Eigen::Vector2d& px, double& depth) const;
  // withTexture: also the LED shading (texture frames); pattern frames of a moving head skip it.
  CameraGeometry computeGeometry(int camera, const Pose& T, bool withTexture = true) const;
  const CameraGeometry& stillGeometry(int camera) const {
    std::call_once(geometryOnce[static_cast<std::size_t>(camera)], [&] {
      geometry[static_cast<std::size_t>(camera)] = computeGeometry(camera, Pose(Eigen::Isometry3d::Identity()));
    });
    return geometry[static_cast<std::size_t>(camera)];
  }
  Eigen::Isometry3d pose(int frameIndex) const;
};

Eigen::Vector3d BoothRenderer::Impl::albedoAt(const RayCaster::Hit& hit) const {
  const double w0 = 1.0 - hit.u - hit.v;
  if (!textureLinear.empty()) {
    const auto& f = mesh.FTC.row(hit.face);
    const Eigen::Vector2d uv = w0 * mesh.TC.row(f(0)).transpose() + hit.u * mesh.TC.row(f(1)).transpose() +
                               hit.v * mesh.TC.row(f(2)).transpose();
    const float x = static_cast<float>(std::clamp(uv.x(), 0.0, 1.0) * textureLinear.cols - 0.5);
    const float y = static_cast<float>((1.0 - std::clamp(uv.y(), 0.0, 1.0)) * textureLinear.rows - 0.5);
    // Bilinear on the 3 channels.
    const int w = textureLinear.cols, h = textureLinear.rows;
    const float u = std::clamp(x, 0.0f, static_cast<float>(w - 1));
    const float v = std::clamp(y, 0.0f, static_cast<float>(h - 1));
    const int x0 = std::min(static_cast<int>(u), std::max(w - 2, 0)),
              y0 = std::min(static_cast<int>(v), std::max(h - 2, 0));
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float fx = u - x0, fy = v - y0;
    const auto* a = textureLinear.ptr<cv::Vec3f>(y0);
    const auto* b = textureLinear.ptr<cv::Vec3f>(y1);
    const cv::Vec3f c = (a[x0] * (1 - fx) + a[x1] * fx) * (1 - fy) + (b[x0] * (1 - fx) + b[x1] * fx) * fy;
    return {c[0], c[1], c[2]};
  }
  if (!vertexAlbedo.empty()) {
    const auto& f = mesh.F.row(hit.face);
    return w0 * vertexAlbedo[static_cast<std::size_t>(f(0))] + hit.u * vertexAlbedo[static_cast<std::size_t>(f(1))] +
           hit.v * vertexAlbedo[static_cast<std::size_t>(f(2))];
  }
  return params.defaultAlbedo;
}

Eigen::Vector3d BoothRenderer::Impl::shadingNormal(const RayCaster::Hit& hit) const {
  const auto& f = mesh.F.row(hit.face);
  const Eigen::Vector3d n = (1.0 - hit.u - hit.v) * normals.row(f(0)).transpose() +
                            hit.u * normals.row(f(1)).transpose() + hit.v * normals.row(f(2)).transpose();
  const double len = n.norm();
  return len > 1e-12 ? Eigen::Vector3d(n / len) : hit.geometricNormal;
}

BoothRenderer::Impl::Surface BoothRenderer::Impl::trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                        const Pose& pose) const {
  Surface s;
  // The wall: analytic plane z = backdropDistance (static, does not move with the head).
  double tWall = std::numeric_limits<double>::infinity();
  if (params.backdropDistanceMm > 0 && d.z() > 1e-9) tWall = (params.backdropDistanceMm - o.z()) / d.z();
  // The head: trace in the scene's own frame (x_rig = T·x_scene).
  const Eigen::Vector3d os = pose.identity ? o : Eigen::Vector3d(pose.Tinv * o);
  const Eigen::Vector3d ds = pose.identity ? d : Eigen::Vector3d(pose.Tinv.linear() * d);
  const RayCaster::Hit hit = caster->intersect(os, ds, 0.0, std::isfinite(tWall) ? tWall : 1e7);
  if (hit.hit) {
    s.hit = true;
    s.onMesh = true;
    s.p = o + hit.t * d;
    s.ng = pose.identity ? hit.geometricNormal : Eigen::Vector3d(pose.T.linear() * hit.geometricNormal);
    s.ns = pose.identity ? shadingNormal(hit) : Eigen::Vector3d(pose.T.linear() * shadingNormal(hit));
    if (s.ng.dot(d) > 0) s.ng = -s.ng;  // we may see the back side of an open scan
    if (s.ns.dot(s.ng) < 0) s.ns = -s.ns;
    s.albedo = albedoAt(hit);
  } else if (std::isfinite(tWall) && tWall > 0) {
    s.hit = true;
    s.p = o + tWall * d;
    s.ng = s.ns = Eigen::Vector3d(0, 0, -1);
    s.albedo = Eigen::Vector3d::Constant(params.backdropAlbedo);
  }
  return s;
}

bool BoothRenderer::Impl::occludedTo(const Eigen::Vector3d& p, const Eigen::Vector3d& ng, const Eigen::Vector3d& target,
                                     const Pose& pose) const {
  const Eigen::Vector3d start = p + kShadowEpsMm * ng;
  Eigen::Vector3d dir = target - start;
  const double dist = dir.norm();
  dir /= dist;
  const Eigen::Vector3d os = pose.identity ? start : Eigen::Vector3d(pose.Tinv * start);
  const Eigen::Vector3d ds = pose.identity ? dir : Eigen::Vector3d(pose.Tinv.linear() * dir);
  return caster->occluded(os, ds, 0.0, dist - kShadowEpsMm);
}

bool BoothRenderer::Impl::projectorPixel(const Eigen::Vector3d& p, Eigen::Vector2d& px, double& depth) const {
  const calib::DeviceModel& P = rig.projector;
  const Eigen::Vector3d q = P.R * p + P.t;
  if (q.z() <= 1e-6) return false;
  const Eigen::Vector2d xn(q.x() / q.z(), q.y() / q.z());
  if (xn.squaredNorm() > 4.0) return false;  // far outside the lens' field (and its model)
  const Eigen::Vector2d xd = calib::distortNormalized(P, xn);
  px = Eigen::Vector2d(P.K(0, 0) * xd.x() + P.K(0, 1) * xd.y() + P.K(0, 2), P.K(1, 1) * xd.y() + P.K(1, 2));
  depth = q.z();
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() <= P.width - 0.5 && px.y() <= P.height - 0.5;
}

CameraGeometry BoothRenderer::Impl::computeGeometry(int camera, const Pose& T, bool withTexture) const {
  const calib::DeviceModel& cam = rig.cameras[static_cast<std::size_t>(camera)];
  const calib::DeviceModel& P = rig.projector;
  const int W = cam.width, H = cam.height, n = params.supersampling;
  const double invS = 1.0 / (n * n);
  const Eigen::Vector3d camCentre = calib::deviceCentre(cam);
  const Eigen::Matrix3d camRt = cam.R.transpose();
  const double camFocal = cam.K(0, 0) * params.pixelPitchMm;
  const double projFocal = P.K(0, 0) * params.projectorPixelPitchMm;

  CameraGeometry g;
  g.width = W;
  g.height = H;
  g.ambient.create(H, W, CV_32FC1);
  g.projectorLevel.create(H, W, CV_32FC1);
  g.cameraLevel.create(H, W, CV_32FC1);
  cv::Mat texture(H, W, CV_32FC3);
  cv::Mat cameraSigma(H, W, CV_32FC1), projectorSigma(H, W, CV_32FC1);
  cv::Mat onMesh(H, W, CV_8UC1, cv::Scalar(0));
  std::vector<std::vector<Sample>> rowSamples(static_cast<std::size_t>(H));
  std::vector<std::uint32_t> counts(static_cast<std::size_t>(W) * H);
  std::atomic<bool> failed{false};

  // Undistorted normalised coordinates at every pixel corner; sub-pixel rays interpolate them
  // bilinearly (the lens map is smooth: the interpolation error is ~1e-5 px).
  cv::Mat lut(H + 1, W + 1, CV_64FC2);
  cv::parallel_for_(cv::Range(0, H + 1), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y)
      for (int x = 0; x <= W; ++x) {
        const double yd = (y - 0.5 - cam.K(1, 2)) / cam.K(1, 1);
        const double xd = (x - 0.5 - cam.K(0, 2) - cam.K(0, 1) * yd) / cam.K(0, 0);
        Eigen::Vector2d xu;
        if (!undistortFast(cam, Eigen::Vector2d(xd, yd), xu)) failed = true;
        lut.at<cv::Vec2d>(y, x) = cv::Vec2d(xu.x(), xu.y());
      }
  });
  if (failed) {
    throw SolverError("simulator: lens undistortion failed for camera '" + cam.name +
                      "' (distortion not invertible over its image)");
  }

  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      auto& out = rowSamples[static_cast<std::size_t>(y)];
      for (int x = 0; x < W; ++x) {
        const std::size_t pix = static_cast<std::size_t>(y) * W + x;
        double ambientSum = 0.0, camDepthSum = 0.0, projDepthSum = 0.0;
        int camDepthN = 0, projDepthN = 0;
        Eigen::Vector3d tex = Eigen::Vector3d::Zero();
        std::uint32_t lit = 0;
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) {
            const std::uint64_t key = streamKey(params.seed, kJitter, static_cast<std::uint64_t>(camera),
                                                pix * 64 + static_cast<std::uint64_t>(j * n + i));
            const double ju = uniform01(splitmix(key)), jv = uniform01(splitmix(key ^ 0x5851F42D4C957F2Dull));
            const double fu = (i + ju) / n, fv = (j + jv) / n;  // position inside the pixel, 0..1
            const cv::Vec2d& c00 = lut.at<cv::Vec2d>(y, x);
            const cv::Vec2d& c10 = lut.at<cv::Vec2d>(y, x + 1);
            const cv::Vec2d& c01 = lut.at<cv::Vec2d>(y + 1, x);
            const cv::Vec2d& c11 = lut.at<cv::Vec2d>(y + 1, x + 1);
            const cv::Vec2d xu = (c00 * (1 - fu) + c10 * fu) * (1 - fv) + (c01 * (1 - fu) + c11 * fu) * fv;
            const Eigen::Vector3d dirDev = Eigen::Vector3d(xu[0], xu[1], 1.0).normalized();
            const double z2 = dirDev.z() * dirDev.z();
            const double vig = params.vignetting ? z2 * z2 : 1.0;
            const Eigen::Vector3d d = camRt * dirDev;
            const Surface s = trace(camCentre, d, T);
            if (!s.hit) continue;
            if (s.onMesh) onMesh.at<std::uint8_t>(y, x) = 1;
            const double camZ = (cam.R * s.p + cam.t).z();
            camDepthSum += camZ;
            ++camDepthN;
            const double mono = luminance(s.albedo);
            ambientSum += mono * params.ambient * vig * invS;
            Eigen::Vector3d texLight = Eigen::Vector3d::Constant(params.ambient);
            // Projector.
            Eigen::Vector3d l = projectorCentre - s.p;
            const double dp = l.norm();
            l /= dp;
            const double cosP = s.ns.dot(l);
            Eigen::Vector2d ppx;
            double pz = 0.0;
            if (cosP > 0 && s.ng.dot(l) > 0 && projectorPixel(s.p, ppx, pz) &&
                !occludedTo(s.p, s.ng, projectorCentre, T)) {
              const double e = cosP * (projectorRefDistance / dp) * (projectorRefDistance / dp);
              out.push_back(makeSample(static_cast<float>(ppx.x()), static_cast<float>(ppx.y()),
                                       static_cast<float>(mono * e * vig * invS), P.width, P.height));
              ++lit;
              projDepthSum += pz;
              ++projDepthN;
              texLight += Eigen::Vector3d::Constant(e * params.projectorBlackLevel);
            }
            // Texture LED.
            if (withTexture && params.ledIrradiance > 0) {
              Eigen::Vector3d ll = params.ledPositionMm - s.p;
              const double dl = ll.norm();
              ll /= dl;
              const double cosL = s.ns.dot(ll);
              if (cosL > 0 && s.ng.dot(ll) > 0 && !occludedTo(s.p, s.ng, params.ledPositionMm, T))
                texLight += Eigen::Vector3d::Constant(params.ledIrradiance * cosL * (ledRefDistance / dl) *
                                                      (ledRefDistance / dl));
            }
            tex += s.albedo.cwiseProduct(texLight) * vig * invS;
          }
        counts[pix] = lit;
        g.ambient.at<float>(y, x) = static_cast<float>(ambientSum);
        texture.at<cv::Vec3f>(y, x) =
            cv::Vec3f(static_cast<float>(tex.x()), static_cast<float>(tex.y()), static_cast<float>(tex.z()));
        const double camDepth = camDepthN ? camDepthSum / camDepthN : params.cameraFocusDistanceMm;
        cameraSigma.at<float>(y, x) =
            static_cast<float>(defocusSigmaPx(camDepth, params.cameraFocusDistanceMm, camFocal, params.cameraFNumber,
                                              params.pixelPitchMm, params.cameraBlurSigmaPx));
        const double projDepth = projDepthN ? projDepthSum / projDepthN : params.projectorFocusDistanceMm;
        projectorSigma.at<float>(y, x) = static_cast<float>(
            defocusSigmaPx(projDepth, params.projectorFocusDistanceMm, projFocal, params.projectorFNumber,
                           params.projectorPixelPitchMm, params.projectorBlurSigmaPx));
      }
    }
  });

  // Gather the samples in pixel order.
  g.start.resize(counts.size() + 1);
  g.start[0] = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) g.start[i + 1] = g.start[i] + counts[i];
  g.samples.reserve(g.start.back());
  for (auto& row : rowSamples) {
    g.samples.insert(g.samples.end(), row.begin(), row.end());
    std::vector<Sample>().swap(row);
  }

  // Blur levels from the σ range this camera needs.
  double cmin, cmax, pmin, pmax;
  cv::minMaxLoc(cameraSigma, &cmin, &cmax);
  cv::minMaxLoc(projectorSigma, &pmin, &pmax);
  g.cameraLevels = makeLevels(cmin, std::min(cmax, 12.0));
  g.projectorLevels = makeLevels(pmin, std::min(pmax, 12.0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      g.cameraLevel.at<float>(y, x) = g.cameraLevels.coordinate(cameraSigma.at<float>(y, x));
      g.projectorLevel.at<float>(y, x) = g.projectorLevels.coordinate(projectorSigma.at<float>(y, x));
    }
  if (withTexture)
    g.textureRadiance = params.cameraBlur ? blendStack(blurStack(texture, g.cameraLevels), g.cameraLevel) : texture;

  // Exposure metering on the face (mesh pixels): 99th percentile under white / under the LED (the patterns may clip
  // at the fringe peaks: SimParams::patternExposureTarget).
  g.patternExposure = params.exposureElectrons;
  g.textureExposure = params.textureExposureElectrons;
  if (params.autoExposure && withTexture) {
    std::vector<float> white, tex;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (!onMesh.at<std::uint8_t>(y, x)) continue;
        const std::size_t pix = static_cast<std::size_t>(y) * W + x;
        float sum = g.ambient.at<float>(y, x);
        for (std::uint32_t k = g.start[pix]; k < g.start[pix + 1]; ++k) sum += g.samples[k].w;
        white.push_back(sum);
        const cv::Vec3f& t = g.textureRadiance.at<cv::Vec3f>(y, x);
        tex.push_back(std::max({t[0], t[1], t[2]}));
      }
    const double pw = percentile(white, 0.99), pt = percentile(tex, 0.99);
    if (pw > 0) g.patternExposure = params.patternExposureTarget * params.fullWellElectrons / pw;
    if (pt > 0) g.textureExposure = params.autoExposureTarget * params.fullWellElectrons / pt;
  }
  logger("sim")->debug("camera {}: {} lit samples of {} ({} px, {}x{} rays each), blur levels cam {} proj {}", cam.name,
                       g.samples.size(), static_cast<std::size_t>(W) * H * n * n, static_cast<std::size_t>(W) * H, n, n,
                       g.cameraLevels.sigma.size(), g.projectorLevels.sigma.size());
  return g;
}

Eigen::Isometry3d BoothRenderer::Impl::pose(int frameIndex) const {
  if (!params.headMotion) return Eigen::Isometry3d::Identity();
  std::lock_guard<std::mutex> lock(poseMutex);
  auto& P = poses;
  if (P.empty()) P.push_back(Eigen::Isometry3d::Identity());
  // Random walk about the head's centre (~100 mm behind the nose tip at the seat point): each
  // step a random direction with magnitude uniform in [0, step].
  const Eigen::Vector3d pivot(0.0, 0.0, params.seatDistanceMm + 100.0);
  while (static_cast<int>(P.size()) <= frameIndex) {
    const std::uint64_t k = streamKey(params.seed, kMotion, P.size(), 0);
    auto unit = [&](std::uint64_t h) {
      double g1, g2, g3, g4;
      gaussPair(h, g1, g2);
      gaussPair(h ^ 0xA0761D6478BD642Full, g3, g4);
      return Eigen::Vector3d(g1, g2, g3).normalized();
    };
    const Eigen::Vector3d tdir = unit(splitmix(k));
    const Eigen::Vector3d axis = unit(splitmix(k ^ 1));
    const double tmag = params.motionStepMm * uniform01(splitmix(k ^ 2));
    const double amag = params.motionStepDeg * std::numbers::pi / 180.0 * uniform01(splitmix(k ^ 3));
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.translate(pivot + tdir * tmag).rotate(Eigen::AngleAxisd(amag, axis)).translate(-pivot);
    P.push_back(step * P.back());
  }
  return P[static_cast<std::size_t>(frameIndex)];
}

BoothRenderer::BoothRenderer(const calib::Rig& rig, Mesh scene, SimParams params) : impl_(std::make_unique<Impl>()) {
  calib::validate(rig);
  validate(params);
  validate(scene);
  if (scene.faceCount() == 0) throw InvalidInputError("simulator: the scene mesh has no triangles");
  // Every camera's border must be undistortable (else the hot loop would fail later).
  for (const calib::DeviceModel& c : rig.cameras)
    for (const Eigen::Vector2d& px :
         {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(c.width - 0.5, -0.5), Eigen::Vector2d(-0.5, c.height - 0.5),
          Eigen::Vector2d(c.width - 0.5, c.height - 0.5)})
      (void)calib::pixelRay(c, px);
  Impl& m = *impl_;
  m.rig = rig;
  m.params = params;
  m.mesh = std::move(scene);
  m.normals = m.mesh.hasNormals() ? m.mesh.N : vertexNormals(m.mesh);
  if (m.mesh.hasTexture() && m.mesh.hasUV()) {
    if (m.mesh.texture.type() != CV_8UC3) throw InvalidInputError("simulator: mesh texture must be CV_8UC3 RGB");
    cv::Mat lut(1, 256, CV_32FC1);
    for (int i = 0; i < 256; ++i) lut.at<float>(i) = static_cast<float>(srgbToLinear(i / 255.0));
    m.textureLinear.create(m.mesh.texture.size(), CV_32FC3);
    for (int y = 0; y < m.mesh.texture.rows; ++y)
      for (int x = 0; x < m.mesh.texture.cols; ++x) {
        const cv::Vec3b c = m.mesh.texture.at<cv::Vec3b>(y, x);
        m.textureLinear.at<cv::Vec3f>(y, x) = cv::Vec3f(lut.at<float>(c[0]), lut.at<float>(c[1]), lut.at<float>(c[2]));
      }
  } else if (m.mesh.hasColors()) {
    m.vertexAlbedo.resize(static_cast<std::size_t>(m.mesh.C.rows()));
    for (Eigen::Index i = 0; i < m.mesh.C.rows(); ++i)
      m.vertexAlbedo[static_cast<std::size_t>(i)] =
          Eigen::Vector3d(srgbToLinear(m.mesh.C(i, 0) / 255.0), srgbToLinear(m.mesh.C(i, 1) / 255.0),
                          srgbToLinear(m.mesh.C(i, 2) / 255.0));
  }
  m.caster = std::make_unique<RayCaster>(m.mesh);
  m.projectorCentre = calib::deviceCentre(rig.projector);
  const Eigen::Vector3d seat(0.0, 0.0, params.seatDistanceMm);
  m.projectorRefDistance = (seat - m.projectorCentre).norm();
  m.ledRefDistance = (seat - params.ledPositionMm).norm();
  if (m.ledRefDistance < 1.0) throw InvalidInputError("SimParams.ledPositionMm: the LED sits at the seat point");
}

BoothRenderer::~BoothRenderer() = default;
BoothRenderer::BoothRenderer(BoothRenderer&&) noexcept = default;
BoothRenderer& BoothRenderer::operator=(BoothRenderer&&) noexcept = default;

const calib::Rig& BoothRenderer::rig() const { return impl_->rig; }
const SimParams& BoothRenderer::params() const { return impl_->params; }
int BoothRenderer::cameraCount() const { return static_cast<int>(impl_->rig.cameras.size()); }
Eigen::Isometry3d BoothRenderer::headPose(int frameIndex) const {
  if (frameIndex < 0) throw InvalidInputError("simulator: negative frame index");
  return impl_->pose(frameIndex);
}

double BoothRenderer::patternExposureElectrons(int camera) const {
  impl_->checkCamera(camera);
  return impl_->stillGeometry(camera).patternExposure;
}

double BoothRenderer::textureExposureElectrons(int camera) const {
  impl_->checkCamera(camera);
  return impl_->stillGeometry(camera).textureExposure;
}

void BoothRenderer::prepare(int camera) const {
  impl_->checkCamera(camera);
  (void)impl_->stillGeometry(camera);
}

namespace {

// Sensor: electrons -> shot noise -> full-well clip -> gain -> read noise -> quantise + clip.
template <class T>
void sense(const cv::Mat& radiance, double exposure, const SimParams& p, std::uint64_t key, int channel, int channels,
           cv::Mat& out, bool srgb) {
  const double maxDN = p.bitDepth == 10 ? 1023.0 : 255.0;
  const double readSigmaDN = p.readNoise ? p.readNoiseFraction * maxDN : 0.0;
  const double gain = maxDN / p.fullWellElectrons;
  const std::vector<float>& gauss = gaussTable();
  cv::parallel_for_(cv::Range(0, radiance.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* r = radiance.ptr<float>(y);
      T* o = out.ptr<T>(y);
      for (int x = 0; x < radiance.cols; ++x) {
        double e = std::max(0.0, static_cast<double>(r[x * channels + channel]) * exposure);
        const std::uint64_t h =
            splitmix(key ^ (static_cast<std::uint64_t>(y) * radiance.cols + x) * 0x9E3779B97F4A7C15ull);
        const double g1 = gauss[h & 0xFFFF], g2 = gauss[(h >> 16) & 0xFFFF];
        if (p.shotNoise) e += std::sqrt(e) * g1;
        e = std::clamp(e, 0.0, p.fullWellElectrons);
        double dn = e * gain + readSigmaDN * g2;
        dn = std::clamp(dn, 0.0, maxDN);
        if (srgb) dn = linearToSrgb(dn / maxDN) * maxDN;
        o[x * channels + channel] = static_cast<T>(static_cast<int>(dn + 0.5));
      }
    }
  });
}

}  // namespace

cv::Mat BoothRenderer::renderPattern(int camera, const cv::Mat& projectorImage, int frameIndex) const {
  const Impl& m = *impl_;
  m.checkCamera(camera);
  if (frameIndex < 0) throw InvalidInputError("simulator: negative frame index " + std::to_string(frameIndex));
  const calib::DeviceModel& P = m.rig.projector;
  if (projectorImage.cols != P.width || projectorImage.rows != P.height)
    throw InvalidInputError("simulator: projector image is " + std::to_string(projectorImage.cols) + "x" +
                            std::to_string(projectorImage.rows) + ", the projector is " + std::to_string(P.width) +
                            "x" + std::to_string(P.height));
  if (projectorImage.type() != CV_8UC1 && projectorImage.type() != CV_32FC1)
    throw InvalidInputError("simulator: projector image must be CV_8UC1 (0..255) or CV_32FC1 (0..1)");

  // Projector radiance: black + (1 - black)·v^γ (uncorrected gamma), then its lens blur levels.
  const SimParams& p = m.params;
  cv::Mat v;
  if (projectorImage.type() == CV_8UC1)
    projectorImage.convertTo(v, CV_32FC1, 1.0 / 255.0);
  else
    v = cv::min(cv::max(projectorImage, 0.0), 1.0);
  cv::Mat radiance;
  cv::pow(v, p.projectorGamma, radiance);
  radiance = radiance * (1.0 - p.projectorBlackLevel) + p.projectorBlackLevel;

  std::unique_ptr<CameraGeometry> moving;
  const CameraGeometry* gp = nullptr;
  if (p.headMotion && frameIndex > 0) {
    moving = std::make_unique<CameraGeometry>(m.computeGeometry(camera, Impl::Pose(m.pose(frameIndex)), false));
    gp = moving.get();
  } else {
    gp = &m.stillGeometry(camera);
  }
  const CameraGeometry& g = *gp;
  const std::vector<cv::Mat> proj =
      p.projectorBlur ? blurStack(radiance, g.projectorLevels) : std::vector<cv::Mat>{radiance};
  const int lastLevel = static_cast<int>(proj.size()) - 1;

  cv::Mat cam(g.height, g.width, CV_32FC1);
  const int pw = P.width;
  for (const cv::Mat& level : proj) CV_Assert(level.isContinuous());
  cv::parallel_for_(cv::Range(0, g.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* out = cam.ptr<float>(y);
      const float* amb = g.ambient.ptr<float>(y);
      const float* lvl = g.projectorLevel.ptr<float>(y);
      for (int x = 0; x < g.width; ++x) {
        const std::size_t pix = static_cast<std::size_t>(y) * g.width + x;
        const int k0 = std::min(static_cast<int>(lvl[x]), lastLevel);
        const int k1 = std::min(k0 + 1, lastLevel);
        const float f = k1 == k0 ? 0.0f : lvl[x] - static_cast<float>(k0);
        const float* a = proj[static_cast<std::size_t>(k0)].ptr<float>();
        const float* b = proj[static_cast<std::size_t>(k1)].ptr<float>();
        float sumA = 0.0f, sumB = 0.0f;
        if (f > 0.0f) {
          for (std::uint32_t s = g.start[pix]; s < g.start[pix + 1]; ++s) {
            sumA += g.samples[s].w * lookup(a, pw, g.samples[s]);
            sumB += g.samples[s].w * lookup(b, pw, g.samples[s]);
          }
        } else {
          for (std::uint32_t s = g.start[pix]; s < g.start[pix + 1]; ++s)
            sumA += g.samples[s].w * lookup(a, pw, g.samples[s]);
          sumB = sumA;
        }
        out[x] = amb[x] + sumA + f * (sumB - sumA);
      }
    }
  });
  if (p.cameraBlur) cam = blendStack(blurStack(cam, g.cameraLevels), g.cameraLevel);

  cv::Mat out(g.height, g.width, p.bitDepth == 10 ? CV_16UC1 : CV_8UC1);
  const std::uint64_t key =
      streamKey(p.seed, kPatternNoise, static_cast<std::uint64_t>(camera), static_cast<std::uint64_t>(frameIndex));
  const double exposure = m.stillGeometry(camera).patternExposure;
  if (p.bitDepth == 10)
    sense<std::uint16_t>(cam, exposure, p, key, 0, 1, out, false);
  else
    sense<std::uint8_t>(cam, exposure, p, key, 0, 1, out, false);
  return out;
}

cv::Mat BoothRenderer::renderTexture(int camera, int frameIndex) const {
  const Impl& m = *impl_;
  m.checkCamera(camera);
  if (frameIndex < 0) throw InvalidInputError("simulator: negative frame index " + std::to_string(frameIndex));
  const SimParams& p = m.params;
  std::unique_ptr<CameraGeometry> moving;
  const CameraGeometry* gp = nullptr;
  if (p.headMotion && frameIndex > 0) {
    moving = std::make_unique<CameraGeometry>(m.computeGeometry(camera, Impl::Pose(m.pose(frameIndex))));
    gp = moving.get();
  } else {
    gp = &m.stillGeometry(camera);
  }
  const CameraGeometry& g = *gp;
  // Colour output is 8-bit sRGB whatever bitDepth says (it is a colour camera's ISP output).
  SimParams q = p;
  q.bitDepth = 8;
  cv::Mat out(g.height, g.width, CV_8UC3);
  for (int c = 0; c < 3; ++c) {
    const std::uint64_t key = streamKey(p.seed, kTextureNoise, static_cast<std::uint64_t>(camera * 3 + c),
                                        static_cast<std::uint64_t>(frameIndex));
    sense<std::uint8_t>(g.textureRadiance, m.stillGeometry(camera).textureExposure, q, key, c, 3, out, true);
  }
  return out;
}

GroundTruth BoothRenderer::groundTruth(int camera) const {
  const Impl& m = *impl_;
  m.checkCamera(camera);
  std::call_once(m.truthOnce[static_cast<std::size_t>(camera)], [&] {
    const calib::DeviceModel& cam = m.rig.cameras[static_cast<std::size_t>(camera)];
    GroundTruth gt;
    gt.pointRig.create(cam.height, cam.width, CV_32FC3);
    gt.depth.create(cam.height, cam.width, CV_32FC1);
    gt.projectorPixel.create(cam.height, cam.width, CV_32FC2);
    gt.onMesh.create(cam.height, cam.width, CV_8UC1);
    const Eigen::Vector3d centre = calib::deviceCentre(cam);
    const Impl::Pose T(Eigen::Isometry3d::Identity());
    cv::parallel_for_(cv::Range(0, cam.height), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y)
        for (int x = 0; x < cam.width; ++x) {
          gt.pointRig.at<cv::Vec3f>(y, x) = cv::Vec3f(kNaN, kNaN, kNaN);
          gt.depth.at<float>(y, x) = kNaN;
          gt.projectorPixel.at<cv::Vec2f>(y, x) = cv::Vec2f(kNaN, kNaN);
          gt.onMesh.at<std::uint8_t>(y, x) = 0;
          const double yd = (y - cam.K(1, 2)) / cam.K(1, 1);
          const double xd = (x - cam.K(0, 2) - cam.K(0, 1) * yd) / cam.K(0, 0);
          Eigen::Vector2d xu;
          if (!undistortFast(cam, Eigen::Vector2d(xd, yd), xu)) continue;
          const Eigen::Vector3d d = cam.R.transpose() * Eigen::Vector3d(xu.x(), xu.y(), 1.0).normalized();
          const Impl::Surface s = m.trace(centre, d, T);
          if (!s.hit) continue;
          gt.pointRig.at<cv::Vec3f>(y, x) =
              cv::Vec3f(static_cast<float>(s.p.x()), static_cast<float>(s.p.y()), static_cast<float>(s.p.z()));
          gt.depth.at<float>(y, x) = static_cast<float>((cam.R * s.p + cam.t).z());
          gt.onMesh.at<std::uint8_t>(y, x) = s.onMesh ? 255 : 0;
          Eigen::Vector3d l = (m.projectorCentre - s.p).normalized();
          Eigen::Vector2d ppx;
          double pz;
          if (s.ns.dot(l) > 0 && s.ng.dot(l) > 0 && m.projectorPixel(s.p, ppx, pz) &&
              !m.occludedTo(s.p, s.ng, m.projectorCentre, T))
            gt.projectorPixel.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(ppx.x()), static_cast<float>(ppx.y()));
        }
    });
    m.truth[static_cast<std::size_t>(camera)] = gt;
  });
  return m.truth[static_cast<std::size_t>(camera)];
}

}  // namespace facebooth::sim
