// Private: the per-format readers and writers behind readMesh/writeMesh, and shared helpers.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/io/mesh_io.hpp"

#include <cctype>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace facebooth::io::detail {

namespace fs = std::filesystem;

// ".PLY" -> ".ply": formats are chosen by extension, case-insensitively.
inline std::string lowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// What a format reader hands back before the common checks, units and texture loading.
struct ParsedMesh {
  Mesh mesh;                   // in the file's units
  std::string format;          // for ReadReport::format
  fs::path textureFile;        // the texture image the file names, resolved ("" = none)
  std::string textureSource;   // who names it, for messages ("MTL map_Kd", "PLY comment TextureFile")
  bool textureLoaded = false;  // the reader filled mesh.texture itself (glTF embeds images)
  bool metres = false;         // the format's default unit is metres (glTF)
  std::vector<std::string> warnings;
};

ParsedMesh readPly(const fs::path& path);
ParsedMesh readObj(const fs::path& path);
ParsedMesh readStl(const fs::path& path);
ParsedMesh readVtkLegacy(const fs::path& path);
ParsedMesh readGltf(const fs::path& path, bool binary, bool loadTexture);

void writePly(const fs::path& path, const Mesh& mesh);
void writeObj(const fs::path& path, const Mesh& mesh);
void writeStl(const fs::path& path, const Mesh& mesh);
void writeGlb(const fs::path& path, const Mesh& mesh);

// The whole file; \throw FileError if it does not exist, is a folder, cannot be read or is empty.
std::string readFileBytes(const fs::path& path);

// The common checks of mesh_io.hpp: throws FileError for unusable input, removes degenerate and
// duplicate faces (counted in `report`, with warnings).
void checkAndClean(const fs::path& path, Mesh& mesh, ReadReport& report);

// A copy with one vertex per distinct (vertex, texture coordinate) pair, for formats whose UVs
// are per vertex (PLY s,t; glTF). Without UVs the copy equals the mesh.
struct PerVertexUvMesh {
  MatX3d V;
  MatX3i F;
  MatX2d UV;                // one row per vertex of V; empty without UVs
  MatX3u8 C;                // empty without colours
  MatX3d N;                 // empty without normals
  std::vector<int> source;  // output vertex -> input vertex
};
PerVertexUvMesh splitAtUvSeams(const Mesh& mesh);

// The texture file the writers put beside `meshPath`: mesh.textureName when it is a bare *.png file name, else
// "<stem>.png".
fs::path textureFileBeside(const fs::path& meshPath, const Mesh& mesh);

// Fan triangulation of a polygon (corner indices), appended to `out` as rows of three.
template <class Index>
void fanTriangulate(const std::vector<Index>& polygon, std::vector<Index>& out) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
    out.push_back(polygon[0]);
    out.push_back(polygon[k]);
    out.push_back(polygon[k + 1]);
  }
}

}  // namespace facebooth::io::detail
