#pragma once
// Writing a recording in ESAM's processed layout (`esam convert --to processed`), one scene of a split
// at a time, so that a folder of converted recordings reads like ESAM's own data:
// * per frame (what ESAM's evaluation feeds the network, data/scannet200-mv):
//     ROOT/points/<scene>/<name>.bin        float32 N×6 row-major: x, y, z (world, metres), r, g, b (0–255)
//     ROOT/super_points/<scene>/<name>.bin  int64 N superpoint ids
// * per scene (the reconstructed scene that ground truth is read from, data/scannet200):
//     ROOT/points/<scene>.bin          float32 V×6 mesh vertices
//     ROOT/instance_mask/<scene>.bin   int64 V object id (0 = none)
//     ROOT/semantic_mask/<scene>.bin   int64 V raw ScanNet200 category id
//     ROOT/scans/<scene>/<scene>_vh_clean_2.0.010000.segs.json   {"segIndices": [V]}
// The reading side is io/processed.h (frames) and eval/gt_loader.h (the reconstructed scene).
#include <cstdint>
#include <string>
#include <vector>

#include "io/processed.h"
#include "io/sequence.h"

namespace esam::io {

// Every path one scene occupies in a processed split (the files above, and the per-frame GT folders
// ESAM's data may hold, which a replaced scene must not keep).
struct ProcessedScenePaths {
  std::string root, scene;
  std::string frame_points, frame_super_points;      // ROOT/points/<scene>/, ROOT/super_points/<scene>/
  std::string frame_instance, frame_semantic;        // ROOT/instance_mask/<scene>/, ROOT/semantic_mask/<scene>/
  std::string points, instance_mask, semantic_mask;  // ROOT/{points,instance_mask,semantic_mask}/<scene>.bin
  std::string segments;                              // ROOT/scans/<scene>/<scene>_vh_clean_2.0.010000.segs.json
  std::string scan_dir;                              // ROOT/scans/<scene>/
};

// Throws esam::Error naming the scene when it cannot be a scene of a split: empty, ".", "..", a '/',
// or all digits (ROOT/points/<digits>.bin would read as a frame of one processed recording).
ProcessedScenePaths processed_scene_paths(const std::string& root, const std::string& scene);

// The scene's paths that already exist (folders only when not empty), in the order of the struct.
std::vector<std::string> existing_scene_entries(const ProcessedScenePaths& paths);

// Removes every path of the scene (what --force replaces); the other scenes of ROOT are untouched.
void remove_scene_entries(const ProcessedScenePaths& paths);

// The files of frame `name` of the scene (what open_sequence(ROOT, {.scene}) lists for it).
FrameFiles processed_frame_files(const ProcessedScenePaths& paths, const std::string& name);

// Writes frame.points (xyz and rgb 0–255) to files.points and frame.superpoints to files.super_points,
// and the instance / semantic ids when both they and their paths are non-empty. The superpoints are
// written first, so an interrupted write never leaves a points file without its superpoints. Creates
// the folders. Throws esam::Error naming the file on a size mismatch or a failed write.
void write_processed_frame(const FrameFiles& files, const ProcessedFrame& frame);

// A class of a synthetic scene and the ScanNet200 id that stands in for it in the processed layout.
struct StandInClass {
  int64_t synthetic_id = 0;
  std::string name;
  bool thing = false;
  int64_t scannet_id = 0;  // 0 = unlabelled (void)
};

// The stand-in ids of the classes of a synthetic scene's classes.json ({"names", "stuff", "thing"}):
// stuff named "wall" → 1, "floor" → 3, other stuff → 0 (void); the k-th thing class in ascending
// synthetic id → scannet_thing_ids[k] (ascending ScanNet200 thing ids). They are distinct per class but
// are not the real categories. Throws esam::Error naming the file on a malformed classes.json, a class
// both stuff and thing, or more thing classes than ids.
std::vector<StandInClass> stand_in_classes(const std::string& classes_json,
                                           const std::vector<int64_t>& scannet_thing_ids);

// A synthetic scene's ground truth in the processed layout's form.
struct ProcessedSceneGt {
  std::string vertices_file;  // gt/points.bin, copied as it is
  std::string segments_file;  // gt/segments.json, copied as it is
  size_t num_vertices = 0;
  std::vector<int64_t> instance;      // V object ids: encoded % 1000 on thing vertices, else 0
  std::vector<int64_t> semantic;      // V stand-in ScanNet200 ids
  std::vector<StandInClass> classes;  // the mapping used
  size_t num_objects = 0;             // distinct object ids > 0
};

// The files of an `esam synth` ground-truth folder (gt_dir = SCENE/gt).
struct SyntheticGtFiles {
  std::string points, instance_mask, semantic_mask, classes, segments;
};
SyntheticGtFiles synthetic_gt_files(const std::string& gt_dir);

// Reads SCENE/gt/ (formats of eval/gt_loader.h's synthetic layout) and converts it. Throws esam::Error
// naming the file on: a missing file, sizes that disagree with points.bin, an instance id that is not
// 1000·class + n (n >= 1) of a thing class agreeing with semantic_mask.bin, an object number used by two
// classes (the processed layout keys objects by number alone).
ProcessedSceneGt convert_synthetic_gt(const std::string& gt_dir, const std::vector<int64_t>& scannet_thing_ids);

// Writes the reconstructed-scene files of `paths` (creating the folders). Throws esam::Error naming the
// file on a failed write or copy.
void write_processed_scene_gt(const ProcessedScenePaths& paths, const ProcessedSceneGt& gt);

}  // namespace esam::io
