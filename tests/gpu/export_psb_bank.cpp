// Writes the slab images of a PSB dataset as a flat bank file (flat_bank_file.hpp), for the GPU
// check on a machine that cannot build datasets (scripts/gpu-check.sh prepare).
//
//   gpu_export_psb_bank PSB_DIR OUT_FILE [CATEGORY...]     (default: Airplane Chair Cup)
#include <iostream>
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
  if (categories.empty()) categories = {"Airplane", "Chair", "Cup"};
  try {
    const partgrasp::BishPaParams params = partgrasp::bish_pa_params("P1");
    const partgrasp::PartDataset ds = partgrasp::build_part_dataset(
        partgrasp::load_psb_clouds(argv[1], categories, {}, params), params);
    const partgrasp::FlatSlabBank bank = partgrasp::make_flat_bank(ds.bank());
    partgrasp::test::save_flat_bank(bank, argv[2]);
    std::cout << argv[2] << ": " << bank.images() << " images of " << ds.clouds.size()
              << " PSB clouds, " << bank.bytes() << " bytes\n";
  } catch (const std::exception& e) {
    std::cerr << "gpu_export_psb_bank: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
