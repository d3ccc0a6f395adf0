#include "meshreel/capture/openni_devices.h"

#include <OpenNI.h>

#include <mutex>

namespace meshreel::capture {

namespace {

// OpenNI2's initialize/shutdown are process-wide and not reference counted: initialise once and leave it
// up until exit (shutting down while a recorder thread runs is one of the crashes in ../shared/notes).
Status ensure_initialized() {
  static std::once_flag once;
  static openni::Status status = openni::STATUS_OK;
  static std::string message;
  std::call_once(once, [] {
    status = openni::OpenNI::initialize();
    if (status != openni::STATUS_OK) message = openni::OpenNI::getExtendedError();
  });
  if (status != openni::STATUS_OK) return Error{"OpenNI2 could not start: " + message};
  return Status::Ok();
}

}  // namespace

Expected<std::vector<DeviceInfo>> list_openni_devices() {
  if (Status st = ensure_initialized(); !st) return st.error();
  openni::Array<openni::DeviceInfo> devices;
  openni::OpenNI::enumerateDevices(&devices);
  std::vector<DeviceInfo> out;
  for (int i = 0; i < devices.getSize(); ++i) {
    const openni::DeviceInfo& d = devices[i];
    out.push_back({d.getUri(), d.getName(), d.getVendor(), d.getUsbVendorId(), d.getUsbProductId()});
  }
  return out;
}

std::string openni_version() {
  const openni::Version v = openni::OpenNI::getVersion();
  return "OpenNI " + std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.maintenance) +
         "." + std::to_string(v.build);
}

}  // namespace meshreel::capture
