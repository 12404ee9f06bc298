// SPDX-License-Identifier: MIT
// Durable writes to the filesystem, and checked reads of what was written: what the project
// writes so that a crash loses nothing it has reported written (maps, recordings, the e-stop
// latch), and reads so that nothing damaged, truncated, edited or swapped is ever misread.
//
// - replaceFileDurably / syncPath: write to a temporary file, fsync, rename, fsync the
//   directory.
// - Sealed YAML (map.yaml, recording.yaml): sealYaml() appends two lines,
//     sections: {name: 0x..., ...}   FNV-1a 64 of each top-level section's lines
//     checksum: 0x...                FNV-1a 64 of every byte above this line
//   checkSeal() refuses a file whose last line is not that checksum (truncated), whose bytes
//   differ from it (one changed byte is enough) or which repeats a top-level key, and names
//   the top-level section that changed. It knows nothing of the content: a new field is
//   covered by the seal without any change here.
// - Files named inside a directory (map blobs, recording frames): checkRelativeName()
//   accepts only a relative path below the directory (no '..', no absolute path, no empty
//   or '.' component); readRegularFile() lstat()s every component (no symbolic link, no
//   device, FIFO or socket: only directories and a regular file), compares the size with the
//   recorded one before reading a byte, then reads exactly that many bytes through a
//   descriptor opened with O_NOFOLLOW and checked again with fstat.
//
// Each caller throws its own error type (RecordingError, MapError, ...), so the helpers take
// it as a template argument or return what went wrong; messages start with the path at fault.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace linenav::core {

// fsync of a file (or, with directory = true, of a directory's entries). Returns why it
// failed ("cannot open to fsync: ...", "fsync failed: ..."), empty on success.
[[nodiscard]] std::string syncPath(const std::filesystem::path& path, bool directory = false);

template <class Error>
void syncPathOrThrow(const std::filesystem::path& path, bool directory = false) {
  if (const std::string why = syncPath(path, directory); !why.empty()) throw Error(path.string() + ": " + why);
}

// Replaces `file` with `text` so that a crash leaves either the old file or the new one:
// written to file + ".tmp", fsynced, renamed over `file`, then its directory fsynced.
template <class Error>
void replaceFileDurably(const std::filesystem::path& file, std::string_view text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw Error(tmp.string() + ": write failed");
  }
  syncPathOrThrow<Error>(tmp);
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw Error(file.string() + ": cannot rename into place: " + ec.message());
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  syncPathOrThrow<Error>(dir, true);
}

// How writeWholeFile() hands the bytes to the disk.
enum class WriteSync {
  none,       // left to the kernel's writeback
  writeback,  // writeback started at once (sync_file_range), not waited for: the data
              // streams to disk while the caller goes on, so a later syncfs() or fsync()
              // has little left to wait for; not durable by itself
  fsync,      // fsynced before returning: durable
};

// Writes `bytes` to a new file (created or truncated). Returns why it failed, empty on
// success.
[[nodiscard]] std::string writeWholeFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                                         WriteSync sync);

// FNV-1a 64: 0xcbf29ce484222325 for no bytes. `seed` continues a previous hash.
inline constexpr std::uint64_t kFnv1a64Offset = 0xcbf29ce484222325ULL;
[[nodiscard]] std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t seed = kFnv1a64Offset) noexcept;
[[nodiscard]] std::uint64_t fnv1a64(std::string_view text, std::uint64_t seed = kFnv1a64Offset) noexcept;
// "0x" and 16 lower-case hex digits, the form sealed files and manifests record.
[[nodiscard]] std::string hex64(std::uint64_t v);

// `text` (YAML whose top-level keys start at column 0, as yaml-cpp emits a block map) with
// the sections and checksum lines appended. The text must end with a newline.
[[nodiscard]] std::string sealYaml(std::string_view text);

struct SealCheck {
  bool ok = false;
  std::string field;           // "checksum", a section name, or empty
  std::string what;            // what differs, for a person
  std::size_t body_bytes = 0;  // the bytes above the seal, when ok: the YAML to parse
};
[[nodiscard]] SealCheck checkSeal(std::string_view text);
// True when the text has a top-level `checksum:` line anywhere (a file that had a seal).
[[nodiscard]] bool hasSealLine(std::string_view text);

// Empty when `name` is a relative path that stays inside its directory, else why not.
[[nodiscard]] std::string checkRelativeName(std::string_view name);

struct CheckedFile {
  std::vector<std::uint8_t> bytes;
  std::string error;  // empty on success; else starts with the path
};
// DIR/NAME must be a regular file of `expected_bytes`, reached without symbolic links.
// read = false checks only (lstat of every component, size), without opening the file.
[[nodiscard]] CheckedFile readRegularFile(const std::filesystem::path& dir, std::string_view name,
                                          std::uint64_t expected_bytes, bool read = true);
// Removes the directories in `parent` named `prefix` + PID (+ anything) that an atomic write
// left behind when it was killed: only real directories (not links) whose process is gone
// and that were last modified before `before`, so a write running beside this one keeps its
// own. Errors are ignored: these are leftovers. Returns how many were removed.
int removeStaleTemporaries(const std::filesystem::path& parent, std::string_view prefix,
                           std::filesystem::file_time_type before);

// Reads a file that must be a regular file (lstat: not a symbolic link, device or FIFO) of
// at most `max_bytes`; for the sealed YAML files themselves.
[[nodiscard]] CheckedFile readSmallFile(const std::filesystem::path& path, std::uint64_t max_bytes);

}  // namespace linenav::core
