// MeshReel's virtual depth sensor as an OpenNI2 driver (libMeshReelVirtual.so.0), written against Debian's
// Driver/OniDriverAPI.h. When MESHREEL_VIRTUAL_SENSOR names a sensor spec, the driver announces one device,
// meshreel-virtual://sensor, whose depth stream serves the spec's frames at its fps (1 mm units; paced like a
// real sensor, see frame_pacer.h). The stream answers every property openni::Recorder stores (cropping, video
// mode, FOV, mirroring, min/max value, stride), so recordings made from it play back, and FOV-based intrinsics
// come out exact when cx, cy are centred.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

// The export macro uses these OpenNI-internal allocation macros, which the public headers do not define.
#define XN_NEW(type, arg) new type(arg)
#define XN_DELETE(p) delete (p)
#include <Driver/OniDriverAPI.h>

#include "frame_pacer.h"
#include "meshreel/capture/depth_source.h"
#include "virtual_sensor.h"

namespace {

using meshreel::capture::FramePacer;
using meshreel::capture::VirtualSensor;

class VirtualDepthStream final : public oni::driver::StreamBase {
 public:
  explicit VirtualDepthStream(std::shared_ptr<const VirtualSensor> sensor) : sensor_(std::move(sensor)) {
    const auto& s = sensor_->spec();
    mode_.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
    mode_.resolutionX = s.intrinsics.width;
    mode_.resolutionY = s.intrinsics.height;
    mode_.fps = static_cast<int>(std::lround(s.fps));
  }
  ~VirtualDepthStream() override { stop(); }

  OniStatus start() override {
    if (running_) return ONI_STATUS_OK;
    running_ = true;
    thread_ = std::thread([this] { run(); });
    return ONI_STATUS_OK;
  }
  // Unlike the stock DummyDevice, joins its thread: destroy() right after stop() is safe.
  void stop() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  int getRequiredFrameSize() override { return mode_.resolutionX * mode_.resolutionY * 2; }

  OniBool isPropertySupported(int id) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_CROPPING:
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
      case ONI_STREAM_PROPERTY_MAX_VALUE:
      case ONI_STREAM_PROPERTY_MIN_VALUE:
      case ONI_STREAM_PROPERTY_STRIDE:
      case ONI_STREAM_PROPERTY_MIRRORING:
        return TRUE;
      default:
        return FALSE;
    }
  }

  OniStatus getProperty(int id, void* data, int* size) override {
    const auto& K = sensor_->spec().intrinsics;
    switch (id) {
      case ONI_STREAM_PROPERTY_CROPPING: {
        OniCropping c{};
        c.enabled = FALSE;
        c.width = mode_.resolutionX;
        c.height = mode_.resolutionY;
        return put(c, data, size);
      }
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
        return put(static_cast<float>(2.0 * std::atan(K.width / (2.0 * K.fx))), data, size);
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
        return put(static_cast<float>(2.0 * std::atan(K.height / (2.0 * K.fy))), data, size);
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
        return put(mode_, data, size);
      case ONI_STREAM_PROPERTY_MAX_VALUE:
        return put(int(10000), data, size);
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        return put(int(0), data, size);
      case ONI_STREAM_PROPERTY_STRIDE:
        return put(int(mode_.resolutionX * 2), data, size);
      case ONI_STREAM_PROPERTY_MIRRORING:
        return put(OniBool(mirror_ ? TRUE : FALSE), data, size);
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniStatus setProperty(int id, const void* data, int size) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_MIRRORING:
        if (size != sizeof(OniBool)) return ONI_STATUS_BAD_PARAMETER;
        mirror_ = *static_cast<const OniBool*>(data) == TRUE;
        return ONI_STATUS_OK;
      case ONI_STREAM_PROPERTY_VIDEO_MODE: {
        if (size != sizeof(OniVideoMode)) return ONI_STATUS_BAD_PARAMETER;
        const auto* m = static_cast<const OniVideoMode*>(data);
        const bool same = m->pixelFormat == mode_.pixelFormat && m->resolutionX == mode_.resolutionX &&
                          m->resolutionY == mode_.resolutionY && m->fps == mode_.fps;
        return same ? ONI_STATUS_OK : ONI_STATUS_NOT_SUPPORTED;
      }
      case ONI_STREAM_PROPERTY_CROPPING: {
        if (size != sizeof(OniCropping)) return ONI_STATUS_BAD_PARAMETER;
        return static_cast<const OniCropping*>(data)->enabled ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
      }
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

 private:
  template <class T>
  static OniStatus put(const T& v, void* data, int* size) {
    if (*size < static_cast<int>(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
    std::memcpy(data, &v, sizeof(T));
    *size = sizeof(T);
    return ONI_STATUS_OK;
  }

  void run() {
    using clock = FramePacer::clock;
    FramePacer pacer(sensor_->spec().fps);
    clock::time_point t0{};
    int64_t i = 0;
    while (running_) {
      auto depth = sensor_->frame(i);
      const clock::time_point due = pacer.due(clock::now());
      if (i == 0) t0 = due;  // timestamps count from the first frame, as a sensor's clock starts with its stream
      std::this_thread::sleep_until(due);
      pacer.delivered(clock::now());
      if (!running_) break;
      if (!depth) {
        // An unreadable image mid-stream: stop sending, so the application times out with its own message.
        running_ = false;
        break;
      }
      OniFrame* f = getServices().acquireFrame();
      if (!f) continue;
      const int W = mode_.resolutionX, H = mode_.resolutionY;
      auto* dst = static_cast<uint16_t*>(f->data);
      for (int v = 0; v < H; ++v) {
        const uint16_t* src = depth->depth.data() + static_cast<size_t>(v) * W;
        uint16_t* row = dst + static_cast<size_t>(v) * W;
        if (mirror_) {
          for (int u = 0; u < W; ++u) row[u] = src[W - 1 - u];
        } else {
          std::memcpy(row, src, static_cast<size_t>(W) * 2);
        }
      }
      f->dataSize = W * H * 2;
      f->sensorType = ONI_SENSOR_DEPTH;
      f->timestamp = static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(clock::now() - t0).count());
      f->frameIndex = static_cast<int>(++i);
      f->width = W;
      f->height = H;
      f->videoMode = mode_;
      f->croppingEnabled = FALSE;
      f->cropOriginX = 0;
      f->cropOriginY = 0;
      f->stride = W * 2;
      raiseNewFrame(f);
      getServices().releaseFrame(f);
    }
  }

  std::shared_ptr<const VirtualSensor> sensor_;
  OniVideoMode mode_{};
  std::atomic<bool> running_{false};
  std::atomic<bool> mirror_{false};
  std::thread thread_;
};

class VirtualDevice final : public oni::driver::DeviceBase {
 public:
  explicit VirtualDevice(std::shared_ptr<const VirtualSensor> sensor) : sensor_(std::move(sensor)) {
    const auto& s = sensor_->spec();
    mode_.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
    mode_.resolutionX = s.intrinsics.width;
    mode_.resolutionY = s.intrinsics.height;
    mode_.fps = static_cast<int>(std::lround(s.fps));
    info_.sensorType = ONI_SENSOR_DEPTH;
    info_.numSupportedVideoModes = 1;
    info_.pSupportedVideoModes = &mode_;
  }
  OniStatus getSensorInfoList(OniSensorInfo** infos, int* n) override {
    *infos = &info_;
    *n = 1;
    return ONI_STATUS_OK;
  }
  oni::driver::StreamBase* createStream(OniSensorType type) override {
    if (type != ONI_SENSOR_DEPTH) return nullptr;
    return new VirtualDepthStream(sensor_);
  }
  void destroyStream(oni::driver::StreamBase* s) override { delete s; }

 private:
  std::shared_ptr<const VirtualSensor> sensor_;
  OniVideoMode mode_{};
  OniSensorInfo info_{};
};

class VirtualDriver final : public oni::driver::DriverBase {
 public:
  explicit VirtualDriver(OniDriverServices* services) : DriverBase(services) {}

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected, oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback changed, void* cookie) override {
    const OniStatus st = DriverBase::initialize(connected, disconnected, changed, cookie);
    if (st != ONI_STATUS_OK) return st;
    const char* spec_path = std::getenv(meshreel::capture::kVirtualSensorEnv);
    if (!spec_path || !*spec_path) return ONI_STATUS_OK;  // loaded, but no virtual sensor requested
    auto spec = meshreel::capture::read_virtual_sensor_spec(spec_path);
    if (!spec) {
      getServices().errorLoggerAppend("MeshReel virtual sensor: %s", spec.error().message.c_str());
      return ONI_STATUS_OK;
    }
    auto sensor = VirtualSensor::load(*spec);
    if (!sensor) {
      getServices().errorLoggerAppend("MeshReel virtual sensor: %s", sensor.error().message.c_str());
      return ONI_STATUS_OK;
    }
    sensor_ = std::make_shared<const VirtualSensor>(std::move(sensor.value()));
    std::memset(&device_info_, 0, sizeof(device_info_));
    std::snprintf(device_info_.uri, sizeof(device_info_.uri), "%s", meshreel::capture::kVirtualSensorUri);
    std::snprintf(device_info_.vendor, sizeof(device_info_.vendor), "MeshReel");
    std::snprintf(device_info_.name, sizeof(device_info_.name), "Virtual depth sensor");
    deviceConnected(&device_info_);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char*) override {
    if (!sensor_ || std::strcmp(uri, device_info_.uri) != 0) return nullptr;
    return new VirtualDevice(sensor_);
  }
  void deviceClose(oni::driver::DeviceBase* d) override { delete d; }
  OniStatus tryDevice(const char* uri) override {
    return (sensor_ && std::strcmp(uri, device_info_.uri) == 0) ? ONI_STATUS_OK : ONI_STATUS_ERROR;
  }
  void shutdown() override { sensor_.reset(); }

 private:
  std::shared_ptr<const VirtualSensor> sensor_;
  OniDeviceInfo device_info_{};
};

}  // namespace

ONI_EXPORT_DRIVER(VirtualDriver)
