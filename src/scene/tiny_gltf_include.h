// tinygltf's header with its warnings silenced (the Debian library is not warning-clean under
// Candela's flags). Private to the scene module: include only from the glTF importer (gltf_importer.h,
// load_gltf*.cpp) and save_gltf.cpp, the only files that use tinygltf (its implementation comes from the
// Debian library).
#pragma once

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <tiny_gltf.h>
#pragma GCC diagnostic pop
