#include "facebooth/io/atomic_file.hpp"

#include "facebooth/core/error.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <string>
#include <system_error>

namespace facebooth::io {

namespace fs = std::filesystem;

namespace {

fs::path temporaryBeside(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  const std::string name =
      "." + target.filename().string() + ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  return target.parent_path() / name;
}

void removeQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

void writeAtomically(const fs::path& target, const std::function<void(const fs::path& temporary)>& write) {
  if (target.filename().empty()) throw FileError(target, "cannot write: the path names no file");
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw FileError(target, "cannot write: folder " + folder.string() + " does not exist");
  if (fs::is_directory(target, ec)) throw FileError(target, "cannot write: a folder of that name exists");

  const fs::path temporary = temporaryBeside(target);
  try {
    write(temporary);
  } catch (...) {
    removeQuietly(temporary);
    throw;
  }
  if (!fs::exists(temporary, ec)) throw FileError(target, "write failed: the writer produced no file");
  fs::rename(temporary, target, ec);
  if (ec) {
    removeQuietly(temporary);
    throw FileError(target, "cannot replace the file: " + ec.message());
  }
}

void writeAtomically(const fs::path& target, const std::function<void(std::ostream& out)>& write) {
  writeAtomically(target, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(target, "cannot create a temporary file in " + temporary.parent_path().string());
    write(out);
    out.flush();
    if (!out) throw FileError(target, "write failed (disk full or I/O error)");
    out.close();
    if (out.fail()) throw FileError(target, "write failed while closing the file");
  });
}

void writeFileAtomically(const fs::path& target, std::string_view bytes) {
  writeAtomically(target,
                  [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

}  // namespace facebooth::io
