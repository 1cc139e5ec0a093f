// segment_cloud: categorise one cloud or mesh and label its parts with BiSH-PA, using the
// installed partgrasp libraries.
//
//   segment_cloud [INPUT]    INPUT: a mesh (.off .obj .ply) or cloud (.pcd .ply), or
//                            builtin:NAME (box, mug, sphere, torus); default builtin:mug
//
// The part dataset is built in memory from the built-in training set, so the example needs no
// data files. A real application builds it once (partgrasp dataset build) and loads it with
// load_part_dataset().
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/query_input.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

int main(int argc, char** argv) {
  const std::string input = argc > 1 ? argv[1] : "builtin:mug";
  try {
    // Parameter set P1 of the paper, with 128-pixel views instead of 256 to keep the example
    // fast.
    partgrasp::BishPaParams params = partgrasp::bish_pa_params("P1");
    params.image_size = 128;

    // Variants 1..4 of each built-in shape; builtin:NAME is close to variant 0, which the
    // dataset has not seen.
    const partgrasp::PartDataset dataset = partgrasp::build_part_dataset(
        partgrasp::builtin_clouds({"box", "mug", "sphere", "torus"}, 1, 4, params), params);

    // The query is loaded, rendered and cut with the dataset's own parameters.
    const partgrasp::LoadedInput query = partgrasp::load_query(input, dataset.params);
    const partgrasp::TestViews views = partgrasp::make_test_views(query.cloud, dataset.params);

    const partgrasp::Categorization found = partgrasp::categorize(dataset, views);
    const partgrasp::DatasetCategory& category = dataset.categories[found.category];
    const partgrasp::Segmentation parts =
        partgrasp::segment(dataset, found.category, query.cloud, views);

    std::vector<std::int64_t> points_per_part(category.labels.size(), 0);
    for (int label : parts.labels) ++points_per_part[label];
    std::cout << input << ": " << category.name << "\n";
    for (std::size_t l = 0; l < category.labels.size(); ++l)
      std::cout << "  " << category.labels[l] << ": " << points_per_part[l] << " points\n";
    return 0;
  } catch (const partgrasp::Error& e) {
    std::cerr << "segment_cloud: " << e.what() << "\n";
    return 1;
  }
}
