// ScanNet instance AP (see instance_ap.h). Structure mirrors the script: a per-scene association step
// (assign_instances_for_scan) that is threshold independent and runs as each scene is added, then per
// threshold and class the greedy matching and PR integration over all scenes (evaluate_matches).
#include "eval/instance_ap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "esam/error.h"

namespace esam::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kWhere = "eval::evaluate_instances";

struct GtInst {
  uint32_t id = 0;
  uint32_t count = 0;
  int cls = 0;            // class index (0 in class-agnostic mode)
  bool eligible = false;  // >= min_region_size (ids >= 1000 always: thing labels are > 0)
};

struct Overlap {
  uint32_t gt;     // index into Assoc::gts
  uint32_t inter;  // |P ∩ G| in vertices
};

struct PredInst {
  int cls = 0;
  uint32_t count = 0;
  uint32_t void_inter = 0;  // vertices on void (label not a thing label, incl. 0 and groups)
  double score = 0.0;
  std::vector<Overlap> overlaps;  // every thing GT it touches, ascending GT id (any class)
};

// A scene after association: the script's gt2pred / pred2gt.
struct Assoc {
  std::vector<GtInst> gts;      // ascending id (np.unique order)
  std::vector<uint32_t> order;  // the GT visiting order of the matching (indices into gts)
  std::vector<PredInst> preds;  // input order, small / bad-label ones removed
  // Per GT: the same-class predictions touching it, in prediction order, with the intersection.
  std::vector<std::vector<Overlap>> gt_preds;  // Overlap::gt holds the prediction index here
};

double overlap_iou(uint32_t inter, uint32_t gt_count, uint32_t pred_count) {
  return double(inter) / double(gt_count + pred_count - inter);
}

Assoc associate(const Scene& scene, const ApOptions& opt, const std::map<int32_t, int>& class_of_label, ApResult& res) {
  Assoc a;
  const size_t nv = scene.gt_ids.size();
  auto thing_class = [&](uint32_t id) -> int {  // -1 when the vertex is void
    auto it = class_of_label.find(int32_t(id / kLabelDivisor));
    return it == class_of_label.end() ? -1 : (opt.class_agnostic ? 0 : it->second);
  };

  // GT instances: every distinct id whose label is a thing label.
  std::map<uint32_t, uint32_t> counts;
  for (uint32_t id : scene.gt_ids)
    if (id != 0 && thing_class(id) >= 0) ++counts[id];
  std::map<uint32_t, uint32_t> index_of_id;
  for (auto [id, n] : counts) {
    index_of_id[id] = uint32_t(a.gts.size());
    a.gts.push_back({id, n, thing_class(id), n >= opt.min_region_size});
  }
  std::vector<int32_t> gt_of_vertex(nv, -1);
  for (size_t v = 0; v < nv; ++v) {
    uint32_t id = scene.gt_ids[v];
    if (id != 0 && thing_class(id) >= 0) gt_of_vertex[v] = int32_t(index_of_id[id]);
  }
  a.gt_preds.resize(a.gts.size());
  a.order.resize(a.gts.size());
  for (uint32_t g = 0; g < a.order.size(); ++g) a.order[g] = g;
  if (scene.gt_order == GtOrder::object_id)  // gts are in ascending encoded id: equal numbers keep that order
    std::stable_sort(a.order.begin(), a.order.end(),
                     [&](uint32_t x, uint32_t y) { return a.gts[x].id % kLabelDivisor < a.gts[y].id % kLabelDivisor; });

  std::vector<uint32_t> inter(a.gts.size(), 0);
  std::vector<uint32_t> touched;
  for (const Prediction& p : scene.predictions) {
    require(std::isfinite(p.score), kWhere, "prediction score is not finite");
    std::vector<uint32_t> verts = mask_indices(p, nv);
    if (verts.size() < opt.min_region_size) {
      ++res.predictions_too_small;
      continue;
    }
    int cls = 0;
    if (!opt.class_agnostic) {
      auto it = class_of_label.find(p.label);
      if (it == class_of_label.end()) {
        ++res.predictions_bad_label;
        continue;
      }
      cls = it->second;
    }
    PredInst pi;
    pi.cls = cls;
    pi.count = uint32_t(verts.size());
    pi.score = p.score;
    touched.clear();
    for (uint32_t v : verts) {
      int32_t g = gt_of_vertex[v];
      if (g < 0) {
        ++pi.void_inter;
        continue;
      }
      if (inter[g]++ == 0) touched.push_back(uint32_t(g));
    }
    std::sort(touched.begin(), touched.end());
    const uint32_t pred_index = uint32_t(a.preds.size());
    for (uint32_t g : touched) {
      pi.overlaps.push_back({g, inter[g]});
      if (a.gts[g].cls == cls) a.gt_preds[g].push_back({pred_index, inter[g]});
      inter[g] = 0;
    }
    a.preds.push_back(std::move(pi));
    ++res.predictions_kept;
  }
  return a;
}

// Fragments and merge errors of one scene (definitions in instance_ap.h); matched_at_50 flags GT
// that were true positives in the IoU > 0.5 pass.
void add_diagnostics(const Assoc& a, const std::vector<char>& matched_at_50, Diagnostics& d) {
  std::vector<uint64_t> fragments(a.gts.size(), 0);
  for (const PredInst& p : a.preds) {
    int covered = 0;
    for (const Overlap& o : p.overlaps) {
      const GtInst& g = a.gts[o.gt];
      if (!g.eligible) continue;
      if (2ull * o.inter > p.count) ++fragments[o.gt];
      if (2ull * o.inter > g.count) ++covered;
    }
    if (covered >= 2) ++d.merge_errors;
  }
  for (size_t g = 0; g < a.gts.size(); ++g)
    if (matched_at_50[g]) {
      ++d.matched_gt;
      d.fragments += fragments[g];
    }
}

}  // namespace

std::vector<double> iou_thresholds() {
  // numpy's arange fills start + i·delta with delta = (start + step) − start, which is why the
  // values are not the decimal ones (0.6000000000000001, …); the strict IoU tests use these.
  const double start = 0.5, step = 0.05, stop = 0.95;
  const size_t n = size_t(std::ceil((stop - start) / step));
  std::vector<double> t;
  const double delta = (start + step) - start;
  for (size_t i = 0; i < n; ++i) t.push_back(i == 0 ? start : i == 1 ? start + step : start + double(i) * delta);
  t.push_back(0.25);
  return t;
}

std::vector<uint32_t> mask_indices(const Prediction& p, size_t num_vertices) {
  constexpr const char* where = "eval::mask_indices";
  require(p.vertices.empty() || p.bitset.empty(), where, "prediction gives both a vertex list and a bitset");
  std::vector<uint32_t> out;
  if (!p.bitset.empty()) {
    require(
        p.bitset.size() == num_vertices, where,
        "bitset has " + std::to_string(p.bitset.size()) + " flags for " + std::to_string(num_vertices) + " vertices");
    for (size_t v = 0; v < num_vertices; ++v)
      if (p.bitset[v]) out.push_back(uint32_t(v));
    return out;
  }
  out = p.vertices;
  std::sort(out.begin(), out.end());
  require(out.empty() || out.back() < num_vertices, where,
          "vertex index " + std::to_string(out.empty() ? 0 : out.back()) + " out of range (" +
              std::to_string(num_vertices) + " vertices)");
  require(std::adjacent_find(out.begin(), out.end()) == out.end(), where, "vertex list repeats an index");
  return out;
}

std::vector<bool> mask_bits(const Prediction& p, size_t num_vertices) {
  std::vector<bool> bits(num_vertices, false);
  for (uint32_t v : mask_indices(p, num_vertices)) bits[v] = true;
  return bits;
}

double integrate_precision_recall(std::vector<ScoredEntry> entries, uint64_t hard_fn) {
  if (entries.empty()) return 0.0;
  // Within equal scores the order is irrelevant: each curve point only uses the count of true
  // positives strictly below its score.
  std::sort(entries.begin(), entries.end(),
            [](const ScoredEntry& x, const ScoredEntry& y) { return x.score < y.score; });
  const size_t n = entries.size();
  std::vector<uint64_t> cumsum(n);
  uint64_t run = 0;
  for (size_t i = 0; i < n; ++i) cumsum[i] = run += entries[i].true_positive ? 1 : 0;
  const double total_true = double(cumsum[n - 1]);

  std::vector<double> prec, rec;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0 && entries[i].score == entries[i - 1].score) continue;  // np.unique: first index per value
    const double below = i > 0 ? double(cumsum[i - 1]) : 0.0;
    const double tp = total_true - below;
    const double fp = double(n - i) - tp;
    const double fn = below + double(hard_fn);
    prec.push_back(tp / (tp + fp));
    rec.push_back(tp / (tp + fn));
  }
  prec.push_back(1.0);  // artificial first point of the curve
  rec.push_back(0.0);

  // np.convolve(r padded as [r0, r..., 0], [-0.5, 0, 0.5], 'valid') then a dot product.
  const size_t m = rec.size();
  double ap = 0.0;
  for (size_t i = 0; i < m; ++i) {
    const double left = i == 0 ? rec[0] : rec[i - 1];
    const double right = i + 1 < m ? rec[i + 1] : 0.0;
    ap += prec[i] * (0.5 * left - 0.5 * right);
  }
  return ap;
}

const char* gt_order_name(GtOrder order) { return order == GtOrder::object_id ? "object-id" : "encoded-id"; }

struct InstanceEvaluator::State {
  ApOptions opt;
  std::map<int32_t, int> class_of_label;
  std::vector<Assoc> assoc;
  ApResult counters;  // predictions_kept / _too_small / _bad_label, accumulated by associate()
};

InstanceEvaluator::InstanceEvaluator(const ApOptions& opt) : state_(std::make_unique<State>()) {
  require(!opt.thing_labels.empty(), kWhere, "no thing labels given");
  for (int32_t l : opt.thing_labels) {
    require(l > 0, kWhere, "thing label " + std::to_string(l) + " is not > 0 (0 is the group/void label)");
    require(state_->class_of_label.emplace(l, int(state_->class_of_label.size())).second, kWhere,
            "thing label " + std::to_string(l) + " given twice");
  }
  state_->opt = opt;
}

InstanceEvaluator::~InstanceEvaluator() = default;
InstanceEvaluator::InstanceEvaluator(InstanceEvaluator&&) noexcept = default;
InstanceEvaluator& InstanceEvaluator::operator=(InstanceEvaluator&&) noexcept = default;

void InstanceEvaluator::add_scene(const Scene& scene) {
  state_->assoc.push_back(associate(scene, state_->opt, state_->class_of_label, state_->counters));
}

size_t InstanceEvaluator::num_scenes() const { return state_->assoc.size(); }

ApResult InstanceEvaluator::result() const {
  const ApOptions& opt = state_->opt;
  const std::vector<Assoc>& assoc = state_->assoc;
  ApResult res;
  res.predictions_kept = state_->counters.predictions_kept;
  res.predictions_too_small = state_->counters.predictions_too_small;
  res.predictions_bad_label = state_->counters.predictions_bad_label;
  res.thresholds = iou_thresholds();
  const size_t nt = res.thresholds.size();
  const size_t nc = opt.class_agnostic ? 1 : opt.thing_labels.size();

  std::vector<bool> has_gt(nc, false), has_pred(nc, false);
  res.scenes.resize(assoc.size());
  for (size_t si = 0; si < assoc.size(); ++si) {
    const Assoc& a = assoc[si];
    SceneCounts& sc = res.scenes[si];
    for (const GtInst& g : a.gts)
      if (g.eligible) has_gt[g.cls] = true, ++sc.gt;
    for (const PredInst& p : a.preds) has_pred[p.cls] = true;
    sc.predictions_kept = a.preds.size();
    sc.matched.assign(nt, 0);
  }

  res.classes.resize(nc);
  for (size_t c = 0; c < nc; ++c) {
    res.classes[c].label = opt.class_agnostic ? 0 : opt.thing_labels[c];
    res.classes[c].ap.assign(nt, kNaN);
    res.classes[c].counts.assign(nt, {});
  }
  std::vector<std::vector<char>> matched_at_50(assoc.size());

  for (size_t ti = 0; ti < nt; ++ti) {
    const double th = res.thresholds[ti];
    std::vector<std::vector<ScoredEntry>> entries(nc);
    std::vector<uint64_t> hard_fn(nc, 0);
    for (size_t si = 0; si < assoc.size(); ++si) {
      const Assoc& a = assoc[si];
      // A prediction serves as a TP for at most one GT per threshold (pred_visited in the script).
      std::vector<char> used(a.preds.size(), 0);
      std::vector<char> matched(a.gts.size(), 0);
      for (const PredInst& p : a.preds) ++res.classes[p.cls].counts[ti].predictions;

      // GT side: the GT in the scene's visiting order, each walking its predictions in prediction
      // (model output) order, not by score.
      for (uint32_t gi : a.order) {
        const GtInst& g = a.gts[gi];
        if (!g.eligible) continue;
        ThresholdCounts& cnt = res.classes[g.cls].counts[ti];
        ++cnt.gt;
        double gt_score = -std::numeric_limits<double>::infinity();
        for (const Overlap& o : a.gt_preds[gi]) {
          if (used[o.gt]) continue;
          const PredInst& p = a.preds[o.gt];
          if (!(overlap_iou(o.inter, g.count, p.count) > th)) continue;
          if (matched[gi]) {
            // The GT keeps the higher score; the lower one becomes a false positive. Like the
            // script, this later prediction is not marked used and may still match another GT.
            entries[g.cls].push_back({std::min(gt_score, p.score), false});
            gt_score = std::max(gt_score, p.score);
            ++cnt.duplicate_fp;
            ++cnt.fp;
          } else {
            matched[gi] = 1;
            gt_score = p.score;
            used[o.gt] = 1;
          }
        }
        if (matched[gi]) {
          entries[g.cls].push_back({gt_score, true});
          ++cnt.tp;
          ++res.scenes[si].matched[ti];
        } else {
          ++hard_fn[g.cls];
          ++cnt.hard_fn;
        }
      }

      // Prediction side: one matching no GT of its class above th is a FP unless it mostly lies on
      // what the evaluation ignores (void, or GT of its class too small to count).
      for (const PredInst& p : a.preds) {
        bool found = false;
        uint64_t ignore = p.void_inter;
        for (const Overlap& o : p.overlaps) {
          const GtInst& g = a.gts[o.gt];
          if (g.cls != p.cls) continue;
          if (overlap_iou(o.inter, g.count, p.count) > th) {
            found = true;
            break;
          }
          if (!g.eligible) ignore += o.inter;
        }
        if (found) continue;
        ThresholdCounts& cnt = res.classes[p.cls].counts[ti];
        if (double(ignore) / double(p.count) <= th) {
          entries[p.cls].push_back({p.score, false});
          ++cnt.fp;
        } else {
          ++cnt.ignored;
        }
      }
      if (ti == kThresholdAp50) matched_at_50[si] = matched;
    }
    for (size_t c = 0; c < nc; ++c) {
      if (has_gt[c]) res.classes[c].ap[ti] = has_pred[c] ? integrate_precision_recall(entries[c], hard_fn[c]) : 0.0;
    }
  }

  // Averages: per class over the 9 thresholds 0.50..0.90, then NaN-aware over classes. A class is NaN
  // at all thresholds or none, so this equals the script's joint nanmean.
  auto nanmean = [](const std::vector<double>& v) {
    double s = 0.0;
    size_t n = 0;
    for (double x : v)
      if (!std::isnan(x)) s += x, ++n;
    return n ? s / double(n) : kNaN;
  };
  std::vector<double> means, ap50, ap25;
  for (ClassAp& c : res.classes) {
    c.ap_mean = nanmean(std::vector<double>(c.ap.begin(), c.ap.begin() + kNumApThresholds));
    means.push_back(c.ap_mean);
    ap50.push_back(c.ap[kThresholdAp50]);
    ap25.push_back(c.ap[kThresholdAp25]);
  }
  res.ap = nanmean(means);
  res.ap50 = nanmean(ap50);
  res.ap25 = nanmean(ap25);

  for (size_t si = 0; si < assoc.size(); ++si) add_diagnostics(assoc[si], matched_at_50[si], res.diagnostics);
  res.diagnostics.fragmentation =
      res.diagnostics.matched_gt ? double(res.diagnostics.fragments) / double(res.diagnostics.matched_gt) : kNaN;
  return res;
}

ApResult evaluate_instances(const std::vector<Scene>& scenes, const ApOptions& opt) {
  InstanceEvaluator ev(opt);
  for (const Scene& s : scenes) ev.add_scene(s);
  return ev.result();
}

}  // namespace esam::eval
