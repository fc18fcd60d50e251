#pragma once
// Ground truth of a synthetic scene: per-frame instance / part / semantic images from the clean render,
// and the scene's "mesh vertices" (dense surface samples with ScanNet-encoded instance ids and segments).
#include <cstdint>
#include <vector>

#include "synth/raycast.h"

namespace esam::synth {

struct GtFrame {
  int width = 0, height = 0;
  std::vector<uint16_t> instance;  // instance number (Object::instance), 0 = stuff or nothing
  std::vector<uint16_t> part;      // Part::id, 0 = nothing (stuff surfaces have part ids too)
  std::vector<uint8_t> semantic;   // class id, 0 = nothing
  std::vector<float> depth;        // clean camera-z depth (metres)
};

GtFrame ground_truth_frame(const Scene& scene, const RenderedFrame& frame);

struct MeshVertices {
  std::vector<float> xyzrgb;      // V × 6: x, y, z (m), r, g, b (0–255)
  std::vector<int64_t> instance;  // 1000·class + instance for things, 0 for stuff
  std::vector<int64_t> semantic;  // class id
  std::vector<int> segment;       // over-segmentation: planar patches of ~patch size, never across parts
  std::vector<int> part;          // index into Scene::parts
  size_t size() const { return instance.size(); }
};

// Samples every part's surface at `spacing`, dropping samples on hidden contact faces (a sample whose
// point 2 mm outside along its normal lies inside another solid or outside the room).
MeshVertices sample_mesh_vertices(const Scene& scene, double spacing, double patch_size);

// Marks (sets observed[v] = 1) the vertices frame `depth_mm` measured: the vertex projects inside the
// image in front of the camera, the sensor has depth there, and the clean depth at that pixel agrees
// with the vertex's within max(3 cm, 2 % of z) — i.e. it is the visible surface, not behind it.
void mark_observed(const MeshVertices& mesh, const CameraPose& camera, const io::Intrinsics& K, int width, int height,
                   const std::vector<float>& clean_depth, const std::vector<uint16_t>& depth_mm,
                   std::vector<uint8_t>& observed);

// The vertices with observed[v] != 0, in their order (a reconstructed mesh covers only what was seen).
MeshVertices select_vertices(const MeshVertices& mesh, const std::vector<uint8_t>& observed);

}  // namespace esam::synth
