// Writes the slab images of a PSB dataset as a flat bank file (flat_bank_file.hpp), for the GPU
// check on a machine that cannot build datasets (scripts/gpu-check.sh prepare). With --labels C,
// also OUT_FILE.labels: category C's images with their label images (LabelledImages), for the
// GPU label transfer's test and benchmark.
//
//   gpu_export_psb_bank PSB_DIR OUT_FILE [--labels CATEGORY] [CATEGORY...]
//                                                           (default: Airplane Chair Cup)
#include <cstdint>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "flat_bank_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: gpu_export_psb_bank PSB_DIR OUT_FILE [CATEGORY...]\n";
    return 2;
  }
  std::vector<std::string> categories(argv + 3, argv + argc);
  std::string labelled;
  if (categories.size() >= 2 && categories[0] == "--labels") {
    labelled = categories[1];
    categories.erase(categories.begin(), categories.begin() + 2);
  }
  if (categories.empty()) categories = {"Airplane", "Chair", "Cup"};
  try {
    const partgrasp::BishPaParams params = partgrasp::bish_pa_params("P1");
    const partgrasp::PartDataset ds = partgrasp::build_part_dataset(
        partgrasp::load_psb_clouds(argv[1], categories, {}, params), params);
    const partgrasp::FlatSlabBank bank = partgrasp::make_flat_bank(ds.bank());
    partgrasp::test::save_flat_bank(bank, argv[2]);
    std::cout << argv[2] << ": " << bank.images() << " images of " << ds.clouds.size()
              << " PSB clouds, " << bank.bytes() << " bytes\n";
    if (!labelled.empty()) {
      const int c = ds.find_category(labelled);
      if (c < 0) throw std::runtime_error("--labels: no category " + labelled + " exported");
      partgrasp::test::LabelledImages l;
      l.ids = ds.category_image_ids(c);
      std::vector<const partgrasp::LabelRunImage*> labels;
      for (const std::int32_t id : l.ids) {
        l.slabs.push_back(ds.images[id].slabs);
        labels.push_back(&ds.images[id].labels);
      }
      l.labels = partgrasp::make_flat_label_bank(labels);
      const std::string file = std::string(argv[2]) + ".labels";
      partgrasp::test::save_labelled_images(l, file);
      std::cout << file << ": " << l.ids.size() << " " << labelled << " images with labels, "
                << l.labels.bytes() << " bytes of label runs\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "gpu_export_psb_bank: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
