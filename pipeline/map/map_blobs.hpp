// SPDX-License-Identifier: MIT
// The files of a map directory beside map.yaml, for map_store.cpp only: the binary lines
// format of a key image's segments and descriptors, and the blobs map.yaml's manifest lists
// (written with size and checksum; read only after name, type, size and checksum are checked).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/types.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::map::detail {

namespace fs = std::filesystem;
using core::hex64;

// A key image's segments (endpoints in pixels) and descriptors as one little-endian file.
std::vector<std::uint8_t> encodeLines(const features::Features& f);
// Throws MapError prefixed with WHERE when the bytes are not EXPECTED segments of this format.
features::Features decodeLines(const std::vector<std::uint8_t>& bytes, const core::Intrinsics& K, std::size_t expected,
                               const std::string& where);

// The files beside map.yaml, as its manifest lists them: written (fsynced) by add(), each
// with its size and checksum, so map.yaml's fields name a blob by its file name only.
class BlobWriter {
 public:
  explicit BlobWriter(fs::path dir) : dir_(std::move(dir)) {}

  // Writes DIR/name and returns name, the reference map.yaml stores.
  std::string add(const std::string& name, std::span<const std::uint8_t> bytes) {
    if (const std::string why = core::writeWholeFile(dir_ / name, bytes, core::WriteSync::fsync); !why.empty()) {
      throw MapError((dir_ / name).string() + ": " + why);
    }
    blobs_.push_back({name, bytes.size(), core::fnv1a64(bytes)});
    return name;
  }

  void emit(YAML::Emitter& y) const {
    y << YAML::Key << "blobs" << YAML::Value << YAML::BeginSeq;
    for (const Blob& b : blobs_) {
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "file" << YAML::Value << b.file << YAML::Key << "bytes"
        << YAML::Value << b.bytes << YAML::Key << "fnv1a64" << YAML::Value << hex64(b.fnv1a64) << YAML::EndMap;
    }
    y << YAML::EndSeq;
  }

 private:
  struct Blob {
    std::string file;
    std::size_t bytes;
    std::uint64_t fnv1a64;
  };
  fs::path dir_;
  std::vector<Blob> blobs_;
};

// The blobs map.yaml's manifest lists; each is checked (relative name inside the map, regular
// file reached without links, recorded size) before a byte of it is read, then its checksum.
// finish() refuses a listed blob that no field referred to.
class BlobReader {
 public:
  BlobReader(fs::path dir, std::string yaml, std::vector<core::YamlReader> items)
      : dir_(std::move(dir)), yaml_(std::move(yaml)) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      core::YamlReader& r = items[i];
      Entry e;
      e.field = "manifest.blobs[" + std::to_string(i) + "]";
      r.require("file", e.file, core::nonEmpty());
      if (const std::string why = core::checkRelativeName(e.file); !why.empty()) r.fail("file", e.file + ": " + why);
      r.require("bytes", e.bytes);
      r.require("fnv1a64", e.fnv1a64, core::nonEmpty());
      r.finish();
      if (!index_.emplace(e.file, entries_.size()).second) r.fail("file", e.file + ": listed twice");
      entries_.push_back(std::move(e));
    }
  }

  std::vector<std::uint8_t> read(const std::string& file, const std::string& field) {
    Entry& e = find(file, field);
    core::CheckedFile f = core::readRegularFile(dir_, e.file, e.bytes);
    if (!f.error.empty()) throw MapError(f.error + " (" + where(e, field) + ")");
    const std::string actual = hex64(core::fnv1a64(f.bytes));
    if (actual != e.fnv1a64) {
      throw MapError((dir_ / e.file).string() + ": checksum mismatch: its FNV-1a 64 is " + actual + " but " + yaml_ +
                     " " + e.field + ".fnv1a64 (" + field + ") says " + e.fnv1a64 + ": the file is corrupted");
    }
    return std::move(f.bytes);
  }

  // The checks that need no reading: name, type, size.
  void check(const std::string& file, const std::string& field) {
    Entry& e = find(file, field);
    const core::CheckedFile f = core::readRegularFile(dir_, e.file, e.bytes, /*read=*/false);
    if (!f.error.empty()) throw MapError(f.error + " (" + where(e, field) + ")");
  }

  void finish() const {
    for (const Entry& e : entries_) {
      if (!e.used)
        throw MapError(yaml_ + ": " + e.field + " = " + e.file + ": listed, but no field of the map refers to it");
    }
  }

 private:
  struct Entry {
    std::string file;
    std::uint64_t bytes = 0;
    std::string fnv1a64;
    std::string field;
    bool used = false;
  };

  Entry& find(const std::string& file, const std::string& field) {
    const auto it = index_.find(file);
    if (it == index_.end()) {
      throw MapError(yaml_ + ": " + field + " = " + file + ": not listed in manifest.blobs (every file of the map is)");
    }
    Entry& e = entries_[it->second];
    if (e.used) throw MapError(yaml_ + ": " + field + " = " + file + ": already used by another field");
    e.used = true;
    return e;
  }

  std::string where(const Entry& e, const std::string& field) const {
    return "map.yaml " + e.field + ", named by " + field;
  }

  fs::path dir_;
  std::string yaml_;
  std::vector<Entry> entries_;
  std::map<std::string, std::size_t> index_;
};

}  // namespace linenav::map::detail
