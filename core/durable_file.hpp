// Durable writes to the filesystem: what the project writes so that a crash loses nothing
// it has reported written (maps, recordings, the e-stop latch).
//
// Each caller throws its own error type (RecordingError, MapError, ...), so the helpers take
// it as a template argument; the message always starts with the path at fault.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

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

}  // namespace linenav::core
