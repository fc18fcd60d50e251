#pragma once
// render.png: a CPU point splatter of the segmented scene (instances coloured as in instances.ply, other
// points dimmed, so the room stays visible). Left panel: top-down orthographic view along the world "up"
// (Scene::up, z when unknown), heights above Scene::top_cut left out so a ceiling does not hide the
// room, nearer-to-the-top points winning. Right panel (when the last camera is known): the scene from
// that camera, nearest point winning. Each point is a square of its voxel's projected size.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "output/scene.h"

namespace esam::output {

struct RenderOptions {
  int panel_width = 640, panel_height = 480;
  float voxel_size = 0.02f;
};

cv::Mat render_top_down(const Scene& scene, const std::vector<int32_t>& owner, const RenderOptions& o);
cv::Mat render_from_camera(const Scene& scene, const std::vector<int32_t>& owner, const Camera& cam,
                           const RenderOptions& o);
// Both panels side by side (BGR, 8-bit).
cv::Mat render_scene(const Scene& scene, const RenderOptions& o = {});
std::vector<uint8_t> render_png(const Scene& scene, const RenderOptions& o = {});
void write_render_png(const std::string& path, const Scene& scene, const RenderOptions& o = {});

}  // namespace esam::output
