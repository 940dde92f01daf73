// The off-screen renderer on analytic scenes: where a sphere lands in the picture, its depth, colours, textures,
// the overlay's occlusion test, and bad input.
#include "facebooth/render/overlay.hpp"
#include "facebooth/render/render.hpp"

#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace facebooth;
using namespace facebooth::render;

namespace {

// A UV sphere of radius r at centre c, CCW from outside, with (u, v) = (longitude, latitude) UVs.
Mesh sphere(double r, const Eigen::Vector3d& c, int slices = 96, int stacks = 48) {
  Mesh m;
  m.V.resize((slices + 1) * (stacks + 1), 3);
  m.TC.resize(m.V.rows(), 2);
  for (int i = 0; i <= stacks; ++i)
    for (int j = 0; j <= slices; ++j) {
      const double th = M_PI * i / stacks, ph = 2 * M_PI * j / slices;
      const int k = i * (slices + 1) + j;
      m.V.row(k) = (c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)))
                       .transpose();
      m.TC.row(k) << double(j) / slices, 1.0 - double(i) / stacks;
    }
  std::vector<Eigen::Vector3i> f;
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const int a = i * (slices + 1) + j, b = a + slices + 1;
      f.emplace_back(a, a + 1, b);
      f.emplace_back(a + 1, b + 1, b);
    }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  m.FTC = m.F;
  return m;
}

calib::DeviceModel frontCamera() {
  return lookAt({0, 0, 0}, {0, 0, 500}, {0, -1, 0}, 320, 240, 30.0);  // the rig frame's own axes
}

}  // namespace

TEST(LookAt, BuildsOpenCvAxesAndAFieldOfView) {
  const calib::DeviceModel cam = frontCamera();
  EXPECT_LE((cam.R - Eigen::Matrix3d::Identity()).norm(), 1e-12);  // looking down +z with y down = identity
  EXPECT_LE(cam.t.norm(), 1e-12);
  EXPECT_NEAR(std::atan(0.5 * 240 / cam.K(1, 1)) * 2 * 180 / M_PI, 30.0, 1e-9);
  // From the side: a camera at +x looking back at the origin, y up.
  const calib::DeviceModel side = lookAt({100, 0, 0}, {0, 0, 0}, {0, 1, 0}, 100, 100, 60);
  EXPECT_LE((side.R * Eigen::Vector3d(0, 0, 0) + side.t - Eigen::Vector3d(0, 0, 100)).norm(), 1e-9);
  EXPECT_NEAR((side.R * Eigen::Vector3d(0, 1, 0)).y(), -1.0, 1e-12);  // world up = picture up (OpenCV y down)
  EXPECT_NEAR(side.R.determinant(), 1.0, 1e-12);
  EXPECT_THROW(lookAt({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, 10, 10, 30), InvalidInputError);
  EXPECT_THROW(lookAt({0, 0, 0}, {0, 1, 0}, {0, 1, 0}, 10, 10, 30), InvalidInputError);
  EXPECT_THROW(lookAt({0, 0, 0}, {0, 0, 1}, {0, 1, 0}, 0, 10, 30), InvalidInputError);
  EXPECT_THROW(lookAt({0, 0, 0}, {0, 0, 1}, {0, 1, 0}, 10, 10, 180), InvalidInputError);
}

TEST(RenderMesh, SphereLandsWhereItProjectsWithItsDepth) {
  const Eigen::Vector3d c(20, -10, 500);
  const double r = 60;
  const calib::DeviceModel cam = frontCamera();
  const Rendering out = renderMesh(sphere(r, c), cam, {.shading = Shading::Clay, .background = {0, 0, 0}});
  ASSERT_EQ(out.image.type(), CV_8UC3);
  ASSERT_EQ(out.image.size(), cv::Size(320, 240));
  // The silhouette's centroid is the sphere centre's projection (the offset (20, -10) checks both image axes; the
  // perspective shift of a sphere's outline centroid is below 0.5 px at this size).
  cv::Mat grey, mask;
  cv::cvtColor(out.image, grey, cv::COLOR_RGB2GRAY);
  mask = grey > 0;
  const cv::Moments mo = cv::moments(mask, true);
  const double u = cam.K(0, 0) * c.x() / c.z() + cam.K(0, 2), v = cam.K(1, 1) * c.y() / c.z() + cam.K(1, 2);
  EXPECT_NEAR(mo.m10 / mo.m00, u, 0.6);
  EXPECT_NEAR(mo.m01 / mo.m00, v, 0.6);
  // Its area: the projected disc of the sphere's outline, radius f·r/sqrt(d² - r²) (tessellation makes it smaller).
  const double rho = cam.K(0, 0) * r / std::sqrt(c.squaredNorm() - r * r);
  EXPECT_NEAR(mo.m00 / (M_PI * rho * rho), 1.0, 0.02);
  // Depth at the centre pixel: the front of the sphere, z ≈ c.z - r (the ray through the centre's projection).
  const float d = out.depth.at<float>(static_cast<int>(std::lround(v)), static_cast<int>(std::lround(u)));
  const double exact = c.norm() - r;  // along the ray through the centre; z of that point:
  EXPECT_NEAR(d, exact * c.z() / c.norm(), 0.3);
  EXPECT_TRUE(std::isnan(out.depth.at<float>(0, 0)));  // background
  // Lit from the camera: brightest at the centre, darker toward the outline.
  EXPECT_GT(grey.at<uchar>(static_cast<int>(v), static_cast<int>(u)),
            grey.at<uchar>(static_cast<int>(v), static_cast<int>(u + 0.9 * rho)));
}

TEST(RenderMesh, VertexColoursAndTexturesShowThrough) {
  Mesh m = sphere(60, {0, 0, 500});
  const calib::DeviceModel cam = frontCamera();
  // Colours: the left half (x < 0) red, the right half blue.
  MatX3u8 colours(m.V.rows(), 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    if (m.V(i, 0) < 0) colours.row(i) << 255, 0, 0;
    else colours.row(i) << 0, 0, 255;
  }
  const Rendering out = renderMesh(m, cam, {.vertexColours = colours, .ambient = 1.0, .diffuse = 0.0});
  const cv::Vec3b left = out.image.at<cv::Vec3b>(120, 140), right = out.image.at<cv::Vec3b>(120, 180);
  EXPECT_GT(left[0], 200);
  EXPECT_LT(left[2], 40);
  EXPECT_GT(right[2], 200);
  EXPECT_LT(right[0], 40);
  // Texture: the image's upper half (v > 0.5) green, its lower half (v < 0.5) magenta.
  m.texture = cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 255, 0));
  m.texture.rowRange(32, 64).setTo(cv::Scalar(255, 0, 255));
  const Rendering tex = renderMesh(m, cam, {.shading = Shading::Texture, .ambient = 1.0, .diffuse = 0.0});
  // The sphere's v = 1 - i/stacks is 1 at y = +r, which is the BOTTOM of the picture (the rig's y points down):
  // the picture's lower half shows the green v > 0.5, its upper half the magenta.
  const cv::Vec3b top = tex.image.at<cv::Vec3b>(100, 160), bottom = tex.image.at<cv::Vec3b>(140, 160);
  EXPECT_GT(top[0], 200);
  EXPECT_LT(top[1], 40);
  EXPECT_GT(bottom[1], 200);
  EXPECT_LT(bottom[0], 40);
}

TEST(Overlay, MarkersBehindTheSurfaceAreDrawnHollow) {
  const Mesh m = sphere(60, {0, 0, 500});
  const calib::DeviceModel cam = frontCamera();
  Rendering out = renderMesh(m, cam, {.shading = Shading::Clay});
  const cv::Mat before = out.image.clone();
  const std::vector<Marker> markers = {{{0, 0, 440}, "front", {1, 0, 0}},  // on the front of the sphere
                                       {{0, 0, 560}, "back", {0, 0, 1}},   // on the back: hidden
                                       {{0, 0, -10}, "behind camera", {0, 1, 0}}};
  EXPECT_EQ(drawMarkers(out, cam, markers), 2);
  const cv::Point centre(160, 120);
  // The front marker is filled red at its pixel (it is drawn after the back one, so it is on top).
  const cv::Vec3b at = out.image.at<cv::Vec3b>(centre);
  EXPECT_GT(at[0], 200);
  EXPECT_LT(at[2], 60);
  // Alone, the hidden back marker leaves its centre pixel untouched (hollow).
  Rendering alone = renderMesh(m, cam, {.shading = Shading::Clay});
  EXPECT_EQ(drawMarkers(alone, cam, {markers[1]}, 4, 0.4), 1);
  EXPECT_EQ(alone.image.at<cv::Vec3b>(centre), before.at<cv::Vec3b>(centre));
  drawAxes(alone, cam, {0, 0, 440}, Eigen::Matrix3d::Identity(), 30);
  EXPECT_NE(alone.image.at<cv::Vec3b>(120, 175), before.at<cv::Vec3b>(120, 175));  // the x axis, to the right
}

TEST(RenderMesh, RefusesWhatItCannotDraw) {
  const Mesh m = sphere(60, {0, 0, 500});
  calib::DeviceModel cam = frontCamera();
  Mesh plain = m;
  plain.TC.resize(0, 2);
  plain.FTC.resize(0, 3);
  EXPECT_THROW(renderMesh(plain, cam, {.shading = Shading::Texture}), InvalidInputError);
  EXPECT_THROW(renderMesh(plain, cam, {.shading = Shading::VertexColour}), InvalidInputError);
  EXPECT_THROW(renderMesh(m, cam, {.vertexColours = MatX3u8(3, 3)}), InvalidInputError);
  EXPECT_THROW(renderMesh(Mesh{}, cam), InvalidInputError);
  calib::DeviceModel distorted = cam;
  distorted.dist[0] = 0.1;
  EXPECT_THROW(renderMesh(m, distorted, {.shading = Shading::Clay}), InvalidInputError);
  EXPECT_THROW(renderMesh(m, cam, {.shading = Shading::Clay, .nearMm = 10, .farMm = 5}), InvalidInputError);
}
