// Fast projection and the z-buffer rasteriser of the texture stage.
#include "view_raster.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace facebooth::texture::detail {

ViewCamera::ViewCamera(const calib::DeviceModel& d)
    : R_(d.R),
      t_(d.t),
      centre_(calib::deviceCentre(d)),
      fx_(d.K(0, 0)),
      fy_(d.K(1, 1)),
      cx_(d.K(0, 2)),
      cy_(d.K(1, 2)),
      k1_(d.dist[0]),
      k2_(d.dist[1]),
      p1_(d.dist[2]),
      p2_(d.dist[3]),
      k3_(d.dist[4]),
      width_(d.width),
      height_(d.height) {
  // Largest r² to accept: twice the image corner's (generous, the face never lies that far off-axis),
  // reduced to where the radial factor r·(1 + k1 r² + k2 r⁴ + k3 r⁶) still grows with r, so that a
  // point far outside the field of view cannot fold back into the image.
  const double cornerX = std::max(cx_, width_ - cx_) / fx_, cornerY = std::max(cy_, height_ - cy_) / fy_;
  double limit = 2.0 * (cornerX * cornerX + cornerY * cornerY);
  constexpr int kSteps = 400;
  for (int i = 1; i <= kSteps; ++i) {
    const double r2 = limit * i / kSteps;
    // d/dr [r (1 + k1 r² + k2 r⁴ + k3 r⁶)] = 1 + 3 k1 r² + 5 k2 r⁴ + 7 k3 r⁶
    if (1 + r2 * (3 * k1_ + r2 * (5 * k2_ + r2 * 7 * k3_)) <= 0.05) {
      limit = limit * (i - 1) / kSteps;
      break;
    }
  }
  maxR2_ = limit;
}

ProjectedVertices projectVertices(const ViewCamera& camera, const MatX3d& V) {
  ProjectedVertices out;
  const auto n = static_cast<std::size_t>(V.rows());
  out.u.resize(n);
  out.v.resize(n);
  out.z.resize(n);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      double u = 0, v = 0, z = 0;
      const auto k = static_cast<std::size_t>(i);
      if (camera.project(V.row(i).transpose(), u, v, z)) {
        out.u[k] = static_cast<float>(u);
        out.v[k] = static_cast<float>(v);
        out.z[k] = static_cast<float>(z);
      } else {
        out.u[k] = out.v[k] = 0;
        out.z[k] = -1;
      }
    }
  });
  return out;
}

void rasterizeDepth(const ProjectedVertices& pv, const MatX3i& F, int width, int height, cv::Mat& depth,
                    cv::Mat* faceId) {
  depth.create(height, width, CV_32FC1);
  depth.setTo(std::numeric_limits<float>::infinity());
  if (faceId) {
    faceId->create(height, width, CV_32SC1);
    faceId->setTo(-1);
  }
  // Horizontal bands rasterised in parallel: each band walks every triangle but only fills its rows,
  // so no two threads write the same pixel.
  const int bands = std::clamp(2 * cv::getNumThreads(), 1, 16);
  const int kBandRows = (height + bands - 1) / bands;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int band = range.start; band < range.end; ++band) {
      const int rowBegin = band * kBandRows, rowEnd = std::min(height, rowBegin + kBandRows) - 1;
      for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const auto a = static_cast<std::size_t>(F(f, 0)), b = static_cast<std::size_t>(F(f, 1)),
                   c = static_cast<std::size_t>(F(f, 2));
        const float va = pv.v[a], vb = pv.v[b], vc = pv.v[c];
        const int y0 = std::max(rowBegin, static_cast<int>(std::ceil(std::min({va, vb, vc}))));
        const int y1 = std::min(rowEnd, static_cast<int>(std::floor(std::max({va, vb, vc}))));
        if (y0 > y1) continue;
        if (pv.z[a] <= 0 || pv.z[b] <= 0 || pv.z[c] <= 0) continue;
        const float ua = pv.u[a], ub = pv.u[b], uc = pv.u[c];
        const float area = (ub - ua) * (vc - va) - (vb - va) * (uc - ua);
        if (!(std::abs(area) > 1e-12f)) continue;
        const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({ua, ub, uc}))));
        const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({ua, ub, uc}))));
        if (x0 > x1) continue;
        const float inv = 1.0f / area;
        const float iza = 1.0f / pv.z[a], izb = 1.0f / pv.z[b], izc = 1.0f / pv.z[c];
        for (int y = y0; y <= y1; ++y) {
          auto* drow = depth.ptr<float>(y);
          int* frow = faceId ? faceId->ptr<int>(y) : nullptr;
          const float py = static_cast<float>(y);
          for (int x = x0; x <= x1; ++x) {
            const float px = static_cast<float>(x);
            // Barycentrics of the pixel centre (signed areas divided by the triangle's, any winding).
            const float wb = ((px - ua) * (vc - va) - (py - va) * (uc - ua)) * inv;
            const float wc = ((ub - ua) * (py - va) - (vb - va) * (px - ua)) * inv;
            const float wa = 1.0f - wb - wc;
            constexpr float kEps = -1e-5f;
            if (wa < kEps || wb < kEps || wc < kEps) continue;
            const float z = 1.0f / (wa * iza + wb * izb + wc * izc);
            if (z < drow[x]) {
              drow[x] = z;
              if (frow) frow[x] = static_cast<int>(f);
            }
          }
        }
      }
    }
  });
}

}  // namespace facebooth::texture::detail
