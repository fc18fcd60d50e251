// esam_vk.Session and esam_vk.FrameReport: the online session, numpy frames in, numpy results out.
#include <limits>
#include <sstream>

#include "common.h"

namespace esam_py {

namespace {

struct PySession {
  std::unique_ptr<esam::Session> session;
  std::shared_ptr<std::mutex> lock;  // the Device's lock, or the session's own
};

// An image argument as a C-contiguous array of exactly T: the caller's buffer itself when it already is
// one, else a contiguous copy (np.ascontiguousarray). Any other dtype is a TypeError naming the argument;
// nothing is cast.
template <class T>
py::array_t<T, py::array::c_style> image_array(py::handle h, const char* arg, const std::string& expected) {
  if (h.is_none()) throw py::type_error(std::string(arg) + " must be " + expected + ", got None");
  py::array a = py::array::ensure(h);
  if (!a) throw py::type_error(std::string(arg) + " must be " + expected + ", got " + type_name(h));
  const char kind = a.dtype().kind();
  if (!py::isinstance<py::array>(h) && kind != 'b' && kind != 'u' && kind != 'i' && kind != 'f')
    throw py::type_error(std::string(arg) + " must be " + expected + ", got " + type_name(h));  // not array-like
  if (!py::isinstance<py::array_t<T>>(a))
    throw py::type_error(std::string(arg) + " must be " + expected + ", got " + describe(a));
  auto c = py::array_t<T, py::array::c_style>::ensure(a);  // same dtype: a view, or a copy when not contiguous
  if (!c) throw py::error_already_set();
  return c;
}

[[noreturn]] void bad_shape(const char* arg, const std::string& expected, const py::array& a) {
  throw py::value_error(std::string(arg) + " must be " + expected + ", got " + describe(a));
}

// An array extent as the int the library's Frame takes.
int extent(py::ssize_t v, const char* arg) {
  if (v > std::numeric_limits<int>::max())
    throw py::value_error(std::string(arg) + " is too large: extent " + std::to_string(v));
  return static_cast<int>(v);
}

std::string hw(py::ssize_t h, py::ssize_t w) { return "(" + std::to_string(h) + ", " + std::to_string(w) + ")"; }

std::string report_line(const esam::FrameReport& r) {
  std::ostringstream s;
  s << "frame " << r.index;
  if (!r.name.empty() && r.name != std::to_string(r.index)) s << " (" << r.name << ")";
  s << ": ";
  if (r.skipped) {
    s << "skipped (" << r.skip_reason << ")";
    return s.str();
  }
  s << r.points << " points, " << r.masks << " masks, " << r.superpoints << " superpoints, " << r.frame_instances
    << " instances (" << r.matched << " matched, " << r.added << " new), " << r.instances << " stored, " << r.map_points
    << " map points, ";
  s.setf(std::ios::fixed);
  s.precision(1);
  s << r.total_ms << " ms";
  return s.str();
}

py::dict instances_dict(std::vector<esam::Instance>&& list) {
  const auto n = static_cast<py::ssize_t>(list.size());
  py::array_t<uint32_t> ids(n), first(n), last(n), model_order(n);
  py::array_t<float> scores(n);
  py::array_t<int32_t> labels(n);
  py::array_t<float> boxes({n, py::ssize_t(6)});
  py::list points;
  for (py::ssize_t i = 0; i < n; ++i) {
    esam::Instance& inst = list[static_cast<size_t>(i)];
    ids.mutable_data()[i] = inst.id;
    scores.mutable_data()[i] = inst.score;
    labels.mutable_data()[i] = inst.label;
    std::copy(inst.box.begin(), inst.box.end(), boxes.mutable_data() + 6 * i);
    first.mutable_data()[i] = inst.first_frame;
    last.mutable_data()[i] = inst.last_frame;
    model_order.mutable_data()[i] = inst.model_order;
    const auto np = static_cast<py::ssize_t>(inst.points.size());
    points.append(adopt(std::move(inst.points), {np}));
  }
  py::dict d;
  d["ids"] = ids;
  d["scores"] = scores;
  d["labels"] = labels;
  d["boxes"] = boxes;
  d["first_frame"] = first;
  d["last_frame"] = last;
  d["model_order"] = model_order;
  d["points"] = points;
  return d;
}

py::dict scene_dict(esam::SceneMap&& map) {
  const auto p = static_cast<py::ssize_t>(map.size());
  py::dict d;
  d["xyz"] = adopt(std::move(map.xyz), {p, 3});
  d["rgb"] = adopt(std::move(map.rgb), {p, 3});
  d["instance"] = adopt(std::move(map.instance), {p});
  return d;
}

uint64_t to_seed(const py::object& h) {
  if (!py::isinstance<py::int_>(h) || py::isinstance<py::bool_>(h))
    throw py::type_error("seed must be an int, got " + type_name(h));
  if (h.cast<py::int_>() < py::int_(0))
    throw py::value_error("seed must be >= 0, got " + py::str(h).cast<std::string>());
  return h.cast<uint64_t>();
}

std::optional<std::string> merge_rule(const py::object& h) {
  if (h.is_none()) return std::nullopt;
  if (!py::isinstance<py::str>(h))
    throw py::type_error("merge must be 'learned', 'geometric' or None, got " + type_name(h));
  return h.cast<std::string>();
}

const char* kDepth = "a uint16 array of shape (H, W)";
const char* kColor = "a uint8 array of shape (H, W, 3)";
const char* kMasks = "None, a (K, H, W) uint8 or bool mask stack, or an (H, W) int32 label image";

// The arrays a frame views, kept alive (and unmoved) until push returns.
struct FrameArrays {
  std::optional<py::array> depth, color, masks;
};

esam::Frame make_frame(FrameArrays& keep, const py::object& rgb, const py::object& depth, const py::object& K,
                       const py::object& pose, const py::object& masks, double depth_scale, const std::string& name) {
  esam::Frame f;
  {
    auto d = image_array<uint16_t>(depth, "depth", kDepth);
    if (d.ndim() != 2 || d.shape(0) < 1 || d.shape(1) < 1) bad_shape("depth", kDepth, d);
    f.depth = d.data();
    f.height = extent(d.shape(0), "depth");
    f.width = extent(d.shape(1), "depth");
    keep.depth = std::move(d);
  }
  if (!rgb.is_none()) {
    auto c = image_array<uint8_t>(rgb, "rgb", std::string(kColor) + " or None");
    if (c.ndim() != 3 || c.shape(2) != 3 || c.shape(0) < 1 || c.shape(1) < 1)
      bad_shape("rgb", std::string(kColor) + " or None", c);
    f.color = c.data();
    f.color_height = extent(c.shape(0), "rgb");
    f.color_width = extent(c.shape(1), "rgb");
    keep.color = std::move(c);
  }
  f.K = to_intrinsics(K, "K");
  f.pose = to_pose(pose, "pose");
  f.depth_scale = depth_scale;
  f.name = name;
  if (!masks.is_none()) {
    py::array a = py::array::ensure(masks);
    if (!a) throw py::type_error(std::string("masks must be ") + kMasks + ", got " + type_name(masks));
    const char kind = a.dtype().kind();
    if (kind != 'b' && kind != 'u' && kind != 'i' && kind != 'f')
      throw py::type_error(std::string("masks must be ") + kMasks + ", got " +
                           (py::isinstance<py::array>(masks) ? describe(a) : type_name(masks)));
    const std::string depth_hw = hw(f.height, f.width);
    if (a.ndim() == 3) {
      if (py::isinstance<py::array_t<uint8_t>>(a)) {
        a = py::array_t<uint8_t, py::array::c_style>::ensure(a);
      } else if (py::isinstance<py::array_t<bool>>(a)) {
        a = py::array_t<bool, py::array::c_style>::ensure(a);  // numpy bools are bytes 0 / 1
      } else {
        throw py::type_error("masks as a (K, H, W) mask stack must be uint8 or bool, got " + describe(a));
      }
      if (!a) throw py::error_already_set();
      if (a.shape(1) != f.height || a.shape(2) != f.width)
        throw py::value_error("masks must be at the depth's size " + depth_hw + ": expected (K, " +
                              std::to_string(f.height) + ", " + std::to_string(f.width) + "), got " + describe(a));
      f.masks = static_cast<const uint8_t*>(a.data());
      f.num_masks = extent(a.shape(0), "masks");
    } else if (a.ndim() == 2) {
      if (!py::isinstance<py::array_t<int32_t>>(a))
        throw py::type_error("masks as an (H, W) label image must be int32, got " + describe(a) +
                             " (convert with masks.astype(np.int32))");
      a = py::array_t<int32_t, py::array::c_style>::ensure(a);
      if (!a) throw py::error_already_set();
      if (a.shape(0) != f.height || a.shape(1) != f.width)
        throw py::value_error("masks must be at the depth's size " + depth_hw + ", got " + describe(a));
      f.mask_labels = static_cast<const int32_t*>(a.data());
    } else {
      throw py::value_error(std::string("masks must be ") + kMasks + ", got " + describe(a));
    }
    keep.masks = std::move(a);
  }
  return f;
}

template <class F>
auto locked(const PySession& s, F&& f) {
  return without_gil(*s.lock, std::forward<F>(f));
}

}  // namespace

void bind_session(py::module_& m) {
  py::class_<esam::FrameReport>(m, "FrameReport", R"doc(What one Session.push did. All attributes are read-only.

str(report) is a one-line summary like the one `esam run` prints per frame.)doc")
      .def_readonly("index", &esam::FrameReport::index, "Position of the frame in the stream.")
      .def_readonly("name", &esam::FrameReport::name, "The frame's name.")
      .def_readonly("skipped", &esam::FrameReport::skipped,
                    "True for a frame ESAM cannot use (non-finite pose, too little depth): nothing changed.")
      .def_readonly("skip_reason", &esam::FrameReport::skip_reason, "Why the frame was skipped ('' otherwise).")
      .def_readonly("points", &esam::FrameReport::points, "Points the network saw.")
      .def_readonly("masks", &esam::FrameReport::masks, "2D masks of the frame.")
      .def_readonly("superpoints", &esam::FrameReport::superpoints, "Superpoints of the frame.")
      .def_readonly("frame_instances", &esam::FrameReport::frame_instances, "Instances the frame produced.")
      .def_readonly("matched", &esam::FrameReport::matched, "Of those: merged into stored instances.")
      .def_readonly("added", &esam::FrameReport::added, "Of those: new instances.")
      .def_readonly("instances", &esam::FrameReport::instances, "Instances stored after the frame.")
      .def_readonly("map_points", &esam::FrameReport::map_points, "Occupied map voxels after the frame.")
      .def_readonly("stages", &esam::FrameReport::stages, "list[tuple[str, float]]: wall milliseconds per stage.")
      .def_readonly("total_ms", &esam::FrameReport::total_ms, "Wall milliseconds of the whole push.")
      .def_readonly("notices", &esam::FrameReport::notices,
                    "list[str]: e.g. that the colour image was resized to the depth's size.")
      .def("__str__", &report_line)
      .def("__repr__", [](const esam::FrameReport& r) { return "<FrameReport " + report_line(r) + ">"; });

  py::class_<PySession>(m, "Session", R"doc(The online session: posed RGB-D frames in, 3D instances out.

Each pushed frame becomes points and superpoints (from its 2D masks), is segmented into 3D instances
(the learned ESAM network with weights, else the training-free geometric baseline) and merged into
the scene's instances on a 2 cm voxel map. The same frames, seed and device give bit-identical results.

Calls that do work (construction, push, push_recording, write, load_weights, ...) release the GIL.
A session is used by one thread at a time: concurrent calls on one session, or on sessions sharing
a Device, wait for each other.)doc")
      .def(
          py::init([](const py::object& weights, const std::string& masks, const py::object& sam_weights,
                      const py::object& merge, py::ssize_t points, const py::object& seed,
                      std::optional<double> max_depth, const PyDevice* device) {
            esam::SessionConfig cfg;
            cfg.weights = optional_path(weights, "weights");
            cfg.masks = masks;
            cfg.sam_weights = optional_path(sam_weights, "sam_weights");
            cfg.merge = merge_rule(merge).value_or("");
            if (points < 1) throw py::value_error("points must be >= 1, got " + std::to_string(points));
            cfg.points = static_cast<size_t>(points);
            cfg.seed = to_seed(seed);
            cfg.max_depth = max_depth;
            std::optional<esam::Device> dev;
            if (device) dev = device->device;
            auto s = std::make_unique<PySession>();
            s->lock = device ? device->lock : std::make_shared<std::mutex>();
            without_gil(*s->lock, [&] { s->session = std::make_unique<esam::Session>(cfg, dev); });
            return s;
          }),
          py::arg("weights") = py::none(), py::arg("masks") = "segmenter", py::arg("sam_weights") = py::none(),
          py::arg("merge") = py::none(), py::arg("points") = 20000, py::arg("seed") = 0,
          py::arg("max_depth") = py::none(), py::arg("device") = py::none(),
          R"doc(Session(weights=None, masks="segmenter", sam_weights=None, merge=None, points=20000, seed=0, max_depth=None, device=None)

Loads and checks the weights and opens what the configuration needs.

Args:
    weights: ESAM / ESAM-E weights (.safetensors, str or os.PathLike); None = the geometric baseline
        (superpoints as instances, merged by voxel overlap and box IoU).
    masks: where the 2D masks of frames pushed without their own come from: 'segmenter' (the
        built-in classical segmenter), 'sam' (SAM on the device) or 'auto' (SAM when its weights are
        installed, else the segmenter).
    sam_weights: SAM weights; None = the installed ones ($ESAM_SAM_WEIGHTS, models/sam/).
    merge: 'learned' or 'geometric'; None = learned with weights, geometric without.
    points: points sampled per frame (ESAM's N).
    seed: run seed (point sampling, k-means).
    max_depth: drop pixels deeper than this many metres.
    device: the Device to run on; None = the best device, opened when the network, the learned
        merging rule or SAM needs one.

Raises:
    esam_vk.Error: missing or corrupt weights (naming the file and every bad key), an unknown mask
        source or merge rule, SAM requested without weights, no usable device.
    TypeError / ValueError: arguments of the wrong type or range.)doc")
      .def(
          "push",
          [](PySession& s, const py::object& rgb, const py::object& depth, const py::object& K, const py::object& pose,
             const py::object& masks, double depth_scale, const std::string& name) {
            FrameArrays keep;
            const esam::Frame frame = make_frame(keep, rgb, depth, K, pose, masks, depth_scale, name);
            return locked(s, [&] { return s.session->push(frame); });
          },
          py::arg("rgb"), py::arg("depth"), py::arg("K"), py::arg("pose"), py::arg("masks") = py::none(),
          py::arg("depth_scale") = 1e-3, py::arg("name") = "",
          R"doc(push(rgb, depth, K, pose, masks=None, depth_scale=1e-3, name="") -> FrameReport

Pushes one posed RGB-D frame. C-contiguous arrays of the right dtype are read in place (no copy);
other memory layouts are copied once (np.ascontiguousarray); other dtypes are refused, never cast.

Args:
    rgb: uint8 array (H', W', 3), or None (points are black; the segmenter works on depth alone).
        Another size than the depth's (same aspect ratio) is resized to it (report.notices says so).
    depth: uint16 array (H, W) in units of depth_scale metres (0 = no measurement).
    K: intrinsics of the depth image: a 3x3 matrix (fx = K[0,0], fy = K[1,1], cx = K[0,2],
        cy = K[1,2]) or a sequence (fx, fy, cx, cy).
    pose: 4x4 camera-to-world matrix (metres). A non-finite pose is not an error: the frame comes
        back skipped (report.skipped, report.skip_reason) and changes nothing.
    masks: the frame's 2D masks at the depth's size: a (K, H, W) uint8 or bool stack (non-zero =
        inside; masks may overlap), or an (H, W) int32 label image (0 = none, k > 0 = mask k);
        None = the session's mask source makes them.
    depth_scale: metres per depth unit (1e-3: millimetres).
    name: the frame's name for messages and outputs ("" = its position in the stream).

Raises:
    TypeError: an argument of the wrong type or dtype (the message names it, the expected and the
        actual dtype and shape).
    ValueError: an argument of the wrong shape, or masks of another size than the depth.
    esam_vk.Error: buffers the library refuses (a colour image of another aspect ratio,
        non-positive focal lengths or depth scale, ...).)doc")
      .def(
          "push_recording",
          [](PySession& s, const PyRecording& rec, py::ssize_t i) {
            const size_t idx = sequence_index(i, rec.rec->size(), "Recording");
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> a(*s.lock);
            std::lock_guard<std::mutex> b(rec.lock);
            return s.session->push(*rec.rec, idx);
          },
          py::arg("recording"), py::arg("i"),
          R"doc(push_recording(recording, i) -> FrameReport

Pushes frame i (negative from the end) of a Recording, read entirely in C++ (any layout, processed
frames included), with the recording's masks when it was opened with a mask folder, else the
session's mask source. Same result as pushing recording[i] through push().

Raises:
    IndexError: i out of range.
    esam_vk.Error: unreadable files (naming the file), buffers the library refuses.)doc")
      .def(
          "instances",
          [](const PySession& s) { return instances_dict(locked(s, [&] { return s.session->instances(); })); },
          R"doc(instances() -> dict

The current instances, in descending score (ties: smaller id first), as numpy arrays over n instances:
    "ids"          uint32 (n,)     stable across frames (registration index)
    "scores"       float32 (n,)    confidence (running mean over the frames that saw it)
    "labels"       int32 (n,)      class label (class-aware models; 0 otherwise)
    "boxes"        float32 (n, 6)  x1, y1, z1, x2, y2, z2 of its map points (metres)
    "first_frame"  uint32 (n,)     merged-frame counter of its first observation
    "last_frame"   uint32 (n,)     ... and of its latest
    "model_order"  uint32 (n,)     position in the model's own output order (what ScanNet's evaluator visits)
    "points"       list of n uint32 arrays: indices into scene() points, ascending, unique
The point lists are the library's own buffers handed over (no copy).)doc")
      .def(
          "scene", [](const PySession& s) { return scene_dict(locked(s, [&] { return s.session->scene(); })); },
          R"doc(scene() -> dict

The scene's map, one point per occupied 2 cm voxel, as numpy arrays (the library's buffers handed
over, no copy):
    "xyz"       float32 (P, 3)  voxel's mean position, metres, world frame
    "rgb"       uint8 (P, 3)    mean colour
    "instance"  int64 (P,)      id of the best-scoring instance containing the point, -1 for none)doc")
      .def(
          "write",
          [](const PySession& s, const py::object& out_dir) {
            const std::string dir = fspath(out_dir, "out_dir");
            locked(s, [&] { s.session->write(dir); });
          },
          py::arg("out_dir"), R"doc(write(out_dir)

Writes what `esam run --out out_dir` writes (the folder is created if missing): points.bin,
instance_points.bin, instances.json, instances.ply, render.png, summary.json. Files are staged and
renamed at the end, so a failure leaves an earlier run's files whole.

Raises:
    esam_vk.Error: nothing was merged yet, or a write error.)doc")
      .def(
          "reset", [](PySession& s) { locked(s, [&] { s.session->reset(); }); },
          "reset()\n\nForgets the scene and the network's memory: the next frame starts a new sequence.")
      .def(
          "load_weights",
          [](PySession& s, const py::object& path) {
            const std::string p = fspath(path, "path");
            locked(s, [&] { s.session->load_weights(p); });
          },
          py::arg("path"), R"doc(load_weights(path)

Switches to the learned network with these weights (and the learned merging rule unless the session
was made with merge="geometric"), opening the best device if the session has none, and starts a new
sequence.

Raises:
    esam_vk.Error: missing or corrupt weights, no usable device; the session is then unchanged.)doc")
      .def_property_readonly(
          "frames_pushed", [](const PySession& s) { return locked(s, [&] { return s.session->frames_pushed(); }); },
          "Frames pushed since the session started or was reset.")
      .def_property_readonly(
          "frames_merged", [](const PySession& s) { return locked(s, [&] { return s.session->frames_merged(); }); },
          "Of those, frames merged (not skipped).")
      .def_property_readonly(
          "segmenter", [](const PySession& s) { return locked(s, [&] { return s.session->segmenter(); }); },
          "The segmenter's name: 'learned ...' with weights, 'geometric (...)' without.")
      .def_property_readonly(
          "mask_source", [](const PySession& s) { return locked(s, [&] { return s.session->mask_source(); }); },
          "The mask source used for frames pushed without masks.")
      .def_property_readonly(
          "device_name", [](const PySession& s) { return locked(s, [&] { return s.session->device_name(); }); },
          "The device's name; '' when no device was needed.")
      .def("__repr__", [](const PySession& s) {
        return locked(s, [&] {
          const std::string dev = s.session->device_name();
          return "<esam_vk.Session segmenter='" + s.session->segmenter() + "', masks='" + s.session->mask_source() +
                 "', " + std::to_string(s.session->frames_merged()) + "/" + std::to_string(s.session->frames_pushed()) +
                 " frames merged" + (dev.empty() ? std::string() : ", device='" + dev + "'") + ">";
        });
      });
}

}  // namespace esam_py
