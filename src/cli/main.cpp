// meshreel: the batch command line over meshreel_core. Exit codes: 0 success, 1 user error (bad arguments,
// unreadable or invalid files), with one line on stderr and no stack trace.
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include "args.h"
#include "commands.h"

namespace {

constexpr const char* kUsage = R"(meshreel: depth scans and a base model to a compact facial animation

usage: meshreel <command> [options]    (meshreel <command> --help for each)

commands:
  info FILE...            what a mesh or point file holds: counts, UVs, normals, bounding box, unit
  convert IN OUT          convert between OBJ and PLY (reads glTF too), keeping or changing the unit
  demo [--out DIR]        run the pipeline headless on the bundled sample and print a summary
  repair IN OUT           fill holes, rebuild from points by screened Poisson, smooth (mesh or point files)
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace meshreel::cli;
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::puts("meshreel 0.1.0");
    return 0;
  }
  const std::map<std::string, int (*)(const Argv&)> commands = {
      {"info", cmd_info}, {"convert", cmd_convert}, {"demo", cmd_demo}, {"repair", cmd_repair}};
  auto it = commands.find(cmd);
  if (it == commands.end()) {
    std::fprintf(stderr, "meshreel: unknown command '%s' (see meshreel --help)\n", cmd.c_str());
    return 1;
  }
  try {
    return it->second(Argv(argv + 2, argv + argc));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "meshreel %s: %s\n", cmd.c_str(), e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "meshreel %s: out of memory\n", cmd.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshreel %s: %s\n", cmd.c_str(), e.what());
    return 1;
  }
}
