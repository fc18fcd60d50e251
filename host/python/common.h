#pragma once
// Shared pieces of the esam_vk Python module (module.cpp, session.cpp, recording.cpp): argument
// conversion with clear errors, zero-copy array helpers, and the wrappers that pair a library object
// with the lock that serialises its use while the GIL is released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "esam/esam_vk.h"

namespace esam_py {

namespace py = pybind11;

// esam::Device is not thread-safe: the device and every session on it are used by one thread at a time.
// The Python Device carries a lock that its sessions share; a session that opened its own device has
// its own lock. Every call that releases the GIL takes the lock first.
struct PyDevice {
  esam::Device device;
  std::shared_ptr<std::mutex> lock = std::make_shared<std::mutex>();
};

struct PyRecording {
  std::unique_ptr<esam::Recording> rec;
  mutable std::mutex lock;
};

struct PyRecordedFrame {
  esam::RecordedFrame frame;
};

// Runs f() with the GIL released and `m` held. f must not touch Python objects.
template <class F>
auto without_gil(std::mutex& m, F&& f) {
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> guard(m);
  return f();
}

// The Python type name of an object ("list", "numpy.ndarray", "NoneType").
std::string type_name(py::handle h);
// "float32 (480, 640)": an array's dtype and shape for error messages.
std::string describe(const py::array& a);
std::string shape_str(const py::array& a);

// str / bytes / os.PathLike → path string; TypeError naming `arg` otherwise.
std::string fspath(py::handle h, const char* arg);
// The same, with None → "".
std::string optional_path(py::handle h, const char* arg);

// Intrinsics from a 3×3 matrix (fx = K[0,0], fy = K[1,1], cx = K[0,2], cy = K[1,2]) or a 4-sequence
// (fx, fy, cx, cy). TypeError / ValueError naming `arg`.
esam::Intrinsics to_intrinsics(py::handle h, const char* arg);
// A 4×4 camera-to-world pose (row-major). TypeError / ValueError naming `arg`.
esam::Pose to_pose(py::handle h, const char* arg);
py::array_t<double> intrinsics_matrix(const esam::Intrinsics& K);
py::array_t<double> pose_matrix(const esam::Pose& pose);

// A numpy array that owns `v` (moved into a capsule): no copy of the elements.
template <class T>
py::array_t<T> adopt(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule base(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), base);
}

// Python-style index (negative from the end) into a sequence of n; IndexError when out of range.
size_t sequence_index(py::ssize_t i, size_t n, const char* what);

void bind_session(py::module_& m);
void bind_recording(py::module_& m);

}  // namespace esam_py
