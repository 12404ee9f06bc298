// SPDX-License-Identifier: MIT
// Runs one image import (IMAGES INTRINSICS OUT) for import_test.cpp, which kills it half-way
// to check that an interrupted import leaves no recording behind.
#include <cstdio>
#include <exception>

#include "linenav/drivers/camera/image_import.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s IMAGES INTRINSICS OUT\n", argv[0]);
    return 2;
  }
  linenav::camera::ImportOptions o;
  o.images = argv[1];
  o.intrinsics = argv[2];
  o.out = argv[3];
  try {
    (void)linenav::camera::importImages(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
