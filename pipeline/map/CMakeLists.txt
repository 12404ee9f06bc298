# Key images, the map and localization (linenav::map). For now: the key-image switching
# criteria of Sec. II-D as pure logic on match counts.
linenav_add_library(NAME map FOLDER pipeline/map
  SOURCES switching.cpp
  PUBLIC_DEPS linenav::core)
