#include "partgrasp/engine/labelled_folder.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <system_error>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

namespace {

// The cloud name of a file called "<name>.pcd" or "<name>.pcd.gz" (any case), or "".
std::string cloud_name(const std::string& file) {
  auto ends_with = [&](std::string_view suffix) {
    if (file.size() <= suffix.size()) return false;
    for (std::size_t k = 0; k < suffix.size(); ++k) {
      const char c = file[file.size() - suffix.size() + k];
      if (static_cast<char>(std::tolower(static_cast<unsigned char>(c))) != suffix[k]) return false;
    }
    return true;
  };
  if (ends_with(".pcd")) return file.substr(0, file.size() - 4);
  if (ends_with(".pcd.gz")) return file.substr(0, file.size() - 7);
  return {};
}

}  // namespace

std::vector<LabelledCloudEntry> list_labelled_folder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw ParseError(dir.string(), 0,
                     "cannot open the folder (expected DIR/<category>/<name>.pcd)");
  std::vector<LabelledCloudEntry> out;
  fs::directory_iterator categories(dir, ec);
  if (ec) throw ParseError(dir.string(), 0, "cannot open the folder: " + ec.message());
  for (const fs::directory_entry& cat : categories) {
    const std::string category = cat.path().filename().string();
    if (category.empty() || category[0] == '.' || !cat.is_directory(ec)) continue;
    fs::directory_iterator files(cat.path(), ec);
    if (ec) throw ParseError(cat.path().string(), 0, "cannot open the folder: " + ec.message());
    for (const fs::directory_entry& f : files) {
      const std::string file = f.path().filename().string();
      if (file.empty() || file[0] == '.' || !f.is_regular_file(ec)) continue;
      std::string name = cloud_name(file);
      if (name.empty()) continue;
      out.push_back({category, std::move(name), f.path()});
    }
  }
  // spec Q19: sort by name so that results do not depend on directory order.
  std::sort(out.begin(), out.end(), [](const LabelledCloudEntry& a, const LabelledCloudEntry& b) {
    if (a.category != b.category) return a.category < b.category;
    if (a.name != b.name) return a.name < b.name;
    return a.path < b.path;
  });
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].category == out[i - 1].category && out[i].name == out[i - 1].name)
      throw InvalidInput(dir.string() + ": category " + out[i].category + " holds both " +
                         out[i - 1].path.filename().string() + " and " +
                         out[i].path.filename().string() + "; keep one");
  return out;
}

CloudReadOptions labelled_cloud_options(LabelColorMode mode) {
  CloudReadOptions o;
  o.label_colors = mode;
  o.allow_missing_normals = true;
  return o;
}

CloudFile load_labelled_cloud(const LabelledCloudEntry& entry, const CloudReadOptions& options) {
  return read_cloud_file(entry.path, options);
}

LabelSet read_part_names(const fs::path& category_dir) {
  const fs::path path = category_dir / kPartNamesFile;
  LabelSet labels;
  std::error_code ec;
  if (!fs::exists(path, ec)) return labels;
  std::ifstream in(path);
  if (!in) throw ParseError(path.string(), 0, "cannot open the file");
  std::string line;
  for (std::int64_t number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name;
    int rgb[3] = {-1, -1, -1};
    std::string rest;
    if (!(fields >> name >> rgb[0] >> rgb[1] >> rgb[2]) || (fields >> rest))
      throw ParseError(
          path.string(), number,
          "expected 'NAME R G B' (a part name and three integers 0..255), got '" + line + "'");
    for (int v : rgb)
      if (v < 0 || v > 255)
        throw ParseError(path.string(), number,
                         "colour channel " + std::to_string(v) + " outside 0..255");
    if (rgb[0] == 255 && rgb[1] == 255 && rgb[2] == 255)
      throw ParseError(path.string(), number,
                       "part '" + name + "' is white, the colour of unlabelled points");
    if (labels.find(name) >= 0)
      throw ParseError(path.string(), number, "part '" + name + "' is named twice");
    const auto r = std::uint8_t(rgb[0]), g = std::uint8_t(rgb[1]), b = std::uint8_t(rgb[2]);
    if (labels.find_color(r, g, b) >= 0)
      throw ParseError(path.string(), number,
                       "part '" + name + "' has the colour of part '" +
                           labels.entries[labels.find_color(r, g, b)].name + "'");
    labels.add(name, r, g, b);
  }
  return labels;
}

void write_part_names(const fs::path& category_dir, const LabelSet& labels) {
  write_atomically(category_dir / kPartNamesFile, [&](std::ostream& out) {
    out << "# part names of the RGB label colours of the clouds in this folder\n";
    for (const LabelSet::Entry& e : labels.entries)
      out << e.name << '\t' << int(e.rgb[0]) << '\t' << int(e.rgb[1]) << '\t' << int(e.rgb[2])
          << '\n';
  });
}

}  // namespace partgrasp
