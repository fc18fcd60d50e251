#pragma once
// Ground truth for `esam eval`, from either of two layouts, converted to what the AP evaluator takes:
// mesh vertices, per-vertex ids in the ScanNet encoding (1000·class + instance for thing vertices,
// 0 = void), the thing classes, the GT visiting order of the layout (instance_ap.h) and, when the data
// has them, mesh segments for smoothing.
//
// * Synthetic scene (`esam synth`): DIR/gt/ or DIR itself holding points.bin (float32 V×6),
//   instance_mask.bin (int64 V, already ScanNet-encoded), semantic_mask.bin (int64 V), classes.json
//   ({"names": {"id": name}, "stuff": [...], "thing": [...]}) and segments.json ({"segIndices": [V]}).
//   GT order: ascending encoded id. The file holds encoded ids, the form the ScanNet script reads
//   and orders, and the format lets two classes use the same instance number (4003 and 5003), so the
//   instance number alone does not order the instances.
// * ESAM processed ScanNet (the reconstructed scenes of a split): ROOT/points/<scene>.bin (float32
//   V×6), ROOT/instance_mask/<scene>.bin (int64 V, object id, 0 = none), ROOT/semantic_mask/<scene>.bin
//   (int64 V, raw ScanNet id) and, when present, ROOT/scans/<scene>/<scene>_vh_clean_2.0.010000.segs.json.
//   A vertex is a thing vertex when its raw id is labelled (scannet_labels.h) and not stuff and its
//   object id is > 0; it then gets 1000·raw_id + object_id. GT order: ascending object id, the order
//   ESAM's evaluation visits these instances in (it hands the script ids renumbered in object-id
//   order). An object id whose thing vertices carry two classes is an error (ESAM's evaluation
//   asserts one class per object).
//
// Splits (`esam eval --scenes`): a GT root of many scenes is either the processed layout above (its
// scenes are the stems of ROOT/points/*.bin) or a folder of synthetic scenes (every sub-folder
// ROOT/<scene> with gt/points.bin, or points.bin and instance_mask.bin, is a scene).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "eval/instance_ap.h"

namespace esam::eval {

struct GroundTruth {
  std::string source;                          // what was read, for the report
  std::vector<float> vertices_xyz;             // V×3
  std::vector<uint32_t> gt_ids;                // V, ScanNet encoding
  std::vector<uint32_t> segments;              // V segment ids, or empty when the data has none
  std::string segments_file;                   // where they came from ("" when none)
  std::vector<int32_t> thing_labels;           // ascending
  std::map<int32_t, std::string> class_names;  // where known
  GtOrder gt_order = GtOrder::encoded_id;      // the layout's official GT visiting order (above)
  std::string layout;                          // "synthetic" | "processed"
  size_t num_vertices() const { return gt_ids.size(); }
};

struct GtOptions {
  std::string scene;                              // non-empty: the ScanNet layout, this scene
  std::string label_set = "scannet200";           // ScanNet layout only
  std::optional<std::vector<int64_t>> stuff_ids;  // overrides the layout's stuff classes (become void)
};

// Picks the layout: ScanNet when options.scene is set, else DIR/gt/points.bin or DIR/points.bin.
GroundTruth load_ground_truth(const std::string& dir, const GtOptions& options = {});

// gt_dir is the folder holding points.bin etc. Throws esam::Error naming the file on a missing or
// malformed file, sizes that disagree between files (V), ids that break the encoding (instance id
// not 1000·thing_class + n with n >= 1, or disagreeing with semantic_mask.bin), bad classes.json.
GroundTruth load_synthetic_gt(const std::string& gt_dir, const std::optional<std::vector<int64_t>>& stuff_ids = {});

// Throws esam::Error naming the file likewise (negative ids, object ids >= 1000 that the encoding
// cannot hold).
GroundTruth load_scannet_gt(const std::string& root, const std::string& scene,
                            const std::string& label_set = "scannet200",
                            const std::optional<std::vector<int64_t>>& stuff_ids = {});

// The scenes of a GT root (layouts above), sorted ascending.
struct GtSplit {
  std::string root;
  std::string layout;  // "processed" | "synthetic"
  std::vector<std::string> scenes;
};
// Throws esam::Error naming the folder when it does not exist, is itself one synthetic scene, is ESAM's
// per-frame split (points/<scene>/ folders: not the reconstructed scenes) or holds no scene.
GtSplit list_gt_scenes(const std::string& root);

// One scene of a split; throws esam::Error (naming the file, as the loaders above) when it is not there.
GroundTruth load_split_scene(const GtSplit& split, const std::string& scene, const GtOptions& options = {});

// Reads a ScanNet-style segments file {"segIndices": [V non-negative ints]}; names the file on error.
std::vector<uint32_t> read_segments(const std::string& path, size_t num_vertices);

}  // namespace esam::eval
