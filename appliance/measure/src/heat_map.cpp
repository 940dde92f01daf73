// The displacement heat map (heat_map.hpp): signed normal displacement, the RdBu diverging scale, the colour bar.
#include "facebooth/measure/heat_map.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace facebooth::measure {

namespace {

// ColorBrewer RdBu, 11 classes, from the darkest blue (index 0, -range) to the darkest red (index 10, +range).
constexpr std::uint8_t kStops[11][3] = {
    {0x05, 0x30, 0x61}, {0x21, 0x66, 0xac}, {0x43, 0x93, 0xc3}, {0x92, 0xc5, 0xde}, {0xd1, 0xe5, 0xf0},
    {0xf7, 0xf7, 0xf7}, {0xfd, 0xdb, 0xc7}, {0xf4, 0xa5, 0x82}, {0xd6, 0x60, 0x4d}, {0xb2, 0x18, 0x2b},
    {0x67, 0x00, 0x1f}};

void checkRange(double rangeMm, const char* who) {
  if (!(rangeMm > 0) || !std::isfinite(rangeMm))
    throw InvalidInputError(std::string(who) + ": the colour range must be a positive number of mm, got " +
                            std::to_string(rangeMm));
}

std::string tickLabel(double v) {
  if (v == 0) return "0";
  char buf[32];
  const double a = std::abs(v);
  std::snprintf(buf, sizeof buf, a < 1 ? "%+.2f" : (a < 10 ? "%+.1f" : "%+.0f"), v);
  return buf;
}

}  // namespace

Eigen::VectorXd normalDisplacement(const Mesh& original, const MatX3d& editedV) {
  if (editedV.rows() != original.V.rows())
    throw InvalidInputError("normalDisplacement: the edited mesh has " + std::to_string(editedV.rows()) +
                            " vertices, the original " + std::to_string(original.V.rows()));
  if (!editedV.allFinite()) throw InvalidInputError("normalDisplacement: the edited vertices are not all finite");
  const MatX3d n0 = vertexNormals(original);
  Eigen::VectorXd d(original.V.rows());
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const Eigen::RowVector3d dv = editedV.row(i) - original.V.row(i);
    d[i] = (dv.x() == 0 && dv.y() == 0 && dv.z() == 0) ? 0.0 : dv.dot(n0.row(i));
  }
  return d;
}

std::array<std::uint8_t, 3> divergingColour(double dMm, double rangeMm) {
  checkRange(rangeMm, "divergingColour");
  const double t = std::clamp(std::isfinite(dMm) ? dMm / rangeMm : 0.0, -1.0, 1.0);  // -1..1
  const double x = (t + 1.0) * 5.0;                                                  // 0..10
  const int i = std::min(9, static_cast<int>(std::floor(x)));
  const double f = x - i;
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(std::lround((1 - f) * kStops[i][k] + f * kStops[i + 1][k]));
  return c;
}

double niceRange(const Eigen::VectorXd& d) {
  double m = 0;
  for (Eigen::Index i = 0; i < d.size(); ++i)
    if (std::isfinite(d[i])) m = std::max(m, std::abs(d[i]));
  if (m <= 0.1) return 0.1;
  const double p = std::pow(10.0, std::floor(std::log10(m)));
  for (double s : {1.0, 2.0, 5.0, 10.0})
    if (m <= s * p * (1 + 1e-12)) return s * p;
  return 10 * p;
}

MatX3u8 heatMapColours(const Eigen::VectorXd& d, double rangeMm) {
  const double range = rangeMm > 0 ? rangeMm : niceRange(d);
  checkRange(range, "heatMapColours");
  MatX3u8 C(d.size(), 3);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const auto c = divergingColour(d[i], range);
    C(i, 0) = c[0];
    C(i, 1) = c[1];
    C(i, 2) = c[2];
  }
  return C;
}

cv::Mat colourBar(double rangeMm, const ColourBarOptions& o) {
  checkRange(rangeMm, "colourBar");
  if (o.widthPx < 200 || o.heightPx < 60)
    throw InvalidInputError("colourBar: the image must be at least 200 x 60 px, got " + std::to_string(o.widthPx) +
                            " x " + std::to_string(o.heightPx));
  if (o.ticks < 3 || o.ticks % 2 == 0)
    throw InvalidInputError("colourBar: the tick count must be odd and >= 3 (so that 0 is a tick), got " +
                            std::to_string(o.ticks));
  cv::Mat img(o.heightPx, o.widthPx, CV_8UC3, cv::Scalar(255, 255, 255));
  const int margin = std::max(20, o.widthPx / 14);
  const int x0 = margin, x1 = o.widthPx - margin;
  const int barTop = o.caption && *o.caption ? 28 : 8;
  const int barBottom = barTop + std::max(12, (o.heightPx - barTop) / 3);
  for (int x = x0; x <= x1; ++x) {
    const double v = (2.0 * (x - x0) / (x1 - x0) - 1.0) * rangeMm;
    const auto c = divergingColour(v, rangeMm);
    cv::line(img, {x, barTop}, {x, barBottom}, cv::Scalar(c[0], c[1], c[2]));  // RGB order, like Mesh::texture
  }
  const cv::Scalar ink(20, 20, 20);
  cv::rectangle(img, {x0, barTop}, {x1, barBottom}, ink, 1);
  const double scale = 0.45;
  for (int k = 0; k < o.ticks; ++k) {
    const double v = (2.0 * k / (o.ticks - 1) - 1.0) * rangeMm;
    const int x = x0 + static_cast<int>(std::lround(static_cast<double>(k) * (x1 - x0) / (o.ticks - 1)));
    cv::line(img, {x, barBottom}, {x, barBottom + 6}, ink, 1);
    const std::string label = tickLabel(v);
    int base = 0;
    const cv::Size sz = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    cv::putText(img, label, {x - sz.width / 2, barBottom + 8 + sz.height}, cv::FONT_HERSHEY_SIMPLEX, scale, ink, 1,
                cv::LINE_AA);
  }
  if (o.caption && *o.caption)
    cv::putText(img, o.caption, {x0, 20}, cv::FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv::LINE_AA);
  return img;
}

}  // namespace facebooth::measure
