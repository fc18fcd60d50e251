#include "io/sequence.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <iterator>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "io/color_resize.h"
#include "io/image_limits.h"

namespace fs = std::filesystem;

namespace esam::io {

namespace {

bool is_int(const std::string& s) { return !s.empty() && std::all_of(s.begin(), s.end(), ::isdigit); }

// Files of `dir` whose stem is an integer and whose extension is one of `exts`, keyed by that integer.
std::map<long long, std::string> numbered_files(const fs::path& dir, std::initializer_list<const char*> exts) {
  std::map<long long, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string stem = e.path().stem().string(), ext = e.path().extension().string();
    if (!is_int(stem) || std::find_if(exts.begin(), exts.end(), [&](const char* x) { return ext == x; }) == exts.end())
      continue;
    out.emplace(std::stoll(stem), e.path().string());
  }
  return out;
}

std::vector<double> read_numbers(const std::string& path) {
  std::ifstream f(path);
  if (!f) fail(path, "cannot open");
  std::vector<double> v;
  std::string tok;
  while (f >> tok) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      fail(path, "not a number: '" + tok + "'");
    }
  }
  return v;
}

Intrinsics intrinsics_from_matrix(const std::vector<double>& m, const std::string& path) {
  size_t n = m.size() == 9 ? 3 : m.size() == 16 ? 4 : 0;
  if (!n) fail(path, "expected a 3×3 or 4×4 matrix, found " + std::to_string(m.size()) + " numbers");
  Intrinsics K{m[0], m[n + 1], m[2], m[n + 2]};
  if (!(K.fx > 0 && K.fy > 0) || !std::isfinite(K.cx) || !std::isfinite(K.cy))
    fail(path, "focal lengths must be positive and finite");
  return K;
}

Pose quaternion_pose(double tx, double ty, double tz, double qx, double qy, double qz, double qw) {
  const double n = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  qx /= n, qy /= n, qz /= n, qw /= n;
  return {1 - 2 * (qy * qy + qz * qz),
          2 * (qx * qy - qz * qw),
          2 * (qx * qz + qy * qw),
          tx,
          2 * (qx * qy + qz * qw),
          1 - 2 * (qx * qx + qz * qz),
          2 * (qy * qz - qx * qw),
          ty,
          2 * (qx * qz - qy * qw),
          2 * (qy * qz + qx * qw),
          1 - 2 * (qx * qx + qy * qy),
          tz,
          0,
          0,
          0,
          1};
}

using TumRows = std::vector<std::pair<double, std::vector<std::string>>>;

// TUM list file: "timestamp value..." lines, '#' comments.
TumRows read_tum_list(const std::string& path) {
  std::ifstream f(path);
  if (!f) fail(path, "cannot open");
  std::vector<std::pair<double, std::vector<std::string>>> rows;
  std::string line;
  for (size_t ln = 1; std::getline(f, line); ++ln) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double t;
    if (!(ls >> t)) fail(path + ":" + std::to_string(ln), "expected a timestamp");
    std::vector<std::string> rest;
    for (std::string tok; ls >> tok;) rest.push_back(tok);
    rows.push_back({t, rest});
  }
  return rows;
}

// The rows of a TUM list by timestamp, for association: nearest(t) is the row closest to t within
// max_diff, the earliest in the file among equally close ones (what a scan in file order finds), found by
// binary search so that lists of 100,000 frames associate in milliseconds.
class TimeIndex {
 public:
  explicit TimeIndex(const TumRows& rows) : rows_(rows) {
    for (size_t i = 0; i < rows.size(); ++i) order_.push_back({rows[i].first, i});
    std::sort(order_.begin(), order_.end());
  }
  const TumRows::value_type* nearest(double t, double max_diff) const {
    const auto at = std::lower_bound(order_.begin(), order_.end(), std::make_pair(t, size_t(0)));
    double best = INFINITY;
    if (at != order_.end()) best = std::abs(at->first - t);
    if (at != order_.begin()) best = std::min(best, std::abs(std::prev(at)->first - t));
    if (!(best <= max_diff)) return nullptr;
    size_t first = SIZE_MAX;  // the earliest row at that distance, on either side
    for (const double ts : {t - best, t + best}) {
      const auto range = std::equal_range(order_.begin(), order_.end(), ts,
                                          [](const auto& a, const auto& b) { return key(a) < key(b); });
      for (auto it = range.first; it != range.second; ++it)
        if (std::abs(it->first - t) == best) first = std::min(first, it->second);
    }
    return first == SIZE_MAX ? nullptr : &rows_[first];
  }

 private:
  static double key(double v) { return v; }
  static double key(const std::pair<double, size_t>& v) { return v.first; }
  const TumRows& rows_;
  std::vector<std::pair<double, size_t>> order_;  // (timestamp, row), sorted
};

// A number of a TUM line; throws naming the file on anything else.
double tum_number(const std::string& text, const std::string& path) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  fail(path, "'" + text + "' is not a finite number");
}

void open_esam(Sequence& s) {
  const fs::path root(s.dir);
  const auto colors = numbered_files(root / "color", {".jpg", ".png"});
  const auto depths = numbered_files(root / "depth", {".png"});
  const fs::path pose_dir = root / "pose";
  if (!fs::is_directory(pose_dir)) fail((pose_dir).string(), "missing folder (esam layout needs pose/<i>.txt)");
  const fs::path intr = root / "intrinsic.txt";
  if (!fs::exists(intr) && s.intrinsics_source.empty())
    fail(intr.string(), "missing intrinsics: add intrinsic.txt (3×3 or 4×4) or pass --intrinsics fx,fy,cx,cy");
  if (s.intrinsics_source.empty()) {
    s.K = intrinsics_from_matrix(read_numbers(intr.string()), intr.string());
    s.intrinsics_source = intr.string();
  }
  for (const auto& [id, depth] : depths) {
    auto c = colors.find(id);
    if (c == colors.end()) fail(depth, "has no colour image color/" + std::to_string(id) + ".jpg|png");
    const std::string pose_path = (pose_dir / (fs::path(depth).stem().string() + ".txt")).string();
    if (!fs::exists(pose_path)) fail(pose_path, "missing pose for frame " + std::to_string(id));
    const auto m = read_numbers(pose_path);
    if (m.size() != 16) fail(pose_path, "expected a 4×4 matrix, found " + std::to_string(m.size()) + " numbers");
    FrameFiles f{c->second, depth, {}, pose_path};
    f.name = fs::path(c->second).stem().string();
    std::copy(m.begin(), m.end(), f.pose.begin());
    s.frames.push_back(f);
  }
}

void open_redwood(Sequence& s) {
  const fs::path root(s.dir);
  const auto colors = numbered_files(root / "color", {".jpg", ".png"});
  const auto depths = numbered_files(root / "depth", {".png"});
  const std::string traj = (root / "trajectory.log").string();
  const auto poses = read_trajectory_log(traj);
  if (s.intrinsics_source.empty()) {
    for (const auto& e : fs::directory_iterator(root)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("camera", 0) != 0 || e.path().extension() != ".json") continue;
      std::ifstream f(e.path());
      try {
        const auto j = nlohmann::json::parse(f);
        const auto& m = j.at("intrinsic_matrix");  // Open3D: column-major 3×3
        s.K = {m.at(0).get<double>(), m.at(4).get<double>(), m.at(6).get<double>(), m.at(7).get<double>()};
      } catch (const std::exception& ex) {
        fail(e.path().string(), std::string("not an Open3D camera JSON: ") + ex.what());
      }
      s.intrinsics_source = e.path().string();
      break;
    }
  }
  if (s.intrinsics_source.empty()) {
    s.K = {525.0, 525.0, 319.5, 239.5};
    s.intrinsics_source = "PrimeSense defaults";
    s.warnings.push_back(
        s.dir +
        ": no camera JSON and no --intrinsics; using the PrimeSense defaults fx = fy = 525, cx = 319.5, cy = 239.5");
  }
  size_t i = 0;
  for (const auto& [id, depth] : depths) {
    auto c = colors.find(id);
    if (c == colors.end()) fail(depth, "has no colour image with the same number");
    if (i >= poses.size())
      fail(traj, "has " + std::to_string(poses.size()) + " poses but depth/ has more frames (" + depth + ")");
    s.frames.push_back({c->second, depth, poses[i], traj + " (frame " + std::to_string(i) + ")"});
    s.frames.back().name = fs::path(c->second).stem().string();
    ++i;
  }
}

void open_tum(Sequence& s) {
  const fs::path root(s.dir);
  const auto rgb = read_tum_list((root / "rgb.txt").string());
  const auto depth = read_tum_list((root / "depth.txt").string());
  const std::string gt_path = (root / "groundtruth.txt").string();
  const auto gt = read_tum_list(gt_path);
  if (s.intrinsics_source.empty()) {
    s.K = {525.0, 525.0, 319.5, 239.5};
    s.intrinsics_source = "TUM ROS defaults";
    s.warnings.push_back(s.dir +
                         ": TUM recordings carry no intrinsics; using fx = fy = 525, cx = 319.5, cy = 239.5 (pass "
                         "--intrinsics for the freiburg calibrations)");
  }
  const TimeIndex rgb_index(rgb), gt_index(gt);
  for (const auto& d : depth) {
    if (d.second.empty()) fail((root / "depth.txt").string(), "line without a file name");
    const auto* c = rgb_index.nearest(d.first, 0.02);
    const auto* g = gt_index.nearest(d.first, 0.02);
    if (!c || !g) continue;  // unassociated frames are dropped, as TUM's associate.py does
    if (c->second.empty()) fail((root / "rgb.txt").string(), "line without a file name");
    if (g->second.size() != 7) fail(gt_path, "expected 'timestamp tx ty tz qx qy qz qw'");
    std::vector<double> q;
    for (const auto& v : g->second) q.push_back(tum_number(v, gt_path));
    s.frames.push_back({(root / c->second.at(0)).string(), (root / d.second[0]).string(),
                        quaternion_pose(q[0], q[1], q[2], q[3], q[4], q[5], q[6]), gt_path});
    s.frames.back().name = fs::path(c->second.at(0)).stem().string();
  }
}

// Sub-folder names of `dir`, sorted ascending.
std::vector<std::string> subfolders(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The folders one processed scene is read from; the mask folders are "" when absent.
struct ProcessedFolders {
  fs::path points, super_points, instance_mask, semantic_mask;
};

fs::path optional_folder(const fs::path& dir) { return fs::is_directory(dir) ? dir : fs::path(); }

ProcessedFolders single_scene_folders(const fs::path& root) {
  return {root / "points", root / "super_points", optional_folder(root / "instance_mask"),
          optional_folder(root / "semantic_mask")};
}

ProcessedFolders split_scene_folders(const fs::path& root, const std::string& scene) {
  return {root / "points" / scene, root / "super_points" / scene, optional_folder(root / "instance_mask" / scene),
          optional_folder(root / "semantic_mask" / scene)};
}

// ESAM's processed split: points/ holds per-scene folders (and no frames of its own).
bool is_processed_split(const fs::path& root) {
  const fs::path points = root / "points";
  return fs::is_directory(points) && numbered_files(points, {".bin"}).empty() && !subfolders(points).empty();
}

// Processed frames are numbered .bin files; points/ drives the frame list and every other folder present
// must hold the same numbers.
void open_processed(Sequence& s, const ProcessedFolders& dirs) {
  const auto points = numbered_files(dirs.points, {".bin"});
  if (points.empty()) {
    const auto scenes = subfolders(dirs.points);
    if (!scenes.empty())
      fail(dirs.points.string(), "holds per-scene folders (ESAM's data/scannet200-mv layout): a split of " +
                                     std::to_string(scenes.size()) +
                                     " scenes: choose one or more with --scenes (first: " + scenes.front() + ")");
  }
  const auto supers = numbered_files(dirs.super_points, {".bin"});
  std::map<long long, std::string> instance, semantic;
  if (!dirs.instance_mask.empty()) instance = numbered_files(dirs.instance_mask, {".bin"});
  if (!dirs.semantic_mask.empty()) semantic = numbered_files(dirs.semantic_mask, {".bin"});
  auto matching = [](const std::map<long long, std::string>& m, long long id, const fs::path& dir) -> std::string {
    auto it = m.find(id);
    if (it == m.end()) fail((dir / (std::to_string(id) + ".bin")).string(), "missing (points/ has this frame)");
    return it->second;
  };
  for (const auto& [id, path] : points) {
    FrameFiles f;
    f.name = fs::path(path).stem().string();
    f.points = path;
    f.super_points = matching(supers, id, dirs.super_points);
    if (!dirs.instance_mask.empty()) f.instance_mask = matching(instance, id, dirs.instance_mask);
    if (!dirs.semantic_mask.empty()) f.semantic_mask = matching(semantic, id, dirs.semantic_mask);
    f.pose = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // the stored points are already in the world frame
    f.pose_source = path;
    s.frames.push_back(f);
  }
  s.intrinsics_source = "none (processed points are already in the world frame)";
}

// The layout `root` is a recording of, or "" when it is none.
std::string detected_layout(const fs::path& root) {
  if (fs::exists(root / "rgb.txt") && fs::exists(root / "depth.txt")) return "tum";
  if (fs::is_directory(root / "points") && fs::is_directory(root / "super_points")) return "processed";
  if (fs::is_directory(root / "pose")) return "esam";
  if (fs::exists(root / "trajectory.log")) return "redwood";
  return "";
}

std::string detect(const fs::path& root) {
  const std::string layout = detected_layout(root);
  if (layout.empty())
    fail(root.string(),
         "unknown recording layout: expected rgb.txt + depth.txt (tum), points/ + super_points/ "
         "(processed), pose/ (esam) or trajectory.log (redwood); choose one with --format");
  return layout;
}

// The name a single recording goes by: its folder's own name (also for "." or a trailing slash).
std::string folder_name(const std::string& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p.filename().string();
}

std::vector<std::string> processed_split_scenes(const fs::path& root) {
  const std::vector<std::string> scenes = subfolders(root / "points");
  for (const auto& scene : scenes)
    if (!fs::is_directory(root / "super_points" / scene))
      fail((root / "super_points" / scene).string(),
           "missing folder (the processed split has points/" + scene + "/ but no superpoints for it)");
  return scenes;
}

std::vector<std::string> recording_scenes(const fs::path& root) {
  std::vector<std::string> scenes;
  for (const auto& name : subfolders(root))
    if (!detected_layout(root / name).empty()) scenes.push_back(name);
  return scenes;
}

[[noreturn]] void no_such_scene(const fs::path& root, const std::string& scene,
                                const std::vector<std::string>& scenes) {
  fail(root.string(), "has no scene '" + scene + "' (a split of " + std::to_string(scenes.size()) +
                          " scenes, first: " + scenes.front() + ")");
}

void apply_intrinsics_option(Sequence& s, const SequenceOptions& o) {
  if (!o.intrinsics) return;
  if (!(o.intrinsics->fx > 0 && o.intrinsics->fy > 0)) fail("--intrinsics", "focal lengths must be positive");
  s.K = *o.intrinsics;
  s.intrinsics_source = "--intrinsics";
}

// Depth scale and the frame selection (every n-th, at most max_frames), common to every layout.
void finish_sequence(Sequence& s, const SequenceOptions& o) {
  s.depth_scale = o.depth_scale ? *o.depth_scale : s.format == "tum" ? 1.0 / 5000.0 : 1e-3;
  if (!(s.depth_scale > 0)) fail("--depth-scale", "must be positive");
  std::vector<FrameFiles> kept;
  for (size_t i = 0; i < s.frames.size(); i += std::max<size_t>(1, o.every))
    if (!o.max_frames || kept.size() < o.max_frames) kept.push_back(s.frames[i]);
  s.frames = std::move(kept);
  if (s.frames.empty()) fail(s.dir, "no frames found (" + s.format + " layout)");
}

// One scene of ESAM's processed split: ROOT/points/<scene>/, ROOT/super_points/<scene>/, ….
Sequence open_processed_scene(const fs::path& root, const SequenceOptions& o) {
  const std::vector<std::string> scenes = processed_split_scenes(root);
  if (!std::binary_search(scenes.begin(), scenes.end(), o.scene)) no_such_scene(root, o.scene, scenes);
  if (!o.format.empty() && o.format != "processed")
    fail("--format", "'" + o.format + "' does not fit " + root.string() + ", a processed split (points/<scene>/)");
  Sequence s;
  s.dir = root.string();
  s.scene = o.scene;
  s.format = "processed";
  s.max_depth = o.max_depth;
  apply_intrinsics_option(s, o);
  const ProcessedFolders dirs = split_scene_folders(root, o.scene);
  open_processed(s, dirs);
  if (s.frames.empty()) fail(dirs.points.string(), "no frames found (processed layout)");
  finish_sequence(s, o);
  return s;
}

// One scene of a folder of recordings: ROOT/<scene>, opened as a single recording. With --format forced
// any sub-folder may be the scene; otherwise it must be a recording detection recognises.
Sequence open_recording_scene(const fs::path& root, const SequenceOptions& o) {
  const std::vector<std::string> folders = subfolders(root);
  const bool is_folder = std::binary_search(folders.begin(), folders.end(), o.scene);
  if (!is_folder || (o.format.empty() && detected_layout(root / o.scene).empty())) {
    if (!detected_layout(root).empty())
      fail(root.string(), "is one recording, not a split of scenes (asked for scene '" + o.scene + "')");
    const std::vector<std::string> scenes = recording_scenes(root);
    if (scenes.empty()) fail(root.string(), "has no scene '" + o.scene + "': no sub-folder is a recording");
    no_such_scene(root, o.scene, scenes);
  }
  SequenceOptions single = o;
  single.scene.clear();
  Sequence s = open_sequence((root / o.scene).string(), single);
  s.scene = o.scene;
  return s;
}

}  // namespace

Sequence open_sequence(const std::string& dir, const SequenceOptions& o) {
  if (!fs::is_directory(dir)) fail(dir, "no such folder");
  if (!(o.max_depth > 0)) fail("--max-depth", "must be positive");
  if (!o.scene.empty()) return is_processed_split(dir) ? open_processed_scene(dir, o) : open_recording_scene(dir, o);
  Sequence s;
  s.max_depth = o.max_depth;
  s.dir = dir;
  s.scene = folder_name(dir);
  s.format = o.format.empty() ? detect(dir) : o.format;
  const bool processed = s.format == "processed";
  const std::array<const char*, 2> image_dirs{"color", "depth"}, processed_dirs{"points", "super_points"};
  if (s.format != "tum")
    for (const char* sub : processed ? processed_dirs : image_dirs)
      if (!fs::is_directory(fs::path(dir) / sub)) fail((fs::path(dir) / sub).string(), "missing folder");
  apply_intrinsics_option(s, o);
  if (s.format == "esam")
    open_esam(s);
  else if (s.format == "redwood")
    open_redwood(s);
  else if (s.format == "tum")
    open_tum(s);
  else if (processed)
    open_processed(s, single_scene_folders(dir));
  else
    fail("--format", "unknown format '" + s.format + "' (esam, redwood, tum, processed)");
  finish_sequence(s, o);
  return s;
}

std::vector<std::string> split_scene_names(const std::string& text, const char* option) {
  std::vector<std::string> names;
  std::stringstream ss(text);
  for (std::string name; std::getline(ss, name, ',');) {
    require(!name.empty(), option, "empty scene name in '" + text + "'");
    names.push_back(name);
  }
  return names;
}

std::vector<std::string> list_scenes(const std::string& root) {
  if (!fs::is_directory(root)) fail(root, "no such folder");
  if (is_processed_split(root)) return processed_split_scenes(root);
  if (!detected_layout(root).empty()) fail(root, "is one recording, not a split of scenes (open it without a scene)");
  std::vector<std::string> scenes = recording_scenes(root);
  if (scenes.empty())
    fail(root,
         "no scenes found: expected points/<scene>/ + super_points/<scene>/ (ESAM's processed split) or "
         "sub-folders that are recordings (esam, redwood, tum or processed layout)");
  return scenes;
}

bool pose_is_finite(const Pose& p) {
  return std::all_of(p.begin(), p.end(), [](double v) { return std::isfinite(v); });
}

RgbdImages read_images(const FrameFiles& f) {
  cv::Mat depth = read_image(f.depth, cv::IMREAD_UNCHANGED);
  if (depth.empty()) fail(f.depth, "cannot read the depth image");
  if (depth.type() != CV_16UC1) fail(f.depth, "depth must be a 16-bit single-channel PNG");
  cv::Mat bgr = read_image(f.color, cv::IMREAD_COLOR);
  if (bgr.empty()) fail(f.color, "cannot read the colour image");
  RgbdImages out;
  out.color_width = bgr.cols;
  out.color_height = bgr.rows;
  if (bgr.size() != depth.size()) {
    if (!color_fits_depth(bgr.size(), depth.size()))
      fail(f.color, "colour is " + size_text(bgr.size()) + " but depth " + f.depth + " is " + size_text(depth.size()) +
                        ": the aspect ratios differ by more than 5 %, so the colour cannot be resized to the depth");
    bgr = resize_color_to_depth(bgr, depth.size(), out.notice);
    out.color_resized = true;
  }
  if (cv::countNonZero(depth) == 0) fail(f.depth, "empty depth: no pixel has a reading");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  out.width = depth.cols;
  out.height = depth.rows;
  out.depth.assign(depth.ptr<uint16_t>(), depth.ptr<uint16_t>() + depth.total());
  out.rgb.assign(rgb.ptr<uint8_t>(), rgb.ptr<uint8_t>() + rgb.total() * 3);
  return out;
}

PointCloud load_frame_points(const Sequence& seq, size_t i) {
  require(i < seq.frames.size(), "load_frame_points", seq.dir + " has no frame " + std::to_string(i));
  require(seq.format != "processed", "load_frame_points",
          seq.dir + " is a processed recording (use read_processed_frame)");
  const FrameFiles& f = seq.frames[i];
  if (!pose_is_finite(f.pose)) fail(f.pose_source, "non-finite pose for frame " + std::to_string(i));
  const RgbdImages img = read_images(f);
  return backproject(img.depth.data(), img.rgb.data(), img.width, img.height, seq.K, f.pose, seq.depth_scale,
                     seq.max_depth);
}

}  // namespace esam::io
