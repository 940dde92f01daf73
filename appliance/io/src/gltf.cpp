// glTF 2.0 (.gltf, .glb) through TinyGLTF; images are decoded and encoded with OpenCV. Every
// accessor is bounds-checked here, because TinyGLTF parses the JSON but does not check that an
// accessor fits its buffer.
#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "formats.hpp"

#include <tiny_gltf.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <sstream>

namespace facebooth::io::detail {

namespace {

constexpr int kMaxNodeDepth = 64;

// TinyGLTF image callback: decode with OpenCV into tightly packed RGB.
bool decodeImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                 const unsigned char* bytes, int size, void* decode) {
  if (!*static_cast<bool*>(decode)) return true;  // textures not wanted: leave the image empty
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(cv::Mat(1, size, CV_8UC1, const_cast<unsigned char*>(bytes)), cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
  }
  if (bgr.empty()) {
    if (err) *err += "image " + std::to_string(index) + " cannot be decoded (PNG/JPEG expected). ";
    return false;
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  image->width = rgb.cols;
  image->height = rgb.rows;
  image->component = 3;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(rgb.data, rgb.data + rgb.total() * 3);
  return true;
}

// Reads accessor `index` as doubles, `components` per element (normalized integers mapped to
// 0..1 / -1..1 as the spec says). \throw FileError for anything that does not fit.
std::vector<double> readAccessor(const fs::path& path, const tinygltf::Model& model, int index, int components,
                                 const std::string& what) {
  auto bad = [&](const std::string& why) {
    throw FileError(path, "glTF " + what + " accessor " + std::to_string(index) + ": " + why);
  };
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) bad("does not exist");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  if (a.sparse.isSparse) bad("sparse accessors are not supported");
  const int n = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  if (n != components) bad("has " + std::to_string(n) + " components, expected " + std::to_string(components));
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (csize <= 0) bad("unknown component type");
  std::vector<double> out(a.count * static_cast<std::size_t>(n), 0.0);
  if (a.bufferView < 0) return out;  // all zeros, per the spec
  if (a.bufferView >= static_cast<int>(model.bufferViews.size())) bad("refers to a missing buffer view");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) bad("refers to a missing buffer");
  const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(view.buffer)].data;
  const std::size_t element = static_cast<std::size_t>(csize) * static_cast<std::size_t>(n);
  const std::size_t stride = view.byteStride ? view.byteStride : element;
  if (view.byteOffset + view.byteLength > data.size())
    bad("its buffer view runs past the end of the buffer (truncated file?)");
  if (a.count > 0 && a.byteOffset + (a.count - 1) * stride + element > view.byteLength)
    bad("runs past the end of its buffer view (truncated file?)");
  const unsigned char* base = data.data() + view.byteOffset + a.byteOffset;
  for (std::size_t i = 0; i < a.count; ++i)
    for (int k = 0; k < n; ++k) {
      const unsigned char* p = base + i * stride + static_cast<std::size_t>(k * csize);
      double v = 0;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
          float f;
          std::memcpy(&f, p, 4);
          v = f;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
          std::memcpy(&v, p, 8);
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          v = *p;
          if (a.normalized) v /= 255.0;
          break;
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
          std::int8_t s;
          std::memcpy(&s, p, 1);
          v = s;
          if (a.normalized) v = std::max(v / 127.0, -1.0);
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          std::uint16_t s;
          std::memcpy(&s, p, 2);
          v = s;
          if (a.normalized) v /= 65535.0;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
          std::int16_t s;
          std::memcpy(&s, p, 2);
          v = s;
          if (a.normalized) v = std::max(v / 32767.0, -1.0);
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
          std::uint32_t s;
          std::memcpy(&s, p, 4);
          v = s;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_INT: {
          std::int32_t s;
          std::memcpy(&s, p, 4);
          v = s;
          break;
        }
        default:
          bad("unknown component type");
      }
      out[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(k)] = v;
    }
  return out;
}

Eigen::Matrix4d localMatrix(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3)
    t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)  // glTF order x, y, z, w
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

struct Builder {
  const fs::path& path;
  const tinygltf::Model& model;
  ParsedMesh& out;
  std::vector<double> V, N, TC, C;
  std::vector<int> F;
  bool anyN = false, allN = true, anyUV = false, allUV = true, anyC = false, allC = true;
  int textureImage = -1;
  std::size_t skippedPrimitives = 0;

  void addPrimitive(const tinygltf::Primitive& prim, const Eigen::Matrix4d& world) {
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      ++skippedPrimitives;
      return;
    }
    auto attribute = [&](const char* name) {
      auto it = prim.attributes.find(name);
      return it == prim.attributes.end() ? -1 : it->second;
    };
    const int pos = attribute("POSITION");
    if (pos < 0) throw FileError(path, "glTF primitive without POSITION");
    const std::vector<double> p = readAccessor(path, model, pos, 3, "POSITION");
    const std::size_t n = p.size() / 3, base = V.size() / 3;
    const Eigen::Matrix3d L = world.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = world.topRightCorner<3, 1>();
    const Eigen::Matrix3d normalMatrix = L.inverse().transpose();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d q = L * Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]) + t;
      V.insert(V.end(), {q.x(), q.y(), q.z()});
    }
    if (const int a = attribute("NORMAL"); a >= 0) {
      const std::vector<double> nr = readAccessor(path, model, a, 3, "NORMAL");
      if (nr.size() != 3 * n) throw FileError(path, "glTF NORMAL count differs from POSITION count");
      for (std::size_t i = 0; i < n; ++i) {
        Eigen::Vector3d q = normalMatrix * Eigen::Vector3d(nr[3 * i], nr[3 * i + 1], nr[3 * i + 2]);
        if (q.norm() > 0) q.normalize();
        N.insert(N.end(), {q.x(), q.y(), q.z()});
      }
      anyN = true;
    } else {
      N.insert(N.end(), 3 * n, 0.0);
      allN = false;
    }
    int texCoord = 0;
    int image = -1;
    if (prim.material >= 0 && prim.material < static_cast<int>(model.materials.size())) {
      const auto& info = model.materials[static_cast<std::size_t>(prim.material)].pbrMetallicRoughness.baseColorTexture;
      if (info.index >= 0 && info.index < static_cast<int>(model.textures.size())) {
        image = model.textures[static_cast<std::size_t>(info.index)].source;
        texCoord = info.texCoord;
      }
    }
    if (const int a = attribute(("TEXCOORD_" + std::to_string(texCoord)).c_str()); a >= 0) {
      const std::vector<double> uv = readAccessor(path, model, a, 2, "TEXCOORD");
      if (uv.size() != 2 * n) throw FileError(path, "glTF TEXCOORD count differs from POSITION count");
      for (std::size_t i = 0; i < n; ++i) TC.insert(TC.end(), {uv[2 * i], 1.0 - uv[2 * i + 1]});  // glTF v runs down
      anyUV = true;
    } else {
      TC.insert(TC.end(), 2 * n, 0.0);
      allUV = false;
    }
    if (const int a = attribute("COLOR_0"); a >= 0) {
      const auto& acc = model.accessors.at(static_cast<std::size_t>(a));
      const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
      const std::vector<double> c = readAccessor(path, model, a, comps == 4 ? 4 : 3, "COLOR_0");
      const std::size_t step = comps == 4 ? 4 : 3;
      if (c.size() != step * n) throw FileError(path, "glTF COLOR_0 count differs from POSITION count");
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) C.push_back(c[step * i + static_cast<std::size_t>(k)]);
      anyC = true;
    } else {
      C.insert(C.end(), 3 * n, 1.0);
      allC = false;
    }
    if (image >= 0) {
      if (textureImage < 0)
        textureImage = image;
      else if (image != textureImage)
        out.warnings.push_back("several baseColor textures; only image " + std::to_string(textureImage) + " is kept");
    }

    std::vector<int> idx;
    if (prim.indices >= 0) {
      const std::vector<double> ii = readAccessor(path, model, prim.indices, 1, "indices");
      idx.reserve(ii.size());
      for (double v : ii) {
        if (v < 0 || v >= static_cast<double>(n))
          throw FileError(path, "glTF primitive index " + std::to_string(static_cast<long long>(v)) +
                                    " is outside its " + std::to_string(n) + " vertices");
        idx.push_back(static_cast<int>(v));
      }
    } else {
      idx.resize(n);
      for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<int>(i);
    }
    const bool flip = L.determinant() < 0;  // a mirroring transform reverses the winding
    auto push = [&](int a, int b, int c) {
      if (flip) std::swap(b, c);
      F.insert(F.end(), {static_cast<int>(base) + a, static_cast<int>(base) + b, static_cast<int>(base) + c});
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      for (std::size_t i = 0; i + 2 < idx.size(); i += 3) push(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (std::size_t i = 2; i < idx.size(); ++i)
        (i % 2) ? push(idx[i - 1], idx[i - 2], idx[i]) : push(idx[i - 2], idx[i - 1], idx[i]);
    } else {
      for (std::size_t i = 2; i < idx.size(); ++i) push(idx[0], idx[i - 1], idx[i]);
    }
  }

  void addNode(int index, const Eigen::Matrix4d& parent, int depth) {
    if (index < 0 || index >= static_cast<int>(model.nodes.size()))
      throw FileError(path, "glTF scene refers to a missing node");
    if (depth > kMaxNodeDepth) throw FileError(path, "glTF node hierarchy deeper than 64 (a cycle?)");
    const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(index)];
    const Eigen::Matrix4d world = parent * localMatrix(node);
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model.meshes.size()))
        throw FileError(path, "glTF node refers to a missing mesh");
      for (const auto& prim : model.meshes[static_cast<std::size_t>(node.mesh)].primitives) addPrimitive(prim, world);
    }
    for (int child : node.children) addNode(child, world, depth + 1);
  }
};

}  // namespace

ParsedMesh readGltf(const fs::path& path, bool binary, bool loadTexture) {
  const std::string bytes = readFileBytes(path);
  if (binary && bytes.compare(0, 4, "glTF") != 0) throw FileError(path, "not a GLB file (no 'glTF' magic)");
  if (!binary) {
    const auto first = bytes.find_first_not_of(" \t\r\n");
    if (first == std::string::npos || bytes[first] != '{')
      throw FileError(path, "not a glTF file (JSON object expected)");
  }
  tinygltf::TinyGLTF loader;
  bool decode = loadTexture;
  loader.SetImageLoader(&decodeImage, &decode);
  tinygltf::Model model;
  std::string err, warn;
  const std::string baseDir = path.parent_path().string();
  const bool ok =
      binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                           static_cast<unsigned int>(bytes.size()), baseDir)
             : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                          baseDir);
  if (!ok || !err.empty()) {
    while (!err.empty() && std::isspace(static_cast<unsigned char>(err.back()))) err.pop_back();
    throw FileError(path, "glTF: " + (err.empty() ? std::string("cannot be parsed") : err));
  }

  ParsedMesh out;
  out.format = binary ? "glTF binary (GLB)" : "glTF";
  out.metres = true;
  if (!warn.empty()) out.warnings.push_back("TinyGLTF: " + warn);
  Builder b{path, model, out, {}, {}, {}, {}, {}};
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int s =
        model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size()) ? model.defaultScene : 0;
    roots = model.scenes[static_cast<std::size_t>(s)].nodes;
  } else {
    std::vector<bool> child(model.nodes.size(), false);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < static_cast<int>(child.size())) child[static_cast<std::size_t>(c)] = true;
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
      if (!child[i]) roots.push_back(static_cast<int>(i));
  }
  for (int r : roots) b.addNode(r, Eigen::Matrix4d::Identity(), 0);
  if (b.skippedPrimitives)
    out.warnings.push_back("skipped " + std::to_string(b.skippedPrimitives) + " non-triangle primitives");

  Mesh& m = out.mesh;
  const auto nv = static_cast<Eigen::Index>(b.V.size() / 3);
  m.V = Eigen::Map<MatX3d>(b.V.data(), nv, 3);
  m.F = Eigen::Map<MatX3i>(b.F.data(), static_cast<Eigen::Index>(b.F.size() / 3), 3);
  if (b.anyN) {
    m.N = Eigen::Map<MatX3d>(b.N.data(), nv, 3);
    if (!b.allN) {
      out.warnings.push_back("some primitives have no normals; normals dropped");
      m.N.resize(0, 3);
    }
  }
  if (b.anyUV) {
    m.TC = Eigen::Map<MatX2d>(b.TC.data(), nv, 2);
    m.FTC = m.F;
    if (!b.allUV) out.warnings.push_back("some primitives have no texture coordinates; they use uv (0,0)");
  }
  if (b.anyC) {
    m.C.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k)
        m.C(i, k) = static_cast<std::uint8_t>(
            std::clamp(std::lround(b.C[static_cast<std::size_t>(3 * i + k)] * 255.0), 0L, 255L));
    if (!b.allC) out.warnings.push_back("some primitives have no colours; they are white");
  }
  if (b.textureImage >= 0) {
    if (b.textureImage >= static_cast<int>(model.images.size()))
      throw FileError(path, "glTF texture refers to a missing image");
    const tinygltf::Image& img = model.images[static_cast<std::size_t>(b.textureImage)];
    out.textureSource = "glTF baseColor texture";
    if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) out.textureFile = path.parent_path() / img.uri;
    m.textureName =
        img.uri.empty() || img.uri.rfind("data:", 0) == 0 ? (img.name.empty() ? "embedded" : img.name) : img.uri;
    if (loadTexture) {
      if (img.component != 3 || img.image.size() != static_cast<std::size_t>(img.width) * img.height * 3)
        throw FileError(path, "glTF baseColor image could not be decoded");
      m.texture = cv::Mat(img.height, img.width, CV_8UC3, const_cast<unsigned char*>(img.image.data())).clone();
      out.textureLoaded = true;
    }
  }
  return out;
}

void writeGlb(const fs::path& path, const Mesh& mesh) {
  const PerVertexUvMesh w = splitAtUvSeams(mesh);
  const bool uv = w.UV.rows() > 0, colours = w.C.rows() > 0, normals = w.N.rows() > 0;
  const bool texture = mesh.hasTexture() && uv;
  const auto nv = static_cast<std::size_t>(w.V.rows());

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facebooth::io";
  tinygltf::Buffer buffer;
  auto align4 = [&] { buffer.data.resize((buffer.data.size() + 3) & ~std::size_t{3}, 0); };
  auto addView = [&](const void* data, std::size_t size, int target) {
    align4();
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.data.size();
    view.byteLength = size;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buffer.data.insert(buffer.data.end(), p, p + size);
    model.bufferViews.push_back(view);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  auto addAccessor = [&](int view, int componentType, int type, std::size_t count, bool normalized = false) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = componentType;
    a.type = type;
    a.count = count;
    a.normalized = normalized;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  std::vector<float> f3(3 * nv);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (std::size_t i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(w.V(static_cast<Eigen::Index>(i), k) * 1e-3);  // mm → m
      f3[3 * i + static_cast<std::size_t>(k)] = v;
      lo[k] = std::min(lo[k], double(v));
      hi[k] = std::max(hi[k], double(v));
    }
  prim.attributes["POSITION"] = addAccessor(addView(f3.data(), f3.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
  model.accessors.back().minValues = {lo.x(), lo.y(), lo.z()};
  model.accessors.back().maxValues = {hi.x(), hi.y(), hi.z()};
  if (normals) {
    for (std::size_t i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k)
        f3[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(w.N(static_cast<Eigen::Index>(i), k));
    prim.attributes["NORMAL"] = addAccessor(addView(f3.data(), f3.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
  }
  if (uv) {
    std::vector<float> f2(2 * nv);
    for (std::size_t i = 0; i < nv; ++i) {
      f2[2 * i] = static_cast<float>(w.UV(static_cast<Eigen::Index>(i), 0));
      f2[2 * i + 1] = static_cast<float>(1.0 - w.UV(static_cast<Eigen::Index>(i), 1));  // glTF v runs down
    }
    prim.attributes["TEXCOORD_0"] = addAccessor(addView(f2.data(), f2.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                                TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, nv);
  }
  if (colours) {  // RGBA bytes: a 4-byte element keeps the vertex-attribute alignment rule
    std::vector<unsigned char> c4(4 * nv);
    for (std::size_t i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k) c4[4 * i + static_cast<std::size_t>(k)] = w.C(static_cast<Eigen::Index>(i), k);
      c4[4 * i + 3] = 255;
    }
    prim.attributes["COLOR_0"] = addAccessor(addView(c4.data(), c4.size(), TINYGLTF_TARGET_ARRAY_BUFFER),
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4, nv, true);
  }
  std::vector<std::uint32_t> indices(static_cast<std::size_t>(w.F.size()));
  for (Eigen::Index f = 0; f < w.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) indices[static_cast<std::size_t>(3 * f + k)] = static_cast<std::uint32_t>(w.F(f, k));
  prim.indices = addAccessor(addView(indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());

  tinygltf::Material material;
  material.name = "material0";
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  material.doubleSided = false;
  if (texture) {
    cv::Mat bgr;
    cv::cvtColor(mesh.texture, bgr, cv::COLOR_RGB2BGR);
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", bgr, png)) throw FileError(path, "cannot encode the texture as PNG");
    tinygltf::Image image;
    image.name = mesh.textureName.empty() ? "texture" : fs::path(mesh.textureName).stem().string();
    image.mimeType = "image/png";
    image.bufferView = addView(png.data(), png.size(), 0);
    model.images.push_back(image);
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    model.samplers.push_back(sampler);
    tinygltf::Texture tex;
    tex.source = 0;
    tex.sampler = 0;
    model.textures.push_back(tex);
    material.pbrMetallicRoughness.baseColorTexture.index = 0;
  }
  model.materials.push_back(material);
  prim.material = 0;
  align4();
  model.buffers.push_back(std::move(buffer));
  tinygltf::Mesh gmesh;
  gmesh.name = "mesh";
  gmesh.primitives.push_back(prim);
  model.meshes.push_back(gmesh);
  tinygltf::Node node;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::ostringstream glb;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, glb, false, true))
    throw FileError(path, "TinyGLTF could not serialise the model");
  writeFileAtomically(path, glb.str());
}

}  // namespace facebooth::io::detail
