// VTK legacy polydata reader (.vtk, ASCII and BINARY, file versions up to 5.1). Own code:
// vtkPolyDataReader (VTK 9.1) crashes (SIGSEGV in vtkDataReader::ReadString) on a file cut
// after its POINTS block, and on a short POINTS block it returns uninitialised points with only a
// global warning.
#include "facebooth/core/error.hpp"
#include "formats.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>

namespace facebooth::io::detail {

namespace {

// A cursor over the file: keywords and ASCII numbers are whitespace-separated tokens; BINARY
// data is raw big-endian right after the keyword line.
class LegacyCursor {
 public:
  LegacyCursor(const fs::path& path, const std::string& data) : path_(path), data_(data) {}

  bool atEnd() {
    skipSpace();
    return pos_ >= data_.size();
  }
  std::string token(const std::string& what) {
    skipSpace();
    if (pos_ >= data_.size()) fail("truncated: file ends where " + what + " was expected");
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    return data_.substr(start, pos_ - start);
  }
  long long integer(const std::string& what) {
    const std::string t = token(what);
    long long v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < 0) fail("malformed " + what + " '" + t + "'");
    return v;
  }
  std::string restOfLine() {
    const std::size_t eol = data_.find('\n', pos_);
    std::string line = data_.substr(pos_, eol == std::string::npos ? std::string::npos : eol - pos_);
    pos_ = eol == std::string::npos ? data_.size() : eol + 1;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    return line;
  }
  // `count` values of VTK type `type` as doubles.
  std::vector<double> values(std::size_t count, const std::string& type, bool binary, const std::string& what) {
    const std::size_t size = typeSize(type, what);
    if (binary) {
      restOfLine();  // data starts on the next line
      if ((data_.size() - pos_) / size < count)
        fail("truncated: " + what + " declares " + std::to_string(count) + " values, the file holds " +
             std::to_string((data_.size() - pos_) / size));
    } else if ((data_.size() - pos_) / 2 + 1 < count) {
      fail("truncated: " + what + " declares " + std::to_string(count) + " values, the file is too short for them");
    }
    std::vector<double> out(count);
    for (std::size_t i = 0; i < count; ++i) out[i] = binary ? binaryValue(type, size) : asciiValue(what, count, i);
    return out;
  }
  [[noreturn]] void fail(const std::string& problem) const { throw FileError(path_, problem); }

 private:
  void skipSpace() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  }
  std::size_t typeSize(const std::string& t, const std::string& what) const {
    if (t == "unsigned_char" || t == "char") return 1;
    if (t == "unsigned_short" || t == "short") return 2;
    if (t == "unsigned_int" || t == "int" || t == "vtkIdType" || t == "float") return 4;
    if (t == "unsigned_long" || t == "long" || t == "vtktypeint64" || t == "vtktypeuint64" || t == "double") return 8;
    fail("unsupported data type '" + t + "' for " + what);
  }
  double asciiValue(const std::string& what, std::size_t count, std::size_t i) {
    skipSpace();
    if (pos_ >= data_.size())
      fail("truncated: " + what + " declares " + std::to_string(count) + " values, the file ends after " +
           std::to_string(i));
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    double v = 0;
    const auto r = std::from_chars(data_.data() + start, data_.data() + pos_, v);
    if (r.ec != std::errc() || r.ptr != data_.data() + pos_)
      fail("malformed number '" + data_.substr(start, std::min<std::size_t>(pos_ - start, 32)) + "' in " + what +
           " (value " + std::to_string(i) + " of " + std::to_string(count) + ")");
    return v;
  }
  double binaryValue(const std::string& t, std::size_t size) {
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, size);
    pos_ += size;
    if constexpr (std::endian::native == std::endian::little) std::reverse(b, b + size);  // files are big-endian
    if (t == "float") {
      float f;
      std::memcpy(&f, b, 4);
      return f;
    }
    if (t == "double") {
      double d;
      std::memcpy(&d, b, 8);
      return d;
    }
    if (t == "unsigned_char") return b[0];
    if (t == "char") return static_cast<std::int8_t>(b[0]);
    if (t == "unsigned_short") {
      std::uint16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    if (t == "short") {
      std::int16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    if (size == 4) {
      if (t == "unsigned_int") {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      std::int32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    if (t == "unsigned_long" || t == "vtktypeuint64") {
      std::uint64_t v;
      std::memcpy(&v, b, 8);
      return static_cast<double>(v);
    }
    std::int64_t v;
    std::memcpy(&v, b, 8);
    return static_cast<double>(v);
  }

  const fs::path& path_;
  const std::string& data_;
  std::size_t pos_ = 0;
};

// Cells of one VERTICES/LINES/POLYGONS/TRIANGLE_STRIPS section as point-index lists.
std::vector<std::vector<int>> readCells(LegacyCursor& in, const std::string& keyword, bool binary, bool v5,
                                        std::size_t points) {
  std::vector<std::vector<int>> cells;
  const auto a = static_cast<std::size_t>(in.integer(keyword + " count"));
  const auto b = static_cast<std::size_t>(in.integer(keyword + " size"));
  auto index = [&](double v, std::size_t cell) {
    if (v < 0 || v >= static_cast<double>(points))
      in.fail(keyword + " cell " + std::to_string(cell) + " refers to vertex " +
              std::to_string(static_cast<long long>(v)) + ", outside 0.." +
              std::to_string(points == 0 ? 0 : points - 1));
    return static_cast<int>(v);
  };
  if (v5) {  // OFFSETS (a = cells + 1) and CONNECTIVITY (b entries)
    if (in.token(keyword + " OFFSETS") != "OFFSETS") in.fail(keyword + ": OFFSETS expected (file version 5)");
    const std::vector<double> offsets = in.values(a, in.token("OFFSETS type"), binary, keyword + " OFFSETS");
    if (in.token(keyword + " CONNECTIVITY") != "CONNECTIVITY") in.fail(keyword + ": CONNECTIVITY expected");
    const std::vector<double> conn = in.values(b, in.token("CONNECTIVITY type"), binary, keyword + " CONNECTIVITY");
    for (std::size_t c = 0; c + 1 < offsets.size(); ++c) {
      if (offsets[c] > offsets[c + 1] || offsets[c + 1] > static_cast<double>(conn.size()))
        in.fail(keyword + " OFFSETS are not increasing within the CONNECTIVITY size");
      std::vector<int> cell;
      for (auto k = static_cast<std::size_t>(offsets[c]); k < static_cast<std::size_t>(offsets[c + 1]); ++k)
        cell.push_back(index(conn[k], c));
      cells.push_back(std::move(cell));
    }
    return cells;
  }
  // Versions < 5: b integers, each cell "k i1 .. ik".
  const std::vector<double> list = in.values(b, "int", binary, keyword);
  std::size_t p = 0;
  for (std::size_t c = 0; c < a; ++c) {
    if (p >= list.size())
      in.fail("truncated or malformed: " + keyword + " declares " + std::to_string(a) + " cells, its list holds " +
              std::to_string(c));
    const auto k = static_cast<std::size_t>(list[p++]);
    if (k > list.size() - p)
      in.fail("malformed: " + keyword + " cell " + std::to_string(c) + " runs past the declared list size");
    std::vector<int> cell(k);
    for (std::size_t j = 0; j < k; ++j) cell[j] = index(list[p++], c);
    cells.push_back(std::move(cell));
  }
  return cells;
}

}  // namespace

ParsedMesh readVtkLegacy(const fs::path& path) {
  const std::string bytes = readFileBytes(path);
  if (bytes.rfind("# vtk DataFile Version", 0) != 0)
    throw FileError(path, "not a VTK legacy file (it does not start with '# vtk DataFile Version')");
  LegacyCursor in(path, bytes);
  const std::string versionLine = in.restOfLine();
  const bool v5 = versionLine.find("Version 5") != std::string::npos;
  in.restOfLine();  // title
  const std::string encoding = in.token("ASCII or BINARY");
  if (encoding != "ASCII" && encoding != "BINARY")
    in.fail("third line must be ASCII or BINARY, found '" + encoding + "'");
  const bool binary = encoding == "BINARY";
  if (in.token("DATASET") != "DATASET") in.fail("DATASET line expected after " + encoding);
  const std::string dataset = in.token("dataset type");
  if (dataset != "POLYDATA") in.fail("VTK legacy dataset is " + dataset + "; only POLYDATA meshes are read");

  ParsedMesh out;
  out.format = std::string("VTK legacy ") + (binary ? "binary" : "ascii");
  Mesh& m = out.mesh;
  std::size_t points = 0;
  bool havePoints = false;
  std::vector<int> tri;
  std::size_t ignoredCells = 0;
  std::size_t attributeCount = 0;  // tuples in the current POINT_DATA/CELL_DATA section
  bool pointData = false;

  auto skipMetadata = [&] {  // "METADATA" ... up to an empty line
    while (!in.atEnd()) {
      const std::string line = in.restOfLine();
      if (line.empty()) break;
    }
  };
  while (!in.atEnd()) {
    const std::string key = in.token("a section keyword");
    if (key == "POINTS") {
      points = static_cast<std::size_t>(in.integer("POINTS count"));
      const std::string type = in.token("POINTS type");
      const std::vector<double> p = in.values(3 * points, type, binary, "POINTS");
      m.V = Eigen::Map<const MatX3d>(p.data(), static_cast<Eigen::Index>(points), 3);
      havePoints = true;
    } else if (key == "METADATA") {
      skipMetadata();
    } else if (key == "POLYGONS" || key == "TRIANGLE_STRIPS" || key == "LINES" || key == "VERTICES") {
      if (!havePoints) in.fail(key + " before POINTS");
      const auto cells = readCells(in, key, binary, v5, points);
      if (key == "POLYGONS") {
        for (const auto& c : cells) fanTriangulate(c, tri);
      } else if (key == "TRIANGLE_STRIPS") {
        for (const auto& c : cells)
          for (std::size_t k = 2; k < c.size(); ++k) {
            const bool odd = (k % 2) == 1;  // every other strip triangle is flipped to keep one orientation
            tri.insert(tri.end(), {c[odd ? k - 1 : k - 2], c[odd ? k - 2 : k - 1], c[k]});
          }
      } else {
        ignoredCells += cells.size();
      }
    } else if (key == "POINT_DATA" || key == "CELL_DATA") {
      attributeCount = static_cast<std::size_t>(in.integer(key + " count"));
      pointData = key == "POINT_DATA";
      if (pointData && attributeCount != points)
        in.fail("POINT_DATA declares " + std::to_string(attributeCount) + " values for " + std::to_string(points) +
                " points");
    } else if (key == "SCALARS") {
      const std::string name = in.token("SCALARS name"), type = in.token("SCALARS type");
      std::string next = in.restOfLine();
      int components = 1;
      if (const auto c = next.find_first_not_of(' '); c != std::string::npos)
        components = std::max(1, std::atoi(next.c_str() + c));
      if (in.token("LOOKUP_TABLE") != "LOOKUP_TABLE") in.fail("SCALARS " + name + ": LOOKUP_TABLE line expected");
      in.token("lookup table name");
      const std::vector<double> v =
          in.values(attributeCount * static_cast<std::size_t>(components), type, binary, "SCALARS " + name);
      if (pointData && type == "unsigned_char" && components >= 3 && m.C.rows() == 0) {
        m.C.resize(static_cast<Eigen::Index>(points), 3);
        for (std::size_t i = 0; i < points; ++i)
          for (int k = 0; k < 3; ++k)
            m.C(static_cast<Eigen::Index>(i), k) = static_cast<std::uint8_t>(v[i * components + k]);
      }
    } else if (key == "COLOR_SCALARS") {
      const std::string name = in.token("COLOR_SCALARS name");
      const auto components = static_cast<std::size_t>(in.integer("COLOR_SCALARS size"));
      const std::vector<double> v =
          in.values(attributeCount * components, binary ? "unsigned_char" : "float", binary, "COLOR_SCALARS " + name);
      if (pointData && components >= 3 && m.C.rows() == 0) {
        m.C.resize(static_cast<Eigen::Index>(points), 3);
        const double scale = binary ? 1.0 : 255.0;  // ASCII colour scalars are 0..1
        for (std::size_t i = 0; i < points; ++i)
          for (std::size_t k = 0; k < 3; ++k)
            m.C(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
                static_cast<std::uint8_t>(std::clamp(v[i * components + k] * scale + 0.5, 0.0, 255.0));
      }
    } else if (key == "LOOKUP_TABLE") {
      in.token("LOOKUP_TABLE name");
      const auto size = static_cast<std::size_t>(in.integer("LOOKUP_TABLE size"));
      in.values(4 * size, binary ? "unsigned_char" : "float", binary, "LOOKUP_TABLE");
    } else if (key == "NORMALS" || key == "VECTORS" || key == "TENSORS") {
      const std::string name = in.token(key + " name"), type = in.token(key + " type");
      const std::size_t per = key == "TENSORS" ? 9 : 3;
      const std::vector<double> v = in.values(attributeCount * per, type, binary, key + " " + name);
      if (key == "NORMALS" && pointData && m.N.rows() == 0)
        m.N = Eigen::Map<const MatX3d>(v.data(), static_cast<Eigen::Index>(points), 3);
    } else if (key == "TEXTURE_COORDINATES") {
      const std::string name = in.token("TEXTURE_COORDINATES name");
      const auto dim = static_cast<std::size_t>(in.integer("TEXTURE_COORDINATES dimension"));
      const std::string type = in.token("TEXTURE_COORDINATES type");
      if (dim < 1 || dim > 3) in.fail("TEXTURE_COORDINATES " + name + " has dimension " + std::to_string(dim));
      const std::vector<double> v = in.values(attributeCount * dim, type, binary, "TEXTURE_COORDINATES " + name);
      if (pointData && dim >= 2 && m.TC.rows() == 0) {
        m.TC.resize(static_cast<Eigen::Index>(points), 2);
        for (std::size_t i = 0; i < points; ++i) m.TC.row(static_cast<Eigen::Index>(i)) << v[i * dim], v[i * dim + 1];
      }
    } else if (key == "FIELD") {
      in.token("FIELD name");
      const auto arrays = in.integer("FIELD array count");
      for (long long a = 0; a < arrays; ++a) {
        std::string name = in.token("FIELD array name");
        if (name == "METADATA") {
          skipMetadata();
          name = in.token("FIELD array name");
        }
        const auto comps = static_cast<std::size_t>(in.integer("FIELD array components"));
        const auto tuples = static_cast<std::size_t>(in.integer("FIELD array tuples"));
        const std::string type = in.token("FIELD array type");
        if (comps != 0 && tuples > std::numeric_limits<std::size_t>::max() / comps)
          in.fail("FIELD array " + name + " is too large");
        in.values(comps * tuples, type, binary, "FIELD array " + name);
      }
    } else {
      in.fail("unknown or unsupported section '" + key.substr(0, 40) + "'");
    }
  }
  if (!havePoints) in.fail("no POINTS section");
  m.F = Eigen::Map<MatX3i>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  if (m.TC.rows() > 0) m.FTC = m.F;
  if (ignoredCells)
    out.warnings.push_back("ignored " + std::to_string(ignoredCells) + " line/vertex cells (not surface)");
  return out;
}

}  // namespace facebooth::io::detail
