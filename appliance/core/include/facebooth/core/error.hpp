// Typed exceptions of the geometry layers (I/O, simulator, reconstruction, editing).
// They are caught at one boundary (the CLI's main, the service's request handler) and turned
// into a clear message and exit code. Hardware layers use Result<T> instead (result.hpp).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace facebooth {

// Input the caller gave us is unusable (bad parameter, malformed config value).
class InvalidInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file could not be read or written, or its content is malformed. The message names the
// file and the problem ("mesh.ply: truncated: expected 1200 vertices, file ends after 17").
class FileError : public std::runtime_error {
 public:
  FileError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem), file_(file), problem_(problem) {}
  const std::filesystem::path& file() const { return file_; }
  const std::string& problem() const { return problem_; }

 private:
  std::filesystem::path file_;
  std::string problem_;
};

// A numerical procedure failed (singular system, no convergence).
class SolverError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace facebooth
