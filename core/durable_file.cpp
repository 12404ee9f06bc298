// SPDX-License-Identifier: MIT
// Durable writes and checked reads; see durable_file.hpp.
#include "linenav/core/durable_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <map>
#include <utility>

namespace linenav::core {

namespace {

std::string errnoText(int err) {
  return std::strerror(err);
}

// Closes a descriptor when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd = -1) noexcept : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd& operator=(Fd&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }
  [[nodiscard]] int get() const noexcept { return fd_; }

 private:
  int fd_;
};

// What kind of thing a non-regular file is, for the message.
std::string kindOf(mode_t mode) {
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISDIR(mode)) return "a directory";
  return "not a regular file";
}

std::string sizeMismatch(std::uint64_t actual, std::uint64_t expected) {
  return std::to_string(actual) + " bytes but " + std::to_string(expected) + " were recorded" +
         (actual < expected ? " (truncated)" : " (extra data)");
}

// Reads exactly `n` bytes, then checks that nothing follows.
std::string readExactly(int fd, std::vector<std::uint8_t>& out, std::uint64_t n) {
  out.resize(static_cast<std::size_t>(n));
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t r = ::read(fd, out.data() + done, out.size() - done);
    if (r < 0) {
      if (errno == EINTR) continue;
      return "read failed: " + errnoText(errno);
    }
    if (r == 0) return "shrank to " + std::to_string(done) + " bytes while being read";
    done += static_cast<std::size_t>(r);
  }
  std::uint8_t extra = 0;
  ssize_t r = 0;
  do {
    r = ::read(fd, &extra, 1);
  } while (r < 0 && errno == EINTR);
  if (r != 0) return "grew while being read";
  return {};
}

// Top-level key of a line, or empty for an indented line, a comment or a sequence item.
std::string_view topLevelKey(std::string_view line) {
  if (line.empty() || line[0] == ' ' || line[0] == '\t' || line[0] == '#' || line[0] == '-' || line[0] == '\r') {
    return {};
  }
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return {};
  return line.substr(0, colon);
}

struct Sections {
  std::vector<std::pair<std::string, std::uint64_t>> hashes;  // in file order
  std::string duplicate;                                      // a key seen twice
};

// FNV-1a 64 of each top-level section: from its key's line to the next key's line. Lines
// before the first key (the file's comment) are left to the whole-file checksum.
Sections sectionHashes(std::string_view text) {
  Sections s;
  std::map<std::string, bool, std::less<>> seen;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    end = end == std::string_view::npos ? text.size() : end + 1;
    const std::string_view line = text.substr(pos, end - pos);
    const std::string_view key = topLevelKey(line);
    if (!key.empty()) {
      if (seen.count(key) != 0 && s.duplicate.empty()) s.duplicate = std::string(key);
      seen.emplace(std::string(key), true);
      s.hashes.emplace_back(std::string(key), kFnv1a64Offset);
    }
    if (!s.hashes.empty()) s.hashes.back().second = fnv1a64(line, s.hashes.back().second);
    pos = end;
  }
  return s;
}

constexpr std::string_view kSectionsKey = "sections: {";
constexpr std::string_view kChecksumKey = "checksum: ";

bool isHex64(std::string_view v) {
  if (v.size() != 18 || v.substr(0, 2) != "0x") return false;
  for (char c : v.substr(2)) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

// "sections: {a: 0x.., b: 0x..}" -> pairs; empty when the line is not of that form.
std::vector<std::pair<std::string, std::string>> parseSections(std::string_view line) {
  std::vector<std::pair<std::string, std::string>> out;
  if (line.substr(0, kSectionsKey.size()) != kSectionsKey || line.size() < kSectionsKey.size() + 2 ||
      line.substr(line.size() - 2) != "}\n") {
    return {};
  }
  std::string_view body = line.substr(kSectionsKey.size(), line.size() - kSectionsKey.size() - 2);
  while (!body.empty()) {
    const std::size_t comma = body.find(", ");
    const std::string_view item = body.substr(0, comma);
    const std::size_t colon = item.find(": ");
    if (colon == std::string_view::npos) return {};
    out.emplace_back(std::string(item.substr(0, colon)), std::string(item.substr(colon + 2)));
    body = comma == std::string_view::npos ? std::string_view() : body.substr(comma + 2);
  }
  return out;
}

}  // namespace

std::string syncPath(const std::filesystem::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) return std::string("cannot open to fsync: ") + std::strerror(errno);
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (r != 0) return std::string("fsync failed: ") + std::strerror(err);
  return {};
}

std::string writeWholeFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes, WriteSync sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create: " + errnoText(errno);
  std::string why;
  std::size_t done = 0;
  while (done < bytes.size() && why.empty()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno != EINTR) why = "write failed: " + errnoText(errno);
      continue;
    }
    done += static_cast<std::size_t>(n);
  }
  if (why.empty() && sync == WriteSync::fsync && ::fsync(fd) != 0) why = "fsync failed: " + errnoText(errno);
  if (why.empty() && sync == WriteSync::writeback) (void)::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);
  // close() reports write-back errors of some filesystems (NFS): they count.
  if (::close(fd) != 0 && why.empty()) why = "close failed: " + errnoText(errno);
  return why;
}

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t h) noexcept {
  for (std::uint8_t b : bytes) {
    h ^= b;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t fnv1a64(std::string_view text, std::uint64_t seed) noexcept {
  return fnv1a64(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), seed);
}

std::string hex64(std::uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, v);
  return buf;
}

std::string sealYaml(std::string_view text) {
  std::string out(text);
  if (out.empty() || out.back() != '\n') out.push_back('\n');
  const Sections s = sectionHashes(out);
  std::string line(kSectionsKey);
  for (std::size_t i = 0; i < s.hashes.size(); ++i) {
    if (i > 0) line += ", ";
    line += s.hashes[i].first + ": " + hex64(s.hashes[i].second);
  }
  line += "}\n";
  out += line;
  out += std::string(kChecksumKey) + hex64(fnv1a64(out)) + "\n";
  return out;
}

bool hasSealLine(std::string_view text) {
  if (text.substr(0, kChecksumKey.size()) == kChecksumKey) return true;
  // Searched as a line start by hand: `"\n" + std::string` makes GCC 12 at -O3 report a
  // bogus -Wrestrict inside basic_string (GCC bug 105329), as in image_import.cpp.
  for (std::size_t at = text.find(kChecksumKey); at != std::string_view::npos; at = text.find(kChecksumKey, at + 1)) {
    if (at > 0 && text[at - 1] == '\n') return true;
  }
  return false;
}

SealCheck checkSeal(std::string_view text) {
  SealCheck c;
  c.field = "checksum";
  if (text.empty()) {
    c.what = "the file is empty";
    return c;
  }
  // The last line, without its newline.
  const bool whole = text.back() == '\n';
  const std::string_view trimmed = whole ? text.substr(0, text.size() - 1) : text;
  const std::size_t last_nl = trimmed.rfind('\n');
  const std::size_t last_start = last_nl == std::string_view::npos ? 0 : last_nl + 1;
  const std::string_view last = trimmed.substr(last_start);
  if (!whole || last.substr(0, kChecksumKey.size()) != kChecksumKey || !isHex64(last.substr(kChecksumKey.size()))) {
    if (hasSealLine(text.substr(0, last_start))) {
      c.what = "the checksum line is not the file's last line (" + std::to_string(text.size() - last_start) +
               " bytes follow it): data was appended or the file was damaged";
    } else {
      c.what = "missing: the file ends at byte " + std::to_string(text.size()) +
               " without its checksum line: it was cut short (truncated), or not written by linenav";
    }
    return c;
  }
  const std::string recorded(last.substr(kChecksumKey.size()));
  const std::string_view sealed = text.substr(0, last_start);
  // The sections line is the one before the checksum.
  const std::size_t sections_nl = sealed.size() >= 2 ? sealed.rfind('\n', sealed.size() - 2) : std::string_view::npos;
  const std::size_t sections_start = sections_nl == std::string_view::npos ? 0 : sections_nl + 1;
  const std::string_view body = sealed.substr(0, sections_start);
  const Sections now = sectionHashes(body);
  if (!now.duplicate.empty()) {
    c.field = now.duplicate;
    c.what = "appears twice at the top level";
    return c;
  }
  const std::string actual = hex64(fnv1a64(sealed));
  if (actual == recorded) {
    c.ok = true;
    c.field.clear();
    c.body_bytes = body.size();
    return c;
  }
  // Name the section that changed, from the per-section hashes written beside the checksum.
  const auto written = parseSections(sealed.substr(sections_start));
  if (written.empty()) {
    c.what = "the file's FNV-1a 64 is " + actual + " but its checksum line says " + recorded +
             ", and the sections line above it is damaged: the file was changed after it was written";
    return c;
  }
  std::map<std::string, std::string> want(written.begin(), written.end());
  for (const auto& [name, hash] : now.hashes) {
    const auto it = want.find(name);
    if (it == want.end()) {
      c.field = name;
      c.what = "was added after the file was written (the checksum does not cover it)";
      return c;
    }
    if (it->second != hex64(hash)) {
      c.field = name;
      c.what = "changed after the file was written (its FNV-1a 64 is " + hex64(hash) + ", recorded " + it->second +
               "): the file is damaged or was edited";
      return c;
    }
    want.erase(it);
  }
  if (!want.empty()) {
    c.field = want.begin()->first;
    c.what = "is missing: the file lost it after it was written";
    return c;
  }
  c.what = "the file's FNV-1a 64 is " + actual + " but its checksum line says " + recorded +
           ": its leading comment, its sections line or the checksum itself was changed";
  return c;
}

std::string checkRelativeName(std::string_view name) {
  if (name.empty()) return "an empty name";
  if (name.find('\0') != std::string_view::npos) return "contains a NUL byte";
  if (name.front() == '/') return "an absolute path: files must be named relative to the directory, inside it";
  std::size_t pos = 0;
  while (pos <= name.size()) {
    const std::size_t slash = name.find('/', pos);
    const std::string_view part =
        name.substr(pos, slash == std::string_view::npos ? std::string_view::npos : slash - pos);
    if (part.empty()) return "has an empty path component ('//' or a trailing '/')";
    if (part == "..") return "'..' would leave the directory: files must be inside it";
    if (part == ".") return "has a '.' component: name the file plainly";
    if (slash == std::string_view::npos) break;
    pos = slash + 1;
  }
  return {};
}

CheckedFile readRegularFile(const std::filesystem::path& dir, std::string_view name, std::uint64_t expected_bytes,
                            bool read) {
  CheckedFile out;
  if (const std::string why = checkRelativeName(name); !why.empty()) {
    out.error = std::string(name) + ": " + why;
    return out;
  }
  Fd at(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (at.get() < 0) {
    out.error = dir.string() + ": cannot open the directory: " + errnoText(errno);
    return out;
  }
  std::size_t pos = 0;
  std::string prefix = dir.string();
  while (true) {
    const std::size_t slash = name.find('/', pos);
    const std::string part(name.substr(pos, slash == std::string_view::npos ? std::string_view::npos : slash - pos));
    prefix += "/" + part;
    struct stat st {};
    if (::fstatat(at.get(), part.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0) {
      out.error = prefix + (errno == ENOENT ? ": missing" : ": cannot stat: " + errnoText(errno));
      return out;
    }
    if (slash != std::string_view::npos) {
      if (!S_ISDIR(st.st_mode)) {
        out.error = prefix + ": is " + kindOf(st.st_mode) + ", expected a directory inside " + dir.string();
        return out;
      }
      Fd next(::openat(at.get(), part.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
      if (next.get() < 0) {
        out.error = prefix + ": cannot open: " + errnoText(errno);
        return out;
      }
      at = std::move(next);
      pos = slash + 1;
      continue;
    }
    if (!S_ISREG(st.st_mode)) {
      out.error = prefix + ": is " + kindOf(st.st_mode) + ", expected a regular file (refused before reading it)";
      return out;
    }
    if (static_cast<std::uint64_t>(st.st_size) != expected_bytes) {
      out.error = prefix + ": " + sizeMismatch(static_cast<std::uint64_t>(st.st_size), expected_bytes);
      return out;
    }
    if (!read) return out;
    Fd fd(::openat(at.get(), part.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
    if (fd.get() < 0) {
      out.error = prefix + ": cannot open: " + errnoText(errno);
      return out;
    }
    // The name may have been swapped between the lstat and the open.
    if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode) ||
        static_cast<std::uint64_t>(st.st_size) != expected_bytes) {
      out.error = prefix + ": changed while being opened";
      return out;
    }
    if (const std::string why = readExactly(fd.get(), out.bytes, expected_bytes); !why.empty()) {
      out.bytes.clear();
      out.error = prefix + ": " + why;
    }
    return out;
  }
}

int removeStaleTemporaries(const std::filesystem::path& parent, std::string_view prefix,
                           std::filesystem::file_time_type before) {
  namespace fs = std::filesystem;
  int removed = 0;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    if (e.is_symlink(ec) || !e.is_directory(ec)) continue;  // only what a write made: a real directory
    const std::size_t digits = name.find_first_not_of("0123456789", prefix.size());
    const std::string pid_text = name.substr(prefix.size(), digits - prefix.size());
    if (pid_text.empty() || pid_text.size() > 9) continue;
    const long pid = std::stol(pid_text);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;  // its write may still run
    const fs::file_time_type mtime = e.last_write_time(ec);
    if (ec || mtime >= before) continue;
    fs::remove_all(e.path(), ec);
    if (!ec) ++removed;
  }
  return removed;
}

CheckedFile readSmallFile(const std::filesystem::path& path, std::uint64_t max_bytes) {
  CheckedFile out;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    out.error = path.string() + (errno == ENOENT ? ": missing" : ": cannot stat: " + errnoText(errno));
    return out;
  }
  if (!S_ISREG(st.st_mode)) {
    out.error = path.string() + ": is " + kindOf(st.st_mode) + ", expected a regular file";
    return out;
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    out.error = path.string() + ": " + std::to_string(st.st_size) + " bytes, more than the " +
                std::to_string(max_bytes) + " such a file may have";
    return out;
  }
  Fd fd(::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0 || ::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) {
    out.error = path.string() + ": cannot open as a regular file: " + errnoText(errno);
    return out;
  }
  if (const std::string why = readExactly(fd.get(), out.bytes, static_cast<std::uint64_t>(st.st_size)); !why.empty()) {
    out.bytes.clear();
    out.error = path.string() + ": " + why;
  }
  return out;
}

}  // namespace linenav::core
