#include "synth/writer.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "synth/fake_sam.h"
#include "synth/ground_truth.h"
#include "synth/rng.h"
#include "synth/trajectory.h"

namespace fs = std::filesystem;

namespace esam::synth {

namespace {

const char* const kOwnEntries[] = {"color", "depth", "pose", "masks", "gt", "intrinsic.txt"};

void prepare_out(const SynthOptions& o) {
  require(!o.out.empty(), "esam synth", "--out DIR is required");
  const fs::path root(o.out);
  if (fs::exists(root)) {
    if (!fs::is_directory(root)) fail(o.out, "exists and is not a folder");
    if (!fs::is_empty(root)) {
      if (!o.force) fail(o.out, "exists and is not empty; pass --force to replace the generator's entries in it");
      for (const char* e : kOwnEntries) fs::remove_all(root / e);
    }
  }
  for (const char* d :
       {"color", "depth", "pose", "gt/frames/instance", "gt/frames/part", "gt/frames/semantic", "gt/pose"})
    fs::create_directories(root / d);
  for (const auto& p : mask_preset_names()) fs::create_directories(root / "masks" / p);
}

void write_png(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 1})) fail(path.string(), "cannot write PNG");
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) fail(path.string(), "cannot write");
}

template <class T>
void write_binary(const fs::path& path, const std::vector<T>& data) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * sizeof(T)));
  if (!f) fail(path.string(), "cannot write");
}

std::string pose_text(const io::Pose& p) {
  std::string s;
  char buf[128];
  for (int r = 0; r < 4; ++r) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g\n", p[r * 4], p[r * 4 + 1], p[r * 4 + 2], p[r * 4 + 3]);
    s += buf;
  }
  return s;
}

std::string dump(const nlohmann::json& j) { return j.dump(1) + "\n"; }

nlohmann::json aabb_json(const Aabb& b) { return {b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z}; }

void write_scene_gt(const fs::path& gt, const Scene& scene, const SynthOptions& o, const io::Intrinsics& K,
                    const MeshVertices& mesh) {
  write_binary(gt / "points.bin", mesh.xyzrgb);
  write_binary(gt / "instance_mask.bin", mesh.instance);
  write_binary(gt / "semantic_mask.bin", mesh.semantic);
  write_text(gt / "segments.json", nlohmann::json{{"segIndices", mesh.segment}}.dump() + "\n");

  nlohmann::json names = nlohmann::json::object(), stuff = nlohmann::json::array(), thing = nlohmann::json::array();
  for (const auto& [id, name] : class_names()) {
    names[std::to_string(id)] = name;
    (is_stuff(id) ? stuff : thing).push_back(id);
  }
  write_text(gt / "classes.json", dump({{"names", names}, {"stuff", stuff}, {"thing", thing}}));

  std::vector<size_t> vertices(scene.objects.size(), 0);
  for (int pi : mesh.part)
    if (scene.parts[pi].object >= 0) ++vertices[scene.parts[pi].object];
  nlohmann::json objects = nlohmann::json::array();
  for (size_t k = 0; k < scene.objects.size(); ++k) {
    const Object& ob = scene.objects[k];
    nlohmann::json parts = nlohmann::json::array();
    for (int pi : ob.parts) parts.push_back({{"id", scene.parts[pi].id}, {"name", scene.parts[pi].name}});
    objects.push_back({{"id", ob.encoded_id()},
                       {"instance", ob.instance},
                       {"name", ob.name},
                       {"class_id", ob.class_id},
                       {"role", ob.role},
                       {"parts", parts},
                       {"aabb", aabb_json(ob.aabb)},
                       {"num_vertices", vertices[k]}});
  }
  write_text(gt / "objects.json", dump({{"objects", objects}}));

  nlohmann::json stuff_parts = nlohmann::json::array();
  for (const auto& p : scene.parts)
    if (p.object < 0) stuff_parts.push_back({{"part", p.id}, {"name", p.name}, {"class_id", p.class_id}});
  nlohmann::json presets = nlohmann::json::object();
  for (const auto& name : mask_preset_names()) {
    const MaskPreset m = mask_preset(name);
    presets[name] = {{"p_miss", m.p_miss},
                     {"min_area", m.min_area},
                     {"p_part", m.p_part},
                     {"p_nest", m.p_nest},
                     {"p_merge", m.p_merge},
                     {"boundary_px", m.boundary_px},
                     {"p_bleed", m.p_bleed},
                     {"bleed_px", m.bleed_px},
                     {"blob_factor", m.blob_factor},
                     {"p_stuff", m.p_stuff},
                     {"p_false_alarm", m.p_false_alarm},
                     {"oracle", m.oracle}};
  }
  const SensorModel& s = o.sensor;
  nlohmann::json meta = {{"generator", "esam-synth"},
                         {"version", kGeneratorVersion},
                         {"seed", o.seed},
                         {"preset", o.preset},
                         {"frames", o.frames},
                         {"size", {o.width, o.height}},
                         {"fast_trajectory", o.fast},
                         {"intrinsics", {{"fx", K.fx}, {"fy", K.fy}, {"cx", K.cx}, {"cy", K.cy}}},
                         {"pose_noise_m", o.pose_noise},
                         {"room", {scene.room.x, scene.room.y, scene.room.z}},
                         {"mesh_spacing_m", o.mesh_spacing},
                         {"segment_size_m", o.segment_size},
                         {"sensor",
                          {{"min_range_m", s.min_range},
                           {"max_range_m", s.max_range},
                           {"grazing_deg", s.grazing_deg},
                           {"edge_jump_m", s.edge_jump},
                           {"edge_rim_px", s.edge_rim},
                           {"dropout", s.dropout},
                           {"noise_scale", s.noise_scale},
                           {"color_sigma", s.color_sigma},
                           {"exposure_sigma", s.exposure_sigma}}},
                         {"stuff_parts", stuff_parts},
                         {"mask_presets", presets}};
  if (o.laps > 1) meta["laps"] = o.laps;  // only then: single-pass scenes keep their bytes
  write_text(gt / "scene.json", dump(meta));
}

struct FrameContext {
  const SynthOptions& o;
  const Scene& scene;
  const io::Intrinsics& K;
  const fs::path& root;
  const std::vector<MaskPreset>& presets;
  const MeshVertices& mesh;
};

struct FrameResult {
  std::string visibility;         // this frame's rows of gt/visibility.csv
  std::vector<uint8_t> observed;  // mesh vertices this frame's depth measured
  size_t masks[3] = {0, 0, 0};
};

// Renders frame f and writes all its files: images, poses, ground-truth images and the masks.
FrameResult write_frame(const FrameContext& c, int f, const CameraPose& camera, const io::Pose& input_pose,
                        const io::Pose& true_pose) {
  const SynthOptions& o = c.o;
  const fs::path& root = c.root;
  const fs::path gt = root / "gt";
  const std::string i = std::to_string(f);
  const uint64_t frame_seed = hash_combine(hash_combine(o.seed, 0xF4A3E), uint64_t(f));
  const RenderedFrame r = render(c.scene, camera, c.K, o.width, o.height);
  const GtFrame g = ground_truth_frame(c.scene, r);
  SensorFrame s = apply_sensor(r, o.sensor, frame_seed);

  cv::Mat rgb(o.height, o.width, CV_8UC3, s.rgb.data()), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  write_png(root / "color" / (i + ".png"), bgr);
  write_png(root / "depth" / (i + ".png"), cv::Mat(o.height, o.width, CV_16UC1, s.depth_mm.data()));
  write_text(root / "pose" / (i + ".txt"), pose_text(input_pose));
  write_text(gt / "pose" / (i + ".txt"), pose_text(true_pose));
  write_png(gt / "frames" / "instance" / (i + ".png"),
            cv::Mat(o.height, o.width, CV_16UC1, const_cast<uint16_t*>(g.instance.data())));
  write_png(gt / "frames" / "part" / (i + ".png"),
            cv::Mat(o.height, o.width, CV_16UC1, const_cast<uint16_t*>(g.part.data())));
  write_png(gt / "frames" / "semantic" / (i + ".png"),
            cv::Mat(o.height, o.width, CV_8UC1, const_cast<uint8_t*>(g.semantic.data())));

  FrameResult res;
  mark_observed(c.mesh, camera, c.K, o.width, o.height, r.depth, s.depth_mm, res.observed);
  std::vector<size_t> pixels(c.scene.objects.size() + 1, 0);
  for (uint16_t v : g.instance) ++pixels[v];
  for (const auto& ob : c.scene.objects)
    res.visibility += i + "," + std::to_string(ob.instance) + "," + std::to_string(pixels[ob.instance]) + "\n";

  for (size_t p = 0; p < c.presets.size(); ++p) {
    const fs::path dir = root / "masks" / c.presets[p].name / i;
    fs::create_directories(dir);
    const auto masks = fake_sam_masks(g, c.presets[p], hash_combine(frame_seed, 0x5A30 + p));
    for (size_t k = 0; k < masks.size(); ++k) write_png(dir / (std::to_string(k) + ".png"), masks[k]);
    res.masks[p] = masks.size();
  }
  return res;
}

}  // namespace

SynthSummary write_scene(const SynthOptions& o, const std::function<void(const std::string&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  require(o.frames >= 1, "esam synth", "frames must be at least 1");
  require(o.width >= 16 && o.height >= 16, "esam synth", "image size must be at least 16×16");
  prepare_out(o);
  const fs::path root(o.out), gt = root / "gt";
  const Scene scene = build_scene(o.seed);
  const io::Intrinsics K = scaled_intrinsics(o.width, o.height);
  const auto cameras = make_trajectory(scene, o.frames, o.fast, o.seed, o.laps);
  std::vector<io::Pose> true_poses;
  for (const auto& c : cameras) true_poses.push_back(c.matrix());
  const auto input_poses = add_pose_noise(true_poses, o.pose_noise, o.seed);

  SynthSummary sum;
  sum.frames = o.frames, sum.objects = int(scene.objects.size());
  const MeshVertices all_vertices = sample_mesh_vertices(scene, o.mesh_spacing, o.segment_size);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.9g 0 %.9g\n0 %.9g %.9g\n0 0 1\n", K.fx, K.cx, K.fy, K.cy);
  write_text(root / "intrinsic.txt", buf);

  std::vector<MaskPreset> presets;
  for (const auto& name : mask_preset_names()) presets.push_back(mask_preset(name));
  const FrameContext ctx{o, scene, K, root, presets, all_vertices};
  // Frames are independent (each has its own noise streams and files), so they are written in
  // parallel; the per-frame renderer then runs single-threaded (no nested parallelism). Results are
  // collected by frame index, so the files do not depend on the thread count or completion order.
  std::vector<FrameResult> results(size_t(o.frames));
  std::string error;
  int done = 0;
#pragma omp parallel for schedule(dynamic, 1)
  for (int f = 0; f < o.frames; ++f) {
    try {
      results[f] = write_frame(ctx, f, cameras[f], input_poses[f], true_poses[f]);
    } catch (const std::exception& e) {
#pragma omp critical(synth_error)
      if (error.empty()) error = e.what();
    }
#pragma omp critical(synth_progress)
    {
      ++done;
      if (progress)
        progress("esam synth: frame " + std::to_string(f) + " written (" + std::to_string(done) + "/" +
                 std::to_string(o.frames) + ")");
    }
  }
  if (!error.empty()) throw Error(error);
  std::string visibility = "frame,instance,visible_pixels\n";
  for (const auto& r : results) {
    visibility += r.visibility;
    for (size_t p = 0; p < 3; ++p) sum.masks[p] += r.masks[p];
  }
  write_text(gt / "visibility.csv", visibility);
  // The ground-truth "mesh" is what the recording observed (as a ScanNet mesh is reconstructed from its
  // own sequence): surfaces no frame's depth measured cannot be segmented and are left out.
  std::vector<uint8_t> observed(all_vertices.size(), 0);
  for (const auto& r : results)
    for (size_t v = 0; v < observed.size(); ++v) observed[v] |= r.observed[v];
  const MeshVertices mesh = select_vertices(all_vertices, observed);
  sum.vertices = mesh.size();
  write_scene_gt(gt, scene, o, K, mesh);
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace esam::synth
