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

void writeFolderAtomically(const fs::path& dir, bool overwrite, std::string_view what,
                           const std::function<void(const fs::path& staging)>& fill) {
  const std::string noun(what);
  std::error_code ec;
  const bool exists = fs::exists(dir, ec);
  if (exists && !fs::is_directory(dir, ec)) throw FileError(dir, "exists and is not a folder");
  if (exists && !fs::is_empty(dir, ec) && !overwrite)
    throw FileError(dir, "exists and is not empty (choose another folder or allow overwriting)");
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) throw FileError(dir, "parent folder " + parent.string() + " does not exist");

  const fs::path staging = parent / ("." + dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code e;
      if (!p.empty()) fs::remove_all(p, e);
    }
  } cleanup{staging};
  try {
    fs::create_directories(staging);
    fill(staging);
  } catch (const fs::filesystem_error& e) {
    throw FileError(dir, "cannot write the " + noun + ": " + e.what());
  }

  // Swap into place: an existing folder is moved aside first and removed only after the rename succeeded.
  const fs::path old = parent / ("." + dir.filename().string() + ".old-" + std::to_string(::getpid()));
  if (exists) {
    fs::rename(dir, old, ec);
    if (ec) throw FileError(dir, "cannot move the existing folder aside: " + ec.message());
  }
  fs::rename(staging, dir, ec);
  if (ec) {
    std::error_code back;
    if (exists) fs::rename(old, dir, back);
    throw FileError(dir, "cannot move the new " + noun + " into place: " + ec.message());
  }
  cleanup.p.clear();
  if (exists) fs::remove_all(old, ec);
}

}  // namespace facebooth::io
