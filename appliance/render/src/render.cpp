// OSMesa off-screen rendering with OpenGL's fixed-function pipeline (compatibility profile): a triangle soup with
// per-corner normals, colours and UVs, a headlight, and a projection matrix built from the pinhole K.
#include "facebooth/render/render.hpp"

#include "facebooth/core/error.hpp"

#include <GL/osmesa.h>
#include <GL/gl.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace facebooth::render {
namespace {

struct ContextDeleter {
  void operator()(osmesa_context* c) const { OSMesaDestroyContext(c); }
};

// The OpenGL projection of a pinhole camera (OpenCV axes: x right, y down, z forward; pixel centres at integers).
// Eye coordinates are OpenGL's (x right, y up, z backward), reached by flipping y and z. A pixel u maps to the NDC
// x of its centre: x_ndc = (2u + 1)/w - 1, and v (down) to y_ndc = 1 - (2v + 1)/h (row 0 at the top after the
// read-back is flipped).
Eigen::Matrix4d projection(const calib::DeviceModel& cam, double n, double f) {
  const double w = cam.width, h = cam.height;
  const double fx = cam.K(0, 0), fy = cam.K(1, 1), cx = cam.K(0, 2), cy = cam.K(1, 2);
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2 * fx / w;
  P(0, 2) = 1 - (2 * cx + 1) / w;
  P(1, 1) = 2 * fy / h;
  P(1, 2) = (2 * cy + 1) / h - 1;
  P(2, 2) = -(f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = -1;
  return P;
}

void checkCamera(const calib::DeviceModel& cam) {
  calib::validate(cam);
  for (double d : cam.dist) {
    if (d != 0) throw InvalidInputError("render camera " + cam.name + ": lens distortion is not supported (use a picture camera)");
  }
}

}  // namespace

calib::DeviceModel lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                          int width, int height, double verticalFovDeg) {
  if (width <= 0 || height <= 0) throw InvalidInputError("picture camera: the size must be positive");
  if (!(verticalFovDeg > 0 && verticalFovDeg < 180))
    throw InvalidInputError("picture camera: the field of view must lie in (0, 180) degrees");
  const Eigen::Vector3d forward = target - eye;
  if (forward.norm() < 1e-9) throw InvalidInputError("picture camera: eye and target coincide");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d xRaw = z.cross(up);  // right in the picture (OpenCV axes: x right, y down, z forward)
  if (xRaw.norm() < 1e-9 * std::max(1.0, up.norm()))
    throw InvalidInputError("picture camera: 'up' is parallel to the view direction");
  const Eigen::Vector3d x = xRaw.normalized();
  const Eigen::Vector3d y = z.cross(x);          // down in the picture
  calib::DeviceModel cam;
  cam.name = "picture";
  cam.width = width;
  cam.height = height;
  const double f = 0.5 * height / std::tan(0.5 * verticalFovDeg * M_PI / 180.0);
  cam.K << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1;
  cam.R.row(0) = x.transpose();
  cam.R.row(1) = y.transpose();
  cam.R.row(2) = z.transpose();
  cam.t = -cam.R * eye;
  return cam;
}

Rendering renderMesh(const Mesh& mesh, const calib::DeviceModel& camera, const RenderOptions& options) {
  validate(mesh);
  checkCamera(camera);
  if (mesh.faceCount() == 0) throw InvalidInputError("render: the mesh has no triangles");
  if (!(options.nearMm > 0 && options.farMm > options.nearMm))
    throw InvalidInputError("render: the clipping range must satisfy 0 < near < far");
  const bool overrideColours = options.vertexColours.rows() > 0;
  if (overrideColours && options.vertexColours.rows() != mesh.vertexCount())
    throw InvalidInputError("render: vertexColours has " + std::to_string(options.vertexColours.rows()) +
                            " rows for " + std::to_string(mesh.vertexCount()) + " vertices");
  Shading shading = overrideColours ? Shading::VertexColour : options.shading;
  if (shading == Shading::Texture && !(mesh.hasUV() && mesh.hasTexture()))
    throw InvalidInputError("render: textured shading needs a mesh with UVs and a texture");
  if (shading == Shading::VertexColour && !overrideColours && !mesh.hasColors())
    throw InvalidInputError("render: vertex-colour shading needs a mesh with vertex colours");

  const int w = camera.width, h = camera.height;
  std::unique_ptr<osmesa_context, ContextDeleter> ctx(OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr));
  if (!ctx) throw SolverError("render: OSMesa could not create a context");
  std::vector<unsigned char> buffer(static_cast<std::size_t>(w) * h * 4);
  if (!OSMesaMakeCurrent(ctx.get(), buffer.data(), GL_UNSIGNED_BYTE, w, h))
    throw SolverError("render: OSMesa could not bind a " + std::to_string(w) + "x" + std::to_string(h) + " buffer");

  // Triangle soup: per corner position, normal, colour and UV (UVs may differ per corner at seams).
  const MatX3d normals = mesh.hasNormals() ? mesh.N : vertexNormals(mesh);
  const Eigen::Index nf = mesh.faceCount();
  std::vector<float> pos(static_cast<std::size_t>(nf) * 9), nrm(pos.size()), col, uv;
  if (shading == Shading::VertexColour) col.resize(pos.size());
  if (shading == Shading::Texture) uv.resize(static_cast<std::size_t>(nf) * 6);
  const MatX3u8& colours = overrideColours ? options.vertexColours : mesh.C;
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k);
      const std::size_t o = static_cast<std::size_t>(f * 3 + k) * 3;
      for (int c = 0; c < 3; ++c) {
        pos[o + c] = static_cast<float>(mesh.V(v, c));
        nrm[o + c] = static_cast<float>(normals(v, c));
        if (!col.empty()) col[o + c] = static_cast<float>(colours(v, c) / 255.0);
      }
      if (!uv.empty()) {
        const int t = mesh.FTC(f, k);
        const std::size_t q = static_cast<std::size_t>(f * 3 + k) * 2;
        uv[q] = static_cast<float>(mesh.TC(t, 0));
        uv[q + 1] = static_cast<float>(1.0 - mesh.TC(t, 1));  // the texture is uploaded top row first
      }
    }
  }

  glViewport(0, 0, w, h);
  glClearColor(static_cast<float>(options.background.x()), static_cast<float>(options.background.y()),
               static_cast<float>(options.background.z()), 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);

  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4f P = projection(camera, options.nearMm, options.farMm).cast<float>();
  glLoadMatrixf(P.data());  // Eigen is column-major, like OpenGL
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  // Headlight in eye coordinates (set before the model-view transform): from the camera toward the scene.
  const GLfloat lightDir[4] = {0.f, 0.f, 1.f, 0.f};
  const GLfloat amb[4] = {static_cast<float>(options.ambient), static_cast<float>(options.ambient),
                          static_cast<float>(options.ambient), 1.f};
  const GLfloat dif[4] = {static_cast<float>(options.diffuse), static_cast<float>(options.diffuse),
                          static_cast<float>(options.diffuse), 1.f};
  const GLfloat none[4] = {0.f, 0.f, 0.f, 1.f};
  glLightfv(GL_LIGHT0, GL_POSITION, lightDir);
  glLightfv(GL_LIGHT0, GL_AMBIENT, amb);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, dif);
  glLightfv(GL_LIGHT0, GL_SPECULAR, none);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, none);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glEnable(GL_NORMALIZE);
  glShadeModel(GL_SMOOTH);
  // Model-view: OpenCV camera frame (x_cam = R·x + t), then y and z flipped into OpenGL's eye frame.
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = camera.R;
  M.topRightCorner<3, 1>() = camera.t;
  M.row(1) *= -1;
  M.row(2) *= -1;
  const Eigen::Matrix4f Mf = M.cast<float>();
  glLoadMatrixf(Mf.data());

  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glColor3f(0.78f, 0.78f, 0.76f);  // clay, and the white under a texture is set below

  GLuint tex = 0;
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, pos.data());
  glNormalPointer(GL_FLOAT, 0, nrm.data());
  if (!col.empty()) {
    glEnableClientState(GL_COLOR_ARRAY);
    glColorPointer(3, GL_FLOAT, 0, col.data());
  }
  if (!uv.empty()) {
    cv::Mat rgb;
    mesh.texture.copyTo(rgb);  // continuous, RGB, top row first
    glColor3f(1.f, 1.f, 1.f);
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, rgb.cols, rgb.rows, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
    glEnable(GL_TEXTURE_2D);
    glEnableClientState(GL_TEXTURE_COORD_ARRAY);
    glTexCoordPointer(2, GL_FLOAT, 0, uv.data());
  }
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(nf * 3));
  glFinish();
  const GLenum err = glGetError();
  if (tex) glDeleteTextures(1, &tex);
  if (err != GL_NO_ERROR) throw SolverError("render: OpenGL error " + std::to_string(err) + " while drawing");

  Rendering out;
  out.image.create(h, w, CV_8UC3);
  out.depth.create(h, w, CV_32FC1);
  std::vector<float> zbuf(static_cast<std::size_t>(w) * h);
  glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, zbuf.data());
  const double n = options.nearMm, f = options.farMm;
  for (int row = 0; row < h; ++row) {
    const int glRow = h - 1 - row;  // OSMesa's buffer starts at the bottom row
    const unsigned char* src = buffer.data() + static_cast<std::size_t>(glRow) * w * 4;
    auto* dst = out.image.ptr<cv::Vec3b>(row);
    auto* d = out.depth.ptr<float>(row);
    for (int x = 0; x < w; ++x) {
      dst[x] = cv::Vec3b(src[4 * x], src[4 * x + 1], src[4 * x + 2]);
      const double zb = zbuf[static_cast<std::size_t>(glRow) * w + x];
      if (zb >= 1.0) {
        d[x] = std::numeric_limits<float>::quiet_NaN();
      } else {
        const double ndc = 2 * zb - 1;
        d[x] = static_cast<float>(2 * f * n / (f + n - ndc * (f - n)));
      }
    }
  }
  return out;
}

}  // namespace facebooth::render
