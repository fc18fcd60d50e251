#pragma once
// Choices shared by `esam run` and the public Session: the merging rule for the given weights, and the
// frame segmenter (the learned network, which also fixes the superpoint settings its training data used,
// or the geometric baseline).
#include <memory>
#include <string>

#include "esam/gpu/context.h"
#include "session/online_session.h"

namespace esam::session {

// merge: "" (learned with weights, geometric without), "learned" or "geometric". Throws esam::Error
// naming `option` on an unknown rule and on "learned" without weights.
merge::MergeRule choose_merge_rule(const std::string& merge, bool has_weights, const char* option = "--merge");

// The learned network for `weights` (ctx required), or the geometric baseline for "". Sets the superpoint
// options of `options` to what the network's training data used. dump_dir: the network's stage dumps.
std::unique_ptr<FrameSegmenter> make_segmenter(gpu::Context* ctx, const std::string& weights, SessionOptions& options,
                                               const std::string& dump_dir = "");

}  // namespace esam::session
