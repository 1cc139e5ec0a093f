// Params (BishPaParams), Dataset (PartDataset), build_dataset(), load_query(), categorize() and
// segment(): BiSH-PA recognition, used as bindings/cli/recognition_commands.cpp uses it.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/query_input.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace py::literals;

namespace partgrasp::python {

namespace {

// The category called `name`; InvalidInput listing the dataset's categories otherwise.
int category_index(const PartDataset& ds, const std::string& name) {
  const int c = ds.find_category(name);
  if (c >= 0) return c;
  std::string known;
  for (const auto& k : ds.categories) known += (known.empty() ? "" : ", ") + k.name;
  throw InvalidInput("category '" + name + "': the dataset has " + known);
}

std::vector<std::string> category_names(const PartDataset& ds) {
  std::vector<std::string> names;
  for (const auto& c : ds.categories) names.push_back(c.name);
  return names;
}

// Like `partgrasp dataset build --from SOURCE`: "builtin" (variants 1..4 of each built-in shape,
// so that builtin:NAME, close to variant 0, is unseen), a PSB copy, or a labelled-PCD folder.
PartDataset build_dataset(const std::string& source, const std::optional<BishPaParams>& given,
                          const std::vector<std::string>& categories,
                          const std::vector<int>& models, const std::string& backend) {
  const BishPaParams params = given ? *given : bish_pa_params("P1");
  py::gil_scoped_release release;
  validate(params);
  // One projector for every cloud; a bad name or an unavailable backend fails before loading.
  const auto projector = make_projector(backend);
  std::vector<LabelledCloud> clouds = load_training_clouds(source, categories, models, params);
  return build_part_dataset(std::move(clouds), params, *projector);
}

CategorizeOptions categorize_options(bool symmetric, bool all_images, bool prune,
                                     const std::string& device) {
  CategorizeOptions o;
  o.device = search_device_from_string(device);
  o.distance = symmetric ? SetDistance::symmetric : SetDistance::oneway;
  o.all_images = all_images;
  o.prune = prune;
  return o;
}

SegmentOptions segment_options(const std::string& refine, const std::string& weights,
                               const std::string& transfer, double graph_lambda, int graph_k,
                               bool prune, const std::string& device) {
  SegmentOptions o;
  o.device = search_device_from_string(device);
  o.refine = refinement_from_string(refine);
  o.weights = weight_mode_from_string(weights);
  if (transfer == "clean")
    o.transfer.compat = false;
  else if (transfer == "compat")
    o.transfer.compat = true;
  else
    raise_value_error("transfer '" + transfer + "': expected clean or compat");
  if (!(graph_lambda >= 0)) raise_value_error("graph_lambda: expected >= 0");
  if (graph_k < 1) raise_value_error("graph_k: expected >= 1");
  o.graphcut.lambda = graph_lambda;
  o.graphcut.neighbours = graph_k;
  o.prune = prune;
  return o;
}

py::dict scores_dict(const PartDataset& ds, const Categorization& cat) {
  py::dict scores;
  for (std::size_t i = 0; i < ds.categories.size(); ++i)
    scores[py::str(ds.categories[i].name)] = cat.scores[i];
  return scores;
}

py::tuple categorize_cloud(const PartDataset& ds, const SurfelCloud& cloud, bool symmetric,
                           bool all_images, const std::string& backend, bool prune,
                           const std::string& device) {
  const CategorizeOptions options = categorize_options(symmetric, all_images, prune, device);
  Categorization cat;
  {
    py::gil_scoped_release release;
    const TestViews views = make_test_views(cloud, ds.params, backend);
    cat = categorize(ds, views, options);
  }
  return py::make_tuple(ds.categories[cat.category].name, scores_dict(ds, cat));
}

py::dict segment_cloud(const PartDataset& ds, const SurfelCloud& cloud,
                       const std::optional<std::string>& category, const std::string& refine,
                       const std::string& weights, const std::string& transfer, double graph_lambda,
                       int graph_k, bool symmetric, bool all_images, const std::string& backend,
                       bool prune, const std::string& device) {
  const SegmentOptions seg_options =
      segment_options(refine, weights, transfer, graph_lambda, graph_k, prune, device);
  const CategorizeOptions cat_options = categorize_options(symmetric, all_images, prune, device);
  int c = category ? category_index(ds, *category) : -1;
  std::optional<Categorization> cat;
  Segmentation seg;
  {
    py::gil_scoped_release release;
    const TestViews views = make_test_views(cloud, ds.params, backend);
    if (c < 0) {
      cat = categorize(ds, views, cat_options);
      c = cat->category;
    }
    seg = segment(ds, c, cloud, views, seg_options);
  }
  const DatasetCategory& dc = ds.categories[c];
  py::array_t<std::int32_t> labels(py::ssize_t(seg.labels.size()));
  py::array_t<std::int32_t> provisional(py::ssize_t(seg.provisional.size()));
  std::copy(seg.labels.begin(), seg.labels.end(), labels.mutable_data());
  std::copy(seg.provisional.begin(), seg.provisional.end(), provisional.mutable_data());
  py::list point_labels;
  for (int l : seg.labels) point_labels.append(dc.labels[l]);
  py::dict out("category"_a = dc.name, "labels"_a = labels, "label_names"_a = dc.labels,
               "point_labels"_a = point_labels, "provisional"_a = provisional,
               "voted_points"_a = seg.voted_points, "matched_images"_a = seg.matched_images);
  if (cat) out["scores"] = scores_dict(ds, *cat);
  return out;
}

std::string params_repr(const BishPaParams& p) {
  return "<partgrasp.Params " + p.name + ": image_size=" + std::to_string(p.image_size) +
         ", slabs=" + std::to_string(p.dataset_slabs) + "/" + std::to_string(p.test_slabs) +
         ", views=" + p.views + ", centre=" + std::string(to_string(p.centre)) + ">";
}

std::string dataset_repr(const PartDataset& ds) {
  std::string r = "<partgrasp.Dataset " + ds.params.name + ": " +
                  std::to_string(ds.categories.size()) + " categories [";
  for (std::size_t i = 0; i < ds.categories.size(); ++i)
    r += (i ? ", " : "") + ds.categories[i].name;
  return r + "], " + std::to_string(ds.clouds.size()) + " clouds, " +
         std::to_string(ds.images.size()) + " images>";
}

}  // namespace

void bind_recognition(py::module_& m) {
  py::class_<BishPaParams>(m, "Params",
                           "The BiSH-PA parameters a dataset is rendered and cut with (paper "
                           "Table II, spec §7). Fields are read/write; check with validate().")
      .def(py::init([](const std::string& name) { return bish_pa_params(name); }), "name"_a = "P1")
      .def_readwrite("name", &BishPaParams::name)
      .def_readwrite("image_size", &BishPaParams::image_size, "w_g: views are image_size² px")
      .def_readwrite("dataset_slabs", &BishPaParams::dataset_slabs, "K_S")
      .def_readwrite("test_slabs", &BishPaParams::test_slabs, "K_T")
      .def_readwrite("views", &BishPaParams::views, "'grid', 'grid:SY,SZ' or 'sphere:K'")
      .def_property(
          "centre", [](const BishPaParams& p) { return std::string(to_string(p.centre)); },
          [](BishPaParams& p, const std::string& s) { p.centre = centre_mode_from_string(s); },
          "'paper' (centroid) or 'ref' (bounding-box centre), quirk Q1")
      .def_readwrite("surfel_radius", &BishPaParams::surfel_radius,
                     "mesh vertex surfel radius, model units; 0 = automatic")
      .def_readwrite("drop_border", &BishPaParams::drop_border, "Q5")
      .def_property(
          "slab_method",
          [](const BishPaParams& p) { return std::string(to_string(p.slab_method)); },
          [](BishPaParams& p, const std::string& s) { p.slab_method = slab_method_from_string(s); },
          "'persistence', 'persistence-clean' or 'topology' (Q7)")
      .def_readwrite("dp_compat", &BishPaParams::dp_compat, "Q9")
      .def_readwrite("prototypes", &BishPaParams::prototypes, "K_proto per category")
      .def_readwrite("prototypes_compat", &BishPaParams::prototypes_compat, "Q12")
      .def_readwrite("seed", &BishPaParams::seed)
      .def(
          "validate", [](const BishPaParams& p) { validate(p); },
          "Raises InvalidInput naming the first field out of range.")
      .def("copy", [](const BishPaParams& p) { return p; })
      .def("__repr__", &params_repr);

  m.def(
      "params", [](const std::string& name) { return bish_pa_params(name); }, "name"_a = "P1",
      "The named parameter set 'P1'..'P5' (Table II); InvalidInput for other names.");
  m.def("param_names", &bish_pa_param_names);

  py::class_<PartDataset>(m, "Dataset",
                          "A BiSH-PA part dataset: labelled views of training clouds, by "
                          "category. Make one with build_dataset() or Dataset.load().")
      .def_static(
          "load",
          [](const fs::path& path) {
            py::gil_scoped_release release;
            return load_part_dataset(path);
          },
          "path"_a, "Loads a dataset file; ParseError naming the file if it is not one.")
      .def(
          "save",
          [](const PartDataset& ds, const fs::path& path) {
            py::gil_scoped_release release;
            save_part_dataset(ds, path);
          },
          "path"_a, "Writes the dataset file (atomically).")
      .def_property_readonly("categories", &category_names, "Category names, sorted.")
      .def(
          "labels",
          [](const PartDataset& ds, const std::string& category) {
            return ds.categories[category_index(ds, category)].labels;
          },
          "category"_a, "The part names of a category, by label index.")
      .def(
          "clouds",
          [](const PartDataset& ds, const std::string& category) {
            std::vector<std::string> names;
            for (int i : ds.categories[category_index(ds, category)].clouds)
              names.push_back(ds.clouds[i].name);
            return names;
          },
          "category"_a, "The names of a category's training clouds.")
      .def(
          "prototypes",
          [](const PartDataset& ds, const std::string& category) {
            std::vector<std::string> names;
            for (int i : ds.categories[category_index(ds, category)].prototypes)
              names.push_back(ds.clouds[i].name);
            return names;
          },
          "category"_a, "The names of a category's prototype clouds (spec §4).")
      .def_property_readonly("num_images", [](const PartDataset& ds) { return ds.images.size(); })
      .def_property_readonly("num_clouds", [](const PartDataset& ds) { return ds.clouds.size(); })
      .def_property_readonly(
          "params", [](const PartDataset& ds) { return ds.params; },
          "A copy of the parameters the dataset was built with.")
      .def("__repr__", &dataset_repr);

  m.def("build_dataset", &build_dataset, "source"_a, "params"_a = py::none(),
        "categories"_a = std::vector<std::string>{}, "models"_a = std::vector<int>{},
        "backend"_a = "cpu",
        "Renders, cuts and prototypes labelled clouds into a Dataset. source: 'builtin' "
        "(variants 1..4 of box, mug, sphere, torus), 'synth', 'synth:N' or 'synth:N:S' (N "
        "generated members of each family, seeds S..S+N-1), a PSB folder (has categories.tsv and "
        "folds.tsv; `models` picks model ids) or a folder DIR/<category>/<name>.pcd with RGB "
        "part labels. params: a Params (default P1). categories: only these (default all). "
        "backend: the projection backend ('cpu', 'embree', 'egl' or 'cuda').");

  m.def(
      "load_query",
      [](const fs::path& path, const PartDataset& ds) {
        const std::string name = path.string();
        py::gil_scoped_release release;
        return load_query(name, ds.params).cloud;
      },
      "path"_a, "dataset"_a,
      "Loads a query the way the dataset's clouds were made (its surfel radius rule; clouds "
      "without radii get discs sized by the point spacing); any labels are dropped. Also "
      "accepts 'synth:CATEGORY:SEED', a generated object.");
  m.def(
      "load_query",
      [](const fs::path& path, const BishPaParams& params) {
        const std::string name = path.string();
        py::gil_scoped_release release;
        return load_query(name, params).cloud;
      },
      "path"_a, "params"_a);

  m.def("synth_categories", &synth_categories, "The generated object families, sorted.");
  m.def("synth_parts", &synth_parts, "category"_a,
        "The part names of a family, in label order. Raises InvalidInput for an unknown one.");
  m.def(
      "synth_object",
      [](const std::string& category, std::uint64_t seed) {
        py::gil_scoped_release release;
        return synth_cloud(category, seed).cloud;
      },
      "category"_a, "seed"_a,
      "Member `seed` of a generated family as a labelled Cloud (vertex surfels, metres, z up, "
      "on z = 0; label_names = synth_parts(category)), as `dataset build --from synth` makes "
      "them.");

  m.def("categorize", &categorize_cloud, "dataset"_a, "cloud"_a, "symmetric"_a = false,
        "all_images"_a = false, "backend"_a = "cpu", "prune"_a = true, "device"_a = "cpu",
        "Categorises the cloud (spec §4): returns (category name, {category: score}), the "
        "lowest score winning. symmetric: BiSH_s of eq. (3) instead of the one-way sum; "
        "all_images: compare with every image, not only the prototypes. device: 'cpu' or "
        "'cuda' (the same scores; raises Unavailable, with the reason, where no GPU is usable: "
        "see cuda_device()).");
  m.def("segment", &segment_cloud, "dataset"_a, "cloud"_a, "category"_a = py::none(),
        "refine"_a = "graphcut", "weights"_a = "ref-clean", "transfer"_a = "clean",
        "graph_lambda"_a = 4.0, "graph_k"_a = 10, "symmetric"_a = false, "all_images"_a = false,
        "backend"_a = "cpu", "prune"_a = true, "device"_a = "cpu",
        "Segments the cloud into the category's parts (spec §5-6); category None = categorise "
        "first. Returns a dict: 'category', 'labels' (N,) int32 label index per point, "
        "'label_names', 'point_labels' (a name per point), 'provisional' (N,) int32 labels "
        "before refinement, 'voted_points', 'matched_images', and 'scores' when categorised. "
        "refine: 'graphcut', 'icm' or 'none'. device: 'cpu' or 'cuda' (the searches and the "
        "label transfers; the same labels), as for categorize. "
        "Raises NoSolution when no point gets a vote.");
  m.def(
      "cuda_device",
      [] {
        const CudaDeviceInfo i = cuda_device_info();
        return py::dict("built"_a = i.built, "available"_a = i.available, "reason"_a = i.reason,
                        "name"_a = i.name,
                        "compute_capability"_a = py::make_tuple(i.compute_major, i.compute_minor),
                        "memory_bytes"_a = i.memory_bytes);
      },
      "The GPU the 'cuda' search device would use: a dict with 'available' and, when it is "
      "not, 'reason'; 'built' says whether this module was built with the CUDA search.");
}

}  // namespace partgrasp::python
