# The simulated world (linenav::sim). Sub-folders (e.g. pioneer/, the simulated Pioneer)
# are their own libraries and are added at the end.
linenav_add_library(NAME sim FOLDER drivers/sim
  SOURCES kinematics.cpp
  PUBLIC_DEPS linenav::core opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen)
linenav_add_subdirectories()
