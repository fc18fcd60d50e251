// The esam_vk Python module: ESAM-VK's public C++ API (include/esam/esam_vk.h) for Python and numpy.
// This file: the module, its exception, devices, and the argument helpers shared with session.cpp and
// recording.cpp.
#include <cmath>
#include <sstream>

#include "common.h"

namespace esam_py {

std::string type_name(py::handle h) {
  PyTypeObject* t = Py_TYPE(h.ptr());
  return t->tp_name ? t->tp_name : "object";
}

std::string shape_str(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

std::string describe(const py::array& a) { return py::str(a.dtype()).cast<std::string>() + " " + shape_str(a); }

std::string fspath(py::handle h, const char* arg) {
  PyObject* p = PyOS_FSPath(h.ptr());
  if (!p) {
    PyErr_Clear();
    throw py::type_error(std::string(arg) + " must be a str or os.PathLike, got " + type_name(h));
  }
  py::object path = py::reinterpret_steal<py::object>(p);
  if (PyBytes_Check(p)) return path.cast<py::bytes>().cast<std::string>();
  return path.cast<std::string>();
}

std::string optional_path(py::handle h, const char* arg) { return h.is_none() ? std::string() : fspath(h, arg); }

namespace {

// A small float64 array from an array-like (copies: these are a few numbers). TypeError naming `arg`
// when the object is not numeric.
py::array_t<double, py::array::c_style> small_matrix(py::handle h, const char* arg, const char* expected) {
  if (h.is_none()) throw py::type_error(std::string(arg) + " must be " + expected + ", got None");
  py::object a;
  try {
    a = py::module_::import("numpy").attr("asarray")(h, py::arg("dtype") = "float64");
  } catch (py::error_already_set&) {
    throw py::type_error(std::string(arg) + " must be " + expected + " of numbers, got " + type_name(h));
  }
  return py::array_t<double, py::array::c_style>::ensure(a);
}

}  // namespace

esam::Intrinsics to_intrinsics(py::handle h, const char* arg) {
  const char* expected = "a 3x3 matrix or a sequence (fx, fy, cx, cy)";
  auto K = small_matrix(h, arg, expected);
  esam::Intrinsics out;
  if (K.ndim() == 2 && K.shape(0) == 3 && K.shape(1) == 3) {
    out = {K.at(0, 0), K.at(1, 1), K.at(0, 2), K.at(1, 2)};
  } else if (K.ndim() == 1 && K.shape(0) == 4) {
    out = {K.at(0), K.at(1), K.at(2), K.at(3)};
  } else {
    throw py::value_error(std::string(arg) + " must be " + expected + ", got shape " + shape_str(K));
  }
  return out;
}

esam::Pose to_pose(py::handle h, const char* arg) {
  auto P = small_matrix(h, arg, "a 4x4 camera-to-world matrix");
  if (P.ndim() != 2 || P.shape(0) != 4 || P.shape(1) != 4)
    throw py::value_error(std::string(arg) + " must be a 4x4 camera-to-world matrix, got shape " + shape_str(P));
  esam::Pose pose;
  for (int i = 0; i < 16; ++i) pose[i] = P.data()[i];
  return pose;
}

py::array_t<double> intrinsics_matrix(const esam::Intrinsics& K) {
  py::array_t<double> a({3, 3});
  double* d = a.mutable_data();
  const double v[9] = {K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1};
  std::copy(v, v + 9, d);
  return a;
}

py::array_t<double> pose_matrix(const esam::Pose& pose) {
  py::array_t<double> a({4, 4});
  std::copy(pose.begin(), pose.end(), a.mutable_data());
  return a;
}

size_t sequence_index(py::ssize_t i, size_t n, const char* what) {
  const py::ssize_t size = static_cast<py::ssize_t>(n);
  const py::ssize_t j = i < 0 ? i + size : i;
  if (j < 0 || j >= size)
    throw py::index_error(std::string(what) + " index " + std::to_string(i) + " out of range (" + std::to_string(n) +
                          (n == 1 ? " frame)" : " frames)"));
  return static_cast<size_t>(j);
}

namespace {

std::string device_repr(const esam::DeviceInfo& d) {
  std::ostringstream s;
  s << "DeviceInfo(index=" << d.index << ", name='" << d.name << "', type='" << d.type << "', driver='" << d.driver
    << "', subgroup_size=" << d.subgroup_size << ", memory=" << std::fixed;
  s.precision(1);
  s << static_cast<double>(d.memory_bytes) / (1024.0 * 1024.0 * 1024.0) << " GiB" << (d.selected ? ", selected" : "")
    << ")";
  return s.str();
}

void bind_devices(py::module_& m) {
  py::class_<esam::DeviceInfo>(m, "DeviceInfo",
                               "A Vulkan device ESAM-VK can run on (see list_devices()). All attributes are read-only.")
      .def_readonly("index", &esam::DeviceInfo::index,
                    "Position in the Vulkan loader's list (what Device(device=...) takes).")
      .def_readonly("name", &esam::DeviceInfo::name,
                    "Device name, e.g. 'NVIDIA H100' or 'llvmpipe (LLVM 15.0.6, 256 bits)'.")
      .def_readonly("type", &esam::DeviceInfo::type, "'discrete', 'integrated', 'virtual', 'cpu' or 'other'.")
      .def_readonly("driver", &esam::DeviceInfo::driver, "Driver name and version.")
      .def_readonly("subgroup_size", &esam::DeviceInfo::subgroup_size, "Subgroup (warp / wave) size.")
      .def_readonly("memory_bytes", &esam::DeviceInfo::memory_bytes, "Size of the device-local memory heap in bytes.")
      .def_readonly("selected", &esam::DeviceInfo::selected,
                    "True for the device Device() opens when none is asked for.")
      .def("__repr__", &device_repr);

  m.def(
      "list_devices",
      [] {
        py::gil_scoped_release release;
        return esam::list_devices();
      },
      R"doc(list_devices() -> list[DeviceInfo]

Every Vulkan device on this machine, in the loader's order; the one Device() opens by default has
selected=True. Thread-safe.

Raises:
    esam_vk.Error: there is no Vulkan loader or no device.)doc");

  py::class_<PyDevice, std::shared_ptr<PyDevice>>(m, "Device", R"doc(An opened Vulkan device.

Sessions given the same Device share its Vulkan instance, device and queue. A Device and the sessions
on it are used by one thread at a time: calls from several Python threads are serialised by a lock
that the Device and its sessions share. Separate Devices (even of the same GPU) run in parallel.)doc")
      .def(
          py::init([](const py::object& device, bool validation) {
            esam::DeviceOptions opt;
            if (py::isinstance<py::bool_>(device))
              throw py::type_error("device must be a str (name substring) or an int (index), got bool");
            if (py::isinstance<py::int_>(device))
              opt.device = std::to_string(device.cast<long long>());
            else if (py::isinstance<py::str>(device))
              opt.device = device.cast<std::string>();
            else if (!device.is_none())
              throw py::type_error("device must be a str (name substring) or an int (index), got " + type_name(device));
            opt.validation = validation;
            py::gil_scoped_release release;
            return std::make_shared<PyDevice>(PyDevice{esam::Device(opt)});
          }),
          py::arg("device") = "", py::arg("validation") = false,
          R"doc(Device(device: str | int = "", validation: bool = False)

Opens a device.

Args:
    device: a device index (see list_devices()) or a case-insensitive substring of its name;
        "" = the ESAM_DEVICE environment variable, else the best device (discrete GPU first).
    validation: turn the Khronos validation layer on; any validation error then raises esam_vk.Error.

Raises:
    esam_vk.Error: no device matches the request, or the device lacks a feature ESAM-VK needs.)doc")
      .def_property_readonly(
          "info", [](const PyDevice& d) { return d.device.info(); }, "The DeviceInfo of the opened device.")
      .def("__repr__", [](const PyDevice& d) { return "Device('" + d.device.info().name + "')"; });
}

}  // namespace
}  // namespace esam_py

PYBIND11_MODULE(esam_vk, m) {
  using namespace esam_py;
  // The docstrings carry the Python signatures (str | os.PathLike, array shapes), not pybind11's "object".
  py::options options;
  options.disable_function_signatures();
  m.doc() = R"doc(ESAM-VK: online 3D instance segmentation of posed RGB-D streams on Vulkan.

Frames go into a Session one at a time (numpy arrays, or frames of a Recording on disk); each is
segmented into 3D instances (the learned ESAM network with weights, else the training-free geometric
baseline) and merged into the scene's instances on a 2 cm voxel map.

    import esam_vk
    rec = esam_vk.Recording("my_recording")
    s = esam_vk.Session(weights="models/esam-small.safetensors")
    for f in rec:
        s.push(f.rgb, f.depth, f.K, f.pose, depth_scale=f.depth_scale)
    inst = s.instances()          # dict of numpy arrays
    s.write("out")                # what `esam run --out out` writes

Every library failure raises esam_vk.Error (a RuntimeError); misuse of the Python API (wrong dtype,
shape or type) raises TypeError / ValueError naming the argument.)doc";

  m.attr("__version__") = esam::library_version();
  // esam::Error → esam_vk.Error (a RuntimeError) with the library's message.
  py::register_exception<esam::Error>(m, "Error", PyExc_RuntimeError);
  m.attr("Error").attr("__doc__") =
      "Every failure of the ESAM-VK library: Vulkan errors, bad frames, missing files, corrupt weights, missing "
      "features. The message names the failing call or file.";

  bind_devices(m);
  bind_recording(m);
  bind_session(m);
}
