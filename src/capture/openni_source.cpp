// OpenNI2 sources: a live device, an .oni recording (manual stepping: setSpeed(-1), repeat on, stop after
// getNumberOfFrames(); never seek(), which crashes in Debian's build), and recording through openni::Recorder.
// See ../shared/notes/openni2.md for the behaviour of Debian's OpenNI2 these rules come from.
#include <OpenNI.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "meshreel/capture/depth_source.h"
#include "meshreel/color_registration.h"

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

// Copies an OpenNI RGB888 frame (any stride, cropping) into a full-size image.
ColorImage to_color_image(const openni::VideoFrameRef& f, int W, int H) {
  ColorImage out;
  out.width = W;
  out.height = H;
  out.rgb.assign(size_t(W) * size_t(H) * 3, 0);
  const int ox = f.getCroppingEnabled() ? f.getCropOriginX() : 0, oy = f.getCroppingEnabled() ? f.getCropOriginY() : 0;
  const int w = f.getWidth(), h = f.getHeight(), stride = f.getStrideInBytes();
  const auto* base = static_cast<const uint8_t*>(f.getData());
  for (int v = 0; v < h; ++v) {
    const int y = v + oy;
    if (y < 0 || y >= H) continue;
    const uint8_t* row = base + static_cast<size_t>(v) * stride;
    for (int u = 0; u < w; ++u) {
      const int x = u + ox;
      if (x >= 0 && x < W) std::memcpy(&out.rgb[(size_t(y) * size_t(W) + size_t(x)) * 3], row + size_t(u) * 3, 3);
    }
  }
  return out;
}

// What device and playback sources share: a device with one started depth stream, and a colour stream where
// there is one, paired with depth by timestamp.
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
  // Opens `uri` (a device URI or an .oni path) and starts depth, and colour where wanted and present.
  Status open_device(const std::string& uri, const std::string& what, const OpenParams& params, bool is_file) {
    if (Status st = ensure_openni(); !st) return st;
    if (device_.open(uri.empty() ? openni::ANY_DEVICE : uri.c_str()) != openni::STATUS_OK)
      return Error{what + (is_file ? ": cannot open (corrupt or truncated .oni?): " : ": cannot open: ") + oni_error()};
    if (!device_.hasSensor(openni::SENSOR_DEPTH)) return Error{what + ": has no depth sensor"};
    if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK)
      return Error{what + ": cannot create the depth stream: " + oni_error()};
    if (!device_.isFile()) depth_.setMirroringEnabled(false);  // a device may not support it; frames then come as sent
    const openni::VideoMode mode = depth_.getVideoMode();
    const int W = mode.getResolutionX(), H = mode.getResolutionY();
    if (params.color && device_.hasSensor(openni::SENSOR_COLOR)) open_color(W, H, is_file);
    // Colour first: then the first depth frame already has a colour frame beside it.
    if (color_.isValid() && color_.start() != openni::STATUS_OK) {
      color_note_ = "the colour stream would not start: " + oni_error();
      color_.destroy();
    }
    if (depth_.start() != openni::STATUS_OK) return Error{what + ": cannot start the depth stream: " + oni_error()};
    info_.intrinsics = intrinsics_from_fov(depth_, W, H);
    if (params.intrinsics) {
      info_.intrinsics = *params.intrinsics;
      info_.intrinsics.width = W;
      info_.intrinsics.height = H;
    }
    info_.depth_units_per_metre = units_per_metre(mode.getPixelFormat());
    info_.fps = mode.getFps() > 0 ? mode.getFps() : 30;
    info_.has_color = color_.isValid();
    if (info_.has_color) {
      const openni::VideoMode cm = color_.getVideoMode();
      color_w_ = cm.getResolutionX();
      color_h_ = cm.getResolutionY();
      reg_.color_intrinsics = scale_intrinsics(info_.intrinsics, color_w_, color_h_);
      if (registered_) {
        info_.color_registration = is_file ? "registered to depth when recorded (image registration depth-to-colour)"
                                           : "the device's depth-to-colour image registration";
      } else {
        // The colour camera's own pinhole, from its field of view, at the pose the caller knows (or at the depth
        // camera's, said so).
        reg_.color_intrinsics = intrinsics_from_fov(color_, color_w_, color_h_);
        if (params.color_from_depth_mm) {
          reg_.color_from_depth_mm = *params.color_from_depth_mm;
          info_.color_registration = "reprojected through the colour stream's field of view and the given depth-to-colour pose";
        } else {
          info_.color_registration = "reprojected through the colour stream's field of view, the colour camera assumed at the depth "
                                     "camera (no registration on the device and no depth-to-colour pose given: expect parallax "
                                     "of a few pixels)";
        }
      }
    } else if (!color_note_.empty()) {
      info_.color_registration = "no colour: " + color_note_;
    }
    // Pairing tolerance: half a frame period, plus a millisecond for clocks that round.
    pair_tolerance_us_ = static_cast<int64_t>(0.5e6 / info_.fps) + 1000;
    what_ = what;
    return Status::Ok();
  }

  // Creates the colour stream: RGB888, at the depth size where the device offers it (else its largest RGB888
  // mode), synchronised and registered to depth where the device can.
  void open_color(int W, int H, bool is_file) {
    if (color_.create(device_, openni::SENSOR_COLOR) != openni::STATUS_OK) {
      color_note_ = "cannot create the colour stream: " + oni_error();
      return;
    }
    if (!is_file) {
      color_.setMirroringEnabled(false);
      const openni::SensorInfo& si = color_.getSensorInfo();
      const openni::Array<openni::VideoMode>& modes = si.getSupportedVideoModes();
      int best = -1;
      for (int k = 0; k < modes.getSize(); ++k) {
        if (modes[k].getPixelFormat() != openni::PIXEL_FORMAT_RGB888) continue;
        const bool same = modes[k].getResolutionX() == W && modes[k].getResolutionY() == H;
        if (best < 0 || same || (!(modes[best].getResolutionX() == W && modes[best].getResolutionY() == H) &&
                                 modes[k].getResolutionX() > modes[best].getResolutionX()))
          best = k;
        if (same) break;
      }
      if (best < 0) {
        color_note_ = "the colour sensor offers no RGB888 mode";
        color_.destroy();
        return;
      }
      if (!(color_.getVideoMode().getPixelFormat() == modes[best].getPixelFormat() &&
            color_.getVideoMode().getResolutionX() == modes[best].getResolutionX() &&
            color_.getVideoMode().getResolutionY() == modes[best].getResolutionY()))
        color_.setVideoMode(modes[best]);
      device_.setDepthColorSyncEnabled(true);  // where supported: both streams on one clock
      if (device_.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) &&
          device_.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) == openni::STATUS_OK)
        registered_ = true;
    } else {
      // A recording stores the streams' properties, not the device's registration mode: take its colour as
      // registered when the two streams share a field of view (the same pinhole), as a registered take has.
      const double dh = std::abs(color_.getHorizontalFieldOfView() - depth_.getHorizontalFieldOfView());
      const double dv = std::abs(color_.getVerticalFieldOfView() - depth_.getVerticalFieldOfView());
      openni::ImageRegistrationMode m = openni::IMAGE_REGISTRATION_OFF;
      registered_ = (device_.getProperty(openni::DEVICE_PROPERTY_IMAGE_REGISTRATION, &m) == openni::STATUS_OK &&
                     m == openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) ||
                    (dh < 0.005 * depth_.getHorizontalFieldOfView() && dv < 0.005 * depth_.getVerticalFieldOfView());
    }
    if (color_.getVideoMode().getPixelFormat() != openni::PIXEL_FORMAT_RGB888) {
      color_note_ = "the colour stream is not RGB888";
      color_.destroy();
    }
  }

  // The next depth frame with the colour frame nearest to it in time (within pair_tolerance_us_), reading
  // both streams as their frames come so that none is lost: a depth frame waits until colour has passed its
  // time (or the colour stream ended, or the next depth frame came).
  Expected<std::optional<DepthFrame>> next_paired(int timeout_ms, int* frame_index) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      if (!pending_.empty()) {
        const Pending& p = pending_.front();
        const bool color_done = !color_.isValid() || color_ended();
        // Colour stamped at or after the depth frame: any colour still to come is further from it.
        const bool passed = !colors_.empty() && colors_.back().timestamp_us >= p.timestamp_us;
        if (color_done || passed || pending_.size() > 1) {
          Pending out = std::move(pending_.front());
          pending_.pop_front();
          attach_color(out);
          // A live reader that fell behind (OpenNI2 keeps only each stream's newest frame) can hold a stale
          // depth frame whose colour was already replaced by the next one: when a newer depth frame is ready,
          // that one is the frame to give, with its colour, and the stale one goes (a live view wants the
          // newest frame anyway; recordings step frame by frame and never get here).
          if (out.frame.color.empty() && live() && color_.isValid() && pending_.empty() && take_ready_depth()) continue;
          if (frame_index) *frame_index = out.index;
          return std::optional<DepthFrame>(std::move(out.frame));
        }
      }
      if (depth_ended()) {
        if (pending_.empty()) return std::optional<DepthFrame>();
      }
      const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count());
      if (left <= 0) {
        if (!pending_.empty()) {
          // Colour stopped coming: the depth frame goes without it rather than not at all.
          Pending out = std::move(pending_.front());
          pending_.pop_front();
          if (frame_index) *frame_index = out.index;
          return std::optional<DepthFrame>(std::move(out.frame));
        }
        return Error{what_ + ": no depth frame within " + std::to_string(timeout_ms) + " ms (the sensor stopped sending?)"};
      }
      openni::VideoStream* wait[2];
      int n = 0;
      if (!depth_ended()) wait[n++] = &depth_;
      if (color_.isValid() && !color_ended()) wait[n++] = &color_;
      if (n == 0) continue;  // both ended: the pending frames go out above
      int ready = -1;
      const openni::Status st = openni::OpenNI::waitForAnyStream(wait, n, &ready, left);
      if (st == openni::STATUS_TIME_OUT) continue;
      if (st != openni::STATUS_OK || ready < 0 || ready >= n) return Error{what_ + ": waiting for a frame failed: " + oni_error()};
      openni::VideoFrameRef f;
      if (wait[ready]->readFrame(&f) != openni::STATUS_OK || !f.isValid())
        return Error{what_ + ": cannot read a " + std::string(wait[ready] == &depth_ ? "depth" : "colour") + " frame: " + oni_error()};
      if (wait[ready] == &depth_) {
        push_depth(f);
      } else {
        ++color_read_;
        ColorFrame c;
        c.timestamp_us = static_cast<int64_t>(f.getTimestamp());
        c.image = to_color_image(f, color_w_, color_h_);
        // A timestamp that goes back is a recording starting over: older colour cannot pair with what follows.
        if (!colors_.empty() && c.timestamp_us < colors_.back().timestamp_us) colors_.clear();
        colors_.push_back(std::move(c));
        while (colors_.size() > 4) colors_.pop_front();
      }
    }
  }

  // Recordings know how many frames each stream holds; a device never ends.
  virtual bool depth_ended() const { return false; }
  virtual bool color_ended() const { return false; }
  virtual bool live() const { return true; }

  // Reads the depth frame that is ready now, if any, into pending_ (no wait).
  bool take_ready_depth() {
    openni::VideoStream* streams[1] = {&depth_};
    int ready = -1;
    if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, 0) != openni::STATUS_OK || ready != 0) return false;
    openni::VideoFrameRef f;
    if (depth_.readFrame(&f) != openni::STATUS_OK || !f.isValid()) return false;
    push_depth(f);
    return true;
  }

  // A depth frame read: it waits in pending_ for its colour.
  void push_depth(const openni::VideoFrameRef& f) {
    ++depth_read_;
    Pending p;
    p.frame = to_depth_frame(f, info_.intrinsics, info_.depth_units_per_metre);
    p.timestamp_us = static_cast<int64_t>(f.getTimestamp());
    p.index = f.getFrameIndex();
    pending_.push_back(std::move(p));
  }

  struct Pending {
    DepthFrame frame;
    int64_t timestamp_us = 0;
    int index = 0;
  };
  struct ColorFrame {
    int64_t timestamp_us = 0;
    ColorImage image;
  };

  void attach_color(Pending& p) {
    const ColorFrame* best = nullptr;
    for (const ColorFrame& c : colors_)
      if (!best || std::llabs(c.timestamp_us - p.timestamp_us) < std::llabs(best->timestamp_us - p.timestamp_us)) best = &c;
    if (!best || std::llabs(best->timestamp_us - p.timestamp_us) > pair_tolerance_us_) {
      ++unpaired_;
      return;
    }
    if (registered_ && color_w_ == p.frame.width() && color_h_ == p.frame.height()) {
      p.frame.color = best->image;
      return;
    }
    auto r = register_color_to_depth(p.frame, best->image, reg_, what_ + ": colour frame");
    if (r) p.frame.color = std::move(r->image);
  }

  openni::Device device_;
  openni::VideoStream depth_, color_;
  SourceInfo info_;
  std::string what_;
  bool closed_ = false;
  bool registered_ = false;
  int color_w_ = 0, color_h_ = 0;
  ColorRegistrationParams reg_;
  std::string color_note_;
  int64_t pair_tolerance_us_ = 17000;
  std::deque<Pending> pending_;
  std::deque<ColorFrame> colors_;
  int64_t depth_read_ = 0, color_read_ = 0, unpaired_ = 0;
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
    if (Status st = open_device(target, what, params, false); !st) return st;
    const openni::DeviceInfo& di = device_.getDeviceInfo();
    info_.description = std::string("OpenNI2 device ") + di.getVendor() + " " + di.getName() + " (" + target + ")";
    return Status::Ok();
  }
  Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) override { return next_paired(timeout_ms, nullptr); }
  openni::VideoStream& depth_stream() { return depth_; }
  openni::VideoStream* color_stream() { return color_.isValid() ? &color_ : nullptr; }
  Expected<std::optional<DepthFrame>> next_frame_indexed(int timeout_ms, int& frame_index) {
    return next_paired(timeout_ms, &frame_index);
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
    if (Status st = open_device(path, what, params, true); !st) return st;
    openni::PlaybackControl* pc = device_.getPlaybackControl();
    if (!pc) return Error{what + ": OpenNI2 gives no playback control"};
    pc->setSpeed(-1.0f);  // manual stepping: one frame per read, none dropped (speed 0 drops frames)
    pc->setRepeatEnabled(true);  // closing with repeat off crashed 1 run in 25
    const int n = pc->getNumberOfFrames(depth_);
    if (n <= 0) return Error{what + ": holds no depth frames"};
    info_.frame_count = n;
    color_count_ = color_.isValid() ? pc->getNumberOfFrames(color_) : 0;
    if (color_.isValid() && color_count_ <= 0) {
      color_.stop();
      color_.destroy();
      info_.has_color = false;
    }
    info_.description = "recording " + path + " (" + std::to_string(n) + " frames, " +
                        std::to_string(info_.intrinsics.width) + "x" + std::to_string(info_.intrinsics.height) +
                        (info_.has_color ? ", with colour" : "") + ")";
    return Status::Ok();
  }
  Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) override {
    if (returned_ >= *info_.frame_count) return std::optional<DepthFrame>();
    auto f = next_paired(timeout_ms, nullptr);
    if (f && f->has_value()) ++returned_;
    return f;
  }

 private:
  // Repeat is on (see above): a stream has ended once its frames were all read, whatever the player does next.
  bool depth_ended() const override { return depth_read_ >= *info_.frame_count; }
  bool live() const override { return false; }
  bool color_ended() const override { return color_read_ >= color_count_; }
  int64_t returned_ = 0;
  int64_t color_count_ = 0;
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
    // Colour as JPEG (the recorder's lossy option applies to colour only): a lossless 640 x 480 colour stream
    // is 27 MB a second.
    if (openni::VideoStream* cs = dev.color_stream(); cs && rec.attach(*cs, true) == openni::STATUS_OK) r.color = true;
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
  r.color = check.value()->info().has_color;
  check.value()->close();
  return r;
}

}  // namespace meshreel::capture
