// PartDataset: the labelled views BiSH-PA compares a test cloud against (architecture.md §6,
// spec §4-5). Built once from labelled clouds — rendered, cut into slabs, label images run-length
// encoded, prototypes chosen — and stored in one versioned binary file that loads without
// rendering.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/kernels/slabs.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

namespace partgrasp {

class CudaImageBank;  // kernels/cuda_search.hpp
class CudaLabelBank;  // kernels/cuda_label_transfer.hpp
class Projector;      // engine/projector.hpp

// Part of the dataset on the GPU (Bank: CudaImageBank, the slab images; CudaLabelBank, the label
// images), uploaded by the first search or transfer with SearchDevice::cuda (search_device.hpp)
// and kept for the next. A copied or moved-to dataset starts without one, so the upload always
// matches the images it is used with.
template <typename Bank>
class GpuUpload {
 public:
  GpuUpload() = default;
  GpuUpload(const GpuUpload&) {}
  GpuUpload(GpuUpload&&) noexcept {}
  GpuUpload& operator=(const GpuUpload&) {
    reset();
    return *this;
  }
  GpuUpload& operator=(GpuUpload&&) noexcept {
    reset();
    return *this;
  }
  // The cached bank, made by `make` under a lock the first time.
  std::shared_ptr<const Bank> get(const std::function<std::shared_ptr<const Bank>()>& make) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!bank_) bank_ = make();
    return bank_;
  }
  void reset() {
    std::lock_guard<std::mutex> lock(mutex_);
    bank_.reset();
  }

 private:
  mutable std::mutex mutex_;
  mutable std::shared_ptr<const Bank> bank_;
};

// One rendered view of a dataset cloud.
struct DatasetImage {
  std::int32_t cloud = 0;  // index into PartDataset::clouds
  std::int32_t view = 0;   // index into the view set of the parameters
  SlabImage slabs;         // cut with K_S slabs
  LabelRunImage labels;    // L: part label per pixel (the category's label indices)
};

struct DatasetCloud {
  std::string name;                               // e.g. "21" for PSB, the file stem for a folder
  std::int32_t category = 0;                      // index into PartDataset::categories
  std::int32_t first_image = 0, image_count = 0;  // its views: images[first, first + count)
};

struct DatasetCategory {
  std::string name;
  std::vector<std::string> labels;       // part names by label index
  std::vector<std::int32_t> clouds;      // indices into PartDataset::clouds, by name
  std::vector<std::int32_t> prototypes;  // the K_proto medoid clouds (spec §4), ascending
};

struct PartDataset {
  static constexpr std::uint32_t kFormatVersion = 3;  // 2: size and CRC-32; 3: flat, mapped

  BishPaParams params;
  std::vector<DatasetCategory> categories;  // sorted by name (Q19)
  std::vector<DatasetCloud> clouds;
  std::vector<DatasetImage> images;

  // -1 when absent.
  int find_category(std::string_view name) const;
  // Pointers to every image of a category (segmentation's bank) or of its prototypes
  // (categorisation's bank), in cloud then view order.
  std::vector<const SlabImage*> category_bank(int category) const;
  std::vector<const SlabImage*> prototype_bank(int category) const;
  // The image behind entry `i` of category_bank(category) / prototype_bank(category).
  std::vector<std::int32_t> category_image_ids(int category) const;
  std::vector<std::int32_t> prototype_image_ids(int category) const;
  // Pointers to the slabs of the given images, in order (for callers that keep the ids too).
  std::vector<const SlabImage*> bank(std::span<const std::int32_t> image_ids) const;
  // Pointers to every image, entry i being images[i] (the GPU upload's order).
  std::vector<const SlabImage*> bank() const;

  // Pointers to every image's labels, entry i being images[i].labels.
  std::vector<const LabelRunImage*> label_bank() const;

  GpuUpload<CudaImageBank> gpu;         // `images`' slabs on the GPU once a search has run there
  GpuUpload<CudaLabelBank> gpu_labels;  // their labels, once a segmentation has run there
};

// One labelled training cloud; labels index `label_names`.
struct LabelledCloud {
  std::string category;
  std::string name;
  SurfelCloud cloud;                     // with labels
  std::vector<std::string> label_names;  // names of cloud.labels' indices
};

struct DatasetBuildReport {
  double render_s = 0, slabs_s = 0, prototypes_s = 0;
  std::int64_t images = 0;
};

// Renders, cuts and prototypes. Categories are merged by name; a category's label list is the
// union of its clouds' label names in order of first appearance (clouds sorted by name). Parallel
// over clouds; the result does not depend on the thread count. Throws InvalidInput for an
// unlabelled or invalid cloud (naming it) or an empty input. Projects with the cpu backend.
PartDataset build_part_dataset(std::vector<LabelledCloud> clouds, const BishPaParams& params,
                               DatasetBuildReport* report = nullptr);
// The same projecting every cloud with `projector` (make_projector(), which a caller calls
// before loading the clouds, so that an unknown or unavailable backend fails first).
PartDataset build_part_dataset(std::vector<LabelledCloud> clouds, const BishPaParams& params,
                               const Projector& projector, DatasetBuildReport* report = nullptr);

// The clouds of a PSB copy (psb.hpp layout), as vertex surfels with the per-vertex labels.
// `categories` empty = every category; `models` empty = every model.
std::vector<LabelledCloud> load_psb_clouds(const std::filesystem::path& psb_dir,
                                           const std::vector<std::string>& categories,
                                           const std::vector<int>& models,
                                           const BishPaParams& params);
// The clouds of a folder in the reference layout (DIR/<category>/<name>.pcd, RGB = label).
// colors_compat (Q6): any colour whose channels are all >= 250 is background, as in the
// reference; clean: only white is.
std::vector<LabelledCloud> load_labelled_folder_clouds(const std::filesystem::path& dir,
                                                       const std::vector<std::string>& categories,
                                                       bool colors_compat = false);

// What `partgrasp dataset build --from SOURCE` reads: "builtin" (variants 1..4 of each built-in
// shape, so that builtin:NAME, close to variant 0, stays unseen; `categories` picks shapes),
// "synth[:N[:S]]" (generated objects, synth/synth_dataset.hpp), a
// PSB copy (a folder with categories.tsv and folds.tsv), or else a folder in the reference
// layout. `models` (PSB ids) is only accepted for a PSB copy. `layout`, when given, receives
// "builtin", "synth", "psb" or "labelled-folder".
std::vector<LabelledCloud> load_training_clouds(const std::string& source,
                                                const std::vector<std::string>& categories,
                                                const std::vector<int>& models,
                                                const BishPaParams& params,
                                                std::string* layout = nullptr,
                                                bool colors_compat = false);

// The file: magic "PGPARTDS", format version, file size, the parameters as JSON, the image table,
// the flat arrays (slabs, runs, label runs, label offsets) as they are in memory, and a CRC-32 of
// everything before it. Written to a temporary name and renamed.
//
// load_part_dataset() memory-maps the file read-only and parses only the small tables: every
// image's SlabSet and LabelRunImage view the mapping (kernels/shared_array.hpp), which the dataset
// keeps open, so processes that load the same file share its pages. It throws ParseError naming
// the file and the element for a wrong magic, another format version, a truncated file, a
// checksum mismatch (corruption) or an inconsistent table; the version, size and checksum errors
// say to rebuild it with `partgrasp dataset build`. No count in the file makes it allocate more
// than the file's own size could hold, and every slice and slab is checked against its table.
void save_part_dataset(const PartDataset& dataset, const std::filesystem::path& path);
PartDataset load_part_dataset(const std::filesystem::path& path);
// The same from bytes in memory (copied once, into storage the dataset keeps); `file` is the name
// errors carry.
PartDataset parse_part_dataset(std::string_view bytes, const std::string& file);

}  // namespace partgrasp
