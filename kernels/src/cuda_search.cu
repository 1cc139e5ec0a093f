// The CUDA nearest-image search (cuda_search.hpp). One thread per (query, candidate) pair; each
// runs the flat per-pair code of flat_bish.hpp, which the host tests check against bish().
#include "partgrasp/kernels/cuda_search.hpp"

#include <cuda_runtime.h>

#include <algorithm>
#include <climits>
#include <string>
#include <utility>

#include "flat_bish.hpp"
#include "partgrasp/kernels/flat_bank.hpp"

namespace partgrasp {

namespace {

// (value, position) as one integer ordered as the search is: the smaller value, then the lower
// position (image_search.cpp's Key).
using Key = unsigned long long;

__host__ __device__ inline Key make_key(int value, int position) {
  return (Key(unsigned(value)) << 32) | Key(unsigned(position));
}

void check(cudaError_t status, const char* call) {
  if (status != cudaSuccess)
    throw CudaUnavailable(std::string("cuda: ") + call + ": " + cudaGetErrorName(status) + ": " +
                          cudaGetErrorString(status));
}
#define PARTGRASP_CUDA_CHECK(call) check((call), #call)

// A device array owned by its host handle.
template <typename T>
class DeviceArray {
 public:
  DeviceArray() = default;
  explicit DeviceArray(std::size_t count) : count_(count) {
    // One element at least: a zero-byte cudaMalloc may return null, which reads as "absent".
    PARTGRASP_CUDA_CHECK(cudaMalloc(&data_, std::max<std::size_t>(count, 1) * sizeof(T)));
  }
  DeviceArray(const std::vector<T>& host, cudaStream_t stream) : DeviceArray(host.size()) {
    if (!host.empty())
      PARTGRASP_CUDA_CHECK(cudaMemcpyAsync(data_, host.data(), host.size() * sizeof(T),
                                           cudaMemcpyHostToDevice, stream));
  }
  ~DeviceArray() {
    if (data_ != nullptr) cudaFree(data_);
  }
  DeviceArray(DeviceArray&& o) noexcept
      : data_(std::exchange(o.data_, nullptr)), count_(std::exchange(o.count_, 0)) {}
  DeviceArray& operator=(DeviceArray&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(count_, o.count_);
    return *this;
  }
  T* get() const { return data_; }
  std::size_t bytes() const { return count_ * sizeof(T); }

 private:
  T* data_ = nullptr;
  std::size_t count_ = 0;
};

// A FlatSlabBank's arrays on the device.
struct DeviceBank {
  DeviceArray<std::int32_t> slab_begin, slab_count, length;
  DeviceArray<std::int16_t> first, last, run_count;
  DeviceArray<std::uint32_t> run_begin, hole_begin;
  DeviceArray<Run> runs;

  DeviceBank(const FlatSlabBank& b, cudaStream_t s)
      : slab_begin(b.slab_begin, s),
        slab_count(b.slab_count, s),
        length(b.length, s),
        first(b.first, s),
        last(b.last, s),
        run_count(b.run_count, s),
        run_begin(b.run_begin, s),
        hole_begin(b.hole_begin, s),
        runs(b.runs, s) {}
  flat::BankView view() const {
    return {slab_begin.get(), slab_count.get(), length.get(),     first.get(), last.get(),
            run_count.get(),  run_begin.get(),  hole_begin.get(), runs.get()};
  }
};

// A stream of one call, so that calls from several threads do not wait on each other.
class Stream {
 public:
  Stream() { PARTGRASP_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking)); }
  ~Stream() { cudaStreamDestroy(stream_); }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;
  cudaStream_t get() const { return stream_; }

 private:
  cudaStream_t stream_ = nullptr;
};

struct LaunchArgs {
  flat::BankView queries, bank;
  const std::int32_t* candidates;  // null: position = bank image
  int count;                       // candidates per query
  int query_offset;                // the first query of this launch
  bool compat, both_directions;
};

__device__ inline int candidate_image(const LaunchArgs& a, int position) {
  return a.candidates != nullptr ? a.candidates[position] : position;
}

// Pass 1: the bound key of every pair, and each query's least bound key.
__global__ void bound_keys(LaunchArgs a, Key* keys, Key* least) {
  const int position = int(blockIdx.x * blockDim.x + threadIdx.x);
  const int q = a.query_offset + int(blockIdx.y);
  if (position >= a.count) return;
  const int bound = flat::pair_value<true>(a.queries, q, a.bank, candidate_image(a, position),
                                           a.compat, a.both_directions);
  const Key key = make_key(bound, position);
  keys[std::size_t(blockIdx.y) * a.count + position] = key;
  atomicMin(&least[blockIdx.y], key);
}

// Pass 2: each query's best starts as the true key of its least-bound pair.
__global__ void seed_best(LaunchArgs a, int queries, const Key* least, Key* best,
                          unsigned long long* evaluated) {
  const int k = int(blockIdx.x * blockDim.x + threadIdx.x);
  if (k >= queries) return;
  const int position = int(least[k] & 0xffffffffull);
  const int value =
      flat::pair_value<false>(a.queries, a.query_offset + k, a.bank, candidate_image(a, position),
                              a.compat, a.both_directions);
  best[k] = make_key(value, position);
  evaluated[k] = 1;
}

// Pass 3: every pair whose bound key does not exceed the best key found so far (spec §8.2: it
// could still beat it, or tie with a lower position). Without `keys` (no pruning), every pair.
// A pair skipped here has a bound key above some true key already found, so above the answer's.
__global__ void evaluate(LaunchArgs a, const Key* keys, const Key* least, Key* best,
                         unsigned long long* evaluated) {
  const int position = int(blockIdx.x * blockDim.x + threadIdx.x);
  if (position >= a.count) return;
  const std::size_t k = blockIdx.y;
  if (keys != nullptr) {
    const Key bound = keys[k * a.count + position];
    if (bound == least[k]) return;  // the seed, already evaluated
    const Key current = *static_cast<volatile const Key*>(&best[k]);
    if (bound > current) return;
  }
  const int value =
      flat::pair_value<false>(a.queries, a.query_offset + int(k), a.bank,
                              candidate_image(a, position), a.compat, a.both_directions);
  atomicMin(&best[k], make_key(value, position));
  atomicAdd(&evaluated[k], 1ull);
}

__global__ void probe(int* out) {
  *out = 12;
}

constexpr int kThreads = 128;
// Queries per launch: the grid's y limit, and a bound on the key buffer (queries × candidates).
constexpr std::size_t kMaxKeyBytes = std::size_t{256} << 20;

CudaDeviceInfo probe_device() {
  CudaDeviceInfo info;
  info.built = true;
  cudaRuntimeGetVersion(&info.runtime_version);
  cudaDriverGetVersion(&info.driver_version);
  int count = 0;
  const cudaError_t status = cudaGetDeviceCount(&count);
  if (status != cudaSuccess) {
    info.reason = std::string("cudaGetDeviceCount: ") + cudaGetErrorName(status) + ": " +
                  cudaGetErrorString(status);
    // CUDA says "driver version is insufficient" also when there is no driver at all.
    if (info.driver_version == 0) info.reason = "no NVIDIA driver (libcuda.so.1): " + info.reason;
    cudaGetLastError();  // clear it
    return info;
  }
  if (count == 0) {
    info.reason = "no CUDA device";
    return info;
  }
  cudaDeviceProp prop{};
  if (const cudaError_t e = cudaGetDeviceProperties(&prop, 0); e != cudaSuccess) {
    info.reason = std::string("cudaGetDeviceProperties: ") + cudaGetErrorString(e);
    return info;
  }
  info.name = prop.name;
  info.compute_major = prop.major;
  info.compute_minor = prop.minor;
  info.multiprocessors = prop.multiProcessorCount;
  info.memory_bytes = prop.totalGlobalMem;
  // A launch proves there is a kernel image for this device (sm_80 and sm_90 code, sm_90 PTX).
  int* flag = nullptr;
  cudaError_t e = cudaMalloc(&flag, sizeof(int));
  if (e == cudaSuccess) {
    probe<<<1, 1>>>(flag);
    e = cudaGetLastError();
    if (e == cudaSuccess) e = cudaDeviceSynchronize();
    int value = 0;
    if (e == cudaSuccess) e = cudaMemcpy(&value, flag, sizeof(int), cudaMemcpyDeviceToHost);
    if (e == cudaSuccess && value != 12) {
      info.reason = "the probe kernel wrote " + std::to_string(value) + ", expected 12";
      cudaFree(flag);
      return info;
    }
    cudaFree(flag);
  }
  if (e != cudaSuccess) {
    info.reason = std::string("probe kernel on ") + prop.name + " (sm_" +
                  std::to_string(prop.major) + std::to_string(prop.minor) +
                  "): " + cudaGetErrorName(e) + ": " + cudaGetErrorString(e);
    cudaGetLastError();
    return info;
  }
  info.available = true;
  return info;
}

}  // namespace

CudaDeviceInfo cuda_device_info() {
  // The probe is made once: the answer does not change while the process runs.
  static const CudaDeviceInfo info = probe_device();
  return info;
}

struct CudaImageBank::Impl {
  int images = 0;
  std::size_t bytes = 0;
  DeviceBank bank;
  Impl(const FlatSlabBank& flat, cudaStream_t stream)
      : images(flat.images()), bytes(flat.bytes()), bank(flat, stream) {}

  // candidates == null: the whole bank (count = images).
  std::vector<NearestImage> search(std::span<const SlabImage* const> queries,
                                   const std::int32_t* candidates, std::size_t count,
                                   const SearchOptions& options, SearchStats* stats) const;
};

CudaImageBank::CudaImageBank(std::span<const SlabImage* const> images) {
  const FlatSlabBank flat = make_flat_bank(images);  // validates before any CUDA call
  const CudaDeviceInfo info = cuda_device_info();
  if (!info.available) throw CudaUnavailable("cuda search: " + info.reason);
  PARTGRASP_CUDA_CHECK(cudaSetDevice(0));
  Stream stream;
  impl_ = std::make_unique<Impl>(flat, stream.get());
  PARTGRASP_CUDA_CHECK(cudaStreamSynchronize(stream.get()));
}

CudaImageBank::~CudaImageBank() = default;
CudaImageBank::CudaImageBank(CudaImageBank&&) noexcept = default;
CudaImageBank& CudaImageBank::operator=(CudaImageBank&&) noexcept = default;

int CudaImageBank::size() const {
  return impl_->images;
}
std::size_t CudaImageBank::device_bytes() const {
  return impl_->bytes;
}

std::vector<NearestImage> CudaImageBank::nearest(std::span<const SlabImage* const> queries,
                                                 const SearchOptions& options,
                                                 SearchStats* stats) const {
  return impl_->search(queries, nullptr, std::size_t(impl_->images), options, stats);
}

std::vector<NearestImage> CudaImageBank::nearest(std::span<const SlabImage* const> queries,
                                                 std::span<const std::int32_t> candidates,
                                                 const SearchOptions& options,
                                                 SearchStats* stats) const {
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i] < 0 || candidates[i] >= impl_->images)
      throw std::invalid_argument("cuda search: candidate " + std::to_string(i) + " is image " +
                                  std::to_string(candidates[i]) + ", expected 0.." +
                                  std::to_string(impl_->images - 1));
  // A null pointer means "the whole bank" below; an empty list has no candidates.
  static const std::int32_t kNone = 0;
  return impl_->search(queries, candidates.empty() ? &kNone : candidates.data(), candidates.size(),
                       options, stats);
}

std::vector<NearestImage> CudaImageBank::Impl::search(std::span<const SlabImage* const> queries,
                                                      const std::int32_t* candidates,
                                                      std::size_t count,
                                                      const SearchOptions& options,
                                                      SearchStats* stats) const {
  const bool whole_bank = candidates == nullptr;
  if (count > std::size_t(INT_MAX))
    throw std::invalid_argument("cuda search: " + std::to_string(count) +
                                " candidates, at most INT_MAX");
  const FlatSlabBank flat_queries = make_flat_bank(queries);
  std::vector<NearestImage> out(queries.size());
  if (stats != nullptr) stats->candidates += std::int64_t(count) * std::int64_t(queries.size());
  if (count == 0 || queries.empty()) return out;

  PARTGRASP_CUDA_CHECK(cudaSetDevice(0));
  Stream stream;
  const cudaStream_t s = stream.get();
  const DeviceBank device_queries(flat_queries, s);
  DeviceArray<std::int32_t> device_candidates;
  if (!whole_bank) {
    device_candidates = DeviceArray<std::int32_t>(count);
    PARTGRASP_CUDA_CHECK(cudaMemcpyAsync(device_candidates.get(), candidates,
                                         count * sizeof(std::int32_t), cudaMemcpyHostToDevice, s));
  }

  const std::size_t per_launch = std::clamp<std::size_t>(
      kMaxKeyBytes / (count * sizeof(Key)), 1, std::min<std::size_t>(65535, queries.size()));
  DeviceArray<Key> keys(options.prune ? per_launch * count : 0);
  DeviceArray<Key> least(per_launch), best(per_launch);
  DeviceArray<unsigned long long> evaluated(per_launch);
  std::vector<Key> host_best(per_launch);
  std::vector<unsigned long long> host_evaluated(per_launch);

  LaunchArgs args{device_queries.view(),
                  bank.view(),
                  whole_bank ? nullptr : device_candidates.get(),
                  int(count),
                  0,
                  options.bish.dp_compat,
                  options.bish.both_directions};
  const unsigned blocks = unsigned((count + kThreads - 1) / kThreads);
  for (std::size_t q0 = 0; q0 < queries.size(); q0 += per_launch) {
    const std::size_t n = std::min(per_launch, queries.size() - q0);
    args.query_offset = int(q0);
    const dim3 grid(blocks, unsigned(n));
    if (options.prune) {
      PARTGRASP_CUDA_CHECK(cudaMemsetAsync(least.get(), 0xff, n * sizeof(Key), s));
      bound_keys<<<grid, kThreads, 0, s>>>(args, keys.get(), least.get());
      PARTGRASP_CUDA_CHECK(cudaGetLastError());
      seed_best<<<unsigned((n + kThreads - 1) / kThreads), kThreads, 0, s>>>(
          args, int(n), least.get(), best.get(), evaluated.get());
      PARTGRASP_CUDA_CHECK(cudaGetLastError());
    } else {
      PARTGRASP_CUDA_CHECK(cudaMemsetAsync(best.get(), 0xff, n * sizeof(Key), s));
      PARTGRASP_CUDA_CHECK(cudaMemsetAsync(evaluated.get(), 0, n * sizeof(Key), s));
    }
    evaluate<<<grid, kThreads, 0, s>>>(args, options.prune ? keys.get() : nullptr, least.get(),
                                       best.get(), evaluated.get());
    PARTGRASP_CUDA_CHECK(cudaGetLastError());
    PARTGRASP_CUDA_CHECK(
        cudaMemcpyAsync(host_best.data(), best.get(), n * sizeof(Key), cudaMemcpyDeviceToHost, s));
    PARTGRASP_CUDA_CHECK(cudaMemcpyAsync(host_evaluated.data(), evaluated.get(),
                                         n * sizeof(unsigned long long), cudaMemcpyDeviceToHost,
                                         s));
    PARTGRASP_CUDA_CHECK(cudaStreamSynchronize(s));
    for (std::size_t k = 0; k < n; ++k) {
      out[q0 + k] = {int(host_best[k] & 0xffffffffull), int(host_best[k] >> 32)};
      if (stats != nullptr) stats->evaluated += std::int64_t(host_evaluated[k]);
    }
  }
  return out;
}

}  // namespace partgrasp
