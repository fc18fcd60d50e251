// 1-NN mask transfer and segment smoothing (see mapping.h).
#include "eval/mapping.h"

#include <nanoflann.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "esam/error.h"

namespace esam::eval {
namespace {

// nanoflann's dataset interface over flat xyz floats.
struct FlatCloud {
  std::span<const float> xyz;
  size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  float kdtree_get_pt(size_t i, size_t d) const { return xyz[3 * i + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;  // let nanoflann compute it
  }
};

using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FlatCloud, double>, FlatCloud, 3, uint32_t>;

// A 1-NN result set that breaks exact distance ties towards the lower index. nanoflann only offers
// points with dist < worstDist() and prunes subtrees whose lower bound exceeds it, so worstDist()
// reports a value slightly above the best distance: points at exactly the best distance still reach
// addPoint, and the rounding of nanoflann's incremental bounds cannot prune them. addPoint decides
// on the exact distances.
class NearestLowestIndex {
 public:
  using DistanceType = double;
  bool full() const { return found_; }
  double worstDist() const {
    if (!found_) return std::numeric_limits<double>::infinity();
    return best_ * (1.0 + 1e-9) + std::numeric_limits<double>::denorm_min();
  }
  bool addPoint(double dist, uint32_t index) {
    if (!found_ || dist < best_ || (dist == best_ && index < index_)) {
      best_ = dist;
      index_ = index;
      found_ = true;
    }
    return true;  // keep searching: a tie elsewhere may have a lower index
  }
  uint32_t index() const { return index_; }

 private:
  bool found_ = false;
  double best_ = 0.0;
  uint32_t index_ = 0;
};

}  // namespace

std::vector<uint32_t> nearest_points(std::span<const float> points_xyz, std::span<const float> queries_xyz) {
  constexpr const char* where = "eval::nearest_points";
  require(points_xyz.size() % 3 == 0 && queries_xyz.size() % 3 == 0, where, "coordinates are not xyz triples");
  const size_t nq = queries_xyz.size() / 3;
  std::vector<uint32_t> out(nq);
  if (nq == 0) return out;
  require(!points_xyz.empty(), where, std::to_string(nq) + " queries but no points");
  require(points_xyz.size() / 3 <= std::numeric_limits<uint32_t>::max(), where, "too many points");
  FlatCloud cloud{points_xyz};
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  for (size_t q = 0; q < nq; ++q) {
    NearestLowestIndex r;
    tree.findNeighbors(r, &queries_xyz[3 * q], nanoflann::SearchParams());
    out[q] = r.index();
  }
  return out;
}

std::vector<Prediction> transfer_masks(const std::vector<Prediction>& over_points, size_t num_points,
                                       std::span<const uint32_t> nearest) {
  for (uint32_t p : nearest)
    require(p < num_points, "eval::transfer_masks",
            "nearest index " + std::to_string(p) + " out of range (" + std::to_string(num_points) + " points)");
  std::vector<Prediction> out;
  out.reserve(over_points.size());
  for (const Prediction& src : over_points) {
    const std::vector<bool> bits = mask_bits(src, num_points);
    Prediction dst;
    dst.score = src.score;
    dst.label = src.label;
    dst.bitset.resize(nearest.size());
    for (size_t v = 0; v < nearest.size(); ++v) dst.bitset[v] = bits[nearest[v]];
    out.push_back(std::move(dst));
  }
  return out;
}

std::vector<Prediction> smooth_by_segments(const std::vector<Prediction>& over_vertices,
                                           std::span<const uint32_t> segment_of_vertex) {
  const size_t nv = segment_of_vertex.size();
  // Dense segment indices, and each segment's size.
  std::unordered_map<uint32_t, uint32_t> dense;
  std::vector<uint32_t> seg(nv), size;
  for (size_t v = 0; v < nv; ++v) {
    auto [it, inserted] = dense.try_emplace(segment_of_vertex[v], uint32_t(size.size()));
    if (inserted) size.push_back(0);
    seg[v] = it->second;
    ++size[it->second];
  }
  std::vector<Prediction> out;
  out.reserve(over_vertices.size());
  std::vector<uint32_t> set_count(size.size());
  for (const Prediction& src : over_vertices) {
    std::fill(set_count.begin(), set_count.end(), 0u);
    for (uint32_t v : mask_indices(src, nv)) ++set_count[seg[v]];
    Prediction dst;
    dst.score = src.score;
    dst.label = src.label;
    dst.bitset.resize(nv);
    // mean > 0.5 in integers (ESAM's float mean agrees for any realistic segment size).
    for (size_t v = 0; v < nv; ++v) dst.bitset[v] = 2ull * set_count[seg[v]] > size[seg[v]];
    out.push_back(std::move(dst));
  }
  return out;
}

std::vector<Prediction> map_to_mesh(const std::vector<Prediction>& over_points, std::span<const float> points_xyz,
                                    std::span<const float> vertices_xyz, std::span<const uint32_t> segments,
                                    const MappingOptions& options) {
  constexpr const char* where = "eval::map_to_mesh";
  require(points_xyz.size() % 3 == 0 && vertices_xyz.size() % 3 == 0, where, "coordinates are not xyz triples");
  const size_t np = points_xyz.size() / 3, nv = vertices_xyz.size() / 3;
  std::vector<Prediction> out;
  if (options.nearest_neighbour) {
    out = transfer_masks(over_points, np, nearest_points(points_xyz, vertices_xyz));
  } else {
    require(np == nv, where,
            "nearest_neighbour off needs predictions over the vertices, but " + std::to_string(np) +
                " points != " + std::to_string(nv) + " vertices");
    out = over_points;
  }
  if (options.segment_smoothing) {
    require(segments.size() == nv, where,
            "segment smoothing needs one segment id per vertex: got " + std::to_string(segments.size()) + " for " +
                std::to_string(nv) + " vertices");
    out = smooth_by_segments(out, segments);
  }
  return out;
}

}  // namespace esam::eval
