// The reference's dataset layout (spec §1.1): a folder with one sub-folder per category, each
// holding RGB-labelled PCD clouds, DIR/<category>/<name>.pcd (".pcd.gz" also accepted).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "partgrasp/engine/cloud_io.hpp"

namespace partgrasp {

struct LabelledCloudEntry {
  std::string category;  // the sub-folder's name
  std::string name;      // the file name without ".pcd" / ".pcd.gz"
  std::filesystem::path path;
};

// Every cloud of the folder, sorted by category and then by name (byte order), not in
// directory-iteration order (spec Q19). Hidden entries (".*"), files directly in `dir` and
// files of other types are ignored; a folder without clouds gives an empty list.
// Throws ParseError "cannot open the folder" when `dir` is not a readable folder, InvalidInput
// when one category holds both "<name>.pcd" and "<name>.pcd.gz".
std::vector<LabelledCloudEntry> list_labelled_folder(const std::filesystem::path& dir);

// The options for reading a labelled cloud: labels from colours in `mode` (white is "no
// object"), and normals allowed to be missing (the reference's clouds are XYZRGB; estimate
// them before use, see CloudFile::had_normals).
CloudReadOptions labelled_cloud_options(LabelColorMode mode = LabelColorMode::clean);

// Reads one entry with `options` (read_cloud_file()).
CloudFile load_labelled_cloud(const LabelledCloudEntry& entry,
                              const CloudReadOptions& options = labelled_cloud_options());

}  // namespace partgrasp
