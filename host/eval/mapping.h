#pragma once
// Transfer of ESAM's final instance masks from the concatenated frame points to the reconstructed mesh
// vertices, and segment smoothing — the evaluation-only steps of docs/inference.md §7.6 that are
// part of the reported numbers (ESAM: pointops.knn_query 1-NN, then segment_smooth).
#include <cstdint>
#include <span>
#include <vector>

#include "eval/instance_ap.h"

namespace esam::eval {

// For every query, the index of its nearest point: exact Euclidean 1-NN over a k-d tree (nanoflann),
// no distance cut-off. Exact ties go to the lowest point index, so the result is deterministic
// (pointops leaves ties to the GPU's order). Coordinates are flat xyz triples; distances are
// accumulated in double. Throws esam::Error when points is empty but queries are not, or a size is
// not a multiple of 3.
std::vector<uint32_t> nearest_points(std::span<const float> points_xyz, std::span<const float> queries_xyz);

// Masks over points → masks over vertices: vertex v gets point nearest[v]'s membership. Score and
// label are kept; the output masks are bitsets over nearest.size() vertices.
std::vector<Prediction> transfer_masks(const std::vector<Prediction>& over_points, size_t num_points,
                                       std::span<const uint32_t> nearest);

// Segment smoothing, per prediction and mesh segment: every vertex of the segment is set iff more
// than half of the segment's vertices are set (mean > 0.5, so exactly half clears the segment).
// segment_of_vertex holds any ids (not necessarily dense); masks become bitsets.
std::vector<Prediction> smooth_by_segments(const std::vector<Prediction>& over_vertices,
                                           std::span<const uint32_t> segment_of_vertex);

struct MappingOptions {
  bool nearest_neighbour = true;  // false: predictions are already over the vertices (points == vertices)
  bool segment_smoothing = true;  // needs segments; ESAM applies it whenever the dataset has them
};

// The whole docs/inference.md §7.6 path: 1-NN transfer then smoothing, each as switched on.
// points_xyz / vertices_xyz: flat xyz; segments: one id per vertex (may be empty when smoothing is off).
std::vector<Prediction> map_to_mesh(const std::vector<Prediction>& over_points, std::span<const float> points_xyz,
                                    std::span<const float> vertices_xyz, std::span<const uint32_t> segments,
                                    const MappingOptions& options = {});

}  // namespace esam::eval
