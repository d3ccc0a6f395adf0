// ARKit blendshape performances (CSV) and their mapping onto ICT FaceKit expressions (arkit_performance.h).
#include "meshreel/arkit_performance.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "../io/text_parse.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      out.push_back(text::trim(line.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

bool is_head_or_eye_rotation(std::string_view name) {
  for (const char* n : {"HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll", "RightEyeYaw",
                        "RightEyePitch", "RightEyeRoll"})
    if (name == n) return true;
  return false;
}

}  // namespace

Expected<ArkitPerformance> read_arkit_csv(const std::string& path, double fps, int64_t max_frames) {
  if (!(fps > 0) || !std::isfinite(fps)) return Error{path + ": the frame rate must be positive"};
  // 52 weights and a few rotations per row, ~20 characters each: 64 MiB is far more than a long take.
  auto text_or = read_file_bytes(path, size_t(64) << 20);
  if (!text_or) return text_or.error();
  std::string_view rest(*text_or);
  auto next_line = [&rest]() {
    const size_t nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  const std::string_view header_line = next_line();
  const std::vector<std::string_view> header = split_commas(header_line);
  if (text::trim(header_line).empty()) return Error{path + ": empty, no header row"};
  ArkitPerformance p;
  p.path = path;
  p.fps = fps;
  // Column roles: -1 skipped (subframe), -2 frame number, -3 .. -5 head yaw, pitch, roll; >= 0 a channel.
  std::vector<int> role(header.size(), -1);
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string_view h = header[c];
    if (h.empty()) return Error{path + ": header column " + std::to_string(c + 1) + " has no name"};
    if (h == "frame") role[c] = -2;
    else if (h == "subframe" || h == "timecode") role[c] = -1;
    else if (h == "HeadYaw") role[c] = -3;
    else if (h == "HeadPitch") role[c] = -4;
    else if (h == "HeadRoll") role[c] = -5;
    else if (is_head_or_eye_rotation(h)) role[c] = -1;
    else {
      role[c] = int(p.channels.size());
      p.channels.emplace_back(h);
    }
  }
  if (p.channels.empty()) return Error{path + ": no blendshape weight columns in the header"};
  std::vector<std::vector<double>> rows;
  std::vector<Eigen::Vector3d> head;
  bool has_frame = false;
  for (int64_t line_no = 2; !rest.empty(); ++line_no) {
    const std::string_view line = next_line();
    if (text::trim(line).empty()) continue;
    if (int64_t(rows.size()) >= max_frames)
      return Error{path + ": more than " + std::to_string(max_frames) + " frames"};
    const std::vector<std::string_view> cells = split_commas(line);
    if (cells.size() != header.size())
      return Error{path + ": line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                   " columns, the header " + std::to_string(header.size())};
    std::vector<double> w(p.channels.size());
    Eigen::Vector3d ypr = Eigen::Vector3d::Zero();
    double frame = 0;
    for (size_t c = 0; c < cells.size(); ++c) {
      double v = 0;
      const text::NumberError e = text::parse_double(cells[c], v);
      if (e != text::NumberError::None)
        return Error{path + ": line " + std::to_string(line_no) + ", column " + std::string(header[c]) + ": '" +
                     std::string(cells[c].substr(0, 40)) + "' " + text::describe(e)};
      if (role[c] >= 0) w[size_t(role[c])] = v;
      else if (role[c] == -2) frame = v, has_frame = true;
      else if (role[c] <= -3) ypr[-3 - role[c]] = v;
    }
    rows.push_back(std::move(w));
    head.push_back(ypr);
    if (has_frame) p.frame_number.push_back(frame);
  }
  if (rows.empty()) return Error{path + ": a header but no frames"};
  p.weights.resize(Eigen::Index(rows.size()), Eigen::Index(p.channels.size()));
  p.head_ypr_rad.resize(Eigen::Index(rows.size()), 3);
  for (size_t f = 0; f < rows.size(); ++f) {
    for (size_t c = 0; c < rows[f].size(); ++c) p.weights(Eigen::Index(f), Eigen::Index(c)) = rows[f][c];
    p.head_ypr_rad.row(Eigen::Index(f)) = head[f].transpose();
  }
  return p;
}

Expected<IctDrive> arkit_to_ict(const ArkitPerformance& performance, const std::vector<std::string>& ict_shape_names,
                                const IctDriveParams& params) {
  IctDrive d;
  d.shape_names = ict_shape_names;
  const Eigen::Index F = performance.weights.rows(), S = Eigen::Index(ict_shape_names.size());
  d.weights = Eigen::MatrixXd::Zero(F, S);
  std::vector<int> driven(size_t(S), 0);
  auto find = [&](const std::string& n) {
    for (Eigen::Index s = 0; s < S; ++s)
      if (ict_shape_names[size_t(s)] == n) return s;
    return Eigen::Index(-1);
  };
  for (size_t c = 0; c < performance.channels.size(); ++c) {
    std::string base = performance.channels[c];
    std::string side;
    // JawLeft and MouthLeft are directions, not sides: ICT names them jawLeft and mouthLeft.
    std::string whole = base;
    if (!whole.empty()) whole[0] = char(std::tolower(static_cast<unsigned char>(whole[0])));
    auto ends_with = [&](const std::string& suffix) {
      return base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends_with("Left")) side = "_L", base.resize(base.size() - 4);
    else if (ends_with("Right")) side = "_R", base.resize(base.size() - 5);
    if (!base.empty()) base[0] = char(std::tolower(static_cast<unsigned char>(base[0])));
    std::vector<Eigen::Index> targets;
    if (const Eigen::Index s = find(whole); s >= 0) targets.push_back(s);
    else if (const Eigen::Index s1 = find(base + side); s1 >= 0) targets.push_back(s1);
    else if (side.empty()) {
      for (const char* sd : {"_L", "_R"})
        if (const Eigen::Index s2 = find(base + sd); s2 >= 0) targets.push_back(s2);
    }
    if (targets.empty()) {
      d.unmapped.push_back(performance.channels[c]);
      continue;
    }
    // Relative to the rest percentile of this channel over the take.
    Eigen::VectorXd col = performance.weights.col(Eigen::Index(c));
    double rest = 0;
    if (params.rest_percentile > 0 && F > 0) {
      std::vector<double> sorted(col.data(), col.data() + F);
      std::sort(sorted.begin(), sorted.end());
      const double q = std::clamp(params.rest_percentile / 100.0, 0.0, 1.0) * double(F - 1);
      rest = sorted[size_t(std::floor(q))];
    }
    for (Eigen::Index f = 0; f < F; ++f) {
      double w = col[f];
      if (rest < 1.0) w = (w - rest) / (1.0 - rest);
      col[f] = std::clamp(w, 0.0, 1.0);
    }
    for (const Eigen::Index s : targets) {
      d.weights.col(s) = d.weights.col(s).cwiseMax(col);
      driven[size_t(s)] = 1;
    }
  }
  for (Eigen::Index s = 0; s < S; ++s)
    if (!driven[size_t(s)]) d.undriven.push_back(ict_shape_names[size_t(s)]);
  if (d.unmapped.size() == performance.channels.size())
    return Error{performance.path + ": none of its " + std::to_string(performance.channels.size()) +
                 " channels names an ICT expression"};
  if (params.mouth_close_at_most_jaw_open) {
    const Eigen::Index close = find("mouthClose"), jaw = find("jawOpen");
    if (close >= 0 && jaw >= 0) d.weights.col(close) = d.weights.col(close).cwiseMin(d.weights.col(jaw));
  }
  return d;
}

}  // namespace meshreel
