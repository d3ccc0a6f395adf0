// libFuzzer harness: the virtual sensor's .vsensor spec. Whatever parses must print (format) to a spec that
// parses back to the same print: the virtual driver and the workbench exchange specs that way.
#include <cstdio>
#include <cstdlib>

#include "fuzz_support.h"
#include "virtual_driver/virtual_sensor.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel::capture;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto spec = parse_virtual_sensor_spec(text, "/nonexistent/in.vsensor");
  if (!spec) return 0;
  const std::string printed = format_virtual_sensor_spec(*spec);
  auto again = parse_virtual_sensor_spec(printed, spec->spec_path);
  if (!again || format_virtual_sensor_spec(*again) != printed) {
    std::fprintf(stderr, "vsensor: a parsed spec does not round-trip: %s\n---\n%s\n",
                 again ? "prints differently" : again.error().message.c_str(), printed.c_str());
    std::abort();
  }
  return 0;
}
