// meshreel-studio's command line. The automation flags exist for tests and docs: load files, pick a tab,
// render a few frames once loading has finished, save a screenshot, exit.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace meshreel::app {

struct Options {
  std::vector<std::string> open;   // --open FILE, repeatable; also bare FILE arguments
  std::string tab;                 // --tab NAME (case-insensitive); empty: Import
  std::string screenshot;          // --screenshot PNG
  int frames = 0;                  // --frames N: frames rendered after loads finish, then exit (0: run on)
  int width = 1280, height = 800;  // --size WxH
  int play_frame = -1;             // --play-frame K: the Play tab shows frame K, paused (-1: play)
  std::string capture_source;      // --capture-source SPEC: the Capture tab opens this depth source at start
  // --capture-action scan|record|generate, repeatable: the Capture tab presses these buttons in order, each
  // once the one before has finished (scan waits for the source's first frame); --frames counts after them.
  std::vector<std::string> capture_actions;
  int capture_frames = 0;          // --capture-frames N: frames to combine, record or convert (0: the tab's)
  std::string capture_record_to;   // --capture-record-to FILE.oni: where Record writes (empty: the tab's)
  bool list_assets = false;        // --list-assets: print the asset store on stdout at exit
  bool help = false;
};

// Parsed options, or the message for a usage error.
std::variant<Options, std::string> parse_options(int argc, char** argv);
std::string usage_text();

}  // namespace meshreel::app
