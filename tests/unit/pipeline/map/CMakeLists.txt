# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME map_tests LABELS map
  SOURCES switching_test.cpp navigator_degenerate_test.cpp navigator_bridge_test.cpp navigator_end_test.cpp
    map_arc_test.cpp localizer_trial_test.cpp paper_profile_test.cpp
  DEPS linenav::map)
# Map store, key image selection, localization and the Navigator (issue #5).
linenav_add_gtest(NAME navigation_tests LABELS map
  SOURCES map_store_test.cpp key_image_selector_test.cpp localization_test.cpp
  DEPS linenav::map linenav::sim_loop opencv_imgproc
  TIMEOUT 300)
# Maps of several routes (issue 20 point 3): graph, planner, route view, store format 3.
linenav_add_gtest(NAME route_graph_tests LABELS map
  SOURCES route_graph_test.cpp
  DEPS linenav::map)
# Joining a route into a map on rendered corridor views.
linenav_add_gtest(NAME map_merge_tests LABELS map
  SOURCES map_merge_test.cpp
  DEPS linenav::map linenav::sim)
