// texture_test: buildTextureAtlas on analytic scenes whose camera images are ray cast in the test from a
// procedural colour, so that the expected colour of every surface point is known exactly.
#include "facebooth/core/error.hpp"
#include "facebooth/texture/texture_atlas.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <optional>
#include <random>

namespace {

using namespace facebooth;
using texture::AtlasParams;
using texture::AtlasReport;
using texture::TextureView;

constexpr int kWidth = 400, kHeight = 300;
const Eigen::Vector3d kTarget(0, 0, 520);

// A camera at `position` (rig frame, mm) looking at kTarget, OpenCV axes (y down), mild distortion.
calib::DeviceModel lookAtCamera(const std::string& name, const Eigen::Vector3d& position) {
  calib::DeviceModel d;
  d.name = name;
  d.width = kWidth;
  d.height = kHeight;
  d.K << 700, 0, 199.5, 0, 700, 149.5, 0, 0, 1;
  d.dist = {-0.08, 0.05, 0.0002, -0.0001, 0.0};
  const Eigen::Vector3d z = (kTarget - position).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  d.R.row(0) = x.transpose();
  d.R.row(1) = y.transpose();
  d.R.row(2) = z.transpose();
  d.t = -d.R * position;
  return d;
}

// The booth-like trio: centre at the rig origin, left and right 250 mm aside, turned toward the seat.
std::vector<calib::DeviceModel> trio() {
  auto centre = lookAtCamera("centre", Eigen::Vector3d::Zero());
  centre.R.setIdentity();
  centre.t.setZero();
  return {lookAtCamera("left", {-250, 0, 60}), centre, lookAtCamera("right", {250, 0, 60})};
}

using Colour = Eigen::Vector3d;  // sRGB 0..255
using ColourFn = std::function<Colour(const Eigen::Vector3d&)>;
// A scene answers a ray with the nearest hit's colour (nullopt = background).
using SceneFn = std::function<std::optional<Colour>(const calib::Ray&)>;

Colour smoothColour(const Eigen::Vector3d& p) {
  return {128 + 90 * std::sin(0.15 * p.x() + 0.3), 128 + 90 * std::sin(0.12 * p.y() + 1.0),
          128 + 90 * std::cos(0.1 * (p.z() - 500) + 0.05 * p.x())};
}

double srgbToLinear(double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); }
double linearToSrgb(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }

// The image the camera takes of the scene: one ray per pixel centre (through the lens distortion),
// exposure `gain` in linear light.
cv::Mat renderView(const calib::DeviceModel& cam, const SceneFn& scene, double gain = 1.0) {
  cv::Mat image(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0));
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const auto c = scene(calib::pixelRay(cam, Eigen::Vector2d(x, y)));
      if (!c) continue;
      auto& px = image.at<cv::Vec3b>(y, x);
      for (int ch = 0; ch < 3; ++ch)
        px[ch] = cv::saturate_cast<uchar>(255 * linearToSrgb(std::min(1.0, gain * srgbToLinear((*c)[ch] / 255))));
    }
  return image;
}

// Icosphere (CCW seen from outside).
Mesh icosphere(const Eigen::Vector3d& centre, double radius, int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> V = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> F = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& v : V) v.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      V.push_back((V[static_cast<std::size_t>(a)] + V[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(V.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : F) {
      const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({ab, f[1], bc});
      next.push_back({ca, bc, f[2]});
      next.push_back({ab, bc, ca});
    }
    F.swap(next);
  }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i)
    m.V.row(static_cast<Eigen::Index>(i)) = (centre + radius * V[i]).transpose();
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = F[i].transpose();
  return m;
}

std::optional<double> hitSphere(const calib::Ray& r, const Eigen::Vector3d& c, double radius) {
  const Eigen::Vector3d oc = r.origin - c;
  const double b = oc.dot(r.direction), disc = b * b - (oc.squaredNorm() - radius * radius);
  if (disc < 0) return std::nullopt;
  const double s = -b - std::sqrt(disc);
  if (s <= 0) return std::nullopt;
  return s;
}

// A rectangle z = zPlane, x ∈ [x0,x1], y ∈ [y0,y1], facing −z (the cameras), as an n×n grid.
Mesh plate(double zPlane, double x0, double x1, double y0, double y1, int n) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.V.row(j * (n + 1) + i) << x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, zPlane;
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      // (b−a)×(c−a) = x̂ × ŷ = +z; reversed so that the normal points to −z, toward the cameras.
      m.F.row(f++) << a, c, b;
      m.F.row(f++) << b, c, d;
    }
  return m;
}

Mesh concat(const Mesh& a, const Mesh& b) {
  Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

Eigen::Vector3d atlasColour(const Mesh& m, Eigen::Index f, double b1, double b2) {
  const Eigen::Vector2d uv = (1 - b1 - b2) * m.TC.row(m.FTC(f, 0)).transpose() +
                             b1 * m.TC.row(m.FTC(f, 1)).transpose() + b2 * m.TC.row(m.FTC(f, 2)).transpose();
  const double x = uv.x() * m.texture.cols - 0.5, y = (1 - uv.y()) * m.texture.rows - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int dy = 0; dy <= 1; ++dy)
    for (int dx = 0; dx <= 1; ++dx) {
      const auto& p = m.texture.at<cv::Vec3b>(std::clamp(y0 + dy, 0, m.texture.rows - 1),
                                              std::clamp(x0 + dx, 0, m.texture.cols - 1));
      c += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * Eigen::Vector3d(p[0], p[1], p[2]);
    }
  return c;
}

Eigen::Vector3d faceNormal(const Mesh& m, Eigen::Index f) {
  const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  return (b - a).cross(c - a).normalized();
}

class SphereScene : public ::testing::Test {
 protected:
  static constexpr double kRadius = 60;
  const Eigen::Vector3d centre_{0, 0, 540};
  Mesh mesh_ = icosphere(centre_, kRadius, 4);
  std::vector<calib::DeviceModel> cams_ = trio();
  SceneFn scene_ = [this](const calib::Ray& r) -> std::optional<Colour> {
    if (auto s = hitSphere(r, centre_, kRadius)) return smoothColour(r.origin + *s * r.direction);
    return std::nullopt;
  };
  std::vector<TextureView> views(double rightGain = 1.0) const {
    std::vector<TextureView> v;
    for (const auto& c : cams_) v.push_back({c.name, c, renderView(c, scene_, c.name == "right" ? rightGain : 1.0)});
    return v;
  }
  static AtlasParams smallAtlas() {
    AtlasParams p;
    p.atlasSize = 1024;
    return p;
  }
  // Mean |atlas − procedure| (8-bit levels, averaged over RGB) at random points whose normal is within
  // 50° of the direction to camera `toward`.
  double meanError(const Mesh& m, const Eigen::Vector3d& toward, int samples = 2000) const {
    std::mt19937 rng(3);
    std::uniform_int_distribution<Eigen::Index> face(0, m.F.rows() - 1);
    std::uniform_real_distribution<double> unit(0, 1);
    double sum = 0;
    int n = 0;
    while (n < samples) {
      const Eigen::Index f = face(rng);
      double b1 = unit(rng), b2 = unit(rng);
      if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
      const Eigen::Vector3d p = (1 - b1 - b2) * m.V.row(m.F(f, 0)) + b1 * m.V.row(m.F(f, 1)) + b2 * m.V.row(m.F(f, 2));
      if (faceNormal(m, f).dot((toward - p).normalized()) < std::cos(50 * M_PI / 180)) continue;
      sum += (atlasColour(m, f, b1, b2) - smoothColour(p)).cwiseAbs().mean();
      ++n;
    }
    return sum / n;
  }
};

TEST_F(SphereScene, AtlasColourMatchesTheProcedureAtRandomSurfacePoints) {
  Mesh m = mesh_;
  AtlasReport rep;
  buildTextureAtlas(m, views(), smallAtlas(), &rep);
  ASSERT_TRUE(m.hasUV());
  ASSERT_EQ(m.texture.type(), CV_8UC3);
  EXPECT_EQ(m.texture.rows, 1024);
  EXPECT_EQ(m.textureName, "texture.png");
  for (const auto& c : cams_) {
    const double e = meanError(m, calib::deviceCentre(c));
    EXPECT_LT(e, 2.0) << "seen head-on by " << c.name;
  }
  // Per-vertex colour: the same blend at the vertices.
  ASSERT_TRUE(m.hasColors());
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d p = m.V.row(i);
    if ((p - centre_).normalized().dot(-p.normalized()) < std::cos(50 * M_PI / 180)) continue;
    sum += (m.C.row(i).cast<double>().transpose() - smoothColour(p)).cwiseAbs().mean();
    ++n;
  }
  ASSERT_GT(n, 100);
  EXPECT_LT(sum / n, 2.0);
  // The back half of the sphere is seen by no camera.
  EXPECT_GT(rep.untexturedFraction, 0.3);
  EXPECT_LT(rep.untexturedFraction, 0.6);
  ASSERT_EQ(rep.viewShare.size(), 3u);
  EXPECT_NEAR(std::accumulate(rep.viewShare.begin(), rep.viewShare.end(), 0.0) + rep.untexturedFraction, 1.0, 1e-9);
  for (double share : rep.viewShare) EXPECT_GT(share, 0.03);  // each camera is best somewhere
  EXPECT_GT(rep.texelMm, 0);
  EXPECT_GT(rep.charts, 3);
}

TEST_F(SphereScene, UvsLieInTheAtlasAndChartsDoNotOverlap) {
  Mesh m = mesh_;
  buildTextureAtlas(m, views(), smallAtlas());
  ASSERT_EQ(m.FTC.rows(), m.F.rows());
  EXPECT_GE(m.TC.minCoeff(), 0.0);
  EXPECT_LE(m.TC.maxCoeff(), 1.0);
  EXPECT_GE(m.FTC.minCoeff(), 0);
  EXPECT_LT(m.FTC.maxCoeff(), m.TC.rows());
  // Charts = faces connected through shared TC corners.
  std::vector<int> parent(static_cast<std::size_t>(m.TC.rows()));
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int j = 1; j < 3; ++j) parent[find(m.FTC(f, j))] = find(m.FTC(f, 0));
  // Each texel centre inside a UV triangle is claimed by one chart only.
  const int S = m.texture.cols;
  cv::Mat owner(S, S, CV_32SC1, cv::Scalar(-1));
  int texels = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int chart = find(m.FTC(f, 0));
    Eigen::Vector2d p[3];
    for (int j = 0; j < 3; ++j) p[j] = {m.TC(m.FTC(f, j), 0) * S, (1 - m.TC(m.FTC(f, j), 1)) * S};
    const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (std::abs(area) < 1e-12) continue;
    for (int y = static_cast<int>(std::min({p[0].y(), p[1].y(), p[2].y()}));
         y <= static_cast<int>(std::max({p[0].y(), p[1].y(), p[2].y()})) && y < S; ++y)
      for (int x = static_cast<int>(std::min({p[0].x(), p[1].x(), p[2].x()}));
           x <= static_cast<int>(std::max({p[0].x(), p[1].x(), p[2].x()})) && x < S; ++x) {
        const Eigen::Vector2d c(x + 0.5, y + 0.5);
        const double b1 = ((c - p[0]).x() * (p[2] - p[0]).y() - (c - p[0]).y() * (p[2] - p[0]).x()) / area;
        const double b2 = ((p[1] - p[0]).x() * (c - p[0]).y() - (p[1] - p[0]).y() * (c - p[0]).x()) / area;
        if (b1 < 0 || b2 < 0 || b1 + b2 > 1) continue;
        int& o = owner.at<int>(y, x);
        ASSERT_TRUE(o < 0 || o == chart) << "texel " << x << "," << y << " in two charts";
        o = chart;
        ++texels;
      }
  }
  EXPECT_GT(texels, 10000);
}

TEST_F(SphereScene, ChartBordersCarryNoSeam) {
  Mesh m = mesh_;
  buildTextureAtlas(m, views(), smallAtlas());
  // An edge on a chart border: the colour at its midpoint looked up through either face's UVs.
  std::map<std::pair<int, int>, std::pair<Eigen::Index, int>> first;
  double sum = 0;
  int n = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int j = 0; j < 3; ++j) {
      const auto key = std::minmax(m.F(f, j), m.F(f, (j + 1) % 3));
      auto it = first.find(key);
      if (it == first.end()) {
        first[key] = {f, j};
        continue;
      }
      const auto [g, jg] = it->second;
      if (m.FTC(f, j) == m.FTC(g, (jg + 1) % 3) && m.FTC(f, (j + 1) % 3) == m.FTC(g, jg)) continue;  // same chart
      // Midpoint of the edge: barycentrics (0.5 at corners j and j+1) in each face.
      auto mid = [&](Eigen::Index face, int corner) {
        double b[3] = {0, 0, 0};
        b[corner] = b[(corner + 1) % 3] = 0.5;
        return atlasColour(m, face, b[1], b[2]);
      };
      sum += (mid(f, j) - mid(g, jg)).cwiseAbs().mean();
      ++n;
    }
  ASSERT_GT(n, 50);
  EXPECT_LT(sum / n, 2.0) << n << " border edges";
}

TEST_F(SphereScene, ExposureDifferenceBetweenViewsIsEqualised) {
  const Eigen::Vector3d rightCentre = calib::deviceCentre(cams_[2]);
  Mesh m = mesh_;
  AtlasReport rep;
  buildTextureAtlas(m, views(0.75), smallAtlas(), &rep);  // the right camera exposed 25 % short
  ASSERT_EQ(rep.viewGain.size(), 3u);
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_NEAR(rep.viewGain[2][static_cast<std::size_t>(ch)], 1 / 0.75, 0.04) << "channel " << ch;
    EXPECT_NEAR(rep.viewGain[0][static_cast<std::size_t>(ch)], 1.0, 0.02) << "channel " << ch;
  }
  EXPECT_LT(meanError(m, rightCentre), 2.5);
  // Without the equalisation the same points are visibly darker: the test can see the difference.
  Mesh raw = mesh_;
  AtlasParams p = smallAtlas();
  p.equalizeExposure = false;
  buildTextureAtlas(raw, views(0.75), p);
  EXPECT_GT(meanError(raw, rightCentre), 6.0);
}

TEST(TextureAtlas, OccludedSurfaceTakesItsColourFromTheViewThatSeesIt) {
  // A red bar in front of a green wall: each camera sees a different part of the wall behind the bar.
  const Mesh wall = plate(600, -120, 120, -90, 90, 48);
  const Mesh bar = plate(470, -12, 12, -90, 90, 6);
  Mesh m = concat(wall, bar);
  const auto wallColour = [](const Eigen::Vector3d& p) { return Colour(40 + 0.1 * p.x(), 190 + 0.1 * p.y(), 60); };
  const Colour red(220, 30, 30);
  const SceneFn scene = [&](const calib::Ray& r) -> std::optional<Colour> {
    const double sBar = (470 - r.origin.z()) / r.direction.z();
    const Eigen::Vector3d q = r.origin + sBar * r.direction;
    if (std::abs(q.x()) <= 12 && std::abs(q.y()) <= 90) return red;
    const double sWall = (600 - r.origin.z()) / r.direction.z();
    const Eigen::Vector3d w = r.origin + sWall * r.direction;
    if (std::abs(w.x()) <= 120 && std::abs(w.y()) <= 90) return wallColour(w);
    return std::nullopt;
  };
  const auto cams = trio();
  std::vector<TextureView> views;
  for (const auto& c : cams) views.push_back({c.name, c, renderView(c, scene)});
  AtlasParams p;
  p.atlasSize = 1024;
  buildTextureAtlas(m, views, p);

  // Wall points hidden from the centre camera (behind the bar) but seen by a side camera.
  const Eigen::Index wallFaces = wall.F.rows();
  std::mt19937 rng(5);
  std::uniform_int_distribution<Eigen::Index> face(0, wallFaces - 1);
  std::uniform_real_distribution<double> unit(0, 1);
  int checked = 0;
  double worst = 0;
  for (int i = 0; i < 200000 && checked < 300; ++i) {
    const Eigen::Index f = face(rng);
    double b1 = unit(rng), b2 = unit(rng);
    if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
    const Eigen::Vector3d q = (1 - b1 - b2) * m.V.row(m.F(f, 0)) + b1 * m.V.row(m.F(f, 1)) + b2 * m.V.row(m.F(f, 2));
    const Eigen::Vector3d onBarFromCentre = q * (470.0 / 600.0);
    if (std::abs(onBarFromCentre.x()) > 10 || std::abs(q.y()) > 80) continue;  // centre sees the wall here
    // Seen by a side camera well away from the bar's shadow in that view.
    bool sideSees = false;
    for (int k : {0, 2}) {
      const Eigen::Vector3d c = calib::deviceCentre(cams[static_cast<std::size_t>(k)]);
      const Eigen::Vector3d at = c + (q - c) * ((470 - c.z()) / (q.z() - c.z()));
      if (std::abs(at.x()) > 20) sideSees = true;
    }
    if (!sideSees) continue;
    const Eigen::Vector3d got = atlasColour(m, f, b1, b2);
    worst = std::max(worst, (got - wallColour(q)).cwiseAbs().maxCoeff());
    ++checked;
  }
  ASSERT_GT(checked, 100);
  EXPECT_LT(worst, 8.0) << "a wall point behind the bar took the bar's red from the centre camera";
}

TEST_F(SphereScene, MonoImagesGiveGreyTexture) {
  std::vector<TextureView> v = views();
  for (auto& view : v) {
    cv::Mat grey(view.image.rows, view.image.cols, CV_8UC1);
    for (int y = 0; y < grey.rows; ++y)
      for (int x = 0; x < grey.cols; ++x) grey.at<uchar>(y, x) = view.image.at<cv::Vec3b>(y, x)[1];
    view.image = grey;
  }
  Mesh m = mesh_;
  buildTextureAtlas(m, v, smallAtlas());
  ASSERT_EQ(m.texture.type(), CV_8UC3);
  // Seen vertices: R = G = B = the green channel of the procedure.
  int n = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d p = m.V.row(i);
    if ((p - centre_).normalized().dot(-p.normalized()) < std::cos(40 * M_PI / 180)) continue;
    EXPECT_EQ(m.C(i, 0), m.C(i, 2));
    EXPECT_NEAR(m.C(i, 1), smoothColour(p).y(), 4.0);
    ++n;
  }
  EXPECT_GT(n, 100);
}

TEST_F(SphereScene, BadInputIsRejected) {
  const auto v = views();
  Mesh m = mesh_;
  EXPECT_THROW(buildTextureAtlas(m, std::span<const TextureView>{}, smallAtlas()), InvalidInputError);
  Mesh empty;
  EXPECT_THROW(buildTextureAtlas(empty, v, smallAtlas()), InvalidInputError);
  Mesh noFaces;
  noFaces.V = mesh_.V;
  EXPECT_THROW(buildTextureAtlas(noFaces, v, smallAtlas()), InvalidInputError);
  Mesh badIndex = mesh_;
  badIndex.F(0, 0) = static_cast<int>(badIndex.V.rows());
  EXPECT_THROW(buildTextureAtlas(badIndex, v, smallAtlas()), InvalidInputError);

  auto wrongSize = v;
  wrongSize[1].image = cv::Mat(kHeight / 2, kWidth / 2, CV_8UC3, cv::Scalar::all(100));
  EXPECT_THROW(buildTextureAtlas(m, wrongSize, smallAtlas()), InvalidInputError);
  auto wrongType = v;
  wrongType[0].image = cv::Mat(kHeight, kWidth, CV_32FC3, cv::Scalar::all(0.5));
  EXPECT_THROW(buildTextureAtlas(m, wrongType, smallAtlas()), InvalidInputError);
  auto noImage = v;
  noImage[2].image = cv::Mat();
  EXPECT_THROW(buildTextureAtlas(m, noImage, smallAtlas()), InvalidInputError);
  auto badCamera = v;
  badCamera[0].camera.K(0, 0) = -5;
  EXPECT_THROW(buildTextureAtlas(m, badCamera, smallAtlas()), InvalidInputError);

  AtlasParams p = smallAtlas();
  p.atlasSize = 8;
  EXPECT_THROW(buildTextureAtlas(m, v, p), InvalidInputError);
  p = smallAtlas();
  p.maxViewAngleDeg = 120;
  EXPECT_THROW(buildTextureAtlas(m, v, p), InvalidInputError);
  p = smallAtlas();
  p.texelMm = -1;
  EXPECT_THROW(buildTextureAtlas(m, v, p), InvalidInputError);
  // The input mesh is untouched by a rejected call.
  EXPECT_FALSE(m.hasUV());
  EXPECT_TRUE(m.texture.empty());
}

TEST_F(SphereScene, FacesSmallerThanATexelAreColoured) {
  // 4 mm faces, 3 mm texels: many faces hold no texel centre; every face's centroid must still read a
  // coloured texel (the procedure is never darker than 38 in any channel; unfilled texels are black).
  Mesh m = mesh_;
  AtlasParams p = smallAtlas();
  p.texelMm = 3.0;
  buildTextureAtlas(m, views(), p);
  int dark = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    if (atlasColour(m, f, 1.0 / 3, 1.0 / 3).maxCoeff() < 20) ++dark;
  EXPECT_EQ(dark, 0) << "of " << m.F.rows() << " faces";
}

TEST_F(SphereScene, MeshNoCameraSeesIsFilledGrey) {
  Mesh m = icosphere({0, 0, -400}, 50, 2);  // behind every camera
  AtlasReport rep;
  buildTextureAtlas(m, views(), smallAtlas(), &rep);
  EXPECT_DOUBLE_EQ(rep.untexturedFraction, 1.0);
  ASSERT_TRUE(m.hasColors());
  EXPECT_EQ(m.C.minCoeff(), m.C.maxCoeff());  // one uniform fill colour
  EXPECT_GE(m.TC.minCoeff(), 0.0);
  EXPECT_LE(m.TC.maxCoeff(), 1.0);
}

TEST_F(SphereScene, ExplicitTexelSizeIsHonouredOrCoarsenedToFit) {
  Mesh m = mesh_;
  AtlasParams p = smallAtlas();
  p.texelMm = 1.5;
  AtlasReport rep;
  buildTextureAtlas(m, views(), p, &rep);
  EXPECT_DOUBLE_EQ(rep.texelMm, 1.5);
  p.atlasSize = 160;  // far too small for a 1.5 mm texel on this sphere
  p.texelMm = 0.5;
  buildTextureAtlas(m, views(), p, &rep);
  EXPECT_GT(rep.texelMm, 0.5);
  EXPECT_GE(m.TC.minCoeff(), 0.0);
  EXPECT_LE(m.TC.maxCoeff(), 1.0);
}

}  // namespace
