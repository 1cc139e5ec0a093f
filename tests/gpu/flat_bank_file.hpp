// A FlatSlabBank (and some images' labels) in a file, for the GPU check: the main build exports the
// slab images of a PSB dataset (export_psb_bank.cpp) and the GPU machine, which cannot build the
// dataset (no PCL), reads them back (psb_search_test.cpp, gpu_bench.cpp). Test tooling, not a
// product format: magic "PGFLATB1", then each array as a uint64 element count and its bytes.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "partgrasp/kernels/flat_bank.hpp"
#include "partgrasp/kernels/flat_label_bank.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/kernels/runs.hpp"
#include "partgrasp/kernels/slabs.hpp"

namespace partgrasp::test {

namespace flat_file_detail {
template <typename T>
void put(std::ofstream& out, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}
template <typename T>
void get(std::ifstream& in, std::vector<T>& v, const std::string& file) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!in || n > (std::uint64_t{1} << 32))
    throw std::runtime_error(file + ": truncated or corrupt");
  v.resize(n);
  in.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
  if (!in) throw std::runtime_error(file + ": truncated");
}

// Writes magic and then what `write` puts into the stream, to a temporary name renamed over
// `path` once complete.
template <typename Write>
void save_with_magic(const std::filesystem::path& path, const char (&magic)[9],
                     const Write& write) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(magic, 8);
    write(out);
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

// Opens `path` and reads past its magic; throws, saying the file is not `what`, otherwise.
inline std::ifstream open_with_magic(const std::filesystem::path& path, const char (&magic)[9],
                                     const char* what) {
  std::ifstream in(path, std::ios::binary);
  char found[8] = {};
  in.read(found, 8);
  if (!in || std::memcmp(found, magic, 8) != 0)
    throw std::runtime_error(path.string() + ": not " + what + " (magic " + magic + ")");
  return in;
}
}  // namespace flat_file_detail

inline void save_flat_bank(const FlatSlabBank& b, const std::filesystem::path& path) {
  flat_file_detail::save_with_magic(path, "PGFLATB1", [&](std::ofstream& out) {
    using flat_file_detail::put;
    put(out, b.slab_begin), put(out, b.slab_count), put(out, b.length);
    put(out, b.first), put(out, b.last), put(out, b.run_count);
    put(out, b.run_begin), put(out, b.hole_begin), put(out, b.runs);
  });
}

inline FlatSlabBank load_flat_bank(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in = flat_file_detail::open_with_magic(path, "PGFLATB1", "a flat bank");
  FlatSlabBank b;
  using flat_file_detail::get;
  get(in, b.slab_begin, file), get(in, b.slab_count, file), get(in, b.length, file);
  get(in, b.first, file), get(in, b.last, file), get(in, b.run_count, file);
  get(in, b.run_begin, file), get(in, b.hole_begin, file), get(in, b.runs, file);
  return b;
}

// The SlabImages a flat bank was made from, as far as BiSH reads them: per slab the
// representative line's runs, extremes and hole class (line ranges become one line per slab).
inline std::vector<SlabImage> slab_images_of(const FlatSlabBank& b) {
  std::vector<SlabImage> out(std::size_t(b.images()));
  for (int i = 0; i < b.images(); ++i)
    for (int d = 0; d < 2; ++d) {
      SlabSet& set = d == 0 ? out[i].rows : out[i].cols;
      set.direction = d == 0 ? Direction::rows : Direction::cols;
      set.length = b.length[2 * i + d];
      set.lines = b.slab_count[2 * i + d];
      std::vector<Slab> slabs;
      std::vector<Run> runs;
      for (int k = 0; k < b.slab_count[2 * i + d]; ++k) {
        const int s = b.slab_begin[2 * i + d] + k;
        Slab slab;
        slab.start = slab.end = slab.rep = std::int16_t(k);
        slab.first = b.first[s];
        slab.last = b.last[s];
        slab.run_count = b.run_count[s];
        slab.hole_count = std::int16_t(slab.run_count == 0 ? 0 : slab.run_count + 1);
        slab.run_offset = std::uint32_t(runs.size());
        for (int r = 0; r < slab.run_count; ++r) {
          const Run run = b.runs[b.run_begin[s] + r];
          slab.pixels += run.last - run.first + 1;
          runs.push_back(run);
        }
        slab.hole_offset = std::uint32_t(runs.size());
        for (int r = 0; r < slab.hole_count; ++r) runs.push_back(b.runs[b.hole_begin[s] + r]);
        slabs.push_back(slab);
      }
      set.slabs = std::move(slabs);
      set.runs = std::move(runs);
    }
  return out;
}

// Some bank images with everything label transfer reads (psb_transfer_jobs.hpp): their bank ids,
// their full slab images (slab_images_of() keeps one line per slab, the pixel map needs the line
// ranges) and their label images as a FlatLabelBank. File: magic "PGFLATL1", the ids, per image
// and direction {lines, length} and the slab and run arrays, then the label bank's arrays.
struct LabelledImages {
  std::vector<std::int32_t> ids;  // into the slab bank of the same export
  std::vector<SlabImage> slabs;
  FlatLabelBank labels;
};

inline void save_labelled_images(const LabelledImages& l, const std::filesystem::path& path) {
  flat_file_detail::save_with_magic(path, "PGFLATL1", [&](std::ofstream& out) {
    using flat_file_detail::put;
    put(out, l.ids);
    for (const SlabImage& image : l.slabs)
      for (const SlabSet* set : {&image.rows, &image.cols}) {
        put(out, std::vector<std::int32_t>{set->lines, set->length});
        put(out, std::vector<Slab>(set->slabs.begin(), set->slabs.end()));
        put(out, std::vector<Run>(set->runs.begin(), set->runs.end()));
      }
    const FlatLabelBank& b = l.labels;
    put(out, b.width), put(out, b.height), put(out, b.last_ring), put(out, b.row_begin);
    put(out, b.row_offsets), put(out, b.runs);
  });
}

inline LabelledImages load_labelled_images(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in = flat_file_detail::open_with_magic(path, "PGFLATL1", "a labelled-images file");
  LabelledImages l;
  using flat_file_detail::get;
  get(in, l.ids, file);
  l.slabs.resize(l.ids.size());
  for (SlabImage& image : l.slabs)
    for (SlabSet* set : {&image.rows, &image.cols}) {
      std::vector<std::int32_t> size;
      std::vector<Slab> slabs;
      std::vector<Run> runs;
      get(in, size, file), get(in, slabs, file), get(in, runs, file);
      if (size.size() != 2) throw std::runtime_error(file + ": corrupt slab set");
      set->direction = set == &image.rows ? Direction::rows : Direction::cols;
      set->lines = size[0];
      set->length = size[1];
      set->slabs = std::move(slabs);
      set->runs = std::move(runs);
    }
  FlatLabelBank& b = l.labels;
  get(in, b.width, file), get(in, b.height, file), get(in, b.last_ring, file);
  get(in, b.row_begin, file), get(in, b.row_offsets, file), get(in, b.runs, file);
  if (b.images() != int(l.ids.size())) throw std::runtime_error(file + ": corrupt label bank");
  return l;
}

// The LabelRunImages a FlatLabelBank was made from.
inline std::vector<LabelRunImage> label_run_images_of(const FlatLabelBank& b) {
  std::vector<LabelRunImage> out(std::size_t(b.images()));
  for (int i = 0; i < b.images(); ++i) {
    LabelRunImage& image = out[i];
    image.width = b.width[i];
    image.height = b.height[i];
    const std::uint32_t* rows = b.row_offsets.data() + b.row_begin[i];
    std::vector<std::uint32_t> offsets(std::size_t(image.height) + 1);
    for (int r = 0; r <= image.height; ++r) offsets[r] = rows[r] - rows[0];
    image.runs =
        std::vector<LabelRun>(b.runs.begin() + rows[0], b.runs.begin() + rows[image.height]);
    image.offsets = std::move(offsets);
  }
  return out;
}

}  // namespace partgrasp::test
