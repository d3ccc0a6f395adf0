// open_depth_source: picks the source a spec names (image folders here, OpenNI2 for the rest).
#include "meshreel/capture/depth_source.h"

namespace meshreel::capture {

Expected<std::unique_ptr<DepthSource>> open_depth_source(const SourceSpec& spec, const OpenParams& given) {
  OpenParams params = given;
  if (spec.intrinsics) params.intrinsics = spec.intrinsics;
  if (spec.color_from_depth_mm) params.color_from_depth_mm = spec.color_from_depth_mm;
  Expected<std::unique_ptr<DepthSource>> src = Error{""};
  switch (spec.kind) {
    case SourceKind::Images:
      return open_image_sequence(spec.location, spec.intrinsics, spec.depth_units_per_metre);
    case SourceKind::OniFile:
      src = open_oni_file(spec.location, params);
      break;
    case SourceKind::Device:
      src = open_openni_device(spec.location, params);
      break;
    case SourceKind::Virtual: {
      auto prepared = prepare_virtual_sensor(spec.location, spec.intrinsics, spec.depth_units_per_metre);
      if (!prepared) return prepared.error();
      src = open_openni_device(kVirtualSensorUri, params);
      break;
    }
  }
  return src;
}

}  // namespace meshreel::capture

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "virtual_driver/virtual_sensor.h"

namespace meshreel::capture {

Expected<std::string> prepare_virtual_sensor(const std::string& what, const std::optional<CameraIntrinsics>& intrinsics,
                                             std::optional<double> depth_units_per_metre) {
  namespace fs = std::filesystem;
  if (!virtual_driver_available())
    return Error{"virtual sensor: this process did not load OpenNI2 from MeshReel's private driver folder (start "
                 "it through reexec_with_private_openni, as the meshreel command does)"};
  std::error_code ec;
  VirtualSensorSpec spec;
  bool write = true;
  if (fs::is_directory(what, ec)) {
    if (!intrinsics)
      return Error{"virtual:" + what + ": intrinsics missing: a folder of depth images needs --intrinsics fx,fy,cx,cy"};
    spec.images = fs::absolute(what).string();
    spec.depth_scale = depth_units_per_metre.value_or(1000.0);
    auto files = list_depth_images(what);
    if (!files) return files.error();
    auto first = read_depth_image(files->front(), *intrinsics, spec.depth_scale);
    if (!first) return first.error();
    spec.intrinsics = first->intrinsics;
  } else if (!fs::is_regular_file(what, ec)) {
    return Error{"virtual:" + what + ": no such mesh, sensor spec or image folder"};
  } else if (format_from_path(what) != MeshFormat::Unknown) {
    spec.mesh = fs::absolute(what).string();
    if (intrinsics) {
      const int W = spec.intrinsics.width, H = spec.intrinsics.height;
      spec.intrinsics = *intrinsics;
      spec.intrinsics.width = W;
      spec.intrinsics.height = H;
    }
  } else {
    auto s = read_virtual_sensor_spec(what);
    if (!s) return s.error();
    spec = std::move(s.value());
    write = intrinsics.has_value();
    if (intrinsics) {
      const int W = spec.intrinsics.width, H = spec.intrinsics.height;
      spec.intrinsics = *intrinsics;
      spec.intrinsics.width = W;
      spec.intrinsics.height = H;
    }
  }
  // Load once here so that a bad mesh or folder is reported by name before OpenNI is involved.
  auto sensor = VirtualSensor::load(spec);
  if (!sensor) return sensor.error();
  std::string path = fs::absolute(what).string();
  if (write) {
    const char* tmpdir = std::getenv("TMPDIR");
    path = (fs::path(tmpdir && *tmpdir ? tmpdir : "/tmp") / ("meshreel-virtual-" + std::to_string(::getpid()) + ".vsensor")).string();
    const std::string text = format_virtual_sensor_spec(spec);
    Status st = write_file_atomically(path, [&](std::ostream& os) -> Status {
      os << text;
      return Status::Ok();
    }, false);
    if (!st) return Error{st.error().message + " (the virtual sensor spec)"};
  }
  ::setenv(kVirtualSensorEnv, path.c_str(), 1);
  return path;
}

}  // namespace meshreel::capture
