// Generated objects as training and test data: labelled surfel clouds for BiSH-PA, and the
// files `partgrasp synth objects` writes (the public reference's layout, which
// `partgrasp dataset build --from DIR` reads back).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// "<category>_<seed>", the name of member `seed` in files and results.
std::string synth_object_name(std::string_view category, std::uint64_t seed);

// Member `seed` of `category` (make_synth_object) as vertex surfels with its part labels: one
// surfel per vertex, radius params.surfel_radius or, when 0, auto_vertex_radius(mesh), as the
// built-in shapes are, except the vertices inside another of the object's solids
// (vertices_inside_other_components: a handle's sunk ends, a neck inside its cap), which no
// scan would see.
LabelledCloud synth_cloud(std::string_view category, std::uint64_t seed,
                          const BishPaParams& params = {});
// The same for a member already made (mesh = make_synth_object(category, seed)).
LabelledCloud synth_cloud(std::string_view category, std::uint64_t seed, const TriMesh& mesh,
                          const BishPaParams& params = {});

// Members first_seed .. first_seed + count - 1 of each category (all of synth_categories() when
// `categories` is empty), category-major. Generated in parallel; the result does not depend on
// the thread count.
std::vector<LabelledCloud> synth_clouds(const std::vector<std::string>& categories,
                                        std::uint64_t first_seed, int count,
                                        const BishPaParams& params = {});

// The dataset `plan`, `demo` and `batch plan` recognise with when given none: members 0..9 of
// every family, vertex surfels, parameter set P1 (the scenes' objects have other seeds).
PartDataset default_synth_dataset();

// A training source string for `dataset build --from`: "synth" (10 members per category, seeds
// 0..9), "synth:N" (seeds 0..N-1) or "synth:N:S" (seeds S..S+N-1). Returns false when `source`
// does not start with "synth"; throws InvalidInput naming the accepted forms when it does but
// does not parse.
bool parse_synth_source(std::string_view source, int& count, std::uint64_t& first_seed);

// The objects of a scene as labelled clouds in the world frame, named by the scene's object
// names: each object's mesh (scene_object_mesh) as vertex surfels with the radius rule of
// synth_cloud, labelled with its parts. They stand in for what perception will hand the
// recogniser (complete clouds, exact segmentation from the table and each other).
std::vector<LabelledCloud> scene_object_clouds(const Scene& scene,
                                               const std::filesystem::path& scene_dir,
                                               const BishPaParams& params = {});

struct SynthFolderOptions {
  std::vector<std::string> categories;  // empty: all
  int count = 10;                       // members per category
  std::uint64_t first_seed = 0;
  bool write_meshes = true;  // DIR/<category>/<name>.ply: the labelled mesh (face labels)
};

struct SynthFolderReport {
  int objects = 0;
  std::vector<std::filesystem::path> files;  // every file written, in order
};

// Writes DIR/<category>/<name>.pcd (binary PCD: x y z, normal, radius, rgb = the part's label
// colour), DIR/<category>/parts.tsv (the colours' part names) and, with write_meshes, the mesh.
// Each file is written atomically. Throws InvalidInput for an unknown category or count < 1,
// Error when a file cannot be written.
SynthFolderReport write_synth_folder(const std::filesystem::path& dir,
                                     const SynthFolderOptions& options);

}  // namespace partgrasp
