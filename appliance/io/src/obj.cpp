// Wavefront OBJ (+MTL) reader and writer. Own code: vtkOBJReader duplicates a vertex for every
// distinct (v, vt) corner, which would split the surface at each texture seam; here UVs stay per
// face corner (TC/FTC) and geometry stays shared.
#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"
#include "formats.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <string_view>

namespace facebooth::io::detail {

namespace {

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

bool parseDouble(std::string_view s, double& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parseInt(std::string_view s, long long& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Lines of a text file, without '\r' and comments; calls fn(lineNumber, words) for non-empty ones.
template <class Fn>
void forEachLine(const std::string& text, Fn&& fn) {
  std::size_t p = 0;
  int lineNo = 0;
  while (p < text.size()) {
    std::size_t eol = text.find('\n', p);
    if (eol == std::string::npos) eol = text.size();
    std::string_view line(text.data() + p, eol - p);
    ++lineNo;
    p = eol + 1;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
    auto words = splitWords(line);
    if (!words.empty()) fn(lineNo, words);
  }
}

std::string joinFrom(const std::vector<std::string_view>& w, std::size_t from) {
  std::string s;
  for (std::size_t i = from; i < w.size(); ++i) {
    if (!s.empty()) s += ' ';
    s += w[i];
  }
  std::replace(s.begin(), s.end(), '\\', '/');
  return s;
}

// The file name of a "map_Kd [-options] file" statement (options per the MTL spec).
std::string mapFileName(const std::vector<std::string_view>& w) {
  static const std::map<std::string_view, int> kFixedArgs = {{"-blendu", 1},  {"-blendv", 1}, {"-bm", 1},
                                                             {"-boost", 1},   {"-cc", 1},     {"-clamp", 1},
                                                             {"-imfchan", 1}, {"-mm", 2},     {"-texres", 1}};
  std::size_t i = 1;
  while (i < w.size() && w[i].size() > 1 && w[i][0] == '-') {
    if (auto it = kFixedArgs.find(w[i]); it != kFixedArgs.end()) {
      i += 1 + static_cast<std::size_t>(it->second);
    } else if (w[i] == "-o" || w[i] == "-s" || w[i] == "-t") {
      ++i;
      double d;
      for (int k = 0; k < 3 && i < w.size() && parseDouble(w[i], d); ++k) ++i;
    } else {
      break;
    }
  }
  return joinFrom(w, std::min(i, w.size()));
}

struct Corner {
  long long v = 0, t = 0, n = 0;  // 1-based as in the file, 0 = absent; negatives resolved later
};

}  // namespace

ParsedMesh readObj(const fs::path& path) {
  const std::string text = readFileBytes(path);
  if (text.find('\0') != std::string::npos) throw FileError(path, "not a text OBJ file (it contains binary data)");

  ParsedMesh out;
  out.format = "OBJ";
  std::vector<double> V, TC, N, C;
  std::size_t coloured = 0, vertices = 0;
  std::vector<int> F, FTC, FN;
  std::vector<int> triLine;  // source line of each triangle, for messages
  std::vector<std::string> mtllibs;
  std::vector<std::string> materialOrder;  // materials in order of first use by a face
  std::string currentMaterial;
  bool currentMaterialCounted = false;
  std::size_t facesWithoutUV = 0, facesWithUV = 0, facesWithoutN = 0, facesWithN = 0, shortFaces = 0;
  std::vector<long long> polyV, polyT, polyN;

  forEachLine(text, [&](int lineNo, const std::vector<std::string_view>& w) {
    auto bad = [&](const std::string& why) { throw FileError(path, "line " + std::to_string(lineNo) + ": " + why); };
    const std::string_view key = w[0];
    if (key == "v") {
      if (w.size() < 4) bad("vertex with fewer than 3 coordinates");
      double x[6];
      const std::size_t n = std::min<std::size_t>(w.size() - 1, 6);
      for (std::size_t k = 0; k < n; ++k)
        if (!parseDouble(w[k + 1], x[k])) bad("malformed vertex coordinate '" + std::string(w[k + 1]) + "'");
      V.insert(V.end(), x, x + 3);
      ++vertices;
      if (n == 6) {
        C.insert(C.end(), x + 3, x + 6);
        ++coloured;
      } else {
        C.insert(C.end(), 3, 0.0);
      }
    } else if (key == "vt") {
      if (w.size() < 2) bad("texture coordinate without values");
      double u = 0, v = 0;
      if (!parseDouble(w[1], u) || (w.size() > 2 && !parseDouble(w[2], v))) bad("malformed texture coordinate");
      TC.push_back(u);
      TC.push_back(v);
    } else if (key == "vn") {
      if (w.size() < 4) bad("normal with fewer than 3 components");
      double x[3];
      for (int k = 0; k < 3; ++k)
        if (!parseDouble(w[k + 1], x[k])) bad("malformed normal");
      N.insert(N.end(), x, x + 3);
    } else if (key == "f") {
      polyV.clear();
      polyT.clear();
      polyN.clear();
      for (std::size_t i = 1; i < w.size(); ++i) {
        const std::string_view c = w[i];
        const std::size_t s1 = c.find('/');
        const std::size_t s2 = s1 == std::string_view::npos ? s1 : c.find('/', s1 + 1);
        long long v = 0, t = 0, n = 0;
        if (!parseInt(c.substr(0, s1), v) || v == 0) bad("malformed face corner '" + std::string(c) + "'");
        if (s1 != std::string_view::npos) {
          const std::string_view ts =
              c.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
          if (!ts.empty() && (!parseInt(ts, t) || t == 0)) bad("malformed face corner '" + std::string(c) + "'");
          if (s2 != std::string_view::npos && !parseInt(c.substr(s2 + 1), n))
            bad("malformed face corner '" + std::string(c) + "'");
        }
        // Negative indices count back from the last element defined so far.
        if (v < 0) v += static_cast<long long>(vertices) + 1;
        if (t < 0) t += static_cast<long long>(TC.size() / 2) + 1;
        if (n < 0) n += static_cast<long long>(N.size() / 3) + 1;
        if (v <= 0) bad("face refers to a vertex before the first one");
        polyV.push_back(v - 1);
        polyT.push_back(t - 1);
        polyN.push_back(n - 1);
      }
      if (polyV.size() < 3) {
        ++shortFaces;
        return;
      }
      const bool allT = std::all_of(polyT.begin(), polyT.end(), [](long long t) { return t >= 0; });
      const bool allN = std::all_of(polyN.begin(), polyN.end(), [](long long n) { return n >= 0; });
      allT ? ++facesWithUV : ++facesWithoutUV;
      allN ? ++facesWithN : ++facesWithoutN;
      if (!currentMaterialCounted) {
        if (std::find(materialOrder.begin(), materialOrder.end(), currentMaterial) == materialOrder.end())
          materialOrder.push_back(currentMaterial);
        currentMaterialCounted = true;
      }
      std::vector<int> pv(polyV.begin(), polyV.end()), pt(polyT.size()), pn(polyN.size());
      for (std::size_t k = 0; k < pt.size(); ++k) {
        pt[k] = allT ? static_cast<int>(polyT[k]) : -1;
        pn[k] = allN ? static_cast<int>(polyN[k]) : -1;
      }
      const std::size_t before = F.size();
      fanTriangulate(pv, F);
      fanTriangulate(pt, FTC);
      fanTriangulate(pn, FN);
      triLine.insert(triLine.end(), (F.size() - before) / 3, lineNo);
    } else if (key == "mtllib") {
      if (w.size() >= 2) mtllibs.push_back(joinFrom(w, 1));
    } else if (key == "usemtl") {
      currentMaterial = w.size() >= 2 ? joinFrom(w, 1) : std::string();
      currentMaterialCounted = false;
    }
    // o, g, s, l, p, curves and anything else: not needed for a triangle mesh.
  });

  if (vertices == 0) throw FileError(path, "no vertices (no 'v' lines: not an OBJ mesh?)");
  const auto nv = static_cast<Eigen::Index>(vertices);
  const auto ntc = static_cast<long long>(TC.size() / 2), nn = static_cast<long long>(N.size() / 3);
  for (std::size_t i = 0; i < F.size(); ++i) {
    const int line = triLine[i / 3];
    if (F[i] >= nv)
      throw FileError(path, "line " + std::to_string(line) + ": face refers to vertex " + std::to_string(F[i] + 1) +
                                ", but there are only " + std::to_string(nv) + " vertices");
    if (FTC[i] >= ntc)
      throw FileError(path, "line " + std::to_string(line) + ": face refers to texture coordinate " +
                                std::to_string(FTC[i] + 1) + ", but there are only " + std::to_string(ntc));
    if (FN[i] >= nn)
      throw FileError(path, "line " + std::to_string(line) + ": face refers to normal " + std::to_string(FN[i] + 1) +
                                ", but there are only " + std::to_string(nn));
  }
  if (shortFaces) out.warnings.push_back("ignored " + std::to_string(shortFaces) + " faces with fewer than 3 corners");

  Mesh& m = out.mesh;
  m.V = Eigen::Map<MatX3d>(V.data(), nv, 3);
  const auto nt = static_cast<Eigen::Index>(F.size() / 3);
  m.F = Eigen::Map<MatX3i>(F.data(), nt, 3);
  if (coloured == vertices) {
    const double top = *std::max_element(C.begin(), C.end());
    const double scale = top <= 1.0 ? 255.0 : 1.0;  // 0..1 is the common convention, some tools write 0..255
    m.C.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k)
        m.C(i, k) = static_cast<std::uint8_t>(std::clamp(std::lround(C[3 * i + k] * scale), 0L, 255L));
  } else if (coloured > 0) {
    out.warnings.push_back("only " + std::to_string(coloured) + " of " + std::to_string(vertices) +
                           " vertices have colours; colours dropped");
  }
  if (facesWithUV > 0) {
    m.TC = Eigen::Map<MatX2d>(TC.data(), ntc, 2);
    if (facesWithoutUV > 0) {
      // Corners without vt share one extra coordinate, so FTC stays complete.
      m.TC.conservativeResize(ntc + 1, 2);
      m.TC.row(ntc) << 0, 0;
      for (int& t : FTC)
        if (t < 0) t = static_cast<int>(ntc);
      out.warnings.push_back(std::to_string(facesWithoutUV) +
                             " faces have no texture coordinates; their corners use uv (0,0)");
    }
    m.FTC = Eigen::Map<MatX3i>(FTC.data(), nt, 3);
  }
  if (facesWithN > 0 && facesWithoutN == 0) {
    m.N = MatX3d::Zero(nv, 3);
    for (std::size_t i = 0; i < F.size(); ++i)
      for (int k = 0; k < 3; ++k) m.N(F[i], k) += N[3 * static_cast<std::size_t>(FN[i]) + k];
    for (Eigen::Index i = 0; i < nv; ++i) {
      const double len = m.N.row(i).norm();
      if (len > 0) m.N.row(i) /= len;
    }
  } else if (facesWithN > 0) {
    out.warnings.push_back(std::to_string(facesWithoutN) + " faces have no normals; normals dropped");
  }

  // Materials: the texture of the first used material that has a map_Kd.
  std::map<std::string, std::string> mapKd;
  for (const std::string& lib : mtllibs) {
    const fs::path mtl = path.parent_path() / lib;
    std::error_code ec;
    if (!fs::is_regular_file(mtl, ec)) {
      out.warnings.push_back("material library " + mtl.string() + " named by mtllib does not exist; materials ignored");
      continue;
    }
    const std::string mtlText = readFileBytes(mtl);
    std::string material;
    forEachLine(mtlText, [&](int, const std::vector<std::string_view>& w) {
      if (w[0] == "newmtl")
        material = joinFrom(w, 1);
      else if (w[0] == "map_Kd" && w.size() >= 2 && !mapKd.count(material))
        mapKd[material] = mapFileName(w);
    });
  }
  for (const std::string& material : materialOrder) {
    auto it = mapKd.find(material);
    if (it == mapKd.end() || it->second.empty()) continue;
    const fs::path texture = path.parent_path() / it->second;
    if (out.textureFile.empty()) {
      out.textureFile = texture;
      out.textureSource = "MTL map_Kd of material '" + material + "'";
    } else if (texture != out.textureFile) {
      out.warnings.push_back("material '" + material + "' has its own texture " + it->second +
                             "; only one texture per mesh is kept (" + out.textureFile.filename().string() + ")");
    }
  }
  return out;
}

namespace {

void appendNumber(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  s.append(buf, r.ptr);
}

}  // namespace

void writeObj(const fs::path& path, const Mesh& mesh) {
  const bool uv = mesh.hasUV(), colours = mesh.hasColors(), normals = mesh.hasNormals();
  const bool texture = mesh.hasTexture() && uv;
  fs::path mtl = path;
  mtl.replace_extension(".mtl");
  const fs::path image = textureFileBeside(path, mesh);
  if (texture) writeImage(image, mesh.texture);
  writeFileAtomically(mtl, "# written by facebooth::io\nnewmtl material0\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\n" +
                               (texture ? "map_Kd " + image.filename().string() + "\n" : std::string()));

  std::string s;
  s.reserve(static_cast<std::size_t>(mesh.V.rows()) * 48 + static_cast<std::size_t>(mesh.F.rows()) * 40);
  s += "# written by facebooth::io; units millimetres\nmtllib " + mtl.filename().string() + "\nusemtl material0\n";
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    s += 'v';
    for (int k = 0; k < 3; ++k) s += ' ', appendNumber(s, mesh.V(i, k));
    if (colours)
      for (int k = 0; k < 3; ++k) s += ' ', appendNumber(s, mesh.C(i, k) / 255.0);
    s += '\n';
  }
  if (uv)
    for (Eigen::Index i = 0; i < mesh.TC.rows(); ++i) {
      s += "vt ";
      appendNumber(s, mesh.TC(i, 0));
      s += ' ';
      appendNumber(s, mesh.TC(i, 1));
      s += '\n';
    }
  if (normals)
    for (Eigen::Index i = 0; i < mesh.N.rows(); ++i) {
      s += "vn";
      for (int k = 0; k < 3; ++k) s += ' ', appendNumber(s, mesh.N(i, k));
      s += '\n';
    }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    s += 'f';
    for (int k = 0; k < 3; ++k) {
      s += ' ';
      s += std::to_string(mesh.F(f, k) + 1);
      if (uv || normals) s += '/';
      if (uv) s += std::to_string(mesh.FTC(f, k) + 1);
      if (normals) s += '/' + std::to_string(mesh.F(f, k) + 1);
    }
    s += '\n';
  }
  writeFileAtomically(path, s);
}

}  // namespace facebooth::io::detail
