#pragma once
// The official state_dict layout (docs/inference.md §10) of a model of the given configuration: every key and its
// shape. Used to validate weights files before anything runs.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "esam/model/config.h"

namespace esam::model {

class Weights;

using TensorLayout = std::map<std::string, std::vector<int64_t>>;

TensorLayout expected_layout(const ModelConfig& config);

// Throws one esam::Error listing every missing, unexpected and mis-shaped key (first few of each kind
// in full, then counts), naming the weights' source file.
void validate_layout(const Weights& weights);

}  // namespace esam::model
