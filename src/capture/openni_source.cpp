// OpenNI2 sources: a live device, an .oni recording (manual stepping: setSpeed(-1), repeat on, stop after
// getNumberOfFrames(); never seek(), which crashes in Debian's build), and recording through openni::Recorder.
// See ../shared/notes/openni2.md for the behaviour of Debian's OpenNI2 these rules come from.
#include <OpenNI.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "meshreel/capture/depth_source.h"

namespace meshreel::capture {

namespace fs = std::filesystem;

namespace {

std::string oni_error() {
  const char* e = openni::OpenNI::getExtendedError();
  std::string s = e ? e : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  while (!s.empty() && (s.front() == '\t' || s.front() == ' ')) s.erase(s.begin());
  return s.empty() ? std::string("no details from OpenNI2") : s;
}

Status ensure_openni() {
  static std::once_flag once;
  static openni::Status status = openni::STATUS_OK;
  static std::string error;
  std::call_once(once, [] {
    status = openni::OpenNI::initialize();
    if (status != openni::STATUS_OK) error = oni_error();
  });
  if (status != openni::STATUS_OK) return Error{"OpenNI2 failed to initialize: " + error};
  return Status::Ok();
}

double units_per_metre(openni::PixelFormat f) {
  return f == openni::PIXEL_FORMAT_DEPTH_100_UM ? 10000.0 : 1000.0;
}

CameraIntrinsics intrinsics_from_fov(const openni::VideoStream& s, int W, int H) {
  CameraIntrinsics K;
  K.width = W;
  K.height = H;
  const double hfov = s.getHorizontalFieldOfView(), vfov = s.getVerticalFieldOfView();
  // A stream that reports no FOV (the stock DummyDevice) gets the Kinect v1 / PrimeSense value, 58.5 x 45.6 deg.
  const double h = hfov > 0.01 ? hfov : 58.5 * M_PI / 180.0, v = vfov > 0.01 ? vfov : 45.6 * M_PI / 180.0;
  K.fx = W / (2.0 * std::tan(h / 2.0));
  K.fy = H / (2.0 * std::tan(v / 2.0));
  K.cx = (W - 1) / 2.0;
  K.cy = (H - 1) / 2.0;
  return K;
}

// Copies an OpenNI depth frame (any stride, cropping) into a full-size DepthFrame.
DepthFrame to_depth_frame(const openni::VideoFrameRef& f, const CameraIntrinsics& K, double scale) {
  DepthFrame out;
  out.intrinsics = K;
  out.depth_units_per_metre = scale;
  out.timestamp_s = static_cast<double>(f.getTimestamp()) * 1e-6;
  out.depth.assign(static_cast<size_t>(K.width) * K.height, 0);
  const int ox = f.getCropOriginX(), oy = f.getCropOriginY();
  const bool crop = f.getCroppingEnabled();
  const int w = f.getWidth(), h = f.getHeight(), stride = f.getStrideInBytes();
  const auto* base = static_cast<const uint8_t*>(f.getData());
  for (int v = 0; v < h; ++v) {
    const int y = v + (crop ? oy : 0);
    if (y < 0 || y >= K.height) continue;
    const auto* row = reinterpret_cast<const uint16_t*>(base + static_cast<size_t>(v) * stride);
    for (int u = 0; u < w; ++u) {
      const int x = u + (crop ? ox : 0);
      if (x >= 0 && x < K.width) out.depth[static_cast<size_t>(y) * K.width + x] = row[u];
    }
  }
  return out;
}

// What device and playback sources share: a device with one started depth stream.
class OpenNISourceBase : public DepthSource {
 public:
  ~OpenNISourceBase() override { close(); }
  const SourceInfo& info() const override { return info_; }
  void close() override {
    if (closed_) return;
    closed_ = true;
    if (color_.isValid()) {
      color_.stop();
      color_.destroy();
    }
    if (depth_.isValid()) {
      depth_.stop();
      depth_.destroy();
    }
    if (device_.isValid()) device_.close();
  }

 protected:
  // Opens `uri` (a device URI or an .oni path) and starts depth.
  Status open_device(const std::string& uri, const std::string& what, const OpenParams& params, bool want_color,
                     bool is_file) {
    if (Status st = ensure_openni(); !st) return st;
    if (device_.open(uri.empty() ? openni::ANY_DEVICE : uri.c_str()) != openni::STATUS_OK)
      return Error{what + (is_file ? ": cannot open (corrupt or truncated .oni?): " : ": cannot open: ") + oni_error()};
    if (!device_.hasSensor(openni::SENSOR_DEPTH)) return Error{what + ": has no depth sensor"};
    if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK)
      return Error{what + ": cannot create the depth stream: " + oni_error()};
    if (!device_.isFile()) depth_.setMirroringEnabled(false);  // a device may not support it; frames then come as sent
    if (depth_.start() != openni::STATUS_OK) return Error{what + ": cannot start the depth stream: " + oni_error()};
    if (want_color && device_.hasSensor(openni::SENSOR_COLOR) &&
        color_.create(device_, openni::SENSOR_COLOR) == openni::STATUS_OK) {
      color_.setMirroringEnabled(false);
      if (color_.start() != openni::STATUS_OK) color_.destroy();
    }
    const openni::VideoMode mode = depth_.getVideoMode();
    const int W = mode.getResolutionX(), H = mode.getResolutionY();
    info_.intrinsics = intrinsics_from_fov(depth_, W, H);
    if (params.intrinsics) {
      info_.intrinsics = *params.intrinsics;
      info_.intrinsics.width = W;
      info_.intrinsics.height = H;
    }
    info_.depth_units_per_metre = units_per_metre(mode.getPixelFormat());
    info_.fps = mode.getFps() > 0 ? mode.getFps() : 30;
    info_.has_color = color_.isValid();
    what_ = what;
    return Status::Ok();
  }

  // Waits for the next depth frame at most timeout_ms.
  Expected<openni::VideoFrameRef> read_raw(int timeout_ms) {
    openni::VideoStream* streams[1] = {&depth_};
    int ready = -1;
    const openni::Status st = openni::OpenNI::waitForAnyStream(streams, 1, &ready, timeout_ms);
    if (st == openni::STATUS_TIME_OUT || (st == openni::STATUS_OK && ready != 0))
      return Error{what_ + ": no depth frame within " + std::to_string(timeout_ms) + " ms (the sensor stopped sending?)"};
    if (st != openni::STATUS_OK) return Error{what_ + ": waiting for a depth frame failed: " + oni_error()};
    openni::VideoFrameRef f;
    if (depth_.readFrame(&f) != openni::STATUS_OK || !f.isValid())
      return Error{what_ + ": cannot read a depth frame: " + oni_error()};
    return f;
  }

  openni::Device device_;
  openni::VideoStream depth_, color_;
  SourceInfo info_;
  std::string what_;
  bool closed_ = false;
};

class OpenNIDeviceSource final : public OpenNISourceBase {
 public:
  Status open(const std::string& uri, const OpenParams& params) {
    if (Status st = ensure_openni(); !st) return st;
    std::string target = uri;
    if (target.empty()) {
      openni::Array<openni::DeviceInfo> list;
      openni::OpenNI::enumerateDevices(&list);
      if (list.getSize() == 0)
        return Error{"no OpenNI2 depth camera found: none is plugged in, or its driver is missing (Debian ships "
                     "PS1080 for PrimeSense / Asus Xtion; Kinect v1/v2 need libfreenect(2)'s OpenNI2 driver); check "
                     "lsusb and the USB permissions, or use --source virtual:MESH for the virtual sensor"};
      target = list[0].getUri();
    }
    const std::string what = "OpenNI2 device " + target;
    if (Status st = open_device(target, what, params, true, false); !st) return st;
    const openni::DeviceInfo& di = device_.getDeviceInfo();
    info_.description = std::string("OpenNI2 device ") + di.getVendor() + " " + di.getName() + " (" + target + ")";
    return Status::Ok();
  }
  Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) override {
    auto f = read_raw(timeout_ms);
    if (!f) return f.error();
    return std::optional<DepthFrame>(to_depth_frame(*f, info_.intrinsics, info_.depth_units_per_metre));
  }
  openni::VideoStream& depth_stream() { return depth_; }
  Expected<std::optional<DepthFrame>> next_frame_indexed(int timeout_ms, int& frame_index) {
    auto f = read_raw(timeout_ms);
    if (!f) return f.error();
    frame_index = f->getFrameIndex();
    return std::optional<DepthFrame>(to_depth_frame(*f, info_.intrinsics, info_.depth_units_per_metre));
  }
};

class OniFileSource final : public OpenNISourceBase {
 public:
  Status open(const std::string& path, const OpenParams& params) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return Error{path + ": no such recording"};
    const auto size = fs::file_size(path, ec);
    if (ec || size < 64) return Error{path + ": not an .oni recording (" + std::to_string(size) + " bytes)"};
    {
      // Check the signature ("NI10", the OpenNI file format) so that a wrong file fails here, with a message.
      std::ifstream f(path, std::ios::binary);
      char magic[4] = {};
      f.read(magic, 4);
      if (!f || std::memcmp(magic, "NI10", 4) != 0) return Error{path + ": not an .oni recording (bad file signature)"};
    }
    const std::string what = "recording " + path;
    if (Status st = open_device(path, what, params, false, true); !st) return st;
    openni::PlaybackControl* pc = device_.getPlaybackControl();
    if (!pc) return Error{what + ": OpenNI2 gives no playback control"};
    pc->setSpeed(-1.0f);  // manual stepping: one frame per read, none dropped (speed 0 drops frames)
    pc->setRepeatEnabled(true);  // closing with repeat off crashed 1 run in 25
    const int n = pc->getNumberOfFrames(depth_);
    if (n <= 0) return Error{what + ": holds no depth frames"};
    info_.frame_count = n;
    info_.description = "recording " + path + " (" + std::to_string(n) + " frames, " +
                        std::to_string(info_.intrinsics.width) + "x" + std::to_string(info_.intrinsics.height) + ")";
    return Status::Ok();
  }
  Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) override {
    if (read_ >= *info_.frame_count) return std::optional<DepthFrame>();
    auto f = read_raw(timeout_ms);
    if (!f) return f.error();
    ++read_;
    return std::optional<DepthFrame>(to_depth_frame(*f, info_.intrinsics, info_.depth_units_per_metre));
  }

 private:
  int64_t read_ = 0;
};

}  // namespace

Expected<std::unique_ptr<DepthSource>> open_openni_device(const std::string& uri, const OpenParams& params) {
  auto src = std::make_unique<OpenNIDeviceSource>();
  if (Status st = src->open(uri, params); !st) return st.error();
  return std::unique_ptr<DepthSource>(std::move(src));
}

Expected<std::unique_ptr<DepthSource>> open_oni_file(const std::string& path, const OpenParams& params) {
  auto src = std::make_unique<OniFileSource>();
  if (Status st = src->open(path, params); !st) return st.error();
  return std::unique_ptr<DepthSource>(std::move(src));
}

Expected<std::vector<DeviceEntry>> list_openni_devices() {
  if (Status st = ensure_openni(); !st) return st.error();
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::vector<DeviceEntry> out;
  for (int i = 0; i < list.getSize(); ++i) out.push_back({list[i].getUri(), list[i].getVendor(), list[i].getName()});
  return out;
}

Expected<RecordResult> record_oni(const std::string& uri, const std::string& out_path, const RecordParams& params) {
  RecordResult r;
  {
    OpenNIDeviceSource dev;
    if (Status st = dev.open(uri, {}); !st) return st.error();
    r.description = dev.info().description;
    const std::string tmp = out_path + ".tmp.oni";
    std::error_code ec;
    fs::remove(tmp, ec);
    openni::Recorder rec;
    if (rec.create(tmp.c_str()) != openni::STATUS_OK) return Error{out_path + ": cannot create the recording: " + oni_error()};
    if (rec.attach(dev.depth_stream(), false) != openni::STATUS_OK)
      return Error{out_path + ": cannot attach the depth stream to the recorder: " + oni_error()};
    if (rec.start() != openni::STATUS_OK) return Error{out_path + ": cannot start recording: " + oni_error()};
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t cpu0 = std::clock();  // process CPU time on Linux, every thread included
    int first_index = -1, last_index = -1;
    Status failure;
    std::chrono::steady_clock::time_point t_first{}, t_last{};
    // The recorder writes on its own thread; this loop only counts frames and watches the frame numbers.
    while ((params.frames <= 0 || r.frames_seen < params.frames) && !(params.stop && params.stop->load())) {
      int index = 0;
      auto f = dev.next_frame_indexed(params.frame_timeout_ms, index);
      if (!f) {
        failure = f.error();
        break;
      }
      if (last_index >= 0 && index > last_index + 1) r.index_gaps += index - last_index - 1;
      if (first_index < 0) first_index = index;
      last_index = index;
      t_last = std::chrono::steady_clock::now();
      if (r.frames_seen == 0) t_first = t_last;
      // Count by the sensor's frame numbers: a frame this loop missed was still handed to the recorder.
      r.frames_seen = last_index - first_index + 1;
    }
    // The sensor's rate: frame arrivals, first to last.
    const double span = std::chrono::duration<double>(t_last - t_first).count();
    r.fps = (r.frames_seen > 1 && span > 0) ? static_cast<double>(r.frames_seen - 1) / span : 0.0;
    // One more frame period lets the asynchronous recorder write the last frame it was handed.
    int spare = 0;
    if (failure.ok()) (void)dev.next_frame_indexed(params.frame_timeout_ms, spare);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_seconds = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    rec.stop();
    rec.destroy();
    dev.close();
    if (!failure.ok()) {
      // Nothing recorded: no file. Otherwise the take so far is the artist's work: keep it, closed by the
      // recorder's stop() above, and say what happened.
      if (r.frames_seen == 0) {
        fs::remove(tmp, ec);
        return failure.error();
      }
      r.interruption = "the device stopped during the take (" + failure.error().message + "); the " +
                       std::to_string(r.frames_seen) + " frames it sent before are kept in " + out_path;
    }
    fs::rename(tmp, out_path, ec);
    if (ec) return Error{out_path + ": cannot rename the finished recording: " + ec.message()};
  }
  auto check = open_oni_file(out_path);
  if (!check) return Error{out_path + ": the finished recording does not play back: " + check.error().message};
  r.frames_in_file = check.value()->info().frame_count.value_or(0);
  check.value()->close();
  return r;
}

}  // namespace meshreel::capture
