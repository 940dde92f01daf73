// The simulated calibration scene: the chessboard card and its poses in front of the booth.
#include "facebooth/simulator/chessboard_scene.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/core.hpp>

#include <numbers>
#include <string>

namespace facebooth::sim {
namespace {

// Spread over the image (the lens distortion needs points toward the corners) and tilted (the focal length needs
// foreshortening). The poses for all cameras show every square with half a square of white around them, 10 px clear
// of the image border, to all three, the poses toward a side camera's image corner (forCamera: 0 left, 2 right; found
// by a search over tilts, centres and depths for the inner corner nearest each image corner, 20-45° between the
// board's normal and the camera's line of sight) to that camera; the projector lights the inner corners 20 px clear of
// its border in every pose (checked by calibration_captures_test). Order: 4 for all cameras, 2 + 2 toward opposite
// corners of the right and left cameras' images, 4 for all, the other 2 + 2 corners, 4 for all.
constexpr int kLeft = 0, kRight = 2;
const ChessboardPose kPoses[kMaxCalibrationPoses] = {
    {0, 0, {0, 0, 500}},
    {26, 8, {-30, 22, 420}},
    {-26, -8, {30, -34, 580}},
    {8, 16, {-42, -30, 560}},
    {-5, -20, {-80, -52, 480}, kRight},  // the right camera's top-left corner
    {30, -5, {40, 52, 530}, kRight},     // ... bottom right
    {0, 15, {88, -44, 480}, kLeft},      // the left camera's top right
    {30, 10, {-40, 60, 530}, kLeft},     // ... bottom left
    {-8, -16, {26, 20, 430}},
    {22, -14, {0, 38, 570}},
    {-22, 10, {0, -22, 440}},
    {16, -12, {40, 0, 550}},
    {-30, -10, {72, -36, 430}, kRight},  // the right camera's top right
    {-30, 10, {-72, -36, 430}, kLeft},   // the left camera's top left
    {5, -25, {-120, 60, 530}, kRight},   // the right camera's bottom left
    {-10, 20, {96, 52, 530}, kLeft},     // the left camera's bottom right
    {-16, 12, {-30, 0, 450}},
    {30, 0, {0, 0, 580}},
    {-30, 0, {0, 0, 410}},
    {0, 16, {0, 0, 500}},
};

}  // namespace

calib::BoardSpec calibrationBoard() { return calib::BoardSpec{cv::Size(12, 8), 12.0}; }

Mesh chessboardMesh(const calib::BoardSpec& board, int texelsPerSquare) {
  if (board.innerCorners.width < 2 || board.innerCorners.height < 2 || !(board.squareMm > 0.0))
    throw InvalidInputError("chessboard mesh: need at least 2×2 inner corners and a positive square size");
  if (texelsPerSquare < 8 || texelsPerSquare > 1000)
    throw InvalidInputError("chessboard mesh: texels per square must be 8..1000, got " +
                            std::to_string(texelsPerSquare));
  const int nx = board.innerCorners.width + 1, ny = board.innerCorners.height + 1;  // squares
  const int mx = nx + 2, my = ny + 2;                                               // with the margin
  const double s = board.squareMm;
  const double x0 = -2 * s, y0 = -2 * s, x1 = x0 + mx * s, y1 = y0 + my * s;
  Mesh m;
  m.V.resize(4, 3);
  m.V << x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0;
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;  // counter-clockwise seen from -z: the printed side faces -z
  m.TC.resize(4, 2);
  m.TC << 0, 1, 1, 1, 1, 0, 0, 0;  // v up: the texture's top row is y0
  m.FTC = m.F;
  cv::Mat tex(my * texelsPerSquare, mx * texelsPerSquare, CV_8UC3, cv::Scalar(230, 230, 230));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if ((i + j) % 2 == 0)
        tex(cv::Rect((i + 1) * texelsPerSquare, (j + 1) * texelsPerSquare, texelsPerSquare, texelsPerSquare))
            .setTo(cv::Scalar(90, 90, 90));
  m.texture = tex;
  m.textureName = "chessboard.png";
  return m;
}

Eigen::Isometry3d boardToRig(const calib::BoardSpec& board, const ChessboardPose& pose) {
  const double d = std::numbers::pi / 180.0;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(pose.tiltXDeg * d, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(pose.tiltYDeg * d, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  const Eigen::Vector3d mid(0.5 * (board.innerCorners.width - 1) * board.squareMm,
                            0.5 * (board.innerCorners.height - 1) * board.squareMm, 0.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = pose.centreMm - R * mid;
  return T;
}

Mesh posedChessboard(const Mesh& boardMesh, const calib::BoardSpec& board, const ChessboardPose& pose) {
  const Eigen::Isometry3d T = boardToRig(board, pose);
  Mesh m = boardMesh;
  transform(m, T.linear(), T.translation());
  return m;
}

std::vector<ChessboardPose> calibrationPoses(int n) {
  if (n < 3 || n > kMaxCalibrationPoses)
    throw InvalidInputError("calibration poses: need 3.." + std::to_string(kMaxCalibrationPoses) + ", got " +
                            std::to_string(n));
  return {kPoses, kPoses + n};
}

}  // namespace facebooth::sim
