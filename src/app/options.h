// meshreel-studio's command line. The automation flags exist for tests and docs: load files, pick a tab,
// render a few frames once loading has finished, save a screenshot, exit.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace meshreel::app {

// One --set or --press, in the order given. --capture-action NAME is --press capture.NAME.
struct AutomationStep {
  enum class Kind { Set, Press };
  Kind kind = Kind::Press;
  std::string tab;    // lower case: capture, register, compress, ...
  std::string name;   // the action, or the field
  std::string value;  // --set's value
  bool operator==(const AutomationStep&) const = default;
};

// The fields --set knows and the buttons --press knows, per tab ("register.take", "compress.run", ...).
const std::vector<std::string>& known_set_fields();
const std::vector<std::string>& known_press_actions();

struct Options {
  std::vector<std::string> open;   // --open FILE, repeatable; also bare FILE arguments
  std::string tab;                 // --tab NAME (case-insensitive); empty: Import
  std::string screenshot;          // --screenshot PNG
  int frames = 0;                  // --frames N: frames rendered after loads finish, then exit (0: run on)
  int width = 1280, height = 800;  // --size WxH
  int play_frame = -1;             // --play-frame K: the Play tab shows frame K, paused (-1: play)
  std::string capture_source;      // --capture-source SPEC: the Capture tab opens this depth source at start
  // --set TAB.FIELD=VALUE and --press TAB.ACTION, repeatable, run in the order given once the --open loads
  // have finished: a set takes effect at once, a press waits until the job before it has ended (a capture
  // scan also waits for the source's first frame); --frames counts after the last. A failed press ends the
  // run with exit code 1.
  std::vector<AutomationStep> steps;
  int capture_frames = 0;          // --capture-frames N: frames to combine, record or convert (0: the tab's)
  std::string capture_record_to;   // --capture-record-to FILE.oni: where Record writes (empty: the tab's)
  bool list_assets = false;        // --list-assets: print the asset store on stdout at exit
  std::string open_project;        // --open-project P.mrproj: open this project at start
  std::string save_project;        // --save-project P.mrproj: save the project there once the steps are done
  std::string recover;             // --recover yes|no: the answer to "restore the autosaved work?" (empty: ask)
  // --autosave-seconds S: autosave this often when there are changes, and after each finished job. 0: every
  // 180 s in an interactive session, never in a --frames run (tests opt in with the flag).
  double autosave_seconds = 0;
  bool help = false;
};

// Parsed options, or the message for a usage error.
std::variant<Options, std::string> parse_options(int argc, char** argv);
std::string usage_text();

}  // namespace meshreel::app
