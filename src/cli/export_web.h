// `meshreel export --format html|web`: the web player (web/, compiled in by embed_web.cmake) with one take.
#pragma once

#include <string>

#include "meshreel/status.h"

namespace meshreel::cli {

struct WebTake {
  std::string name;           // the .3ba's file name: shown by the player, and its name in a player folder
  std::string bytes;          // the .3ba, unchanged (the player decodes it, as `meshreel decompress` does)
  std::string texture_name;   // empty: no texture beside the file (a v1 file may embed its own)
  std::string texture_bytes;  // PNG or JPEG
};

// One HTML page with the player, its worker and decoders, the take and its texture inlined (base64): it plays
// when opened from disk, with no server and no network.
std::string player_page(const WebTake& take);

// The player folder, for a web server: DIR/index.html (which plays the take by default), player.js,
// decode-worker.js, vendor/, and the take (and texture) beside them. Each file is written atomically.
Status write_player_folder(const std::string& dir, const WebTake& take);

}  // namespace meshreel::cli
