// MeshReel's virtual depth sensor as an OpenNI2 driver (libMeshReelVirtual.so.0), written against Debian's
// Driver/OniDriverAPI.h. When MESHREEL_VIRTUAL_SENSOR names a sensor spec, the driver announces one device,
// meshreel-virtual://sensor, whose depth stream serves the spec's frames at its fps (1 mm units; paced like a
// real sensor, see frame_pacer.h), and, where the spec has colour, a colour stream (RGB888, the same size).
// One clock drives both, as a sensor with depth-colour sync does: frame k of each carries the same
// timestamp and frame number. The colour camera is the depth camera's pinhole, so depth is registered to
// colour in either image registration mode (the device accepts DEPTH_TO_COLOR, as a PrimeSense does).
// The streams answer every property openni::Recorder stores (cropping, video mode, FOV, mirroring, min/max
// value, stride), so recordings made from it play back, and FOV-based intrinsics come out exact when cx, cy
// are centred.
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
#include <vector>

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

class VirtualDevice;

// One stream of the device, depth or colour. Its frames come from the device's clock thread, which runs while
// any stream is started.
class VirtualStream final : public oni::driver::StreamBase {
 public:
  VirtualStream(VirtualDevice* device, OniSensorType type, const OniVideoMode& mode, const meshreel::CameraIntrinsics& K)
      : device_(device), type_(type), mode_(mode), K_(K) {}
  ~VirtualStream() override;

  OniStatus start() override;
  // Unlike the stock DummyDevice, stop() waits until the clock thread is done with this stream: destroy()
  // right after it is safe.
  void stop() override;
  int getRequiredFrameSize() override { return mode_.resolutionX * mode_.resolutionY * bytes_per_pixel(); }

  OniBool isPropertySupported(int id) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_CROPPING:
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
      case ONI_STREAM_PROPERTY_STRIDE:
      case ONI_STREAM_PROPERTY_MIRRORING:
        return TRUE;
      case ONI_STREAM_PROPERTY_MAX_VALUE:
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        return type_ == ONI_SENSOR_DEPTH ? TRUE : FALSE;
      default:
        return FALSE;
    }
  }

  OniStatus getProperty(int id, void* data, int* size) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_CROPPING: {
        OniCropping c{};
        c.enabled = FALSE;
        c.width = mode_.resolutionX;
        c.height = mode_.resolutionY;
        return put(c, data, size);
      }
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
        return put(static_cast<float>(2.0 * std::atan(K_.width / (2.0 * K_.fx))), data, size);
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
        return put(static_cast<float>(2.0 * std::atan(K_.height / (2.0 * K_.fy))), data, size);
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
        return put(mode_, data, size);
      case ONI_STREAM_PROPERTY_MAX_VALUE:
        if (type_ != ONI_SENSOR_DEPTH) return ONI_STATUS_NOT_SUPPORTED;
        return put(int(10000), data, size);
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        if (type_ != ONI_SENSOR_DEPTH) return ONI_STATUS_NOT_SUPPORTED;
        return put(int(0), data, size);
      case ONI_STREAM_PROPERTY_STRIDE:
        return put(int(mode_.resolutionX * bytes_per_pixel()), data, size);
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

  OniSensorType type() const { return type_; }

  // Called on the clock thread: frame `index` (1-based), stamped `timestamp_us`.
  void deliver(const meshreel::DepthFrame& frame, uint64_t timestamp_us, int index) {
    OniFrame* f = getServices().acquireFrame();
    if (!f) return;
    const int W = mode_.resolutionX, H = mode_.resolutionY, bpp = bytes_per_pixel();
    const uint8_t* src = type_ == ONI_SENSOR_DEPTH ? reinterpret_cast<const uint8_t*>(frame.depth.data()) : frame.color.rgb.data();
    auto* dst = static_cast<uint8_t*>(f->data);
    for (int v = 0; v < H; ++v) {
      const uint8_t* in = src + static_cast<size_t>(v) * W * bpp;
      uint8_t* row = dst + static_cast<size_t>(v) * W * bpp;
      if (mirror_) {
        for (int u = 0; u < W; ++u) std::memcpy(row + u * bpp, in + (W - 1 - u) * bpp, static_cast<size_t>(bpp));
      } else {
        std::memcpy(row, in, static_cast<size_t>(W) * bpp);
      }
    }
    f->dataSize = W * H * bpp;
    f->sensorType = type_;
    f->timestamp = timestamp_us;
    f->frameIndex = index;
    f->width = W;
    f->height = H;
    f->videoMode = mode_;
    f->croppingEnabled = FALSE;
    f->cropOriginX = 0;
    f->cropOriginY = 0;
    f->stride = W * bpp;
    raiseNewFrame(f);
    getServices().releaseFrame(f);
  }

 private:
  int bytes_per_pixel() const { return type_ == ONI_SENSOR_DEPTH ? 2 : 3; }
  template <class T>
  static OniStatus put(const T& v, void* data, int* size) {
    if (*size < static_cast<int>(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
    std::memcpy(data, &v, sizeof(T));
    *size = sizeof(T);
    return ONI_STATUS_OK;
  }

  VirtualDevice* device_;
  OniSensorType type_;
  OniVideoMode mode_;
  meshreel::CameraIntrinsics K_;
  std::atomic<bool> mirror_{false};
  bool started_ = false;
};

class VirtualDevice final : public oni::driver::DeviceBase {
 public:
  explicit VirtualDevice(std::shared_ptr<const VirtualSensor> sensor) : sensor_(std::move(sensor)) {
    const auto& s = sensor_->spec();
    depth_mode_.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
    depth_mode_.resolutionX = s.intrinsics.width;
    depth_mode_.resolutionY = s.intrinsics.height;
    depth_mode_.fps = static_cast<int>(std::lround(s.fps));
    color_mode_ = depth_mode_;
    color_mode_.pixelFormat = ONI_PIXEL_FORMAT_RGB888;
    infos_[0].sensorType = ONI_SENSOR_DEPTH;
    infos_[0].numSupportedVideoModes = 1;
    infos_[0].pSupportedVideoModes = &depth_mode_;
    infos_[1].sensorType = ONI_SENSOR_COLOR;
    infos_[1].numSupportedVideoModes = 1;
    infos_[1].pSupportedVideoModes = &color_mode_;
  }
  ~VirtualDevice() override { halt(); }

  OniStatus getSensorInfoList(OniSensorInfo** infos, int* n) override {
    *infos = infos_;
    *n = sensor_->has_color() ? 2 : 1;
    return ONI_STATUS_OK;
  }
  oni::driver::StreamBase* createStream(OniSensorType type) override {
    if (type == ONI_SENSOR_DEPTH) return new VirtualStream(this, type, depth_mode_, sensor_->spec().intrinsics);
    if (type == ONI_SENSOR_COLOR && sensor_->has_color()) return new VirtualStream(this, type, color_mode_, sensor_->spec().intrinsics);
    return nullptr;
  }
  void destroyStream(oni::driver::StreamBase* s) override { delete s; }

  OniBool isPropertySupported(int id) override { return id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION ? TRUE : FALSE; }
  OniStatus getProperty(int id, void* data, int* size) override {
    if (id != ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION) return ONI_STATUS_NOT_SUPPORTED;
    if (*size < static_cast<int>(sizeof(OniImageRegistrationMode))) return ONI_STATUS_BAD_PARAMETER;
    const OniImageRegistrationMode m = registration_;
    std::memcpy(data, &m, sizeof m);
    *size = sizeof m;
    return ONI_STATUS_OK;
  }
  OniStatus setProperty(int id, const void* data, int size) override {
    if (id != ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION) return ONI_STATUS_NOT_SUPPORTED;
    if (size != static_cast<int>(sizeof(OniImageRegistrationMode))) return ONI_STATUS_BAD_PARAMETER;
    OniImageRegistrationMode m;
    std::memcpy(&m, data, sizeof m);
    if (!isImageRegistrationModeSupported(m)) return ONI_STATUS_NOT_SUPPORTED;
    registration_ = m;
    return ONI_STATUS_OK;
  }
  // Both modes give the same images when the colour camera is the depth camera's pinhole; a colour camera
  // beside it (colour_offset_mm) stands for a device that cannot register.
  OniBool isImageRegistrationModeSupported(OniImageRegistrationMode mode) override {
    return (mode == ONI_IMAGE_REGISTRATION_OFF || (mode == ONI_IMAGE_REGISTRATION_DEPTH_TO_COLOR && sensor_->color_registered()))
               ? TRUE
               : FALSE;
  }

  // A stream started or stopped: the clock thread runs while any stream is started.
  void started(VirtualStream* s) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (std::find(active_.begin(), active_.end(), s) == active_.end()) active_.push_back(s);
    if (!running_) {
      if (thread_.joinable()) thread_.join();  // a thread that ended by itself (an unreadable image)
      running_ = true;
      thread_ = std::thread([this] { run(); });
    }
  }
  void stopped(VirtualStream* s) {
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      active_.erase(std::remove(active_.begin(), active_.end(), s), active_.end());
      last = active_.empty();
    }
    // The clock thread delivers under the mutex: once the stream is out of the list it is not touched again.
    if (last) halt();
  }

 private:
  void halt() {
    running_ = false;
    if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
  }

  void run() {
    using clock = FramePacer::clock;
    FramePacer pacer(sensor_->spec().fps);
    clock::time_point t0{};
    int64_t i = 0;
    while (running_) {
      bool want_color = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const VirtualStream* s : active_) want_color = want_color || s->type() == ONI_SENSOR_COLOR;
      }
      auto frame = sensor_->frame(i, want_color);
      const clock::time_point due = pacer.due(clock::now());
      if (i == 0) t0 = due;  // timestamps count from the first frame, as a sensor's clock starts with its stream
      std::this_thread::sleep_until(due);
      pacer.delivered(clock::now());
      if (!running_) break;
      if (!frame) {
        // An unreadable image mid-stream: stop sending, so the application times out with its own message.
        running_ = false;
        break;
      }
      const auto ts = static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(clock::now() - t0).count());
      ++i;
      std::lock_guard<std::mutex> lock(mutex_);
      for (VirtualStream* s : active_) {
        if (s->type() == ONI_SENSOR_COLOR && frame->color.empty()) continue;  // started between the check and the render
        s->deliver(*frame, ts, static_cast<int>(i));
      }
    }
  }

  std::shared_ptr<const VirtualSensor> sensor_;
  OniVideoMode depth_mode_{}, color_mode_{};
  OniSensorInfo infos_[2]{};
  OniImageRegistrationMode registration_ = ONI_IMAGE_REGISTRATION_OFF;
  std::mutex mutex_;
  std::vector<VirtualStream*> active_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

VirtualStream::~VirtualStream() { stop(); }

OniStatus VirtualStream::start() {
  if (!started_) {
    started_ = true;
    device_->started(this);
  }
  return ONI_STATUS_OK;
}

void VirtualStream::stop() {
  if (!started_) return;
  started_ = false;
  device_->stopped(this);
}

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
    std::snprintf(device_info_.name, sizeof(device_info_.name), "%s", sensor_->has_color() ? "Virtual RGB-D sensor" : "Virtual depth sensor");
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
