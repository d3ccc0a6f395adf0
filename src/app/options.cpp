#include "options.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace meshreel::app {

namespace {
bool parse_int(std::string_view text, int& out) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}
}  // namespace

const std::vector<std::string>& known_set_fields() {
  static const std::vector<std::string> fields = {
      "capture.source",      "capture.color_offset_mm", "capture.frames",        "capture.record_to",   "capture.min_depth_mm",
      "capture.max_depth_mm",   "register.source",
      "register.target",     "register.take",         "register.method",     "register.units",
      "register.start",      "register.node_spacing_mm", "register.evidence_z", "register.max_rms_mm", "register.denoise_mm",
      "register.max_depth_mm", "register.background_gap_mm", "register.intrinsics", "register.depth_scale", "compress.codec",
      "compress.max_error_mm", "compress.components", "compress.save_to",    "compress.export_to",
      "register.stabilize",  "register.second_pass", "register.source_pose", "register.rigid_when_still", "register.measurement_refit", "register.head_smooth_frames", "register.smooth_expression", "register.keep_onsets", "register.color",        "play.take",             "play.head_motion",
      "import.scale_points", "import.scale_mm",       "import.orient_points", "import.crop_sphere",  "import.crop_box",
      "import.keep_largest", "import.min_part_fraction", "import.decimate",   "import.decimate_error_mm",
      "import.fill_holes",   "import.smooth",         "import.save_to",      "import.photos"};
  return fields;
}

const std::vector<std::string>& known_press_actions() {
  static const std::vector<std::string> actions = {"capture.scan",   "capture.record", "capture.generate",
                                                   "register.run",   "register.step",  "register.track",
                                                   "compress.run",   "compress.save",  "compress.export",
                                                   "import.scale",   "import.orient",  "import.crop",
                                                   "import.clean",   "import.decimate", "import.fill_holes",
                                                   "import.smooth",  "import.undo",    "import.redo",
                                                   "import.save",    "import.photos"};
  return actions;
}

namespace {
bool known(const std::vector<std::string>& list, const std::string& key) {
  return std::find(list.begin(), list.end(), key) != list.end();
}
std::string joined(const std::vector<std::string>& list) {
  std::string out;
  for (const std::string& s : list) out += (out.empty() ? "" : ", ") + s;
  return out;
}
}  // namespace

std::string usage_text() {
  return "usage: meshreel-studio [options] [FILE...]\n"
         "\n"
         "The MeshReel workbench: tabs Capture, Import, Register, Compress, Play over one 3D viewport.\n"
         "\n"
         "options:\n"
         "  --open FILE        load a mesh (OBJ, PLY, glTF/GLB), a .3ba, an animation (folder or glob of OBJ\n"
         "                     frames, .pc2) or a 16-bit depth PNG; repeatable; bare FILE arguments too\n"
         "  --tab NAME         start on tab NAME: capture, import, register, compress or play (default import)\n"
         "  --screenshot PNG   save the whole window as PNG once loading has finished, then exit\n"
         "  --frames N         render N frames after all --open loads have finished, then exit\n"
         "                     (with --screenshot: the screenshot is of frame N; default 3)\n"
         "  --play-frame K     show frame K of the played animation, paused (for screenshots)\n"
         "  --capture-source SPEC\n"
         "                     open a depth source in the Capture tab at start: device[:URI], oni:FILE,\n"
         "                     images:DIR or virtual:SPEC (with --frames: counted from its first frame)\n"
         "  --set TAB.FIELD=VALUE\n"
         "                     set a field, e.g. register.source=base.obj, register.take='scans/*.ply',\n"
         "                     register.method=graph, register.units=mm, compress.max_error_mm=0.5,\n"
         "                     compress.save_to=out.3ba (docs/gui.md lists them all); in order with --press\n"
         "  --press TAB.ACTION press a button: capture.scan|record|generate, register.run|step|track,\n"
         "                     compress.run|save|export, import.scale|orient|crop|clean|decimate|fill_holes|\n"
         "                     smooth|undo|redo|save|photos; repeatable, in order, each once the job before it\n"
         "                     has finished; a failed one exits 1 with the error (with --frames: counted\n"
         "                     after them)\n"
         "  --capture-action NAME\n"
         "                     the same as --press capture.NAME\n"
         "  --capture-frames N frames for those actions: scan combines N, record records N, generate\n"
         "                     converts at most N (default: the tab's fields)\n"
         "  --capture-record-to FILE\n"
         "                     the .oni that record writes and generate reads (default: the tab's field)\n"
         "  --list-assets      print the asset store (name, kind, points, faces) on stdout at exit\n"
         "  --open-project P   open the project folder P (NAME.mrproj) at start\n"
         "  --save-project P   save the session as project P once loads and steps have finished (before\n"
         "                     --frames counts); the run waits for the save and exits 1 if it fails\n"
         "  --recover yes|no   answer the start-up question \"restore the autosaved work?\" (automation never\n"
         "                     waits for it: without this flag a --frames run leaves the recovery copy alone)\n"
         "  --autosave-seconds S\n"
         "                     autosave changes this often, and after every finished job (default: 180 s;\n"
         "                     --frames runs autosave only with this flag)\n"
         "  --size WxH         window size in pixels (default 1280x800)\n"
         "  --help             show this text\n"
         "\n"
         "viewport: left drag orbits, middle drag or shift+left drag pans, the wheel zooms towards the cursor,\n"
         "F frames everything visible.\n";
}

std::variant<Options, std::string> parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&](std::string& out) -> bool {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    // The next argument as a whole number >= min.
    auto number = [&](int& out, int min) -> bool {
      std::string text;
      return value(text) && parse_int(text, out) && out >= min;
    };
    std::string v;
    if (arg == "--help" || arg == "-h") {
      o.help = true;
    } else if (arg == "--open") {
      if (!value(v)) return std::string("--open needs a FILE");
      o.open.push_back(v);
    } else if (arg == "--tab") {
      if (!value(o.tab)) return std::string("--tab needs a NAME");
    } else if (arg == "--screenshot") {
      if (!value(o.screenshot)) return std::string("--screenshot needs a PNG path");
    } else if (arg == "--frames") {
      if (!number(o.frames, 1)) return std::string("--frames needs a count >= 1");
    } else if (arg == "--play-frame") {
      if (!number(o.play_frame, 0)) return std::string("--play-frame needs a frame number >= 0");
    } else if (arg == "--capture-source") {
      if (!value(o.capture_source)) return std::string("--capture-source needs a SPEC");
    } else if (arg == "--capture-action") {
      if (!value(v) || (v != "scan" && v != "record" && v != "generate")) {
        return std::string("--capture-action needs scan, record or generate");
      }
      o.steps.push_back({AutomationStep::Kind::Press, "capture", v, {}});
    } else if (arg == "--press") {
      if (!value(v)) return std::string("--press needs TAB.ACTION");
      const size_t dot = v.find('.');
      if (dot == std::string::npos || !known(known_press_actions(), v)) {
        return "--press: unknown action '" + v + "' (known: " + joined(known_press_actions()) + ")";
      }
      o.steps.push_back({AutomationStep::Kind::Press, v.substr(0, dot), v.substr(dot + 1), {}});
    } else if (arg == "--set") {
      if (!value(v)) return std::string("--set needs TAB.FIELD=VALUE");
      const size_t eq = v.find('=');
      const std::string key = v.substr(0, eq);
      const size_t dot = key.find('.');
      if (eq == std::string::npos || dot == std::string::npos) return "--set: '" + v + "' is not TAB.FIELD=VALUE";
      if (!known(known_set_fields(), key)) {
        return "--set: unknown field '" + key + "' (known: " + joined(known_set_fields()) + ")";
      }
      o.steps.push_back({AutomationStep::Kind::Set, key.substr(0, dot), key.substr(dot + 1), v.substr(eq + 1)});
    } else if (arg == "--capture-frames") {
      if (!number(o.capture_frames, 1)) return std::string("--capture-frames needs a count >= 1");
    } else if (arg == "--capture-record-to") {
      if (!value(o.capture_record_to)) return std::string("--capture-record-to needs a FILE");
    } else if (arg == "--list-assets") {
      o.list_assets = true;
    } else if (arg == "--open-project") {
      if (!value(o.open_project)) return std::string("--open-project needs a project folder (NAME.mrproj)");
    } else if (arg == "--save-project") {
      if (!value(o.save_project)) return std::string("--save-project needs a project folder (NAME.mrproj)");
    } else if (arg == "--recover") {
      if (!value(o.recover) || (o.recover != "yes" && o.recover != "no")) return std::string("--recover needs yes or no");
    } else if (arg == "--autosave-seconds") {
      char* end = nullptr;
      const double s = value(v) ? std::strtod(v.c_str(), &end) : -1.0;
      if (v.empty() || !end || *end != '\0' || !(s > 0.0)) return std::string("--autosave-seconds needs a number of seconds > 0");
      o.autosave_seconds = s;
    } else if (arg == "--size") {
      const size_t x = value(v) ? v.find('x') : std::string::npos;
      if (x == std::string::npos || !parse_int(std::string_view(v).substr(0, x), o.width) ||
          !parse_int(std::string_view(v).substr(x + 1), o.height) || o.width < 320 || o.height < 240) {
        return std::string("--size needs WxH, at least 320x240");
      }
    } else if (!arg.empty() && arg[0] == '-') {
      return "unknown option " + std::string(arg);
    } else {
      o.open.emplace_back(arg);
    }
  }
  if (!o.screenshot.empty() && o.frames == 0) o.frames = 3;
  return o;
}

}  // namespace meshreel::app
