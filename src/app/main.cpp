// meshreel-studio: the MeshReel workbench. See docs/gui.md.
#include <cstdio>

#include "app.h"
#include "options.h"

int main(int argc, char** argv) {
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
