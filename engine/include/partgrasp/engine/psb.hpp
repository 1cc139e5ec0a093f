// The labelled Princeton Segmentation Benchmark as stored in shared/data/psb (its README.md):
// categories.tsv (category, semantic, labels), folds.tsv (model, category, fold) and per model
// <Category>/<id>.off.gz (mesh), <id>.seg.gz (one label per face), <id>.vseg.gz (one label per
// vertex). Uncompressed ".off", ".seg", ".vseg" are used instead when present.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

struct PsbCategory {
  std::string name;
  bool semantic = true;             // 0 for Bust, Mech, Bearing: part names not graspable
  std::vector<std::string> labels;  // label names by index
};

struct PsbModel {
  int id = 0;
  std::string category;
  int fold = 0;
};

struct PsbIndex {
  std::vector<PsbCategory> categories;  // in categories.tsv order
  std::vector<PsbModel> models;         // in folds.tsv order

  // nullptr when absent.
  const PsbCategory* find_category(std::string_view name) const;
  const PsbModel* find_model(int id) const;
  // The ids of a category's models, ascending.
  std::vector<int> model_ids(std::string_view category) const;
};

// Reads and checks categories.tsv and folds.tsv of `dir`. Throws ParseError naming the file and
// line: a missing or wrong header, a wrong column count, a bad integer or flag, an empty or
// repeated category or label name, a repeated model, a category in folds.tsv that
// categories.tsv does not list.
PsbIndex read_psb_index(const std::filesystem::path& dir);

// Loads one model: the mesh, face_labels from .seg, vertex_labels from .vseg (from the face
// labels, spec §1.2, when there is no .vseg file), label_set from the category's names with
// default_label_color() colours. Throws InvalidInput for a category or model the index does not
// list, ParseError for a missing file, a label count that differs from the face (vertex) count,
// a non-integer token, or a label outside [0, labels) (.seg) or [-1, labels) (.vseg).
TriMesh load_psb_model(const PsbIndex& index, const std::filesystem::path& dir,
                       std::string_view category, int model_id);

}  // namespace partgrasp
