// OpenNI2 device discovery for the capture layer. The only layer that sees OpenNI; core never does.
#pragma once

#include <string>
#include <vector>

#include "meshreel/status.h"

namespace meshreel::capture {

struct DeviceInfo {
  std::string uri;     // what Device::open takes
  std::string name;    // product name reported by the driver
  std::string vendor;
  int usb_vendor_id = 0;
  int usb_product_id = 0;
};

// Initialises OpenNI2 (once per process) and lists the attached sensors. An empty list is the ordinary
// "no camera connected" case, not an error; an error means OpenNI2 itself could not start (message says
// why, e.g. no drivers found).
Expected<std::vector<DeviceInfo>> list_openni_devices();

// "OpenNI 2.2.0.33" of the library actually loaded.
std::string openni_version();

}  // namespace meshreel::capture
