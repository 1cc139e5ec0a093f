// Cloud (SurfelCloud), load() and project(): the engine side of the module.
//
// Arrays: a Cloud's `positions`, `normals`, `radii` and `labels` are writable numpy views of the
// C++ planes (no copy), kept alive by the Cloud; the planes never change size after
// construction, so the views stay valid. project() moves its ImageBatch into a capsule that owns
// the returned arrays, so they are not copied either.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/image_batch.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/normals.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace partgrasp::python {

namespace {

// A numpy array of `shape` over `data`, owned by `base` (no copy).
template <typename T>
py::array view_of(T* data, std::vector<py::ssize_t> shape, py::handle base) {
  return py::array_t<T>(std::move(shape), data, base);
}

// The dtype kinds numpy reports: 'f' floating, 'i' signed, 'u' unsigned integer, 'b' bool.
bool is_floating_or_integer(const py::array& a) {
  const char kind = a.dtype().kind();
  return kind == 'f' || kind == 'i' || kind == 'u';
}

// `arg` as a C-contiguous float32 array of shape (N, 3); raises ValueError naming `name`.
py::array_t<float, py::array::c_style | py::array::forcecast> as_points(const py::handle& arg,
                                                                        const char* name) {
  const py::array a = py::array::ensure(arg);
  if (!a) raise_value_error(std::string(name) + ": expected a numpy array of shape (N, 3)");
  if (!is_floating_or_integer(a))
    raise_value_error(std::string(name) + ": dtype " + std::string(py::str(a.dtype())) +
                      ", expected a real number type (float32 preferred)");
  if (a.ndim() != 2 || a.shape(1) != 3) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d)
      shape += (d ? ", " : "") + std::to_string(a.shape(d));
    shape += a.ndim() == 1 ? ",)" : ")";
    raise_value_error(std::string(name) + ": shape " + shape + ", expected (N, 3)");
  }
  return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
}

// `arg` as a 1-D array of `n` elements of T; raises ValueError naming `name`.
template <typename T>
py::array_t<T, py::array::c_style | py::array::forcecast> as_vector(const py::handle& arg,
                                                                    const char* name, std::size_t n,
                                                                    bool integers_only) {
  const py::array a = py::array::ensure(arg);
  if (!a) raise_value_error(std::string(name) + ": expected a numpy array of shape (N,)");
  const char kind = a.dtype().kind();
  if (integers_only ? !(kind == 'i' || kind == 'u') : !is_floating_or_integer(a))
    raise_value_error(std::string(name) + ": dtype " + std::string(py::str(a.dtype())) +
                      (integers_only ? ", expected an integer type (int32 preferred)"
                                     : ", expected a real number type (float32 preferred)"));
  if (a.ndim() != 1 || std::size_t(a.shape(0)) != n)
    raise_value_error(
        std::string(name) + ": shape (" +
        (a.ndim() == 1 ? std::to_string(a.shape(0)) + ",)" : std::to_string(a.ndim()) + "-D)") +
        ", expected (" + std::to_string(n) + ",) to match positions");
  return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
}

SurfelCloud make_cloud(const py::handle& positions, const py::handle& normals,
                       const py::handle& radii, const py::handle& labels,
                       const std::optional<std::vector<std::string>>& label_names) {
  const auto p = as_points(positions, "positions");
  const std::size_t n = std::size_t(p.shape(0));
  SurfelCloud cloud;
  cloud.positions.assign(p.data(), p.data() + 3 * n);
  cloud.radii.assign(n, 0.f);
  if (!normals.is_none()) {
    const auto nn = as_points(normals, "normals");
    if (std::size_t(nn.shape(0)) != n)
      raise_value_error("normals: " + std::to_string(nn.shape(0)) + " rows, expected " +
                        std::to_string(n) + " to match positions");
    cloud.normals.assign(nn.data(), nn.data() + 3 * n);
  }
  if (!labels.is_none()) {
    const auto l = as_vector<std::int32_t>(labels, "labels", n, true);
    cloud.labels.assign(l.data(), l.data() + n);
  }
  if (label_names) {
    if (labels.is_none()) raise_value_error("label_names given without labels");
    for (const std::string& name : *label_names) {
      if (cloud.label_set.find(name) >= 0)
        raise_value_error("label_names: '" + name + "' appears twice");
      cloud.label_set.add(name);
    }
  }
  if (normals.is_none()) {
    // Plane fits over the 10 nearest points, oriented away from the centroid (normals.hpp).
    cloud.normals.assign(3 * n, 0.f);
    if (n > 0) estimate_normals(cloud);
  }
  if (!radii.is_none()) {
    const auto r = as_vector<float>(radii, "radii", n, false);
    cloud.radii.assign(r.data(), r.data() + n);
  } else if (n > 0) {
    // The query rule (query_input.cpp): discs sized by the point spacing from a negligible base.
    reference_radii(cloud, 1e-4f * std::max(bounds(cloud).half_diagonal(), 1e-6f));
  }
  validate(cloud, "cloud");
  return cloud;
}

LabelColorMode label_color_mode(const std::string& name) {
  if (name == "none") return LabelColorMode::none;
  if (name == "clean") return LabelColorMode::clean;
  if (name == "compat") return LabelColorMode::compat;
  raise_value_error("label_colors '" + name + "': expected none, clean or compat");
}

// The camera poses and intrinsics as arrays, for mapping pixels back to rays.
py::dict camera_arrays(const std::vector<Camera>& cameras) {
  py::array_t<float> poses({py::ssize_t(cameras.size()), py::ssize_t(4), py::ssize_t(4)});
  auto w = poses.mutable_unchecked<3>();
  for (std::size_t v = 0; v < cameras.size(); ++v)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) w(v, r, c) = cameras[v].X_WC.matrix()(r, c);
  py::array_t<float> k({py::ssize_t(3), py::ssize_t(3)});
  auto kw = k.mutable_unchecked<2>();
  const Intrinsics K = cameras.empty() ? Intrinsics{} : cameras.front().K;
  const float values[3][3] = {{K.fx, 0.f, K.cx}, {0.f, K.fy, K.cy}, {0.f, 0.f, 1.f}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) kw(r, c) = values[r][c];
  return py::dict("X_WC"_a = poses, "K"_a = k);
}

py::dict project_cloud(const SurfelCloud& cloud, const std::string& views, int size,
                       const std::string& backend, const std::string& centre,
                       bool back_face_culling) {
  if (size < 1) raise_value_error("size " + std::to_string(size) + ": expected >= 1 pixels");
  auto batch = std::make_unique<ImageBatch>();
  std::vector<Camera> cameras;
  {
    py::gil_scoped_release release;
    const CentreMode mode = centre_mode_from_string(centre);
    const Intrinsics K = Intrinsics::square(size);
    cameras = make_views(views, K, frame_cloud(cloud, K, mode));
    ProjectOptions options;
    options.back_face_culling = back_face_culling;
    *batch = make_projector(backend)->project(cloud, cameras, options);
  }
  // Ownership passes to the capsule (the C API's way to tie memory to a Python object); every
  // array below is a view of one of its planes and keeps it alive.
  ImageBatch& planes = *batch;
  py::capsule base(batch.release(), [](void* p) { delete static_cast<ImageBatch*>(p); });
  const std::vector<py::ssize_t> shape = {planes.views, planes.height, planes.width};
  py::dict out;
  out["mask"] = view_of(planes.mask.data(), shape, base);
  out["index"] = view_of(planes.index.data(), shape, base);
  out["depth"] = view_of(planes.depth.data(), shape, base);
  if (!planes.label.empty()) out["label"] = view_of(planes.label.data(), shape, base);
  const py::dict cams = camera_arrays(cameras);
  out["X_WC"] = cams["X_WC"];
  out["K"] = cams["K"];
  return out;
}

std::string cloud_repr(const SurfelCloud& c) {
  std::string r = "<partgrasp.Cloud " + std::to_string(c.size()) + " surfels";
  if (c.has_labels()) {
    r += ", labels [";
    for (int i = 0; i < c.label_set.size(); ++i) r += (i ? ", " : "") + c.label_set.entries[i].name;
    r += "]";
  }
  return r + ">";
}

}  // namespace

void bind_cloud(py::module_& m) {
  m.attr("EMPTY_INDEX") = ImageBatch::kEmptyIndex;
  m.attr("NO_LABEL") = ImageBatch::kNoLabel;

  py::class_<SurfelCloud>(m, "Cloud",
                          "A surfel cloud: N oriented discs (centre, unit normal, radius, metres), "
                          "optionally with a part label per surfel.")
      .def(py::init(&make_cloud), "positions"_a, "normals"_a = py::none(), "radii"_a = py::none(),
           "labels"_a = py::none(), "label_names"_a = py::none(),
           "Makes a cloud from numpy arrays (copied in): positions (N, 3) and normals (N, 3) "
           "float32, radii (N,) float32, labels (N,) int32 (-1 = unlabelled) and the names of "
           "the label indices. Other real dtypes are converted. Without normals they are "
           "estimated (10-NN plane fits, oriented away from the centroid); without radii they "
           "come from the point spacing as for a query cloud. Raises ValueError for wrong "
           "shapes or dtypes and InvalidInput for values that fail validation (NaN, radius <= 0, "
           "normals not of unit length, labels beyond label_names).")
      .def("__len__", &SurfelCloud::size)
      .def("__repr__", &cloud_repr)
      .def_property_readonly(
          "positions",
          [](py::object self) {
            auto& c = self.cast<SurfelCloud&>();
            return view_of(c.positions.data(), {py::ssize_t(c.size()), 3}, self);
          },
          "(N, 3) float32 view of the centres, metres (no copy; writes go to the cloud).")
      .def_property_readonly(
          "normals",
          [](py::object self) {
            auto& c = self.cast<SurfelCloud&>();
            return view_of(c.normals.data(), {py::ssize_t(c.size()), 3}, self);
          },
          "(N, 3) float32 view of the unit normals (no copy).")
      .def_property_readonly(
          "radii",
          [](py::object self) {
            auto& c = self.cast<SurfelCloud&>();
            return view_of(c.radii.data(), {py::ssize_t(c.size())}, self);
          },
          "(N,) float32 view of the disc radii, metres (no copy).")
      .def_property_readonly(
          "labels",
          [](py::object self) -> py::object {
            auto& c = self.cast<SurfelCloud&>();
            if (!c.has_labels()) return py::none();
            return view_of(c.labels.data(), {py::ssize_t(c.size())}, self);
          },
          "(N,) int32 view of the part labels (-1 = none, no copy), or None when unlabelled.")
      .def_property_readonly(
          "label_names",
          [](const SurfelCloud& c) {
            std::vector<std::string> names;
            for (const auto& e : c.label_set.entries) names.push_back(e.name);
            return names;
          },
          "Names of the label indices (a copy).")
      .def_property_readonly("has_labels", &SurfelCloud::has_labels)
      .def(
          "validate", [](const SurfelCloud& c) { validate(c, "cloud"); },
          "Raises InvalidInput if the arrays were edited into an invalid cloud.")
      .def(
          "save",
          [](const SurfelCloud& c, const std::filesystem::path& path, bool ascii) {
            CloudWriteOptions o;
            o.encoding = ascii ? CloudEncoding::ascii : CloudEncoding::binary;
            py::gil_scoped_release release;
            write_cloud(c, path, o);
          },
          "path"_a, "ascii"_a = false,
          "Writes .pcd or .ply (optionally .gz) with normals, radii and labels (label names as "
          "comments).");

  m.def(
      "load",
      [](const std::filesystem::path& input, float surfel_radius, const std::string& label_colors) {
        LoadOptions o;
        o.surfel_radius = surfel_radius;
        o.label_colors = label_color_mode(label_colors);
        const std::string name = input.string();
        py::gil_scoped_release release;
        return load_surfels(name, o).cloud;
      },
      "path_or_builtin"_a, "surfel_radius"_a = 0.f, "label_colors"_a = "none",
      "Loads a mesh (.off .obj .ply, one surfel per vertex), a cloud (.pcd .ply) — either "
      "optionally .gz — or a built-in shape ('builtin:mug', 'builtin:box', 'builtin:sphere', "
      "'builtin:torus', with their part labels). surfel_radius: mesh surfels' radius in metres, "
      "0 = automatic. label_colors: 'none', 'clean' or 'compat' (cloud colours as part labels). "
      "Raises ParseError naming the file for a malformed file, InvalidInput for an unknown "
      "extension or built-in name.");

  m.def("project", &project_cloud, "cloud"_a, "views"_a = "grid", "size"_a = 256,
        "backend"_a = "cpu", "centre"_a = "paper", "back_face_culling"_a = false,
        "Projects the cloud into a view set around it (spec §1.3-1.5) and returns a dict of "
        "arrays of shape (V, size, size): 'mask' uint8 (1 = covered), 'index' int32 (the "
        "visible surfel, EMPTY_INDEX = -1 where empty), 'depth' float32 (camera depth, metres, "
        "+inf where empty), 'label' int16 (the visible surfel's label, NO_LABEL = -1; only for a "
        "labelled cloud), plus 'X_WC' (V, 4, 4) world-from-camera poses and 'K' (3, 3) "
        "intrinsics (OpenCV convention). views: 'grid' (40), 'grid:SY,SZ' or 'sphere:K'; "
        "backend: 'cpu', 'embree', 'egl' or 'cuda'; centre: 'paper' (centroid) or 'ref' (box "
        "centre).");
  m.def("projector_names", &projector_names,
        "The backends project() accepts, whether or not each can run here.");
}

}  // namespace partgrasp::python
