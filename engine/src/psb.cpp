#include "partgrasp/engine/psb.hpp"

#include <algorithm>
#include <system_error>
#include <unordered_set>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/mesh_io.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

namespace {

// Splits a TSV line at every tab (empty columns kept).
void split_tabs(std::string_view line, std::vector<std::string_view>& columns) {
  columns.clear();
  for (;;) {
    const std::size_t tab = line.find('\t');
    columns.push_back(line.substr(0, tab));
    if (tab == std::string_view::npos) return;
    line.remove_prefix(tab + 1);
  }
}

// The next non-blank line of a TSV table, split; false at the end.
bool next_row(LineCursor& cur, std::vector<std::string_view>& columns) {
  std::string_view line;
  while (cur.next(line))
    if (!Tokens(line).empty()) {
      split_tabs(line, columns);
      return true;
    }
  return false;
}

void expect_header(LineCursor& cur, std::vector<std::string_view>& columns,
                   std::initializer_list<std::string_view> names) {
  std::string want;
  for (std::string_view n : names) want += (want.empty() ? "" : "\\t") + std::string(n);
  if (!next_row(cur, columns)) cur.fail("empty table, expected the header '" + want + "'");
  bool same = columns.size() == names.size();
  std::size_t k = 0;
  for (std::string_view n : names) same = same && k < columns.size() && columns[k++] == n;
  if (!same) cur.fail("expected the header '" + want + "'");
}

// ".off" -> the uncompressed file if present, else the ".gz" one.
fs::path pick_file(const fs::path& stem, const std::string& ext) {
  fs::path plain = stem;
  plain += ext;
  std::error_code ec;
  if (fs::exists(plain, ec)) return plain;
  fs::path gz = plain;
  gz += ".gz";
  return gz;
}

// Reads one integer label per token; checks count and range.
std::vector<std::int32_t> read_labels(const fs::path& path, std::size_t expected, const char* per,
                                      int lo, int num_labels, const std::string& category,
                                      const fs::path& mesh_path) {
  const std::string name = path.string();
  const std::string bytes = read_file_bytes(path);
  std::vector<std::int32_t> labels;
  labels.reserve(expected);
  LineCursor cur(bytes, name);
  std::string_view line, t;
  while (cur.next(line)) {
    Tokens tok(line);
    while (tok.next(t)) {
      std::int32_t v;
      if (!parse_number(t, v)) cur.fail(quote_token(t) + " is not an integer label");
      if (v < lo || v >= num_labels)
        cur.fail("label " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
                 std::to_string(num_labels) + "): category " + category + " has " +
                 std::to_string(num_labels) + " labels");
      if (labels.size() == expected)
        cur.fail("more labels than the " + std::to_string(expected) + " " + per + "s of " +
                 mesh_path.string());
      labels.push_back(v);
    }
  }
  if (labels.size() != expected)
    throw ParseError(name, 0,
                     std::to_string(labels.size()) + " labels, expected " +
                         std::to_string(expected) + " (one per " + per + " of " +
                         mesh_path.string() + ")");
  return labels;
}

}  // namespace

const PsbCategory* PsbIndex::find_category(std::string_view name) const {
  for (const PsbCategory& c : categories)
    if (c.name == name) return &c;
  return nullptr;
}

const PsbModel* PsbIndex::find_model(int id) const {
  for (const PsbModel& m : models)
    if (m.id == id) return &m;
  return nullptr;
}

std::vector<int> PsbIndex::model_ids(std::string_view category) const {
  std::vector<int> ids;
  for (const PsbModel& m : models)
    if (m.category == category) ids.push_back(m.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

PsbIndex read_psb_index(const fs::path& dir) {
  PsbIndex index;
  std::vector<std::string_view> col;
  {
    const fs::path path = dir / "categories.tsv";
    const std::string bytes = read_file_bytes(path);
    LineCursor cur(bytes, path.string());
    expect_header(cur, col, {"category", "semantic", "labels"});
    while (next_row(cur, col)) {
      if (col.size() != 3)
        cur.fail(std::to_string(col.size()) + " columns, expected 3 (category, semantic, labels)");
      PsbCategory c;
      c.name = col[0];
      if (c.name.empty()) cur.fail("empty category name");
      if (index.find_category(c.name)) cur.fail("category " + c.name + " is listed twice");
      if (col[1] != "0" && col[1] != "1")
        cur.fail("semantic " + quote_token(col[1]) + ", expected 0 or 1");
      c.semantic = col[1] == "1";
      std::string_view rest = col[2];
      for (;;) {
        const std::size_t comma = rest.find(',');
        const std::string_view label = rest.substr(0, comma);
        if (label.empty() || label.find_first_of(" \t\r") != std::string_view::npos)
          cur.fail("category " + c.name + ": bad label name " + quote_token(label) + " in " +
                   quote_token(col[2]));
        if (std::find(c.labels.begin(), c.labels.end(), label) != c.labels.end())
          cur.fail("category " + c.name + ": label " + std::string(label) + " is listed twice");
        c.labels.emplace_back(label);
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
      }
      index.categories.push_back(std::move(c));
    }
  }
  {
    const fs::path path = dir / "folds.tsv";
    const std::string bytes = read_file_bytes(path);
    LineCursor cur(bytes, path.string());
    expect_header(cur, col, {"model", "category", "fold"});
    std::unordered_set<int> seen;
    while (next_row(cur, col)) {
      if (col.size() != 3)
        cur.fail(std::to_string(col.size()) + " columns, expected 3 (model, category, fold)");
      PsbModel m;
      if (!parse_number(col[0], m.id) || m.id < 0)
        cur.fail("model " + quote_token(col[0]) + ", expected a non-negative integer id");
      if (!seen.insert(m.id).second) cur.fail("model " + std::to_string(m.id) + " is listed twice");
      m.category = col[1];
      if (!index.find_category(m.category))
        cur.fail("unknown category " + quote_token(col[1]) + " (not in categories.tsv)");
      if (!parse_number(col[2], m.fold) || m.fold < 0)
        cur.fail("fold " + quote_token(col[2]) + ", expected a non-negative integer");
      index.models.push_back(std::move(m));
    }
  }
  return index;
}

TriMesh load_psb_model(const PsbIndex& index, const fs::path& dir, std::string_view category,
                       int model_id) {
  const PsbCategory* cat = index.find_category(category);
  if (!cat) throw InvalidInput("PSB: unknown category " + quote_token(category));
  const PsbModel* model = index.find_model(model_id);
  if (!model || model->category != category)
    throw InvalidInput("PSB: model " + std::to_string(model_id) + " is not listed for category " +
                       cat->name + " in folds.tsv");
  const fs::path stem = dir / cat->name / std::to_string(model_id);
  const fs::path mesh_path = pick_file(stem, ".off");
  TriMesh mesh = read_mesh(mesh_path);
  const int n = static_cast<int>(cat->labels.size());
  for (const std::string& label : cat->labels) mesh.label_set.add(label);
  mesh.face_labels =
      read_labels(pick_file(stem, ".seg"), mesh.num_faces(), "face", 0, n, cat->name, mesh_path);
  const fs::path vseg = pick_file(stem, ".vseg");
  std::error_code ec;
  if (fs::exists(vseg, ec))
    mesh.vertex_labels =
        read_labels(vseg, mesh.num_vertices(), "vertex", -1, n, cat->name, mesh_path);
  else
    mesh.vertex_labels = vertex_labels_from_faces(mesh);
  return mesh;
}

}  // namespace partgrasp
