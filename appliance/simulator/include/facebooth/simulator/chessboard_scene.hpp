// The simulated calibration scene: a printed chessboard (a textured plane) and the board poses a
// technician would hold in front of the booth, shared by `facebooth simulate-calibration`, the
// calibration tests and the CLI.
#pragma once

#include "facebooth/calibration/chessboard.hpp"
#include "facebooth/core/mesh.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace facebooth::sim {

// The booth's calibration board: 12 × 8 inner corners (13 × 9 squares) of 12 mm, i.e. a 156 ×
// 108 mm pattern on a 180 × 132 mm card (one square of white margin). Small enough that all
// three cameras (±35° apart) and the projector see it whole in tilted and off-centre poses from
// 410 to 580 mm; 96 corners per view (the former 9 × 6 board of 16 mm had 54: with them the side
// cameras' extrinsics stayed at 0.28-0.31 mm, calibration README).
calib::BoardSpec calibrationBoard();

// The board as a textured plane in the BOARD frame (mm; calib::boardCorners' frame): inner corner
// (c, r) at (c·square, r·square, 0), squares alternating dark (sRGB 90, dark but still decodable
// under the patterns) and light (sRGB 230), the top-left square dark, with a light margin of one
// square. Its front faces -z (toward a camera at the identity pose looking along +z).
// texelsPerSquare: texture resolution (≥ 8). \throw InvalidInputError for a bad spec.
Mesh chessboardMesh(const calib::BoardSpec& board, int texelsPerSquare = 100);

// One pose of the board in front of the booth: tilts (degrees) about the rig's x, then y axis,
// applied about the middle of the inner-corner grid, which is then placed at centreMm (rig
// frame, mm).
struct ChessboardPose {
  double tiltXDeg = 0.0;  // + = the board's top edge away from the cameras
  double tiltYDeg = 0.0;  // + = the board's right edge (rig +x) toward the cameras
  Eigen::Vector3d centreMm{0.0, 0.0, 500.0};
  int forCamera = -1;  // -1: all three cameras see the whole board; else (a camera index of sim::defaultRig) the
                       // pose reaches toward a corner of that camera's image, which alone is sure to see it whole
};

// The board frame -> rig frame transform of a pose: x_rig = T·x_board.
Eigen::Isometry3d boardToRig(const calib::BoardSpec& board, const ChessboardPose& pose);

// The board mesh (of chessboardMesh(board)) moved to a pose, in the rig frame.
Mesh posedChessboard(const Mesh& boardMesh, const calib::BoardSpec& board, const ChessboardPose& pose);

// n calibration poses of calibrationBoard() for the default rig (sim::defaultRig): distances 410
// to 580 mm (the depth spread pins the focal lengths, hence the extrinsics' depth), tilts up to
// 30° about x and y, centres spread over the image so the lens distortion is observed. Most
// poses show the whole board to all three cameras; that leaves the outer third of each side
// camera's image unseen (the three views overlap in the middle), so 8 poses each reach toward
// one corner of a side camera's image (forCamera), seen whole by that camera and the projector
// (and by the centre camera in some). Without them the right camera's distance traded against
// its principal point: |Δt| 0.113 mm with the former 12 poses on noise seed 7, 0.14 mm with 7
// (calibration README). The first 8 poses are the most informative (4 for all cameras, 2 toward
// opposite corners of each side camera's image); any n ≥ 4 calibrates the rig. \throw
// InvalidInputError unless 3 ≤ n ≤ kMaxCalibrationPoses.
std::vector<ChessboardPose> calibrationPoses(int n);
inline constexpr int kMaxCalibrationPoses = 20;

}  // namespace facebooth::sim
