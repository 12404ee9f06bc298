# SPDX-License-Identifier: MIT
linenav_add_library(
  NAME core FOLDER core
  SOURCES clock.cpp config.cpp durable_file.cpp frame_pool.cpp intrinsics_yaml.cpp log.cpp profile.cpp thread.cpp
          yaml_reader.cpp yaml_scan.cpp
  PUBLIC_DEPS spdlog::spdlog fmt::fmt yaml-cpp Threads::Threads)
