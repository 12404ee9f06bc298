# SPDX-License-Identifier: MIT
# The control law and what shapes its output (linenav::control): line interaction matrix
# (eq. 8), IBVS law (eq. 9-14), speed profile, obstacle governor (sonar ranges), safety
# gate. Knows nothing of cameras or images: it works on (rho, theta) in normalized
# coordinates.
linenav_add_library(NAME control FOLDER control
  SOURCES line_interaction.cpp ibvs_law.cpp speed_profile.cpp safety_gate.cpp obstacle_governor.cpp
  PUBLIC_DEPS linenav::core Eigen3::Eigen)
