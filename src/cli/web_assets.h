// The web player's files (web/ in the source tree), compiled into the CLI by src/cli/embed_web.cmake.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

namespace meshreel::cli {

struct WebAsset {
  const char* path;  // relative to web/, e.g. "vendor/fzstd/fzstd.js"
  const unsigned char* data;
  size_t size;
  std::string_view bytes() const { return {reinterpret_cast<const char*>(data), size}; }
};

std::span<const WebAsset> web_assets();

}  // namespace meshreel::cli
