# SPDX-License-Identifier: MIT
# Key images, the map and localization (linenav::map): the key-image switching criteria of
# Sec. II-D (switching.*), key image selection of Sec. II-C, the map and its store,
# initial and successive localization, and linenav::Navigator, the repeat phase per frame.
linenav_add_library(NAME map FOLDER pipeline/map
  SOURCES switching.cpp map.cpp map_store.cpp map_blobs.cpp key_image_selector.cpp map_builder.cpp localizer.cpp route.cpp navigator.cpp
    graph.cpp route_planner.cpp map_merge.cpp
  PUBLIC_DEPS linenav::core linenav::features linenav::matching linenav::control opencv_core
  PRIVATE_DEPS opencv_imgcodecs)
add_subdirectory(sim_loop)
