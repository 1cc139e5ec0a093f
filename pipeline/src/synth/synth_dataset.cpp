#include "partgrasp/pipeline/synth/synth_dataset.hpp"

#include <charconv>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/labelled_folder.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_components.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

namespace {

LabelledCloud cloud_of(std::string_view category, std::string name, const TriMesh& mesh,
                       const BishPaParams& params) {
  LabelledCloud c;
  c.category = std::string(category);
  c.name = std::move(name);
  const SurfelCloud all = vertex_surfels(
      mesh, params.surfel_radius > 0 ? params.surfel_radius : auto_vertex_radius(mesh));
  // The glued parts' vertices inside another part are surface no scan sees: leave them out.
  std::vector<std::uint8_t> keep = vertices_inside_other_components(mesh);
  for (std::uint8_t& k : keep) k = !k;
  c.cloud = select_surfels(all, keep);
  for (const auto& e : mesh.label_set.entries) c.label_names.push_back(e.name);
  return c;
}

std::vector<std::string> or_all(const std::vector<std::string>& categories) {
  if (categories.empty()) return synth_categories();
  for (const std::string& c : categories) synth_parts(c);  // throws for an unknown one
  return categories;
}

}  // namespace

std::string synth_object_name(std::string_view category, std::uint64_t seed) {
  return std::string(category) + "_" + std::to_string(seed);
}

LabelledCloud synth_cloud(std::string_view category, std::uint64_t seed,
                          const BishPaParams& params) {
  return synth_cloud(category, seed, make_synth_object(category, seed), params);
}

LabelledCloud synth_cloud(std::string_view category, std::uint64_t seed, const TriMesh& mesh,
                          const BishPaParams& params) {
  return cloud_of(category, synth_object_name(category, seed), mesh, params);
}

std::vector<LabelledCloud> synth_clouds(const std::vector<std::string>& categories,
                                        std::uint64_t first_seed, int count,
                                        const BishPaParams& params) {
  if (count < 0) throw InvalidInput("synth_clouds: count " + std::to_string(count) + " < 0");
  const std::vector<std::string> cats = or_all(categories);
  std::vector<LabelledCloud> out(cats.size() * std::size_t(count));
  // Each slot is a function of (category, seed) alone, so the thread count does not matter.
  tbb::parallel_for(std::size_t(0), out.size(), [&](std::size_t i) {
    out[i] = synth_cloud(cats[i / count], first_seed + i % count, params);
  });
  return out;
}

PartDataset default_synth_dataset() {
  const BishPaParams params = bish_pa_params("P1");
  return build_part_dataset(synth_clouds({}, 0, 10, params), params);
}

std::vector<LabelledCloud> scene_object_clouds(const Scene& scene, const fs::path& scene_dir,
                                               const BishPaParams& params) {
  std::vector<LabelledCloud> out;
  for (const SceneObject& object : scene.objects)
    out.push_back(
        cloud_of(object.category, object.name, scene_object_mesh(object, scene_dir), params));
  return out;
}

bool parse_synth_source(std::string_view source, int& count, std::uint64_t& first_seed) {
  if (source.substr(0, 5) != "synth") return false;
  count = 10;
  first_seed = 0;
  std::string_view rest = source.substr(5);
  if (rest.empty()) return true;
  auto bad = [&]() {
    return InvalidInput("training source '" + std::string(source) +
                        "': expected synth, synth:N or synth:N:S (N members per category, N >= 1, "
                        "seeds S..S+N-1)");
  };
  if (rest[0] != ':') throw bad();
  rest.remove_prefix(1);
  const std::size_t colon = rest.find(':');
  const std::string_view n_text = rest.substr(0, colon);
  auto [p, ec] = std::from_chars(n_text.data(), n_text.data() + n_text.size(), count);
  if (ec != std::errc() || p != n_text.data() + n_text.size() || count < 1) throw bad();
  if (colon != std::string_view::npos) {
    const std::string_view s_text = rest.substr(colon + 1);
    auto [q, ec2] = std::from_chars(s_text.data(), s_text.data() + s_text.size(), first_seed);
    if (ec2 != std::errc() || q != s_text.data() + s_text.size() || s_text.empty()) throw bad();
  }
  return true;
}

SynthFolderReport write_synth_folder(const fs::path& dir, const SynthFolderOptions& options) {
  if (options.count < 1)
    throw InvalidInput("synth objects: --count " + std::to_string(options.count) +
                       ", expected >= 1");
  SynthFolderReport report;
  CloudWriteOptions cloud_options;
  cloud_options.labels_as_colors = true;  // the reference's RGB-coded labels
  cloud_options.write_labels = false;
  for (const std::string& category : or_all(options.categories)) {
    const fs::path folder = dir / category;
    make_output_folder(folder);
    LabelSet parts;
    for (int i = 0; i < options.count; ++i) {
      const std::uint64_t seed = options.first_seed + std::uint64_t(i);
      const TriMesh mesh = make_synth_object(category, seed);
      if (parts.empty()) parts = mesh.label_set;
      const LabelledCloud c = synth_cloud(category, seed, mesh);
      const fs::path cloud_path = folder / (c.name + ".pcd");
      write_cloud(c.cloud, cloud_path, cloud_options);
      report.files.push_back(cloud_path);
      if (options.write_meshes) {
        const fs::path mesh_path = folder / (c.name + ".ply");
        MeshWriteOptions mesh_options;
        mesh_options.ply_encoding = PlyEncoding::binary_little_endian;
        write_mesh(mesh, mesh_path, mesh_options);
        report.files.push_back(mesh_path);
      }
      ++report.objects;
    }
    write_part_names(folder, parts);
    report.files.push_back(folder / kPartNamesFile);
  }
  return report;
}

}  // namespace partgrasp
