// SPDX-License-Identifier: MIT
// The counters of a server's I/O thread (ControlServer, ViewServer), readable from any
// thread: the I/O thread changes its own copy of the stats struct and publishes it whole
// through a seqlock after each change, before whatever it counted reaches a client. So a
// reader sees all the counters of one moment, and the stats struct is the one list of them.
#pragma once

#include <type_traits>

#include "linenav/core/seqlock.hpp"

namespace linenav::pipeline {

template <typename Stats>
class ServerCounters {
 public:
  // The I/O thread only.
  template <typename Field>
  void add(Field Stats::*field, std::type_identity_t<Field> n = 1) noexcept {
    own_.*field += n;
    published_.store(own_);
  }
  template <typename Field>
  void set(Field Stats::*field, std::type_identity_t<Field> value) noexcept {
    own_.*field = value;
    published_.store(own_);
  }
  // Any thread.
  [[nodiscard]] Stats load() const noexcept { return published_.load(); }

 private:
  Stats own_{};
  core::Seqlock<Stats> published_;
};

}  // namespace linenav::pipeline
