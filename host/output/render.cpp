#include "output/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "output/atomic_file.h"
#include "output/ply_writer.h"

namespace esam::output {

namespace {

const cv::Vec3b kBackground(40, 36, 32);

struct Basis {
  std::array<double, 3> e1, e2, up;
};

// Two unit vectors spanning the plane perpendicular to `up`.
Basis basis_for(std::array<double, 3> up) {
  const double n = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
  for (auto& x : up) x /= n;
  std::array<double, 3> a = std::abs(up[0]) < 0.9 ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 1, 0};
  const double d = a[0] * up[0] + a[1] * up[1] + a[2] * up[2];
  std::array<double, 3> e1{a[0] - d * up[0], a[1] - d * up[1], a[2] - d * up[2]};
  const double m = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (auto& x : e1) x /= m;
  // e2 = up × e1 keeps (e1, e2) right-handed when looking down along −up.
  std::array<double, 3> e2{up[1] * e1[2] - up[2] * e1[1], up[2] * e1[0] - up[0] * e1[2], up[0] * e1[1] - up[1] * e1[0]};
  return {e1, e2, up};
}

double dot3(const float* p, const std::array<double, 3>& v) { return p[0] * v[0] + p[1] * v[1] + p[2] * v[2]; }

void splat(cv::Mat& img, cv::Mat& depth, int x, int y, int r, float key, cv::Vec3b color) {
  for (int yy = std::max(0, y - r); yy <= std::min(img.rows - 1, y + r); ++yy)
    for (int xx = std::max(0, x - r); xx <= std::min(img.cols - 1, x + r); ++xx)
      if (key < depth.at<float>(yy, xx)) {
        depth.at<float>(yy, xx) = key;
        img.at<cv::Vec3b>(yy, xx) = color;
      }
}

cv::Vec3b bgr(std::array<uint8_t, 3> c, double shade) {
  auto s = [&](uint8_t v) { return uint8_t(std::clamp(double(v) * shade, 0.0, 255.0)); };
  return {s(c[2]), s(c[1]), s(c[0])};
}

}  // namespace

cv::Mat render_top_down(const Scene& scene, const std::vector<int32_t>& owner, const RenderOptions& o) {
  cv::Mat img(o.panel_height, o.panel_width, CV_8UC3, cv::Scalar(kBackground[0], kBackground[1], kBackground[2]));
  const size_t P = scene.num_points();
  if (P == 0) return img;
  const Basis B = basis_for(scene.up.value_or(std::array<double, 3>{0, 0, 1}));
  const double cut = scene.top_cut.value_or(std::numeric_limits<double>::infinity());
  double lo1 = 1e300, hi1 = -1e300, lo2 = 1e300, hi2 = -1e300, loh = 1e300, hih = -1e300;
  for (size_t p = 0; p < P; ++p) {
    const float* q = &scene.points[6 * p];
    const double h = dot3(q, B.up);
    if (h > cut) continue;
    const double a = dot3(q, B.e1), b = dot3(q, B.e2);
    lo1 = std::min(lo1, a), hi1 = std::max(hi1, a), lo2 = std::min(lo2, b), hi2 = std::max(hi2, b);
    loh = std::min(loh, h), hih = std::max(hih, h);
  }
  if (lo1 > hi1) return img;
  const double margin = 12;
  const double scale = std::min((o.panel_width - 2 * margin) / std::max(hi1 - lo1, 1e-3),
                                (o.panel_height - 2 * margin) / std::max(hi2 - lo2, 1e-3));
  const int r = std::max(0, int(std::ceil(o.voxel_size * scale / 2)));
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  const double ox = (o.panel_width - scale * (hi1 - lo1)) / 2, oy = (o.panel_height - scale * (hi2 - lo2)) / 2;
  for (size_t p = 0; p < P; ++p) {
    const float* q = &scene.points[6 * p];
    const double h = dot3(q, B.up);
    if (h > cut) continue;
    const int x = int(ox + (dot3(q, B.e1) - lo1) * scale);
    const int y = int(o.panel_height - 1 - (oy + (dot3(q, B.e2) - lo2) * scale));
    const double shade = 0.55 + 0.45 * (h - loh) / std::max(hih - loh, 1e-6);  // higher = brighter
    splat(img, depth, x, y, r, float(-h), bgr(display_color(scene, p, owner[p]), shade));
  }
  return img;
}

cv::Mat render_from_camera(const Scene& scene, const std::vector<int32_t>& owner, const Camera& cam,
                           const RenderOptions& o) {
  cv::Mat img(o.panel_height, o.panel_width, CV_8UC3, cv::Scalar(kBackground[0], kBackground[1], kBackground[2]));
  require(cam.width > 0 && cam.height > 0, "render_from_camera", "camera image size unknown");
  const double s = std::min(double(o.panel_width) / cam.width, double(o.panel_height) / cam.height);
  const double fx = cam.K.fx * s, fy = cam.K.fy * s;
  const double cx = cam.K.cx * s + (o.panel_width - cam.width * s) / 2,
               cy = cam.K.cy * s + (o.panel_height - cam.height * s) / 2;
  const auto& T = cam.pose;  // camera-to-world: p_cam = Rᵀ (p − t)
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (size_t p = 0; p < scene.num_points(); ++p) {
    const float* q = &scene.points[6 * p];
    const double d[3] = {q[0] - T[3], q[1] - T[7], q[2] - T[11]};
    double c[3];
    for (int a = 0; a < 3; ++a) c[a] = T[a] * d[0] + T[4 + a] * d[1] + T[8 + a] * d[2];
    if (c[2] < 0.05) continue;
    const double u = fx * c[0] / c[2] + cx, v = fy * c[1] / c[2] + cy;
    if (u < -50 || v < -50 || u > o.panel_width + 50 || v > o.panel_height + 50) continue;
    const int r = std::max(0, int(std::ceil(o.voxel_size * fx / c[2] / 2)));
    splat(img, depth, int(u), int(v), std::min(r, 12), float(c[2]), bgr(display_color(scene, p, owner[p]), 1.0));
  }
  return img;
}

cv::Mat render_scene(const Scene& scene, const RenderOptions& o) {
  const auto owner = point_owner(scene);
  std::vector<cv::Mat> panels{render_top_down(scene, owner, o)};
  if (scene.last_camera) panels.push_back(render_from_camera(scene, owner, *scene.last_camera, o));
  const char* titles[] = {"top-down", "last camera"};
  for (size_t i = 0; i < panels.size(); ++i)
    cv::putText(panels[i], titles[i], {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(230, 230, 230), 1,
                cv::LINE_AA);
  cv::Mat out;
  cv::hconcat(panels, out);
  const std::string caption =
      std::to_string(scene.instances.size()) + " instances, " + std::to_string(scene.num_points()) + " map points";
  cv::putText(out, caption, {10, out.rows - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(230, 230, 230), 1,
              cv::LINE_AA);
  return out;
}

std::vector<uint8_t> render_png(const Scene& scene, const RenderOptions& o) {
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", render_scene(scene, o), png)) fail("render.png", "PNG encoding failed");
  return png;
}

void write_render_png(const std::string& path, const Scene& scene, const RenderOptions& o) {
  write_file_atomic(path, render_png(scene, o));
}

}  // namespace esam::output
