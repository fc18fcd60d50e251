#pragma once
// Which raw semantic ids of the ESAM processed ScanNet data are instance ("thing") classes, which are
// stuff and which are unlabeled — the evaluation protocol of docs/inference.md §9 expressed in raw ids.
//
// ScanNet200 (`semantic_mask` holds raw ScanNet category ids, docs/inference.md §2.2): the 200 benchmark ids are
// labelled; of them wall (1) and floor (3) are stuff (ESAM's stuff_class_inds [0, 1] are wall and floor
// after oneformer3d's chair/floor swap; the data's SCANNET200_OBJ_CLASS_IDS list is the 200 ids minus
// 1 and 3). Every other raw id (0 included) is unlabeled. Both stuff and unlabeled are void.
// ScanNet (20 classes, NYU40 ids): the 20 benchmark ids; wall (1) and floor (2) are stuff.
#include <cstdint>
#include <string>
#include <vector>

namespace esam::eval {

struct ScanNetLabels {
  std::string name;                // "scannet200" or "scannet20"
  std::vector<int64_t> valid_ids;  // labelled raw ids, ascending
  std::vector<int64_t> stuff_ids;  // the valid ids that are stuff
};

// name: "scannet200" | "scannet20"; throws esam::Error on anything else.
ScanNetLabels scannet_labels(const std::string& name);

}  // namespace esam::eval
