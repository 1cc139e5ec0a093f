#include "partgrasp/pipeline/recognition/part_dataset.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <numeric>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/labelled_folder.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/normals.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/psb.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"
#include "partgrasp/pipeline/recognition/prototypes.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {

namespace {

// Names in natural order: all-digit names by value ("2" < "10", PSB model ids), then bytes.
bool natural_less(const std::string& a, const std::string& b) {
  auto digits = [](const std::string& s) {
    return !s.empty() && s.size() < 10 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (digits(a) && digits(b)) {
    const long va = std::stol(a), vb = std::stol(b);
    if (va != vb) return va < vb;
  }
  return a < b;
}

std::vector<std::int32_t> images_of(const PartDataset& ds, std::span<const std::int32_t> clouds) {
  std::vector<std::int32_t> ids;
  for (std::int32_t c : clouds) {
    const DatasetCloud& cloud = ds.clouds[c];
    for (int i = 0; i < cloud.image_count; ++i) ids.push_back(cloud.first_image + i);
  }
  return ids;
}

}  // namespace

int PartDataset::find_category(std::string_view name) const {
  for (std::size_t i = 0; i < categories.size(); ++i)
    if (categories[i].name == name) return int(i);
  return -1;
}

std::vector<std::int32_t> PartDataset::category_image_ids(int category) const {
  return images_of(*this, categories.at(category).clouds);
}
std::vector<std::int32_t> PartDataset::prototype_image_ids(int category) const {
  return images_of(*this, categories.at(category).prototypes);
}
std::vector<const SlabImage*> PartDataset::bank(std::span<const std::int32_t> image_ids) const {
  std::vector<const SlabImage*> out;
  out.reserve(image_ids.size());
  for (std::int32_t id : image_ids) out.push_back(&images.at(id).slabs);
  return out;
}
std::vector<const SlabImage*> PartDataset::bank() const {
  std::vector<const SlabImage*> out;
  out.reserve(images.size());
  for (const DatasetImage& image : images) out.push_back(&image.slabs);
  return out;
}
std::vector<const LabelRunImage*> PartDataset::label_bank() const {
  std::vector<const LabelRunImage*> out;
  out.reserve(images.size());
  for (const DatasetImage& image : images) out.push_back(&image.labels);
  return out;
}
std::vector<const SlabImage*> PartDataset::category_bank(int category) const {
  return bank(category_image_ids(category));
}
std::vector<const SlabImage*> PartDataset::prototype_bank(int category) const {
  return bank(prototype_image_ids(category));
}

PartDataset build_part_dataset(std::vector<LabelledCloud> clouds, const BishPaParams& params,
                               DatasetBuildReport* report) {
  return build_part_dataset(std::move(clouds), params, *make_projector("cpu"), report);
}

PartDataset build_part_dataset(std::vector<LabelledCloud> clouds, const BishPaParams& params,
                               const Projector& projector, DatasetBuildReport* report) {
  validate(params);
  if (clouds.empty()) throw InvalidInput("part dataset: no labelled clouds to build from");
  for (const LabelledCloud& c : clouds) {
    const std::string what = "dataset cloud " + c.category + "/" + c.name;
    if (c.category.empty()) throw InvalidInput(what + ": empty category name");
    if (c.cloud.empty()) throw InvalidInput(what + ": no points");
    if (!c.cloud.has_labels()) throw InvalidInput(what + ": no part labels");
    validate(c.cloud, what);
    for (std::size_t j = 0; j < c.cloud.size(); ++j)
      if (c.cloud.labels[j] < -1 || c.cloud.labels[j] >= int(c.label_names.size()))
        throw InvalidInput(what + ": point " + std::to_string(j) + " has label " +
                           std::to_string(c.cloud.labels[j]) + ", expected -1.." +
                           std::to_string(int(c.label_names.size()) - 1));
  }
  // Q19: categories by name, clouds by name within a category.
  std::sort(clouds.begin(), clouds.end(), [](const LabelledCloud& a, const LabelledCloud& b) {
    if (a.category != b.category) return a.category < b.category;
    return natural_less(a.name, b.name);
  });
  for (std::size_t i = 1; i < clouds.size(); ++i)
    if (clouds[i].category == clouds[i - 1].category && clouds[i].name == clouds[i - 1].name)
      throw InvalidInput("part dataset: cloud " + clouds[i].category + "/" + clouds[i].name +
                         " appears twice");

  PartDataset ds;
  ds.params = params;
  // Categories and their label lists; each cloud's labels remapped to its category's indices.
  for (LabelledCloud& c : clouds) {
    int cat = ds.find_category(c.category);
    if (cat < 0) {
      cat = int(ds.categories.size());
      ds.categories.push_back({c.category, {}, {}, {}});
    }
    std::vector<std::string>& names = ds.categories[cat].labels;
    std::vector<int> remap(c.label_names.size());
    for (std::size_t l = 0; l < c.label_names.size(); ++l) {
      auto it = std::find(names.begin(), names.end(), c.label_names[l]);
      if (it == names.end()) {
        names.push_back(c.label_names[l]);
        it = names.end() - 1;
      }
      remap[l] = int(it - names.begin());
    }
    for (auto& l : c.cloud.labels)
      if (l >= 0) l = remap[l];
    if (names.size() > 32767) throw InvalidInput("category " + c.category + ": too many labels");
    ds.categories[cat].clouds.push_back(std::int32_t(ds.clouds.size()));
    ds.clouds.push_back({c.name, cat, 0, 0});
  }

  // Render and cut every cloud (parallel over clouds; each projection is parallel over views).
  std::vector<std::vector<DatasetImage>> per_cloud(clouds.size());
  auto t0 = std::chrono::steady_clock::now();
  tbb::parallel_for(0, int(clouds.size()), [&](int i) {
    TestViews views = make_test_views(clouds[i].cloud, params, projector, /*dataset_slabs=*/true);
    const int W = views.images.width, H = views.images.height;
    std::vector<DatasetImage>& images = per_cloud[i];
    images.resize(views.cameras.size());
    for (std::size_t v = 0; v < views.cameras.size(); ++v) {
      images[v].cloud = i;
      images[v].view = int(v);
      images[v].slabs = std::move(views.slabs[v]);
      images[v].labels = make_label_run_image(views.images.label_view(int(v)), W, H);
    }
  });
  const double render_s = seconds_since(t0);
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    ds.clouds[i].first_image = std::int32_t(ds.images.size());
    ds.clouds[i].image_count = std::int32_t(per_cloud[i].size());
    for (auto& im : per_cloud[i]) ds.images.push_back(std::move(im));
  }

  t0 = std::chrono::steady_clock::now();
  for (int cat = 0; cat < int(ds.categories.size()); ++cat)
    ds.categories[cat].prototypes = choose_prototypes(ds, cat);
  if (report) {
    report->render_s = render_s;
    report->prototypes_s = seconds_since(t0);
    report->images = std::int64_t(ds.images.size());
  }
  return ds;
}

std::vector<LabelledCloud> load_psb_clouds(const std::filesystem::path& psb_dir,
                                           const std::vector<std::string>& categories,
                                           const std::vector<int>& models,
                                           const BishPaParams& params) {
  const PsbIndex index = read_psb_index(psb_dir);
  for (const std::string& c : categories)
    if (!index.find_category(c))
      throw InvalidInput("PSB " + psb_dir.string() + ": no category '" + c + "'");
  struct Job {
    const PsbCategory* category;
    int model;
  };
  std::vector<Job> jobs;
  for (const PsbCategory& cat : index.categories) {
    if (!categories.empty() &&
        std::find(categories.begin(), categories.end(), cat.name) == categories.end())
      continue;
    for (int id : index.model_ids(cat.name))
      if (models.empty() || std::find(models.begin(), models.end(), id) != models.end())
        jobs.push_back({&cat, id});
  }
  std::vector<LabelledCloud> out(jobs.size());
  tbb::parallel_for(0, int(jobs.size()), [&](int i) {
    const TriMesh mesh = load_psb_model(index, psb_dir, jobs[i].category->name, jobs[i].model);
    const float radius = params.surfel_radius > 0 ? params.surfel_radius : auto_vertex_radius(mesh);
    out[i].category = jobs[i].category->name;
    out[i].name = std::to_string(jobs[i].model);
    out[i].cloud = vertex_surfels(mesh, radius);
    out[i].label_names = jobs[i].category->labels;
  });
  return out;
}

std::vector<LabelledCloud> load_labelled_folder_clouds(const std::filesystem::path& dir,
                                                       const std::vector<std::string>& categories,
                                                       bool colors_compat) {
  std::vector<LabelledCloud> out;
  std::map<std::string, LabelSet> part_names;  // per category: parts.tsv, when present
  for (const LabelledCloudEntry& e : list_labelled_folder(dir)) {
    if (!categories.empty() &&
        std::find(categories.begin(), categories.end(), e.category) == categories.end())
      continue;
    // The category's parts.tsv, when present, fixes the labels: its names in its order, and a
    // colour it does not list is an error naming the file and point.
    auto names = part_names.find(e.category);
    if (names == part_names.end())
      names = part_names.emplace(e.category, read_part_names(dir / e.category)).first;
    CloudReadOptions options =
        labelled_cloud_options(colors_compat ? LabelColorMode::compat : LabelColorMode::clean);
    options.label_table = names->second;
    CloudFile file = load_labelled_cloud(e, options);
    if (!file.had_normals) estimate_normals(file.cloud);
    LabelledCloud c;
    c.category = e.category;
    c.name = e.name;
    // Without parts.tsv the name of a label is its colour, so clouds of one category that use
    // the same colour for a part share the label.
    for (const auto& entry : file.cloud.label_set.entries) {
      const bool generated = names->second.empty() && entry.name.rfind("part", 0) == 0;
      char hex[8];
      std::snprintf(hex, sizeof hex, "#%02x%02x%02x", entry.rgb[0], entry.rgb[1], entry.rgb[2]);
      c.label_names.push_back(generated ? std::string(hex) : entry.name);
    }
    c.cloud = std::move(file.cloud);
    out.push_back(std::move(c));
  }
  if (out.empty()) throw InvalidInput("labelled folder " + dir.string() + ": no clouds found");
  return out;
}

std::vector<LabelledCloud> load_training_clouds(const std::string& source,
                                                const std::vector<std::string>& categories,
                                                const std::vector<int>& models,
                                                const BishPaParams& params, std::string* layout,
                                                bool colors_compat) {
  const std::filesystem::path dir(source);
  int synth_count = 0;
  std::uint64_t synth_seed = 0;
  const bool synth = parse_synth_source(source, synth_count, synth_seed);
  const bool psb = source != "builtin" && !synth &&
                   std::filesystem::exists(dir / "categories.tsv") &&
                   std::filesystem::exists(dir / "folds.tsv");
  if (!psb && !models.empty())
    throw InvalidInput("model ids (" + std::to_string(models.size()) +
                       " given) apply to a PSB folder only; " + source + " is not one");
  if (layout)
    *layout = source == "builtin" ? "builtin" : synth ? "synth" : psb ? "psb" : "labelled-folder";
  if (synth) return synth_clouds(categories, synth_seed, synth_count, params);
  if (source == "builtin") {
    std::vector<std::string> shapes = categories;
    if (shapes.empty()) shapes = {"box", "mug", "sphere", "torus"};
    return builtin_clouds(shapes, 1, 4, params);
  }
  if (psb) return load_psb_clouds(dir, categories, models, params);
  return load_labelled_folder_clouds(dir, categories, colors_compat);
}

}  // namespace partgrasp
