// PLY reader (ascii, binary little/big endian) and binary little-endian writer. Own code, because
// vtkPLYReader (VTK 9.1) ignores s,t texture coordinates and crashes on truncated binary files.
#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"
#include "formats.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <sstream>

namespace facebooth::io::detail {

namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> typeFromName(std::string_view n) {
  if (n == "char" || n == "int8") return PlyType::Int8;
  if (n == "uchar" || n == "uint8") return PlyType::UInt8;
  if (n == "short" || n == "int16") return PlyType::Int16;
  if (n == "ushort" || n == "uint16") return PlyType::UInt16;
  if (n == "int" || n == "int32") return PlyType::Int32;
  if (n == "uint" || n == "uint32") return PlyType::UInt32;
  if (n == "float" || n == "float32") return PlyType::Float32;
  if (n == "double" || n == "float64") return PlyType::Float64;
  return std::nullopt;
}

std::size_t sizeOf(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 1;
}

bool isFloat(PlyType t) { return t == PlyType::Float32 || t == PlyType::Float64; }

struct Property {
  std::string name;
  PlyType type = PlyType::Float32;
  bool list = false;
  PlyType countType = PlyType::UInt8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
  std::size_t minBytes() const {
    std::size_t n = 0;
    for (const Property& p : props) n += p.list ? sizeOf(p.countType) : sizeOf(p.type);
    return n;
  }
  int find(std::initializer_list<std::string_view> names) const {
    for (std::string_view wanted : names)
      for (std::size_t i = 0; i < props.size(); ++i)
        if (!props[i].list && props[i].name == wanted) return static_cast<int>(i);
    return -1;
  }
  int findList(std::initializer_list<std::string_view> names) const {
    for (std::string_view wanted : names)
      for (std::size_t i = 0; i < props.size(); ++i)
        if (props[i].list && props[i].name == wanted) return static_cast<int>(i);
    return -1;
  }
};

enum class Encoding { Ascii, BinaryLittle, BinaryBig };

// Reads values one by one from the body, in either encoding; every read is bounds-checked.
class BodyReader {
 public:
  BodyReader(const fs::path& path, const std::string& data, std::size_t start, Encoding enc)
      : path_(path), data_(data), pos_(start), enc_(enc) {}

  // `what` names the element being read, for the truncation message.
  double read(PlyType t, const Element& e, std::size_t item) {
    return enc_ == Encoding::Ascii ? readAscii(t, e, item) : readBinary(t, e, item);
  }
  std::size_t remaining() const { return data_.size() - pos_; }

  [[noreturn]] void truncated(const Element& e, std::size_t item) const {
    throw FileError(path_, "truncated: the header declares " + std::to_string(e.count) + " " + e.name +
                               " elements, the data ends after " + std::to_string(item));
  }

 private:
  double readBinary(PlyType t, const Element& e, std::size_t item) {
    const std::size_t n = sizeOf(t);
    if (data_.size() - pos_ < n) truncated(e, item);
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    const bool swap = (enc_ == Encoding::BinaryBig) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case PlyType::Int8: {
        std::int8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PlyType::UInt8:
        return b[0];
      case PlyType::Int16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::UInt16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::Int32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::UInt32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::Float32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::Float64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
    }
    return 0;
  }

  double readAscii(PlyType t, const Element& e, std::size_t item) {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) truncated(e, item);
    std::size_t end = pos_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    const char* first = data_.data() + pos_;
    const char* last = data_.data() + end;
    double v = 0;
    std::from_chars_result r{};
    if (isFloat(t)) {
      r = std::from_chars(first, last, v);  // accepts nan/inf; the common checks reject them
    } else {
      long long i = 0;
      r = std::from_chars(first, last, i);
      v = static_cast<double>(i);
    }
    if (r.ec != std::errc() || r.ptr != last)
      throw FileError(path_, "malformed number '" + std::string(first, std::min<std::size_t>(last - first, 32)) +
                                 "' in " + e.name + " " + std::to_string(item));
    pos_ = end;
    return v;
  }

  const fs::path& path_;
  const std::string& data_;
  std::size_t pos_;
  Encoding enc_;
};

std::uint8_t colourByte(double v, PlyType t) {
  if (isFloat(t))
    v *= 255.0;
  else if (t == PlyType::UInt16)
    v /= 257.0;
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

}  // namespace

ParsedMesh readPly(const fs::path& path) {
  const std::string data = readFileBytes(path);
  if (data.size() < 4 || data.compare(0, 3, "ply") != 0 || (data[3] != '\n' && data[3] != '\r'))
    throw FileError(path, "not a PLY file (it does not start with the 'ply' magic line)");

  constexpr std::size_t kMaxHeader = 1 << 20;
  std::size_t headerEnd = std::string::npos;
  for (std::size_t p = 0; p < std::min(data.size(), kMaxHeader);) {
    std::size_t eol = data.find('\n', p);
    if (eol == std::string::npos) break;
    std::string_view line(data.data() + p, eol - p);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line == "end_header") {
      headerEnd = eol + 1;
      break;
    }
    p = eol + 1;
  }
  if (headerEnd == std::string::npos) throw FileError(path, "PLY header has no end_header line (truncated or corrupt)");

  ParsedMesh out;
  std::optional<Encoding> enc;
  std::vector<Element> elements;
  std::string textureName;
  std::istringstream header(data.substr(0, headerEnd));
  std::string line;
  int lineNo = 0;
  while (std::getline(header, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    auto bad = [&](const std::string& why) {
      throw FileError(path, "PLY header line " + std::to_string(lineNo) + " ('" + line + "'): " + why);
    };
    if (key == "format") {
      std::string f, version;
      ls >> f >> version;
      if (f == "ascii")
        enc = Encoding::Ascii;
      else if (f == "binary_little_endian")
        enc = Encoding::BinaryLittle;
      else if (f == "binary_big_endian")
        enc = Encoding::BinaryBig;
      else
        bad("unknown format");
      out.format = "PLY " + f;
    } else if (key == "comment") {
      std::string word;
      ls >> word;
      if (word == "TextureFile" && textureName.empty()) {
        std::getline(ls >> std::ws, textureName);
        while (!textureName.empty() && std::isspace(static_cast<unsigned char>(textureName.back())))
          textureName.pop_back();
      }
    } else if (key == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      if (e.name.empty() || count < 0 || ls.fail()) bad("malformed element line");
      e.count = static_cast<std::size_t>(count);
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) bad("property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        auto c = typeFromName(ct), i = typeFromName(it);
        if (!c || !i || isFloat(*c) || p.name.empty()) bad("malformed list property");
        p.list = true;
        p.countType = *c;
        p.type = *i;
      } else {
        auto ty = typeFromName(t);
        ls >> p.name;
        if (!ty || p.name.empty()) bad("unknown property type");
        p.type = *ty;
      }
      elements.back().props.push_back(std::move(p));
    } else if (key == "ply" || key == "obj_info" || key == "end_header" || key.empty()) {
    } else {
      bad("unknown header keyword");
    }
  }
  if (!enc) throw FileError(path, "PLY header has no format line");

  const Element* vertexEl = nullptr;
  const Element* faceEl = nullptr;
  for (const Element& e : elements) {
    if (e.name == "vertex" && !vertexEl) vertexEl = &e;
    if (e.name == "face" && !faceEl) faceEl = &e;
  }
  if (!vertexEl) throw FileError(path, "PLY header declares no vertex element");
  const int ix = vertexEl->find({"x"}), iy = vertexEl->find({"y"}), iz = vertexEl->find({"z"});
  if (ix < 0 || iy < 0 || iz < 0) throw FileError(path, "PLY vertex element lacks x, y or z");
  const int inx = vertexEl->find({"nx"}), iny = vertexEl->find({"ny"}), inz = vertexEl->find({"nz"});
  const int ir = vertexEl->find({"red", "r", "diffuse_red"}), ig = vertexEl->find({"green", "g", "diffuse_green"}),
            ib = vertexEl->find({"blue", "b", "diffuse_blue"});
  int iu = -1, iv = -1;
  for (auto [u, v] : {std::pair{"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}}) {
    iu = vertexEl->find({u});
    iv = vertexEl->find({v});
    if (iu >= 0 && iv >= 0) break;
  }
  const bool hasN = inx >= 0 && iny >= 0 && inz >= 0, hasC = ir >= 0 && ig >= 0 && ib >= 0, hasUV = iu >= 0 && iv >= 0;
  int faceIdx = -1, faceTex = -1;
  if (faceEl) {
    faceIdx = faceEl->findList({"vertex_indices", "vertex_index"});
    faceTex = faceEl->findList({"texcoord"});
    if (faceIdx < 0) throw FileError(path, "PLY face element has no vertex_indices list");
  }

  const std::size_t nv = vertexEl->count;
  Mesh& m = out.mesh;
  std::vector<int> tri;
  std::vector<double> cornerUV;  // per-corner UVs from a face texcoord list
  std::vector<int> triUV;
  bool cornerUVComplete = faceTex >= 0;
  std::size_t shortFaces = 0;
  BodyReader body(path, data, headerEnd, *enc);
  std::vector<double> values;
  for (const Element& e : elements) {
    // Guard allocation against a header that declares more than the file can hold.
    const std::size_t perItem = *enc == Encoding::Ascii ? 2 * std::max<std::size_t>(1, e.props.size()) : e.minBytes();
    if (e.count > 0 && perItem > 0 && body.remaining() / perItem < e.count) {
      const std::size_t fit = body.remaining() / perItem;
      body.truncated(e, fit);
    }
    const bool isVertex = &e == vertexEl, isFace = &e == faceEl;
    if (isVertex) {
      m.V.resize(static_cast<Eigen::Index>(nv), 3);
      if (hasN) m.N.resize(static_cast<Eigen::Index>(nv), 3);
      if (hasC) m.C.resize(static_cast<Eigen::Index>(nv), 3);
      if (hasUV) m.TC.resize(static_cast<Eigen::Index>(nv), 2);
    }
    values.resize(e.props.size());
    std::vector<int> polygon, polygonUV;
    for (std::size_t item = 0; item < e.count; ++item) {
      for (std::size_t p = 0; p < e.props.size(); ++p) {
        const Property& prop = e.props[p];
        if (!prop.list) {
          values[p] = body.read(prop.type, e, item);
          continue;
        }
        const double n = body.read(prop.countType, e, item);
        if (n < 0 || n > 1e6)
          throw FileError(path,
                          e.name + " " + std::to_string(item) + " has a list of " + std::to_string(n) + " entries");
        const auto count = static_cast<std::size_t>(n);
        const bool idx = isFace && static_cast<int>(p) == faceIdx, tex = isFace && static_cast<int>(p) == faceTex;
        if (idx) polygon.clear();
        if (tex) polygonUV.clear();
        for (std::size_t k = 0; k < count; ++k) {
          const double v = body.read(prop.type, e, item);
          if (idx) {
            if (v < 0 || v >= static_cast<double>(nv))
              throw FileError(path, "face " + std::to_string(item) + " refers to vertex " +
                                        std::to_string(static_cast<long long>(v)) + ", but there are only " +
                                        std::to_string(nv) + " vertices");
            polygon.push_back(static_cast<int>(v));
          } else if (tex) {
            polygonUV.push_back(static_cast<int>(cornerUV.size()));
            cornerUV.push_back(v);
          }
        }
      }
      if (isVertex) {
        const auto r = static_cast<Eigen::Index>(item);
        m.V.row(r) << values[ix], values[iy], values[iz];
        if (hasN) m.N.row(r) << values[inx], values[iny], values[inz];
        if (hasC)
          m.C.row(r) << colourByte(values[ir], e.props[ir].type), colourByte(values[ig], e.props[ig].type),
              colourByte(values[ib], e.props[ib].type);
        if (hasUV) m.TC.row(r) << values[iu], values[iv];
      } else if (isFace) {
        if (polygon.size() < 3) {  // a point or an edge, not a face
          ++shortFaces;
          continue;
        }
        fanTriangulate(polygon, tri);
        if (faceTex >= 0) {
          if (polygonUV.size() != 2 * polygon.size()) {
            cornerUVComplete = false;
          } else {
            std::vector<int> corner(polygon.size());
            for (std::size_t k = 0; k < polygon.size(); ++k) corner[k] = polygonUV[2 * k] / 2;
            fanTriangulate(corner, triUV);
          }
        }
      }
    }
  }
  if (shortFaces > 0)
    out.warnings.push_back("ignored " + std::to_string(shortFaces) + " faces with fewer than 3 vertices");
  m.F = Eigen::Map<MatX3i>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  if (faceTex >= 0 && cornerUVComplete && !tri.empty()) {
    m.TC = Eigen::Map<MatX2d>(cornerUV.data(), static_cast<Eigen::Index>(cornerUV.size() / 2), 2);
    m.FTC = Eigen::Map<MatX3i>(triUV.data(), static_cast<Eigen::Index>(triUV.size() / 3), 3);
  } else if (hasUV) {
    m.FTC = m.F;
    if (faceTex >= 0) out.warnings.push_back("face texcoord lists do not match the faces; per-vertex UVs used");
  } else if (faceTex >= 0) {
    out.warnings.push_back("face texcoord lists do not match the faces; texture coordinates dropped");
  }
  if (!textureName.empty()) {
    out.textureFile = path.parent_path() / textureName;
    out.textureSource = "PLY comment TextureFile";
  }
  return out;
}

void writePly(const fs::path& path, const Mesh& mesh) {
  // Without seams the UVs go per vertex (s,t: what most tools read). With seams the vertices are NOT split: each face
  // carries its three corners' UVs in a `texcoord` list (MeshLab's layout), so the surface stays one connected mesh
  // and reads back with the same vertices and faces (editing and measurement need the topology).
  const PerVertexUvMesh split = splitAtUvSeams(mesh);
  const bool perCornerUv = mesh.hasUV() && split.V.rows() != mesh.V.rows();
  const MatX3d& V = mesh.V;
  const MatX3i& F = mesh.F;
  const bool uv = mesh.hasUV() && !perCornerUv, colours = mesh.hasColors(), normals = mesh.hasNormals();
  const fs::path texture = textureFileBeside(path, mesh);
  const bool writeTexture = mesh.hasTexture() && mesh.hasUV();
  if (writeTexture) writeImage(texture, mesh.texture);

  std::string h = "ply\nformat binary_little_endian 1.0\ncomment written by facebooth::io; units millimetres\n";
  if (writeTexture) h += "comment TextureFile " + texture.filename().string() + "\n";
  h += "element vertex " + std::to_string(V.rows()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colours) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (uv) h += "property float s\nproperty float t\n";
  h += "element face " + std::to_string(F.rows()) + "\nproperty list uchar int vertex_indices\n";
  if (perCornerUv) h += "property list uchar float texcoord\n";
  h += "end_header\n";

  std::string body;
  const std::size_t vertexBytes = 12 + (normals ? 12 : 0) + (colours ? 3 : 0) + (uv ? 8 : 0);
  body.reserve(static_cast<std::size_t>(V.rows()) * vertexBytes +
               static_cast<std::size_t>(F.rows()) * (perCornerUv ? 38 : 13));
  static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
  auto putFloat = [&](double v) {
    const float f = static_cast<float>(v);
    body.append(reinterpret_cast<const char*>(&f), 4);
  };
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    for (int k = 0; k < 3; ++k) putFloat(V(i, k));
    if (normals)
      for (int k = 0; k < 3; ++k) putFloat(mesh.N(i, k));
    if (colours)
      for (int k = 0; k < 3; ++k) body.push_back(static_cast<char>(mesh.C(i, k)));
    if (uv)
      for (int k = 0; k < 2; ++k) putFloat(split.UV(i, k));  // no seams: the copy is the mesh, in order
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    body.push_back(3);
    for (int k = 0; k < 3; ++k) {
      const std::int32_t idx = F(f, k);
      body.append(reinterpret_cast<const char*>(&idx), 4);
    }
    if (perCornerUv) {
      body.push_back(6);
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 2; ++c) putFloat(mesh.TC(mesh.FTC(f, k), c));
    }
  }
  writeAtomically(path, [&](std::ostream& out) {
    out.write(h.data(), static_cast<std::streamsize>(h.size()));
    out.write(body.data(), static_cast<std::streamsize>(body.size()));
  });
}

}  // namespace facebooth::io::detail
