# SPDX-License-Identifier: MIT
# The Pioneer 3DX driver (linenav::pioneer): ARCOS codec, SIP decoding, transports and
# the ArcosRobot client. The codec sources are also compiled into the fuzz target.
linenav_add_library(NAME pioneer FOLDER drivers/pioneer
  SOURCES codec.cpp model.cpp sip.cpp transport.cpp arcos_robot.cpp
  PUBLIC_DEPS linenav::core Threads::Threads)
