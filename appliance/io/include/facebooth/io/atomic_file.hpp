// Atomic file replacement: write beside the target, then rename, so readers never see half a file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

namespace facebooth::io {

// Writes `target` through `write`, which receives a temporary path in the same folder and must
// create that file. Only when `write` returns normally is the temporary renamed over `target`
// (rename(2) is atomic within one file system); if `write` throws, the temporary is removed, the
// exception propagates and an existing `target` is left untouched.
// \throw FileError naming `target` when the folder does not exist or the rename fails.
void writeAtomically(const std::filesystem::path& target,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

// The same for a writer that produces bytes on a stream (opened in binary mode). A stream that
// reports failure after `write` (disk full, ...) counts as a failed write.
void writeAtomically(const std::filesystem::path& target, const std::function<void(std::ostream& out)>& write);

// Convenience: atomically replaces `target` with `bytes`.
void writeFileAtomically(const std::filesystem::path& target, std::string_view bytes);

// Atomic folder replacement: `fill` receives an empty staging folder beside `dir` (".<name>.partial-<pid>") and
// writes everything into it; only when it returns normally is the staging folder renamed to `dir`. A throwing
// `fill` leaves no staging folder and `dir` untouched. An existing non-empty `dir` is replaced only with
// `overwrite` (it is moved aside first and removed after the rename). `what` names the content in messages
// ("capture set", "scan"). \throw FileError (exists, no parent folder, rename failed); what `fill` throws.
void writeFolderAtomically(const std::filesystem::path& dir, bool overwrite, std::string_view what,
                           const std::function<void(const std::filesystem::path& staging)>& fill);

}  // namespace facebooth::io
