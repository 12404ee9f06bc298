# SPDX-License-Identifier: MIT
# Sub-libraries (features, matching, map) first, then the runtime library if it has sources.
linenav_add_subdirectories()
