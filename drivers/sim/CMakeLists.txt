# SPDX-License-Identifier: MIT
# The simulated world (linenav::sim): world files, renderer, perturbations, kinematics and
# the teach driver. Sub-folders (e.g. pioneer/, the simulated Pioneer) are their own
# libraries and are added at the end.
linenav_add_library(NAME sim FOLDER drivers/sim
  SOURCES kinematics.cpp world.cpp world_file.cpp world_geometry.cpp texture.cpp renderer.cpp pose_channel.cpp perturb.cpp pure_pursuit.cpp teach.cpp plot.cpp world_gen.cpp world_gen_layout.cpp world_gen_dressing.cpp
  PUBLIC_DEPS linenav::core opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d Eigen3::Eigen)
# Worlds are found by name in the source tree (when run from a build) or the installed share dir.
target_compile_definitions(linenav_sim PRIVATE LINENAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               LINENAV_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}")
linenav_add_subdirectories()
