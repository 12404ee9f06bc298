# SPDX-License-Identifier: MIT
linenav_add_subdirectories()
