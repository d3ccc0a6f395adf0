// One function per subcommand, each in its own file. They return the process exit code and throw
// UsageError for user errors.
#pragma once

#include <string>
#include <vector>

namespace meshreel::cli {

using Argv = std::vector<std::string>;

int cmd_info(const Argv& args);
int cmd_convert(const Argv& args);
int cmd_demo(const Argv& args);
int cmd_compress(const Argv& args);
int cmd_decompress(const Argv& args);
int cmd_export(const Argv& args);
int cmd_register(const Argv& args);
int cmd_smooth(const Argv& args);
int cmd_albedo(const Argv& args);
int cmd_capture(const Argv& args);
int cmd_frames(const Argv& args);
int cmd_repair(const Argv& args);
int cmd_merge(const Argv& args);
int cmd_track(const Argv& args);
int cmd_prepare(const Argv& args);
int cmd_photos(const Argv& args);

// The bundled sample folder (data/ beside the sources, or $MESHREEL_DATA_DIR).
std::string sample_data_dir();

}  // namespace meshreel::cli
