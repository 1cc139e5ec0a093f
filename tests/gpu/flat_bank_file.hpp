// A FlatSlabBank in a file, for the GPU check: the main build exports the slab images of a PSB
// dataset (export_psb_bank.cpp) and the GPU machine, which cannot build the dataset (no PCL),
// reads them back (psb_search_test.cpp, gpu_bench.cpp). Test tooling, not a product format:
// magic "PGFLATB1", then each array as a uint64 element count and its bytes.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "partgrasp/kernels/flat_bank.hpp"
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
}  // namespace flat_file_detail

inline void save_flat_bank(const FlatSlabBank& b, const std::filesystem::path& path) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write("PGFLATB1", 8);
    using flat_file_detail::put;
    put(out, b.slab_begin), put(out, b.slab_count), put(out, b.length);
    put(out, b.first), put(out, b.last), put(out, b.run_count);
    put(out, b.run_begin), put(out, b.hole_begin), put(out, b.runs);
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

inline FlatSlabBank load_flat_bank(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  if (!in || std::memcmp(magic, "PGFLATB1", 8) != 0)
    throw std::runtime_error(file + ": not a flat bank (magic PGFLATB1)");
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

}  // namespace partgrasp::test
