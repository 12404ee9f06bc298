# SPDX-License-Identifier: MIT
# Example configuration, worlds and intrinsics, installed as data.
install(FILES linenavd.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/linenav/conf)
foreach(dir worlds)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir})
    install(DIRECTORY ${dir} DESTINATION ${CMAKE_INSTALL_DATADIR}/linenav/conf)
  endif()
endforeach()
file(GLOB extra_conf CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.yaml)
list(REMOVE_ITEM extra_conf ${CMAKE_CURRENT_SOURCE_DIR}/linenavd.yaml)
if(extra_conf)
  install(FILES ${extra_conf} DESTINATION ${CMAKE_INSTALL_DATADIR}/linenav/conf)
endif()
