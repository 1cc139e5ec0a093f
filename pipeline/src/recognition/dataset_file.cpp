// The part dataset file (part_dataset.hpp), format version 3:
//   header   "PGPARTDS", u32 format version, u32 flags (0), u64 file size in bytes;
//   metadata u32 length + JSON (parameters, categories, clouds), zero-padded to 8 bytes;
//   images   u64 count, then per image a fixed record (kImageBytes) of where its arrays are;
//   arrays   four flat tables, each a u64 count and its elements as they are in memory (Slab,
//            Run, LabelRun, u32 label-row offsets), each starting 8-byte aligned;
//   trailer  u32 CRC-32 (zlib's) of every byte before it.
// Little-endian. The arrays are not copied on load: the file is memory-mapped read-only
// (engine/mapped_file.hpp) and every image's SlabSet and LabelRunImage view its slice of the
// mapping, so processes that open the same file share one copy of it. The size and the checksum
// are checked before anything else is parsed, so a truncated or damaged file is named as such
// instead of failing somewhere in the middle; every count is bounded by the bytes left, and every
// slice and slab is checked against its table before the search may follow it.
#include <bit>
#include <cstring>
#include <fstream>
#include <sstream>

#include <zlib.h>
#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mapped_file.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

constexpr char kMagic[8] = {'P', 'G', 'P', 'A', 'R', 'T', 'D', 'S'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8;
constexpr std::size_t kTrailerBytes = 4;
constexpr std::size_t kAlign = 8;
// One image record: cloud, view; per direction: direction, lines, length, slab first/count, run
// first/count; label width, height, label-run first/count, first label-row offset.
constexpr std::size_t kSlabSetRecordBytes = 4 + 4 + 4 + 8 + 4 + 8 + 4;
constexpr std::size_t kImageBytes = 4 + 4 + 2 * kSlabSetRecordBytes + 4 + 4 + 8 + 4 + 8;
static_assert(std::endian::native == std::endian::little,
              "the dataset file stores its arrays as they are in memory, little-endian");

std::uint32_t crc32_update(std::uint32_t crc, std::string_view bytes) {
  uLong c = crc;
  // zlib takes uInt lengths; feed large files in pieces.
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, std::size_t{1} << 30);
    c = crc32(c, reinterpret_cast<const Bytef*>(bytes.data() + at), uInt(n));
    at += n;
  }
  return std::uint32_t(c);
}

std::uint32_t crc32_of(std::string_view bytes) {
  return crc32_update(std::uint32_t(crc32(0L, Z_NULL, 0)), bytes);
}

std::string rebuild_hint(const std::string& file) {
  return "; rebuild it with `partgrasp dataset build --from SOURCE --out " + file + "`";
}

// Writes fields and arrays to a stream (or, without one, only counts them: the first pass that
// sizes the file for its header) and keeps the checksum of everything written.
class Writer {
 public:
  explicit Writer(std::ostream* out) : out_(out), crc_(crc32_of({})) {}
  template <typename T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  void bytes(const void* p, std::size_t n) {
    if (out_ != nullptr) {
      out_->write(static_cast<const char*>(p), std::streamsize(n));
      crc_ = crc32_update(crc_, {static_cast<const char*>(p), n});
    }
    written_ += n;
  }
  template <typename T>
  void array(const SharedArray<T>& a) {
    bytes(a.data(), a.size() * sizeof(T));
  }
  void pad() {
    static constexpr char zeros[kAlign] = {};
    bytes(zeros, (kAlign - written_ % kAlign) % kAlign);
  }
  std::uint64_t written() const { return written_; }
  std::uint32_t crc() const { return crc_; }

 private:
  std::ostream* out_;
  std::uint64_t written_ = 0;
  std::uint32_t crc_;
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
  // Skips the zero padding up to the next 8-byte boundary.
  void pad(const std::string& element) {
    const std::size_t n = (kAlign - pos_ % kAlign) % kAlign;
    for (char c : take(n, element))
      if (c != 0) fail(element, "non-zero padding");
  }
  // `count` elements of T as they lie in the file (the position is 8-byte aligned).
  template <typename T>
  std::span<const T> elements(std::uint64_t count, const std::string& element) {
    const std::string_view raw = take(count * sizeof(T), element);
    return {reinterpret_cast<const T*>(raw.data()), std::size_t(count)};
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

// Where one image's arrays are in the four tables.
struct SlabSetRecord {
  std::uint32_t direction = 0;
  std::int32_t lines = 0, length = 0;
  std::uint64_t slab_first = 0;
  std::uint32_t slab_count = 0;
  std::uint64_t run_first = 0;
  std::uint32_t run_count = 0;
};

struct ImageRecord {
  std::int32_t cloud = 0, view = 0;
  SlabSetRecord rows, cols;
  std::int32_t label_width = 0, label_height = 0;
  std::uint64_t label_run_first = 0;
  std::uint32_t label_run_count = 0;
  std::uint64_t label_offset_first = 0;  // label_height + 1 entries
};

// The offsets of every table while writing: each image's arrays follow the previous image's.
struct TableSizes {
  std::uint64_t slabs = 0, runs = 0, label_runs = 0, label_offsets = 0;
};

void put_slab_set_record(Writer& w, const SlabSet& s, TableSizes& at) {
  w.put(std::uint32_t(s.direction));
  w.put(std::int32_t(s.lines));
  w.put(std::int32_t(s.length));
  w.put(at.slabs);
  w.put(std::uint32_t(s.slabs.size()));
  w.put(at.runs);
  w.put(std::uint32_t(s.runs.size()));
  at.slabs += s.slabs.size();
  at.runs += s.runs.size();
}

SlabSetRecord get_slab_set_record(Reader& r, const std::string& element) {
  SlabSetRecord s;
  s.direction = r.get<std::uint32_t>(element);
  s.lines = r.get<std::int32_t>(element);
  s.length = r.get<std::int32_t>(element);
  s.slab_first = r.get<std::uint64_t>(element);
  s.slab_count = r.get<std::uint32_t>(element);
  s.run_first = r.get<std::uint64_t>(element);
  s.run_count = r.get<std::uint32_t>(element);
  return s;
}

// Writes the whole file to `out`, or only counts its bytes when `out` is null; returns the size.
std::uint64_t write_file(const PartDataset& ds, const std::string& json, std::uint64_t file_size,
                         std::ostream* out) {
  Writer w(out);
  w.bytes(kMagic, sizeof kMagic);
  w.put(PartDataset::kFormatVersion);
  w.put(std::uint32_t(0));
  w.put(file_size);
  w.put(std::uint32_t(json.size()));
  w.bytes(json.data(), json.size());
  w.pad();
  w.put(std::uint64_t(ds.images.size()));
  TableSizes at;
  for (const DatasetImage& im : ds.images) {
    w.put(im.cloud);
    w.put(im.view);
    put_slab_set_record(w, im.slabs.rows, at);
    put_slab_set_record(w, im.slabs.cols, at);
    w.put(std::int32_t(im.labels.width));
    w.put(std::int32_t(im.labels.height));
    w.put(at.label_runs);
    w.put(std::uint32_t(im.labels.runs.size()));
    w.put(at.label_offsets);
    at.label_runs += im.labels.runs.size();
    at.label_offsets += im.labels.offsets.size();
  }
  w.pad();
  w.put(at.slabs);
  for (const DatasetImage& im : ds.images) {
    w.array(im.slabs.rows.slabs);
    w.array(im.slabs.cols.slabs);
  }
  w.pad();
  w.put(at.runs);
  for (const DatasetImage& im : ds.images) {
    w.array(im.slabs.rows.runs);
    w.array(im.slabs.cols.runs);
  }
  w.pad();
  w.put(at.label_runs);
  for (const DatasetImage& im : ds.images) w.array(im.labels.runs);
  w.pad();
  w.put(at.label_offsets);
  for (const DatasetImage& im : ds.images) w.array(im.labels.offsets);
  w.pad();
  const std::uint32_t crc = w.crc();
  w.put(crc);
  return w.written();
}

// A table: its count (bounded by the bytes left), then its elements, viewed in place.
template <typename T>
SharedArray<T> read_table(Reader& r, const std::string& element,
                          const std::shared_ptr<const void>& owner) {
  r.pad(element);
  const auto count = r.count<std::uint64_t>(element, sizeof(T));
  return SharedArray<T>(r.elements<T>(count, element), owner);
}

// `count` entries from `first` of `table`, or a ParseError naming `element`.
template <typename T>
SharedArray<T> slice(const Reader& r, const SharedArray<T>& table, std::uint64_t first,
                     std::uint64_t count, const std::string& element,
                     const std::shared_ptr<const void>& owner) {
  if (first > table.size() || count > table.size() - first)
    r.fail(element, "entries " + std::to_string(first) + ".." + std::to_string(first + count) +
                        " outside the table of " + std::to_string(table.size()));
  return SharedArray<T>(table.span().subspan(first, count), owner);
}

SlabSet make_slab_set(const Reader& r, const SlabSetRecord& rec, const SharedArray<Slab>& slabs,
                      const SharedArray<Run>& runs, const std::string& element,
                      const std::shared_ptr<const void>& owner) {
  SlabSet s;
  if (rec.direction > 1)
    r.fail(element, "direction " + std::to_string(rec.direction) + ", expected 0 or 1");
  s.direction = Direction(rec.direction);
  s.lines = rec.lines;
  s.length = rec.length;
  if (s.lines < 0 || s.lines > 32000 || s.length < 0 || s.length > 32000)
    r.fail(element, "image size out of range");
  if (rec.slab_count > std::uint32_t(kMaxSlabs))
    r.fail(element,
           std::to_string(rec.slab_count) + " slabs, at most " + std::to_string(kMaxSlabs));
  s.slabs = slice(r, slabs, rec.slab_first, rec.slab_count, element + " slabs", owner);
  s.runs = slice(r, runs, rec.run_first, rec.run_count, element + " runs", owner);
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

void parse_metadata(Reader& r, PartDataset& ds) {
  const auto json_size = r.get<std::uint32_t>("metadata");
  const std::string_view json = r.take(json_size, "metadata");
  try {
    const nlohmann::json meta = nlohmann::json::parse(json);
    ds.params = bish_pa_params_from_json(meta.at("params").dump(), "params");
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
}

// The body after the header, up to (not including) the trailer. `owner` keeps the bytes alive.
PartDataset parse_body(Reader& r, const std::shared_ptr<const void>& owner) {
  PartDataset ds;
  parse_metadata(r, ds);
  r.pad("metadata");
  const auto count = r.count<std::uint64_t>("image table", kImageBytes);
  std::vector<ImageRecord> records(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::string element = "image " + std::to_string(i);
    ImageRecord& rec = records[i];
    rec.cloud = r.get<std::int32_t>(element);
    rec.view = r.get<std::int32_t>(element);
    rec.rows = get_slab_set_record(r, element + " rows");
    rec.cols = get_slab_set_record(r, element + " cols");
    rec.label_width = r.get<std::int32_t>(element);
    rec.label_height = r.get<std::int32_t>(element);
    rec.label_run_first = r.get<std::uint64_t>(element);
    rec.label_run_count = r.get<std::uint32_t>(element);
    rec.label_offset_first = r.get<std::uint64_t>(element);
  }
  const auto slabs = read_table<Slab>(r, "slab table", owner);
  const auto runs = read_table<Run>(r, "run table", owner);
  const auto label_runs = read_table<LabelRun>(r, "label run table", owner);
  const auto label_offsets = read_table<std::uint32_t>(r, "label offset table", owner);
  r.pad("end");
  if (!r.at_end()) r.fail("end", "unexpected bytes after the last table");

  ds.images.resize(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::string element = "image " + std::to_string(i);
    const ImageRecord& rec = records[i];
    DatasetImage& im = ds.images[i];
    im.cloud = rec.cloud;
    im.view = rec.view;
    im.slabs.rows = make_slab_set(r, rec.rows, slabs, runs, element + " rows", owner);
    im.slabs.cols = make_slab_set(r, rec.cols, slabs, runs, element + " cols", owner);
    if (rec.label_width != ds.params.image_size || rec.label_height != ds.params.image_size)
      r.fail(element, "label image size differs from the parameters' image size");
    im.labels.width = rec.label_width;
    im.labels.height = rec.label_height;
    im.labels.runs = slice(r, label_runs, rec.label_run_first, rec.label_run_count,
                           element + " label runs", owner);
    im.labels.offsets =
        slice(r, label_offsets, rec.label_offset_first, std::uint64_t(rec.label_height) + 1,
              element + " label offsets", owner);
    const auto& offsets = im.labels.offsets;
    if (offsets.front() != 0 || offsets.back() != im.labels.runs.size() ||
        !std::is_sorted(offsets.begin(), offsets.end()))
      r.fail(element, "label run offsets inconsistent");
    for (const LabelRun& run : im.labels.runs)
      if (run.first < 0 || run.first > run.last || run.last >= im.labels.width || run.label < 0)
        r.fail(element, "label run out of range");
  }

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

// Checks the header, the size and the checksum of `data`, then parses it; `owner` keeps `data`
// alive (the mapping, or a copy), and the dataset's arrays share it.
PartDataset parse_checked(std::string_view data, const std::string& file,
                          const std::shared_ptr<const void>& owner) {
  Reader r(data, file);
  const std::string hint = rebuild_hint(file);
  const std::size_t magic_bytes = std::min(data.size(), sizeof kMagic);
  if (magic_bytes > 0 && std::memcmp(data.data(), kMagic, magic_bytes) != 0)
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
  return parse_body(body, owner);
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
  // Two passes: one counts the bytes for the header, one streams the file (nothing is held in
  // memory but the dataset itself).
  const std::uint64_t size = write_file(ds, json, 0, nullptr);
  write_atomically(path, [&](std::ostream& out) { write_file(ds, json, size, &out); });
}

PartDataset load_part_dataset(const std::filesystem::path& path) {
  const std::shared_ptr<const MappedFile> file = MappedFile::open(path);
  return parse_checked(file->bytes(), path.string(), file);
}

PartDataset parse_part_dataset(std::string_view data, const std::string& file) {
  // A copy, 8-byte aligned as a mapping is, that the dataset's arrays keep alive.
  auto copy = std::make_shared<std::vector<std::uint64_t>>((data.size() + 7) / 8);
  if (!data.empty()) std::memcpy(copy->data(), data.data(), data.size());
  const std::string_view bytes(reinterpret_cast<const char*>(copy->data()), data.size());
  return parse_checked(bytes, file, copy);
}

}  // namespace partgrasp
