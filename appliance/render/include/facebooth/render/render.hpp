// Off-screen rendering of a mesh (OSMesa, software OpenGL: no display, no GPU) from a pinhole camera, for the
// pictures the booth writes: README figures, region previews, before/after renders, report pages.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace facebooth::render {

// What colours the surface.
enum class Shading {
  Texture,       // the mesh's texture (needs UVs and a texture), lit
  VertexColour,  // the mesh's per-vertex colours (Mesh::C), lit
  Clay,          // one matte grey, lit: the shape alone
};

struct RenderOptions {
  Shading shading = Shading::Texture;
  // When not empty (one row per vertex), these colours replace the mesh's own and Shading::VertexColour is used:
  // region masks, heat maps.
  MatX3u8 vertexColours;
  Eigen::Vector3d background{1.0, 1.0, 1.0};  // RGB in 0..1
  // Light: a directional headlight from the camera (diffuse) plus ambient; fractions of full brightness.
  double ambient = 0.35;
  double diffuse = 0.75;
  double nearMm = 10.0, farMm = 5000.0;  // clipping range along the view direction (mm)
};

struct Rendering {
  cv::Mat image;  // CV_8UC3 RGB (R first), the camera's size, row 0 = the top of the picture
  cv::Mat depth;  // CV_32FC1: z of the visible surface in the camera frame (mm); NaN where nothing was drawn
};

// Renders `mesh` (in the frame the camera's pose refers to, e.g. the rig frame, mm) as `camera` sees it: the pinhole
// K, pose (R, t: x_cam = R·x + t, OpenCV axes) and size of the DeviceModel; its lens distortion must be zero
// (a picture camera, see lookAt). Thread-safe (one OSMesa context per call).
// \throw InvalidInputError for an invalid mesh or camera, or distortion; SolverError when OSMesa fails (e.g. out of
// memory) — naming the step.
Rendering renderMesh(const Mesh& mesh, const calib::DeviceModel& camera, const RenderOptions& options = {});

// A picture camera: at `eye`, looking at `target`, with `up` pointing up in the picture (all in the same frame, mm);
// `verticalFovDeg` the full vertical field of view; square pixels, principal point at the centre, no distortion.
// \throw InvalidInputError when eye == target, up is parallel to the view direction, the size is not positive or
// the field of view is outside (0, 180).
calib::DeviceModel lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                          int width, int height, double verticalFovDeg);

}  // namespace facebooth::render
