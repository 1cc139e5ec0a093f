// No reader trusts a header (issue 10): a file of about 100 bytes that claims 2^40 vertices,
// points, pixels or images is refused with a ParseError before anything of that size is
// allocated. This program replaces the global operator new to count the bytes each read has live
// at its peak, and asserts a few MB; the time each refusal takes is printed (and recorded as a
// test property), never asserted.
#include <malloc.h>
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <new>
#include <string>

#include <gtest/gtest.h>
#include <zlib.h>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/depth_png.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "test_support.hpp"

namespace {

// Bytes handed out by operator new and not yet deleted, and the most of them at any moment.
std::atomic<std::size_t> g_live{0};
std::atomic<std::size_t> g_peak{0};

void* counted(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  const std::size_t live = g_live += malloc_usable_size(p);
  std::size_t peak = g_peak.load();
  while (live > peak && !g_peak.compare_exchange_weak(peak, live)) {
  }
  return p;
}

void uncounted(void* p) {
  if (p == nullptr) return;
  g_live -= malloc_usable_size(p);
  std::free(p);
}

std::size_t round_up(std::size_t n, std::size_t a) {
  return (n + a - 1) / a * a;
}

}  // namespace

void* operator new(std::size_t n) {
  return counted(std::malloc(n == 0 ? 1 : n));
}
void* operator new[](std::size_t n) {
  return counted(std::malloc(n == 0 ? 1 : n));
}
void* operator new(std::size_t n, std::align_val_t a) {
  return counted(std::aligned_alloc(std::size_t(a), round_up(n == 0 ? 1 : n, std::size_t(a))));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted(std::aligned_alloc(std::size_t(a), round_up(n == 0 ? 1 : n, std::size_t(a))));
}
void operator delete(void* p) noexcept {
  uncounted(p);
}
void operator delete[](void* p) noexcept {
  uncounted(p);
}
void operator delete(void* p, std::size_t) noexcept {
  uncounted(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  uncounted(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  uncounted(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  uncounted(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  uncounted(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  uncounted(p);
}

namespace partgrasp {
namespace {

constexpr std::size_t kAllowedPeakBytes = std::size_t{4} << 20;  // "a few MB"

// A header with `claim` in it, padded (with bytes the format allows there) to `size` bytes.
std::string padded(std::string head, std::size_t size, char pad) {
  if (head.size() < size) head.append(size - head.size(), pad);
  return head;
}

std::string big_endian(std::uint32_t v) {
  return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

std::string png_chunk(const std::string& type, const std::string& data) {
  const std::string body = type + data;
  const auto crc = std::uint32_t(
      crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(body.data()), uInt(body.size())));
  return big_endian(std::uint32_t(data.size())) + body + big_endian(crc);
}

struct Measured {
  std::string what;  // the error's message
  std::size_t peak_bytes = 0;
  double seconds = 0;
};

// Reads the file, expecting a ParseError naming it; measures the peak of operator new's live
// bytes above what was live before, and the time.
Measured read_expecting_refusal(const std::filesystem::path& path,
                                const std::function<void(const std::filesystem::path&)>& read) {
  Measured m;
  const std::size_t before = g_live.load();
  g_peak = before;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    read(path);
    ADD_FAILURE() << path << " was read without an error";
  } catch (const ParseError& e) {
    m.what = e.what();
    EXPECT_EQ(e.file(), path.string());
  }
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.peak_bytes = g_peak.load() - before;
  return m;
}

struct Case {
  const char* name;    // file name; its extension picks the reader
  std::string bytes;   // about 100 bytes
  std::string expect;  // a fragment of the error message
  std::function<void(const std::filesystem::path&)> read;
};

// The readers, each with a ~100-byte file claiming `claim` elements.
std::vector<Case> cases(std::uint64_t claim) {
  const std::string n = std::to_string(claim);
  const auto mesh = [](const std::filesystem::path& p) { read_mesh(p); };
  const auto cloud = [](const std::filesystem::path& p) { read_cloud(p); };
  const std::string ply_head = "ply\nformat ascii 1.0\nelement vertex " + n +
                               "\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string pcd_head =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      "COUNT 1 1 1\nWIDTH " +
      n + "\nHEIGHT 1\nPOINTS " + n + "\n";

  std::vector<Case> all;
  all.push_back({"vertices.off", padded("OFF\n" + n + " 1 0\n", 100, '0'), n, mesh});
  all.push_back(
      {"faces.off", padded("OFF\n3 " + n + " 0\n0 0 0\n1 0 0\n0 1 0\n", 100, ' '), n, mesh});
  all.push_back({"ascii.ply", padded(ply_head + "end_header\n", 100, '0'), n, mesh});
  std::string binary_ply = ply_head + "end_header\n";
  binary_ply.replace(binary_ply.find("ascii"), 5, "binary_little_endian");
  all.push_back({"binary.ply", padded(binary_ply, 100, '\0'), n, mesh});
  all.push_back({"cloud.ply", padded(binary_ply, 100, '\0'), n, cloud});
  all.push_back({"ascii.pcd", padded(pcd_head + "DATA ascii\n", 100, '0'), n, cloud});
  all.push_back({"binary.pcd", padded(pcd_head + "DATA binary\n", 100, '\0'), n, cloud});
  // A part dataset whose header says it is `claim` bytes long.
  std::string dataset = "PGPARTDS";
  const std::uint32_t version = PartDataset::kFormatVersion, flags = 0;
  dataset.append(reinterpret_cast<const char*>(&version), 4);
  dataset.append(reinterpret_cast<const char*>(&flags), 4);
  dataset.append(reinterpret_cast<const char*>(&claim), 8);
  all.push_back({"claims.pgds", padded(dataset, 100, '\0'), "the file is truncated",
                 [](const std::filesystem::path& p) { load_part_dataset(p); }});
  return all;
}

// Claims that are not element counts: sizes of a compressed block and of an image.
std::vector<Case> size_cases() {
  std::vector<Case> all;
  // binary_compressed: one point, but the block claims 4 GiB uncompressed.
  std::string compressed =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      "COUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {8, 0xFFFFFFFFu};
  compressed.append(reinterpret_cast<const char*>(sizes), 8);
  all.push_back({"compressed.pcd", padded(compressed, 130, '\0'), "4294967295",
                 [](const std::filesystem::path& p) { read_cloud(p); }});
  // A 16-bit PNG whose IHDR claims 2^31 - 1 squared pixels.
  const std::string ihdr =
      big_endian(0x7FFFFFFFu) + big_endian(0x7FFFFFFFu) + std::string{char(16), 0, 0, 0, 0};
  std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + png_chunk("IHDR", ihdr) +
                    png_chunk("IDAT", std::string(20, '\0')) + png_chunk("IEND", "");
  all.push_back({"depth.png", png, "cannot come from a file of",
                 [](const std::filesystem::path& p) { read_depth_png(p); }});
  return all;
}

void expect_all_refused(const std::vector<Case>& all) {
  test::TempDir dir;
  std::printf("%-16s %6s %12s %10s  %s\n", "file", "bytes", "peak alloc", "time", "error");
  for (const Case& c : all) {
    SCOPED_TRACE(c.name);
    const std::filesystem::path path = dir / c.name;
    test::write_text(path, c.bytes);
    const Measured m = read_expecting_refusal(path, c.read);
    EXPECT_NE(m.what.find(c.expect), std::string::npos) << m.what;
    EXPECT_LT(m.peak_bytes, kAllowedPeakBytes) << m.what;
    std::printf("%-16s %6zu %10zu B %8.3f ms  %s\n", c.name, c.bytes.size(), m.peak_bytes,
                m.seconds * 1e3, m.what.substr(m.what.find(':') + 1).c_str());
    ::testing::Test::RecordProperty(std::string(c.name) + "_peak_bytes", int(m.peak_bytes));
    ::testing::Test::RecordProperty(std::string(c.name) + "_microseconds", int(m.seconds * 1e6));
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("max resident set of this test process: %ld kB\n", usage.ru_maxrss);
}

TEST(HeaderBounds, TwoToTheFortyElementsAreRefusedBeforeAllocating) {
  expect_all_refused(cases(std::uint64_t{1} << 40));
}

TEST(HeaderBounds, ClaimsThatFitAnIndexAreBoundedByTheFileSize) {
  // 2^31 - 1 passes any "fits in 32 bits" check; only the bytes actually left can refuse it.
  expect_all_refused(cases(0x7FFFFFFFu));
}

TEST(HeaderBounds, BlockAndImageSizesAreBoundedByTheFileSize) {
  expect_all_refused(size_cases());
}

TEST(HeaderBounds, TheCounterSeesLargeAllocations) {
  // The measurement itself: a reader that did allocate per its header would be caught.
  const std::size_t before = g_live.load();
  g_peak = before;
  {
    std::vector<char> v(std::size_t{8} << 20, 1);
    asm volatile("" : : "g"(v.data()) : "memory");  // keep the allocation
  }
  EXPECT_GE(g_peak.load() - before, std::size_t{8} << 20);
  EXPECT_EQ(g_live.load(), before);
}

}  // namespace
}  // namespace partgrasp
