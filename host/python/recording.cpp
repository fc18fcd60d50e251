// esam_vk.Recording and esam_vk.RecordedFrame: recordings on disk and their frames as numpy arrays.
#include <sstream>

#include "common.h"

namespace esam_py {

namespace {

std::optional<std::string> optional_str(py::handle h, const char* arg) {
  if (h.is_none()) return std::nullopt;
  if (!py::isinstance<py::str>(h))
    throw py::type_error(std::string(arg) + " must be a str or None, got " + type_name(h));
  return h.cast<std::string>();
}

size_t non_negative(py::ssize_t v, const char* arg, bool positive) {
  if (positive ? v < 1 : v < 0)
    throw py::value_error(std::string(arg) + (positive ? " must be >= 1" : " must be >= 0") + ", got " +
                          std::to_string(v));
  return static_cast<size_t>(v);
}

std::unique_ptr<PyRecordedFrame> load_frame(const PyRecording& r, py::ssize_t i) {
  const size_t idx = sequence_index(i, r.rec->size(), "Recording");
  auto out = std::make_unique<PyRecordedFrame>();
  out->frame = without_gil(r.lock, [&] { return r.rec->frame(idx); });
  return out;
}

// A view of one of the frame's buffers, kept alive by the RecordedFrame object.
template <class T>
py::object frame_view(const py::object& self, const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  return py::array_t<T>(std::move(shape), v.data(), self);
}

struct RecordingIterator {
  py::object recording;  // the Recording (kept alive)
  size_t next = 0;
};

}  // namespace

void bind_recording(py::module_& m) {
  py::class_<PyRecordedFrame>(m, "RecordedFrame", R"doc(One RGB-D frame read from a Recording; it owns its images.

The array attributes are views of the frame's own buffers (no copy; they keep the frame alive), in
exactly the form Session.push takes:

    f = rec[i]
    s.push(f.rgb, f.depth, f.K, f.pose, masks=f.masks, depth_scale=f.depth_scale))doc")
      .def_property_readonly(
          "name", [](const PyRecordedFrame& f) { return f.frame.name; }, "The frame's name (its file stem).")
      .def_property_readonly(
          "width", [](const PyRecordedFrame& f) { return f.frame.width; }, "Depth image width.")
      .def_property_readonly(
          "height", [](const PyRecordedFrame& f) { return f.frame.height; }, "Depth image height.")
      .def_property_readonly(
          "rgb",
          [](const py::object& self) -> py::object {
            const auto& f = self.cast<const PyRecordedFrame&>().frame;
            if (f.color.empty()) return py::none();
            return frame_view(self, f.color, {f.height, f.width, 3});
          },
          "uint8 array (H, W, 3), resized to the depth's size when the recording's colour differed; None when "
          "the frame has no colour.")
      .def_property_readonly(
          "depth",
          [](const py::object& self) {
            const auto& f = self.cast<const PyRecordedFrame&>().frame;
            return frame_view(self, f.depth, {f.height, f.width});
          },
          "uint16 array (H, W), in units of depth_scale metres (0 = no measurement).")
      .def_property_readonly(
          "masks",
          [](const py::object& self) -> py::object {
            const auto& rf = self.cast<const PyRecordedFrame&>();
            const auto& f = rf.frame;
            if (!f.has_masks) return py::none();
            return frame_view(self, f.masks, {f.num_masks, f.height, f.width});
          },
          "uint8 array (num_masks, H, W) of masks (255 inside, 0 outside) from the recording's mask folder "
          "(num_masks may be 0); "
          "None when the recording was opened without masks.")
      .def_property_readonly(
          "num_masks", [](const PyRecordedFrame& f) { return f.frame.num_masks; }, "Number of masks.")
      .def_property_readonly(
          "K", [](const PyRecordedFrame& f) { return intrinsics_matrix(f.frame.K); },
          "3x3 float64 intrinsics matrix of the depth image (a new array).")
      .def_property_readonly(
          "pose", [](const PyRecordedFrame& f) { return pose_matrix(f.frame.pose); },
          "4x4 float64 camera-to-world pose, metres (a new array).")
      .def_property_readonly(
          "depth_scale", [](const PyRecordedFrame& f) { return f.frame.depth_scale; }, "Metres per depth unit.")
      .def_property_readonly(
          "notices", [](const PyRecordedFrame& f) { return f.frame.notices; },
          "list[str]: what reading the frame noticed (e.g. the colour was resized).")
      .def("__repr__", [](const PyRecordedFrame& f) {
        std::ostringstream s;
        s << "RecordedFrame('" << f.frame.name << "', " << f.frame.width << "x" << f.frame.height
          << (f.frame.color.empty() ? ", no colour" : "");
        if (f.frame.has_masks) s << ", " << f.frame.num_masks << " masks";
        s << ")";
        return s.str();
      });

  py::class_<RecordingIterator>(m, "_RecordingIterator")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](RecordingIterator& it) {
        const auto& r = it.recording.cast<const PyRecording&>();
        if (it.next >= r.rec->size()) throw py::stop_iteration();
        return load_frame(r, static_cast<py::ssize_t>(it.next++));
      });

  py::class_<PyRecording>(m, "Recording", R"doc(A posed RGB-D recording on disk, in a layout `esam run` reads.

Layouts (detected unless format= says):
    esam       color/<i>.jpg|png, depth/<i>.png (16-bit), pose/<i>.txt (4x4 camera-to-world), intrinsic.txt
    redwood    color/, depth/, trajectory.log; intrinsics from camera*.json or the PrimeSense defaults
    tum        rgb.txt, depth.txt, groundtruth.txt
    processed  ESAM's preprocessed frames (points/<i>.bin, super_points/<i>.bin; no images, so only
               Session.push_recording can use them)

len(rec) is the number of frames kept; rec[i] (negative i from the end) and rec.frame(i) read frame i
as a RecordedFrame; iterating yields every frame in order.)doc")
      .def(
          py::init([](const py::object& path, const py::object& scene, const py::object& masks,
                      const py::object& format, py::ssize_t every, py::ssize_t max_frames,
                      std::optional<double> depth_scale, std::optional<double> max_depth,
                      const py::object& intrinsics) {
            const std::string p = fspath(path, "path");
            esam::RecordingOptions opt;
            opt.scene = optional_str(scene, "scene").value_or("");
            opt.masks = optional_path(masks, "masks");
            opt.format = optional_str(format, "format").value_or("");
            opt.every = non_negative(every, "every", true);
            opt.max_frames = non_negative(max_frames, "max_frames", false);
            opt.depth_scale = depth_scale;
            opt.max_depth = max_depth;
            if (!intrinsics.is_none()) opt.intrinsics = to_intrinsics(intrinsics, "intrinsics");
            auto r = std::make_unique<PyRecording>();
            {
              py::gil_scoped_release release;
              r->rec = std::make_unique<esam::Recording>(p, opt);
            }
            return r;
          }),
          py::arg("path"), py::arg("scene") = py::none(), py::arg("masks") = py::none(), py::arg("format") = py::none(),
          py::arg("every") = 1, py::arg("max_frames") = 0, py::arg("depth_scale") = py::none(),
          py::arg("max_depth") = py::none(), py::arg("intrinsics") = py::none(),
          R"doc(Recording(path, scene=None, masks=None, format=None, every=1, max_frames=0, depth_scale=None, max_depth=None, intrinsics=None)

Opens the recording at `path` (or scene `scene` of the split at `path`).

Args:
    path: the recording's folder (str or os.PathLike), or a split's folder with scene=.
    scene: a scene of the split at path (see Recording.scenes).
    masks: a folder of per-frame 2D masks (label PNGs or folders of binary PNGs); frames then carry
        them (RecordedFrame.masks) and Session.push_recording uses them.
    format: 'esam', 'redwood', 'tum' or 'processed'; None = detect.
    every: keep every n-th frame (>= 1).
    max_frames: keep at most this many frames (0 = all).
    depth_scale: metres per depth unit; None = the layout's default (1e-3; tum 2e-4).
    max_depth: drop pixels deeper than this many metres.
    intrinsics: override the recording's intrinsics: a 3x3 matrix or (fx, fy, cx, cy).

Raises:
    esam_vk.Error: no such folder, an unknown layout, missing intrinsics, malformed pose or list
        files, a scene the split does not have, a mask folder that is not one (the message names it).
    TypeError / ValueError: arguments of the wrong type or range.)doc")
      .def_static(
          "scenes",
          [](const py::object& root) {
            const std::string p = fspath(root, "root");
            py::gil_scoped_release release;
            return esam::Recording::scenes(p);
          },
          py::arg("root"), R"doc(Recording.scenes(root) -> list[str]

The scenes of the split at `root`, sorted: ESAM's processed split (points/<scene>/...) or a folder
whose subfolders are recordings.

Raises:
    esam_vk.Error: root is missing, is itself one recording, or holds no scene.)doc")
      .def("__len__", [](const PyRecording& r) { return r.rec->size(); })
      .def(
          "__getitem__", [](const PyRecording& r, py::ssize_t i) { return load_frame(r, i); }, py::arg("i"),
          "__getitem__(i) -> RecordedFrame\n\nrec[i]: frame i (negative from the end); IndexError out of range.")
      .def(
          "frame", [](const PyRecording& r, py::ssize_t i) { return load_frame(r, i); }, py::arg("i"),
          R"doc(frame(i) -> RecordedFrame

Reads frame i (negative from the end): images, camera, pose, and masks when a mask folder was given.

Raises:
    IndexError: i out of range.
    esam_vk.Error: unreadable or inconsistent images (naming the file), or a processed recording
        (it has no images: use Session.push_recording).)doc")
      .def(
          "__iter__",
          [](const py::object& self) {
            return RecordingIterator{self, 0};
          },
          "Iterates over the frames in order (each read when reached).")
      .def(
          "frame_name",
          [](const PyRecording& r, py::ssize_t i) {
            return r.rec->frame_name(sequence_index(i, r.rec->size(), "Recording"));
          },
          py::arg("i"), "frame_name(i) -> str\n\nThe name of frame i, without reading the frame.")
      .def_property_readonly(
          "format", [](const PyRecording& r) { return r.rec->format(); },
          "The layout read: esam, redwood, tum or processed.")
      .def_property_readonly(
          "scene", [](const PyRecording& r) { return r.rec->scene(); },
          "The scene name (the folder's name for one recording).")
      .def_property_readonly(
          "path", [](const PyRecording& r) { return r.rec->path(); }, "The recording's folder.")
      .def_property_readonly(
          "has_images", [](const PyRecording& r) { return r.rec->has_images(); },
          "False for the processed layout (frames cannot be read as images).")
      .def_property_readonly(
          "intrinsics", [](const PyRecording& r) { return intrinsics_matrix(r.rec->intrinsics()); },
          "3x3 float64 intrinsics matrix of the depth images (RGB-D layouts).")
      .def_property_readonly(
          "warnings", [](const PyRecording& r) { return r.rec->warnings(); },
          "list[str]: what opening noticed, e.g. that default intrinsics were used.")
      .def("__repr__", [](const PyRecording& r) {
        return "Recording('" + r.rec->path() + "', format='" + r.rec->format() + "', " + std::to_string(r.rec->size()) +
               " frames)";
      });
}

}  // namespace esam_py
