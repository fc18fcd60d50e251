#pragma once
// The run directory read by `esam eval --pred DIR` (docs/formats.md, "A run directory"): points.bin (float32 P×6),
// instance_points.bin (uint32, each instance's sorted point indices, concatenated in instances.json
// order) and instances.json (format "esam-vk-instances", version 1; instances in descending score, each
// with its "model_order", the position in the model's output).
#include <string>

#include "output/scene.h"

namespace esam::output {

// The files' bytes (for a FileBatch) ...
std::string points_bytes(const Scene& scene);
struct InstanceFiles {
  std::string instance_points_bin, instances_json;
};
InstanceFiles instances_bytes(const Scene& scene);

// ... and single-file writers.
void write_points_bin(const std::string& path, const Scene& scene);
// Writes instance_points.bin and instances.json (in that order, so the JSON never names a file that is
// not complete yet).
void write_instances(const std::string& dir, const Scene& scene);

// Reads a run directory back (used by the tests and by tools); throws esam::Error naming the file on a
// malformed one: size not a multiple of the record, offsets or indices out of range, unsorted indices.
// A file without "model_order" (written before it existed) gives each instance its file position.
Scene read_run_directory(const std::string& dir);

}  // namespace esam::output
