// meshreel-studio: the MeshReel workbench. See docs/gui.md.
#include <cstdio>

#include "app.h"
#include "meshreel/capture/depth_source.h"
#include "options.h"

int main(int argc, char** argv) {
  // The virtual sensor is an OpenNI2 driver in MeshReel's private folder: OpenNI2 finds it only when the
  // process starts with LD_LIBRARY_PATH there, so re-execute once with it set (as the CLI does).
  if (meshreel::Status st = meshreel::capture::reexec_with_private_openni(argc, argv); !st) {
    std::fprintf(stderr, "meshreel-studio: %s (the virtual sensor is unavailable)\n", st.error().message.c_str());
  }
  auto parsed = meshreel::app::parse_options(argc, argv);
  if (auto* message = std::get_if<std::string>(&parsed)) {
    std::fprintf(stderr, "meshreel-studio: %s\n\n%s", message->c_str(), meshreel::app::usage_text().c_str());
    return 2;
  }
  auto& options = std::get<meshreel::app::Options>(parsed);
  if (options.help) {
    std::fputs(meshreel::app::usage_text().c_str(), stdout);
    return 0;
  }
  meshreel::app::App app(std::move(options));
  return app.run();
}
