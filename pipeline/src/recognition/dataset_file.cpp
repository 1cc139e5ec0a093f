// The part dataset file (part_dataset.hpp), format version 2:
//   header   "PGPARTDS", u32 format version, u32 flags (0), u64 file size in bytes;
//   body     u32 length + JSON (parameters, categories, clouds), u64 image count, then per image
//            its slabs and label runs;
//   trailer  u32 CRC-32 (zlib's) of every byte before it.
// Little-endian, fixed-width fields written one by one (no struct padding in the file). The size
// and the checksum are checked before anything else is parsed, so a truncated or damaged file is
// named as such instead of failing somewhere in the middle; every count is then bounded by the
// bytes left, so no header makes the reader allocate more than the file could hold.
#include <cstring>
#include <sstream>

#include <zlib.h>
#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

constexpr char kMagic[8] = {'P', 'G', 'P', 'A', 'R', 'T', 'D', 'S'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8;
constexpr std::size_t kTrailerBytes = 4;
// The fewest bytes one element of each table can take in the file (the bound on its count).
constexpr std::size_t kSlabBytes = 7 * 2 + 3 * 4;
constexpr std::size_t kRunBytes = 2 * 2;
constexpr std::size_t kLabelRunBytes = 3 * 2;
constexpr std::size_t kSlabSetBytes = 1 + 4 * 4;
constexpr std::size_t kImageBytes = 2 * 4 + 2 * kSlabSetBytes + 3 * 4 + 4;

std::uint32_t crc32_of(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths; feed large files in pieces.
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, std::size_t{1} << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), uInt(n));
    at += n;
  }
  return std::uint32_t(crc);
}

std::string rebuild_hint(const std::string& file) {
  return "; rebuild it with `partgrasp dataset build --from SOURCE --out " + file + "`";
}

class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  template <typename T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void bytes(const void* p, std::size_t n) {
    out_.write(static_cast<const char*>(p), std::streamsize(n));
  }

 private:
  std::ostream& out_;
};

// Bounds-checked reads; every failure names the file and the element being read.
class Reader {
 public:
  Reader(std::string_view data, std::string file) : data_(data), file_(std::move(file)) {}
  template <typename T>
  T get(const std::string& element) {
    T v;
    need(sizeof v, element);
    std::memcpy(&v, data_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string_view take(std::size_t n, const std::string& element) {
    need(n, element);
    std::string_view s = data_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  // A table size that the bytes left can hold, each entry taking at least `entry_bytes`.
  template <typename T>
  T count(const std::string& element, std::size_t entry_bytes) {
    const T n = get<T>(element);
    if (std::uint64_t(n) > remaining() / entry_bytes)
      fail(element, std::to_string(n) + " entries of at least " + std::to_string(entry_bytes) +
                        " bytes, but only " + std::to_string(remaining()) + " bytes are left");
    return n;
  }
  [[noreturn]] void fail(const std::string& element, const std::string& what) const {
    throw ParseError(file_, 0, element + ": " + what);
  }
  std::size_t remaining() const { return data_.size() - pos_; }
  bool at_end() const { return pos_ == data_.size(); }
  const std::string& file() const { return file_; }

 private:
  void need(std::size_t n, const std::string& element) const {
    if (data_.size() - pos_ < n)
      fail(element, "the file ends early (truncated at byte " + std::to_string(data_.size()) + ")");
  }
  std::string_view data_;
  std::size_t pos_ = 0;
  std::string file_;
};

void write_slab_set(Writer& w, const SlabSet& s) {
  w.put(std::uint8_t(s.direction));
  w.put(std::int32_t(s.lines));
  w.put(std::int32_t(s.length));
  w.put(std::uint32_t(s.slabs.size()));
  for (const Slab& k : s.slabs) {
    for (std::int16_t v : {k.start, k.end, k.rep, k.first, k.last, k.run_count, k.hole_count})
      w.put(v);
    w.put(k.pixels);
    w.put(k.run_offset);
    w.put(k.hole_offset);
  }
  w.put(std::uint32_t(s.runs.size()));
  for (const Run& r : s.runs) {
    w.put(r.first);
    w.put(r.last);
  }
}

SlabSet read_slab_set(Reader& r, const std::string& element) {
  SlabSet s;
  const auto dir = r.get<std::uint8_t>(element);
  if (dir > 1) r.fail(element, "direction " + std::to_string(dir) + ", expected 0 or 1");
  s.direction = Direction(dir);
  s.lines = r.get<std::int32_t>(element);
  s.length = r.get<std::int32_t>(element);
  if (s.lines < 0 || s.lines > 32000 || s.length < 0 || s.length > 32000)
    r.fail(element, "image size out of range");
  const auto count = r.count<std::uint32_t>(element, kSlabBytes);
  if (count > std::uint32_t(kMaxSlabs))
    r.fail(element, std::to_string(count) + " slabs, at most " + std::to_string(kMaxSlabs));
  s.slabs.resize(count);
  for (Slab& k : s.slabs) {
    for (std::int16_t* v :
         {&k.start, &k.end, &k.rep, &k.first, &k.last, &k.run_count, &k.hole_count})
      *v = r.get<std::int16_t>(element);
    k.pixels = r.get<std::int32_t>(element);
    k.run_offset = r.get<std::uint32_t>(element);
    k.hole_offset = r.get<std::uint32_t>(element);
  }
  const auto runs = r.count<std::uint32_t>(element, kRunBytes);
  s.runs.resize(runs);
  for (Run& run : s.runs) {
    run.first = r.get<std::int16_t>(element);
    run.last = r.get<std::int16_t>(element);
  }
  for (std::size_t i = 0; i < s.slabs.size(); ++i) {
    const Slab& k = s.slabs[i];
    const std::string slab = element + " slab " + std::to_string(i);
    if (k.start < 0 || k.start > k.end || k.end >= s.lines || k.rep < k.start || k.rep > k.end)
      r.fail(slab, "line range out of order or outside the image");
    if (k.run_count < 1 || k.hole_count != k.run_count + 1 ||
        std::size_t(k.run_offset) + k.run_count > s.runs.size() ||
        std::size_t(k.hole_offset) + k.hole_count > s.runs.size())
      r.fail(slab, "runs outside the run table");
  }
  return s;
}

// The body after the header, up to (not including) the trailer.
PartDataset parse_body(Reader& r) {
  const auto json_size = r.get<std::uint32_t>("metadata");
  const std::string_view json = r.take(json_size, "metadata");
  PartDataset ds;
  try {
    const nlohmann::json meta = nlohmann::json::parse(json);
    ds.params = bish_pa_params_from_json(meta.at("params").dump(), r.file());
    for (const auto& c : meta.at("categories"))
      ds.categories.push_back({c.at("name").get<std::string>(),
                               c.at("labels").get<std::vector<std::string>>(),
                               c.at("clouds").get<std::vector<std::int32_t>>(),
                               c.at("prototypes").get<std::vector<std::int32_t>>()});
    for (const auto& c : meta.at("clouds"))
      ds.clouds.push_back({c.at("name").get<std::string>(), c.at("category").get<std::int32_t>(),
                           c.at("first_image").get<std::int32_t>(),
                           c.at("image_count").get<std::int32_t>()});
  } catch (const nlohmann::json::exception& e) {
    r.fail("metadata", std::string("bad JSON: ") + e.what());
  } catch (const InvalidInput& e) {
    r.fail("metadata", e.what());
  }
  try {
    validate(ds.params);
  } catch (const InvalidInput& e) {
    r.fail("params", e.what());
  }

  const auto count = r.count<std::uint64_t>("image table", kImageBytes);
  ds.images.resize(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::string element = "image " + std::to_string(i);
    DatasetImage& im = ds.images[i];
    im.cloud = r.get<std::int32_t>(element);
    im.view = r.get<std::int32_t>(element);
    im.slabs.rows = read_slab_set(r, element + " rows");
    im.slabs.cols = read_slab_set(r, element + " cols");
    im.labels.width = r.get<std::int32_t>(element);
    im.labels.height = r.get<std::int32_t>(element);
    if (im.labels.width != ds.params.image_size || im.labels.height != ds.params.image_size)
      r.fail(element, "label image size differs from the parameters' image size");
    if (std::uint64_t(im.labels.height) + 1 > r.remaining() / 4)
      r.fail(element, "the file ends early (truncated label run offsets)");
    const auto runs = r.get<std::uint32_t>(element);
    im.labels.offsets.resize(std::size_t(im.labels.height) + 1);
    for (auto& o : im.labels.offsets) o = r.get<std::uint32_t>(element);
    if (im.labels.offsets.front() != 0 || im.labels.offsets.back() != runs ||
        !std::is_sorted(im.labels.offsets.begin(), im.labels.offsets.end()))
      r.fail(element, "label run offsets inconsistent");
    if (runs > r.remaining() / kLabelRunBytes) r.fail(element, "label run count out of range");
    im.labels.runs.resize(runs);
    for (LabelRun& run : im.labels.runs) {
      run.first = r.get<std::int16_t>(element);
      run.last = r.get<std::int16_t>(element);
      run.label = r.get<std::int16_t>(element);
      if (run.first < 0 || run.first > run.last || run.last >= im.labels.width || run.label < 0)
        r.fail(element, "label run out of range");
    }
  }
  if (!r.at_end()) r.fail("end", "unexpected bytes after the last image");

  // Cross-references.
  for (std::size_t c = 0; c < ds.clouds.size(); ++c) {
    const DatasetCloud& cl = ds.clouds[c];
    if (cl.category < 0 || cl.category >= int(ds.categories.size()) || cl.first_image < 0 ||
        cl.image_count < 0 || std::uint64_t(cl.first_image) + cl.image_count > count)
      r.fail("cloud " + std::to_string(c), "category or image range out of range");
  }
  for (std::size_t k = 0; k < ds.categories.size(); ++k) {
    const DatasetCategory& cat = ds.categories[k];
    for (auto list : {&cat.clouds, &cat.prototypes})
      for (std::int32_t c : *list)
        if (c < 0 || c >= int(ds.clouds.size()) || ds.clouds[c].category != int(k))
          r.fail("category " + cat.name, "cloud index " + std::to_string(c) + " out of range");
  }
  for (std::uint64_t i = 0; i < count; ++i) {
    const DatasetImage& im = ds.images[i];
    if (im.cloud < 0 || im.cloud >= int(ds.clouds.size()))
      r.fail("image " + std::to_string(i), "cloud index out of range");
    const int labels = int(ds.categories[ds.clouds[im.cloud].category].labels.size());
    for (const LabelRun& run : im.labels.runs)
      if (run.label >= labels)
        r.fail("image " + std::to_string(i), "label " + std::to_string(run.label) +
                                                 " but the category has " + std::to_string(labels));
  }
  return ds;
}

}  // namespace

void save_part_dataset(const PartDataset& ds, const std::filesystem::path& path) {
  nlohmann::json meta;
  meta["partgrasp_version"] = std::string(version());
  meta["params"] = nlohmann::json::parse(to_json(ds.params));
  meta["categories"] = nlohmann::json::array();
  for (const DatasetCategory& c : ds.categories)
    meta["categories"].push_back({{"name", c.name},
                                  {"labels", c.labels},
                                  {"clouds", c.clouds},
                                  {"prototypes", c.prototypes}});
  meta["clouds"] = nlohmann::json::array();
  for (const DatasetCloud& c : ds.clouds)
    meta["clouds"].push_back({{"name", c.name},
                              {"category", c.category},
                              {"first_image", c.first_image},
                              {"image_count", c.image_count}});
  const std::string json = meta.dump();

  // The body first, in memory: the header records its size and the trailer its checksum.
  std::ostringstream body_stream;
  Writer w(body_stream);
  w.put(std::uint32_t(json.size()));
  w.bytes(json.data(), json.size());
  w.put(std::uint64_t(ds.images.size()));
  for (const DatasetImage& im : ds.images) {
    w.put(im.cloud);
    w.put(im.view);
    write_slab_set(w, im.slabs.rows);
    write_slab_set(w, im.slabs.cols);
    w.put(std::int32_t(im.labels.width));
    w.put(std::int32_t(im.labels.height));
    w.put(std::uint32_t(im.labels.runs.size()));
    for (std::uint32_t o : im.labels.offsets) w.put(o);
    for (const LabelRun& r : im.labels.runs) {
      w.put(r.first);
      w.put(r.last);
      w.put(r.label);
    }
  }
  std::ostringstream header_stream;
  Writer h(header_stream);
  h.bytes(kMagic, sizeof kMagic);
  h.put(PartDataset::kFormatVersion);
  h.put(std::uint32_t(0));
  h.put(std::uint64_t(kHeaderBytes + body_stream.view().size() + kTrailerBytes));
  std::string file = std::move(header_stream).str();
  file += body_stream.view();
  const std::uint32_t crc = crc32_of(file);

  write_atomically(path, [&](std::ostream& out) {
    out.write(file.data(), std::streamsize(file.size()));
    Writer(out).put(crc);
  });
}

PartDataset load_part_dataset(const std::filesystem::path& path) {
  return parse_part_dataset(read_file_bytes(path), path.string());
}

PartDataset parse_part_dataset(std::string_view data, const std::string& file) {
  Reader r(data, file);
  const std::string hint = rebuild_hint(file);
  const std::size_t magic_bytes = std::min(data.size(), sizeof kMagic);
  if (std::memcmp(data.data(), kMagic, magic_bytes) != 0)
    r.fail("header", "not a partgrasp part dataset (expected the magic PGPARTDS)");
  r.take(sizeof kMagic, "header");
  const auto format = r.get<std::uint32_t>("header");
  if (format != PartDataset::kFormatVersion)
    r.fail("header", "format version " + std::to_string(format) + ", this build reads version " +
                         std::to_string(PartDataset::kFormatVersion) + hint);
  r.get<std::uint32_t>("header");  // flags, none defined
  const auto size = r.get<std::uint64_t>("header");
  if (data.size() < size)
    r.fail("header", "the file is truncated: " + std::to_string(data.size()) + " of the " +
                         std::to_string(size) + " bytes it was written with" + hint);
  if (data.size() > size)
    r.fail("end", "unexpected bytes after the end: " + std::to_string(data.size()) +
                      " bytes, written with " + std::to_string(size) + hint);
  if (size < kHeaderBytes + kTrailerBytes)
    r.fail("header", "file size " + std::to_string(size) + " is below the header and trailer");
  std::uint32_t stored_crc;
  std::memcpy(&stored_crc, data.data() + data.size() - kTrailerBytes, kTrailerBytes);
  const std::uint32_t crc = crc32_of(data.substr(0, data.size() - kTrailerBytes));
  // The fuzz build (tests/fuzz) skips this one comparison so that mutated files reach the
  // parser behind it; the common convention of libFuzzer and OSS-Fuzz builds.
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  if (crc != stored_crc) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "stored %08x, computed %08x", unsigned(stored_crc),
                  unsigned(crc));
    r.fail("checksum", std::string("the file is corrupted (CRC-32 ") + buf + ")" + hint);
  }
#endif
  // From here on the trailer is not part of the body.
  Reader body(data.substr(0, data.size() - kTrailerBytes), file);
  body.take(kHeaderBytes, "header");
  return parse_body(body);
}

}  // namespace partgrasp
