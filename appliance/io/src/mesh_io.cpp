#include "facebooth/io/mesh_io.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/io/image_io.hpp"
#include "formats.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace facebooth::io {

namespace fs = std::filesystem;

namespace {

// The texture for a .vtk file, which cannot name one: "<stem>.png/.jpg" beside it.
fs::path sameStemImage(const fs::path& meshPath) {
  for (const char* ext : {".png", ".jpg", ".jpeg", ".PNG", ".JPG"}) {
    fs::path candidate = meshPath;
    candidate.replace_extension(ext);
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate;
  }
  return {};
}

double scaleFor(const fs::path& path, const ReadOptions& options, const detail::ParsedMesh& parsed,
                std::string& sentence) {
  char buffer[160];
  if (options.mmPerUnit < 0 || std::isnan(options.mmPerUnit))
    throw InvalidInputError("ReadOptions::mmPerUnit must be > 0 (or 0 to use ReadOptions::units) for " + path.string());
  if (options.mmPerUnit > 0) {
    std::snprintf(buffer, sizeof buffer, "explicit scale: x%g mm per file unit", options.mmPerUnit);
    sentence = buffer;
    return options.mmPerUnit;
  }
  switch (options.units) {
    case Units::Auto: {
      const UnitGuess guess = guessUnits(parsed.mesh);
      sentence = guess.sentence;
      return guess.mmPerUnit;
    }
    case Units::FormatDefault:
      if (parsed.metres) {
        sentence = "format default: glTF coordinates are metres (x1000)";
        return 1000;
      }
      sentence = "format default: coordinates taken as millimetres (x1)";
      return 1;
    default: {
      const double f = millimetresPer(options.units);
      std::snprintf(buffer, sizeof buffer, "units given by the caller: x%g mm per file unit", f);
      sentence = buffer;
      return f;
    }
  }
}

}  // namespace

namespace detail {

std::string readFileBytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "file does not exist");
  if (fs::is_directory(path, ec)) throw FileError(path, "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open the file for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw FileError(path, "read error");
  if (bytes.empty()) throw FileError(path, "file is empty");
  return bytes;
}

fs::path textureFileBeside(const fs::path& meshPath, const Mesh& mesh) {
  const fs::path named(mesh.textureName);
  if (!named.empty() && named == named.filename() && lowerExtension(named) == ".png" && named != meshPath.filename())
    return meshPath.parent_path() / named;
  fs::path p = meshPath;
  p.replace_extension(".png");
  return p;
}

}  // namespace detail

Mesh readMesh(const fs::path& path, const ReadOptions& options, ReadReport* reportOut) {
  ReadReport report;
  const std::string ext = detail::lowerExtension(path);
  detail::ParsedMesh parsed;
  if (ext == ".ply") {
    parsed = detail::readPly(path);
  } else if (ext == ".obj") {
    parsed = detail::readObj(path);
  } else if (ext == ".stl") {
    parsed = detail::readStl(path);
  } else if (ext == ".vtk") {
    parsed = detail::readVtkLegacy(path);
  } else if (ext == ".gltf" || ext == ".glb") {
    parsed = detail::readGltf(path, ext == ".glb", options.loadTexture && options.texture.empty());
  } else {
    throw FileError(path, "unknown mesh file extension '" + ext + "' (readable: .ply .obj .stl .vtk .gltf .glb)");
  }
  report.format = parsed.format;
  report.warnings = std::move(parsed.warnings);
  Mesh& mesh = parsed.mesh;

  detail::checkAndClean(path, mesh, report);

  if (!options.toYUp.allFinite() || !(options.toYUp * options.toYUp.transpose()).isIdentity(1e-9) ||
      !(std::abs(options.toYUp.determinant() - 1.0) < 1e-9))
    throw InvalidInputError("ReadOptions::toYUp must be a rotation (orthonormal, determinant +1) for " + path.string());
  if (!options.toYUp.isIdentity()) transform(mesh, options.toYUp, Eigen::Vector3d::Zero());

  report.mmPerUnit = scaleFor(path, options, parsed, report.unitsSentence);
  if (report.mmPerUnit != 1) mesh.V *= report.mmPerUnit;

  // Texture: the caller's choice first, then what the file names, then (.vtk) a same-stem image.
  fs::path texture = parsed.textureFile;
  std::string source = parsed.textureSource;
  if (!options.texture.empty()) {
    texture = options.texture.is_absolute() ? options.texture : path.parent_path() / options.texture;
    source = "ReadOptions::texture";
    parsed.textureLoaded = false;
    mesh.texture.release();
  } else if (texture.empty() && !parsed.textureLoaded && ext == ".vtk") {
    texture = sameStemImage(path);
    source = "same-stem image beside the .vtk file";
  }
  if (!texture.empty()) mesh.textureName = texture.filename().string();
  if (parsed.textureLoaded) {
    report.textureFile = texture;
  } else if (!texture.empty() && options.loadTexture) {
    std::error_code ec;
    if (!fs::is_regular_file(texture, ec))
      throw FileError(path, "texture file " + texture.string() + " (named by " + source + ") does not exist");
    try {
      mesh.texture = readImage(texture);
    } catch (const FileError& e) {
      throw FileError(path, "texture named by " + source + " is unusable: " + e.what());
    }
    report.textureFile = texture;
  }
  if (mesh.hasTexture() && !mesh.hasUV())
    report.warnings.push_back("the mesh has a texture but no texture coordinates");

  try {
    validate(mesh);
  } catch (const InvalidInputError& e) {
    throw FileError(path, e.what());
  }
  for (const std::string& w : report.warnings) logger("io")->warn("{}: {}", path.string(), w);
  logger("io")->debug("{}: {} vertices, {} faces, {}; {}", path.string(), mesh.V.rows(), mesh.F.rows(), report.format,
                      report.unitsSentence);
  if (reportOut) *reportOut = std::move(report);
  return std::move(parsed.mesh);
}

void writeMesh(const fs::path& path, const Mesh& mesh) {
  const std::string ext = detail::lowerExtension(path);
  if (ext != ".ply" && ext != ".obj" && ext != ".stl" && ext != ".glb")
    throw FileError(path, "unknown mesh file extension '" + ext + "' for writing (writable: .ply .obj .stl .glb)");
  try {
    validate(mesh);
  } catch (const InvalidInputError& e) {
    throw FileError(path, std::string("refusing to write an invalid mesh: ") + e.what());
  }
  if (ext == ".ply")
    detail::writePly(path, mesh);
  else if (ext == ".obj")
    detail::writeObj(path, mesh);
  else if (ext == ".stl")
    detail::writeStl(path, mesh);
  else
    detail::writeGlb(path, mesh);
}

}  // namespace facebooth::io
