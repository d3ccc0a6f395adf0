// The texture term's constraints (texture_term.h). Papers: Weise et al. 2011, Thies et al. 2016, Innmann et
// al. 2016, Fyffe et al. 2014 (see the header); DIS flow: T. Kroeger, R. Timofte, D. Dai, L. Van Gool, "Fast
// optical flow using dense inverse search", ECCV 2016.
#include "meshreel/texture_term.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <Eigen/Dense>

#include "meshreel/virtual_depth_camera.h"

namespace meshreel {

namespace {

float grey(float r, float g, float b) { return 0.299f * r + 0.587f * g + 0.114f * b; }

// (I - local mean) / local deviation over the pixels of `mask` (1) only, 0 elsewhere: smooth shading, gain
// and the render's missing lighting all vanish, texture stays. As 8 bits around 128 for the flow.
cv::Mat normalise(const cv::Mat& I, const cv::Mat& mask, double sigma, double floor) {
  cv::Mat Im = I.mul(mask), I2m = I.mul(I).mul(mask), m, s1, s2;
  const cv::Size k(0, 0);
  cv::GaussianBlur(mask, m, k, sigma, sigma, cv::BORDER_REPLICATE);
  cv::GaussianBlur(Im, s1, k, sigma, sigma, cv::BORDER_REPLICATE);
  cv::GaussianBlur(I2m, s2, k, sigma, sigma, cv::BORDER_REPLICATE);
  cv::Mat out(I.size(), CV_32F);
  for (int y = 0; y < I.rows; ++y)
    for (int x = 0; x < I.cols; ++x) {
      const float w = m.at<float>(y, x);
      if (mask.at<float>(y, x) <= 0 || w < 1e-3f) {
        out.at<float>(y, x) = 0;
        continue;
      }
      const float mean = s1.at<float>(y, x) / w;
      const float var = std::max(0.0f, s2.at<float>(y, x) / w - mean * mean);
      // The floor: below it there is no texture to speak of, and dividing by less would blow sensor noise up
      // into texture the flow then matches.
      out.at<float>(y, x) = (I.at<float>(y, x) - mean) / std::sqrt(var + float(floor * floor));
    }
  return out;
}

cv::Mat to8(const cv::Mat& n) {
  cv::Mat out;
  n.convertTo(out, CV_8U, 32.0, 128.0);  // +-4 deviations fill the range
  return out;
}

Eigen::Vector2f bilinear_flow(const cv::Mat& flow, float x, float y) {
  const int x0 = std::clamp(int(std::floor(x)), 0, flow.cols - 2), y0 = std::clamp(int(std::floor(y)), 0, flow.rows - 2);
  const float fx = std::clamp(x - float(x0), 0.0f, 1.0f), fy = std::clamp(y - float(y0), 0.0f, 1.0f);
  auto at = [&](int xx, int yy) {
    const cv::Vec2f v = flow.at<cv::Vec2f>(yy, xx);
    return Eigen::Vector2f(v[0], v[1]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

}  // namespace

double block_artifact_ratio(const float* g, int w, int h, int u0, int v0) {
  if (w < 17 || h < 17) return 0.0;
  double across = 0, within = 0;
  int64_t n_across = 0, n_within = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float c = g[size_t(y) * size_t(w) + size_t(x)];
      // The step to the right neighbour and to the one below; a step between pixels 8k - 1 and 8k of the
      // frame crosses a block border.
      // Each step clipped at 5 grey levels: the codec's steps are a level or two, and a few strong edges of
      // the image (the face's outline) would otherwise decide the ratio by where they happen to fall.
      constexpr double kClip = 5.0 / 255.0;
      if (x + 1 < w) {
        const double d = std::min(kClip, double(std::abs(g[size_t(y) * size_t(w) + size_t(x + 1)] - c)));
        if ((u0 + x + 1) % 8 == 0) across += d, ++n_across;
        else within += d, ++n_within;
      }
      if (y + 1 < h) {
        const double d = std::min(kClip, double(std::abs(g[size_t(y + 1) * size_t(w) + size_t(x)] - c)));
        if ((v0 + y + 1) % 8 == 0) across += d, ++n_across;
        else within += d, ++n_within;
      }
    }
  if (n_across == 0 || n_within == 0 || !(within > 0)) return 0.0;
  return (across / double(n_across)) / (within / double(n_within));
}

void texture_residual(const Eigen::Vector3d& p, const Eigen::Vector2d& t, const CameraIntrinsics& K, Eigen::Vector2d& e,
                      Eigen::Matrix<double, 2, 3>& J) {
  // (z / fx) (project(p) - t) = (x + (cx - tu) z / fx, (fy / fx) y + (cy - tv) z / fx): linear in p, so
  // Gauss-Newton takes it exactly, and its size is the miss in mm at the point's depth.
  J << 1.0, 0.0, (K.cx - t.x()) / K.fx, 0.0, K.fy / K.fx, (K.cy - t.y()) / K.fx;
  e = J * p;
}

TextureTermResult texture_constraints(const Mesh& mesh, const AlbedoSource& albedo, const MatrixX3d& V,
                                      const ColorImage& observed, const std::vector<int32_t>& pap,
                                      const CameraIntrinsics& K, const TextureTermParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  TextureTermResult out;
  const int W = K.width, H = K.height;
  if (params.w_texture <= 0 || W <= 0 || H <= 0 || observed.width != W || observed.height != H ||
      observed.rgb.size() != size_t(W) * size_t(H) * 3 || pap.size() != size_t(W) * size_t(H) || mesh.F.rows() == 0) {
    return out;
  }
  const Raster r = rasterize(V, mesh.F, K);
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      if (r.triangle[size_t(v) * size_t(W) + size_t(u)] >= 0) {
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
        ++out.pixels_rendered;
      }
  if (out.pixels_rendered < 16) return out;
  u0 = std::max(0, u0 - params.margin_px), v0 = std::max(0, v0 - params.margin_px);
  u1 = std::min(W - 1, u1 + params.margin_px), v1 = std::min(H - 1, v1 + params.margin_px);
  const int cw = u1 - u0 + 1, ch = v1 - v0 + 1;

  // The render and the observation, grey, on the crop. The render is the albedo under the lighting the
  // observation shows: second-order spherical harmonics of the normal (Ramamoorthi and Hanrahan 2001, "An
  // efficient representation for irradiance environment maps"), fitted by least squares to the observed grey
  // over the rendered surface, as Face2Face estimates its lighting. Without it, the shading of the nose and eye
  // sockets in the observation (at the scale of the texture) is what the flow would match.
  const MatrixX3f N = vertex_normals(V.cast<float>(), mesh.F);
  cv::Mat R(ch, cw, CV_32F, cv::Scalar(0)), Rmask(ch, cw, CV_32F, cv::Scalar(0)), O(ch, cw, CV_32F);
  std::vector<Eigen::Matrix<double, 9, 1>> basis;
  std::vector<float> albedo_grey, observed_grey;
  std::vector<std::pair<int, int>> where;
  std::vector<float> rendered_z;  // for the inset's size in pixels
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      const size_t idx = size_t(v0 + y) * size_t(W) + size_t(u0 + x);
      const uint8_t* c = observed.rgb.data() + idx * 3;
      O.at<float>(y, x) = grey(c[0], c[1], c[2]) / 255.0f;
      const int32_t f = r.triangle[idx];
      if (f < 0) continue;
      const float b1 = r.bary[idx].x(), b2 = r.bary[idx].y(), b0 = 1.0f - b1 - b2;
      const Eigen::Vector3f a = albedo_at(mesh, albedo, f, b1, b2);
      Eigen::Vector3d n = (b0 * N.row(mesh.F(f, 0)) + b1 * N.row(mesh.F(f, 1)) + b2 * N.row(mesh.F(f, 2))).cast<double>().transpose();
      const Eigen::Vector3d ray((u0 + x - K.cx) / K.fx, (v0 + y - K.cy) / K.fy, 1.0);
      if (n.dot(ray) > 0) n = -n;
      n.normalize();
      Eigen::Matrix<double, 9, 1> Y;
      Y << 1, n.x(), n.y(), n.z(), n.x() * n.y(), n.x() * n.z(), n.y() * n.z(), n.x() * n.x() - n.y() * n.y(), 3 * n.z() * n.z() - 1;
      basis.push_back(Y);
      albedo_grey.push_back(grey(a.x(), a.y(), a.z()));
      observed_grey.push_back(O.at<float>(y, x));
      where.emplace_back(x, y);
      rendered_z.push_back(r.z_mm[idx]);
      Rmask.at<float>(y, x) = 1;
    }
  // O ~ albedo * (l . Y(n)): linear in l. Twice: the second time without the pixels the first fit missed by
  // more than 3 robust deviations (a specular highlight, a region that moved).
  Eigen::Matrix<double, 9, 1> l = Eigen::Matrix<double, 9, 1>::Zero();
  l(0) = 1;
  std::vector<uint8_t> use(basis.size(), 1);
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> bvec = Eigen::Matrix<double, 9, 1>::Zero();
    for (size_t i = 0; i < basis.size(); ++i) {
      if (!use[i]) continue;
      const Eigen::Matrix<double, 9, 1> row = double(albedo_grey[i]) * basis[i];
      A += row * row.transpose();
      bvec += row * double(observed_grey[i]);
    }
    A.diagonal().array() += 1e-6 * (A.trace() / 9 + 1e-12);
    l = A.ldlt().solve(bvec);
    std::vector<float> res(basis.size());
    for (size_t i = 0; i < basis.size(); ++i) res[i] = std::abs(observed_grey[i] - float(albedo_grey[i] * l.dot(basis[i])));
    std::vector<float> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
    const float cut = 3.0f * 1.4826f * std::max(1e-4f, sorted[sorted.size() / 2]);
    for (size_t i = 0; i < basis.size(); ++i) use[i] = res[i] <= cut;
  }
  for (size_t i = 0; i < basis.size(); ++i)
    R.at<float>(where[i].second, where[i].first) = float(albedo_grey[i] * l.dot(basis[i]));
  // Around the face the render shows nothing where the observation shows the neck, shoulders, background;
  // the observation itself is what the render would show there, so it is pasted in (fill_outside). The
  // face's own holes (eyes, mouth) stay empty: what shows through them moved with the face. Both images are
  // then normalised over the same pixels, so their local means and deviations agree up to the border.
  cv::Mat Rf = R.clone(), Rfmask = Rmask.clone();
  if (params.fill_outside) {
    cv::Mat empty8 = Rmask <= 0, labels;
    cv::connectedComponents(empty8, labels, 4, CV_32S);
    std::vector<uint8_t> outer(size_t(cw) * size_t(ch) + 1, 0);
    for (int x = 0; x < cw; ++x)
      for (const int y : {0, ch - 1}) outer[size_t(labels.at<int32_t>(y, x))] = 1;
    for (int y = 0; y < ch; ++y)
      for (const int x : {0, cw - 1}) outer[size_t(labels.at<int32_t>(y, x))] = 1;
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) {
        const int32_t lab = labels.at<int32_t>(y, x);
        if (lab > 0 && outer[size_t(lab)]) Rf.at<float>(y, x) = O.at<float>(y, x), Rfmask.at<float>(y, x) = 1;
      }
  }
  const cv::Mat Rn = normalise(Rf, Rfmask, params.normalise_sigma_px, params.normalise_floor),
                On = normalise(O, cv::Mat(ch, cw, CV_32F, cv::Scalar(1)), params.normalise_sigma_px, params.normalise_floor);
  const cv::Mat R8 = to8(Rn), O8 = to8(On);
  cv::Mat fw, bw;
  out.finest_scale = std::max(0, params.flow_finest_scale);
  if (params.block_artifact_ratio > 0 && out.finest_scale < 1) {
    // Over the whole frame: the codec's blocks are everywhere, the face's texture only in the crop, where
    // on the test plane it hid them (ratio 1.05 in the crop, 1.67 over the frame, JPEG quality 90).
    std::vector<float> g(size_t(W) * size_t(H));
    for (size_t i = 0; i < g.size(); ++i) {
      const uint8_t* c = observed.rgb.data() + 3 * i;
      g[i] = grey(c[0], c[1], c[2]) / 255.0f;
    }
    out.block_ratio = block_artifact_ratio(g.data(), W, H, 0, 0);
    if (out.block_ratio > params.block_artifact_ratio) out.finest_scale = 1;
  }
  if (!params.oracle) {
    cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
    dis->setFinestScale(out.finest_scale);
    dis->calc(R8, O8, fw);
    dis->calc(O8, R8, bw);
  }

  // The render's structure tensor, of the render's own grey (albedo under the fitted light), so that its size
  // is absolute: a gradient at the sensor's noise level constrains nothing. The weight W = T (T + eps I)^-1
  // (eigenvalues lambda / (lambda + eps), eps = gradient_noise^2) is near 1 across an edge of the lips or a
  // brow, about 1/2 on a 5 % blotch, near 0 on blank skin. (A weight relative to the face's median gradient
  // gave blank skin half weight on a face with little texture, and its flow noise cost the still parts of the
  // face 1.8 mm: tracking_bench --take sliding --set color=1.)
  cv::Mat Ix, Iy;
  cv::Sobel(R, Ix, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(R, Iy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::Mat Txx = Ix.mul(Ix), Txy = Ix.mul(Iy), Tyy = Iy.mul(Iy);
  const cv::Size k(0, 0);
  cv::GaussianBlur(Txx, Txx, k, params.tensor_sigma_px);
  cv::GaussianBlur(Txy, Txy, k, params.tensor_sigma_px);
  cv::GaussianBlur(Tyy, Tyy, k, params.tensor_sigma_px);
  const double eps = params.gradient_noise * params.gradient_noise;
  // Kept pixels are this far inside the rendered surface: at the face's holes (eyes, mouth) and its border
  // the render shows nothing where the observation shows eyeballs, teeth or hair.
  cv::Mat inside;
  {
    auto mid = rendered_z.begin() + std::ptrdiff_t(rendered_z.size() / 2);
    std::nth_element(rendered_z.begin(), mid, rendered_z.end());
    const double z_mid = std::max(1.0, double(*mid));
    out.inset_px = std::clamp(int(std::lround(params.inset_mm * K.fx / z_mid)), 1, 64);
  }
  cv::erode(Rmask, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * out.inset_px + 1, 2 * out.inset_px + 1)));

  cv::Mat border;  // diagnostics only
  if (params.inspect) {
    cv::Mat mask8;
    Rmask.convertTo(mask8, CV_8U);
    cv::distanceTransform(mask8, border, cv::DIST_L2, 3);
  }
  std::vector<double> flows;
  const int stride = std::max(1, params.stride_px);
  for (int y = 1; y + 1 < ch; y += stride) {
    for (int x = 1; x + 1 < cw; x += stride) {
      const int u = u0 + x, v = v0 + y;
      const size_t idx = size_t(v) * size_t(W) + size_t(u);
      const int32_t f = r.triangle[idx];
      if (f < 0) continue;
      ++out.pixels_checked;
      // Not at a depth edge of the render: all four neighbours on a surface within depth_edge_mm.
      bool edge = false;
      for (const int d : {-1, 1}) {
        for (const size_t n : {idx + size_t(d), size_t(int64_t(idx) + int64_t(d) * W)}) {
          if (n >= r.z_mm.size() || r.triangle[n] < 0 || std::abs(r.z_mm[n] - r.z_mm[idx]) > params.depth_edge_mm) edge = true;
        }
      }
      if (edge || inside.at<float>(y, x) <= 0) continue;
      Eigen::Vector2f fl;
      if (params.oracle) {
        const auto at = params.oracle(f, r.bary[idx]);
        if (!at) continue;
        fl = Eigen::Vector2f(float(at->x() - u), float(at->y() - v));
      } else {
        const cv::Vec2f fv = fw.at<cv::Vec2f>(y, x);
        fl = Eigen::Vector2f(fv[0], fv[1]);
      }
      if (!(fl.norm() < params.max_flow_px)) continue;
      const float xt = float(x) + fl.x(), yt = float(y) + fl.y();
      if (xt < 0 || yt < 0 || xt > float(cw - 1) || yt > float(ch - 1)) continue;
      if (!params.oracle && (fl + bilinear_flow(bw, xt, yt)).norm() > params.forward_backward_px) continue;
      const int ut = u0 + int(std::lround(xt)), vt = v0 + int(std::lround(yt));
      if (ut < 0 || vt < 0 || ut >= W || vt >= H || pap[size_t(vt) * size_t(W) + size_t(ut)] < 0) continue;
      Eigen::Matrix2d T;
      T << Txx.at<float>(y, x), Txy.at<float>(y, x), Txy.at<float>(y, x), Tyy.at<float>(y, x);
      const double tr = T.trace();
      if (!(tr > 0.05 * eps)) continue;  // blank: nothing to constrain, skip the work
      TextureConstraint c;
      c.triangle = f;
      c.bary = r.bary[idx];
      const float b0 = 1.0f - c.bary.x() - c.bary.y();
      const int corner = b0 >= c.bary.x() && b0 >= c.bary.y() ? 0 : c.bary.x() >= c.bary.y() ? 1 : 2;
      c.vertex = mesh.F(f, corner);
      c.target_px = Eigen::Vector2d(double(u0) + xt, double(v0) + yt);
      c.source_px = Eigen::Vector2d(double(u), double(v));
      if (!border.empty()) c.border_px = border.at<float>(y, x);
      c.weight = params.w_texture * T * (T + eps * Eigen::Matrix2d::Identity()).inverse();
      c.weight = 0.5 * (c.weight + c.weight.transpose());  // symmetric in exact arithmetic
      out.constraints.push_back(c);
      flows.push_back(fl.norm());
    }
  }
  out.pixels_kept = int64_t(out.constraints.size());
  if (!flows.empty()) {
    std::nth_element(flows.begin(), flows.begin() + std::ptrdiff_t(flows.size() / 2), flows.end());
    out.median_flow_px = flows[flows.size() / 2];
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (params.inspect) params.inspect(out);
  return out;
}

}  // namespace meshreel
