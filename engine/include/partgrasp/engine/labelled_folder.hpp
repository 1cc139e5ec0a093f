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

// Optional part names of a category folder: DIR/<category>/parts.tsv, one part per line,
// "NAME<TAB>R<TAB>G<TAB>B" (0..255), '#' starts a comment line. The clouds' RGB label colours
// then read as these names instead of "#rrggbb" (partgrasp synth objects writes the file).
inline constexpr const char* kPartNamesFile = "parts.tsv";

// The part names of `category_dir`, or an empty set when it has no parts.tsv. Throws ParseError
// naming the file and line for a malformed line, a colour out of range, white (the background),
// or a name or colour given twice.
LabelSet read_part_names(const std::filesystem::path& category_dir);

// Writes `labels` as `category_dir`/parts.tsv (atomically).
void write_part_names(const std::filesystem::path& category_dir, const LabelSet& labels);

// Reads one entry with `options` (read_cloud_file()).
CloudFile load_labelled_cloud(const LabelledCloudEntry& entry,
                              const CloudReadOptions& options = labelled_cloud_options());

}  // namespace partgrasp
