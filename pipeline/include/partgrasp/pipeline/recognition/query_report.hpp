// One query through categorisation (and segmentation), and its JSON report: what the categorize
// and segment commands print and batch runs write per input (batch/batch_run.hpp).
#pragma once

#include <optional>
#include <string>

#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

namespace partgrasp {

struct QueryOptions {
  CategorizeOptions categorize;
  SegmentOptions segment;
  std::string backend = "cpu";  // projection backend of the test views
  std::string category;         // segment: the known category; "" = categorise first
};

struct QueryRun {
  bool segmented = false;
  LoadedInput input;
  TestViews views;
  std::optional<Categorization> categorization;  // absent when the category was given
  int category = -1;                             // index into the dataset's categories
  Segmentation segmentation;                     // when segmented
  double load_s = 0;
};

// Loads `input` as the dataset's clouds were made (query_input.hpp), projects its views and
// categorises it. Throws what load_query() throws.
QueryRun categorize_query(const PartDataset& dataset, const std::string& input,
                          const QueryOptions& options);
// The same, then segments it (against options.category when given: InvalidInput naming the
// dataset's categories when it has no such one).
QueryRun segment_query(const PartDataset& dataset, const std::string& input,
                       const QueryOptions& options);

// The report of a run, as JSON text: the command ("categorize" or "segment"), input, dataset
// path, points, category, the scores (when categorised), for a segmentation the label names and
// one label per point, and the stage times ("times_s", which differ between runs).
std::string query_report_json(const PartDataset& dataset, const QueryRun& run,
                              const std::string& input, const std::string& dataset_path,
                              const QueryOptions& options);

}  // namespace partgrasp
