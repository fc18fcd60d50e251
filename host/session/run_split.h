#pragma once
// `esam run ROOT --scenes …`: the scenes of a split (io::list_scenes), one run folder OUT/<scene>/ each.
// Shards (`--shard K/N`: every N-th scene from the K-th) let an existing scheduler — GNU parallel, a Slurm
// job array — spread a split over processes or machines; a scene whose run folder is complete is skipped
// (unless --force), so a killed shard resumes where it stopped.
#include <string>
#include <vector>

#include "session/run_recording.h"

namespace esam::session {

struct SplitOptions {
  std::string scenes = "all";  // "all" or comma-separated scene names
  std::string shard;           // "" = every chosen scene; "K/N" = positions K, K+N, K+2N, … of the chosen list
  bool force = false;          // re-run scenes whose outputs are complete
};

struct Shard {
  size_t index = 0, count = 1;
};

// "K/N" with 0 ≤ K < N; throws esam::Error naming --shard on anything else (e.g. "3/2", "0/0", "1").
Shard parse_shard(const std::string& text);

// The scenes `options` choose from `available` (the split's sorted list), in that order, then the shard's
// share. Throws esam::Error naming --scenes on an unknown or empty name.
std::vector<std::string> choose_scenes(const std::vector<std::string>& available, const SplitOptions& options,
                                       const std::string& root);

// True when dir holds every file of a finished run (instances.json is renamed into place last).
bool run_is_complete(const std::string& dir);

// Runs the chosen scenes of the split at run.input into run.out_dir/<scene>/ with "scene k of n"
// progress, frames per second and an ETA. A scene that fails is reported and the others still run;
// returns 1 when any failed (naming them), 0 otherwise.
int run_split(const RunOptions& run, const SplitOptions& split);

}  // namespace esam::session
