// BiSH against the reference implementation's own numbers (shared/data/bish-vectors, README
// there): every ordered pair of pairs.tsv (values, Q9 included, and the DP path) and the
// nearest-image winners of search.tsv. The slabs are taken from slabs.tsv, so this checks the
// matching alone, independent of make_slabs().
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/image_search.hpp"
#include "slab_fixtures.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr int kImageSize = 256;  // every vector mask is 256 × 256
constexpr int kTestSlabs = 10, kDataSlabs = 5;

using Row = std::vector<std::string>;

// A tab-separated file with a header line: the header's column names and the rows.
struct Table {
  std::map<std::string, int> column;
  std::vector<Row> rows;
  const std::string& at(const Row& row, const std::string& name) const {
    return row.at(std::size_t(column.at(name)));
  }
};

Row split_tabs(const std::string& line) {
  Row fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, '\t')) fields.push_back(field);
  if (!line.empty() && line.back() == '\t') fields.push_back("");
  return fields;
}

Table read_table(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  Table table;
  std::string line;
  std::getline(in, line);
  const Row header = split_tabs(line);
  for (std::size_t k = 0; k < header.size(); ++k) table.column[header[k]] = int(k);
  while (std::getline(in, line))
    if (!line.empty()) table.rows.push_back(split_tabs(line));
  return table;
}

// "4:3,3:2,…" to (i, j) pairs.
std::vector<std::pair<int, int>> parse_path(const std::string& text) {
  std::vector<std::pair<int, int>> path;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const std::size_t colon = item.find(':');
    path.push_back({std::stoi(item.substr(0, colon)), std::stoi(item.substr(colon + 1))});
  }
  return path;
}

std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> values;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) values.push_back(std::stoi(item));
  return values;
}

// Slab images of every mask at K = 5 and K = 10, from slabs.tsv.
class BishVectors : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto dir = test::bish_vectors_dir();
    if (!dir) GTEST_SKIP() << "shared/data/bish-vectors not present: reference vectors skipped";
    dir_ = *dir;
    const Table slabs = read_table(dir_ / "slabs.tsv");
    // (mask, K, dir) → slabs in k order (the file lists them so; sorted to be sure).
    std::map<std::tuple<int, int, std::string>, std::vector<std::pair<int, test::SlabSpec>>> specs;
    for (const Row& row : slabs.rows) {
      test::SlabSpec spec{std::stoi(slabs.at(row, "start")), std::stoi(slabs.at(row, "end")),
                          std::stoi(slabs.at(row, "rep")),
                          test::parse_runs(slabs.at(row, "rep_line"))};
      specs[{std::stoi(slabs.at(row, "mask_id")), std::stoi(slabs.at(row, "K")),
             slabs.at(row, "dir")}]
          .push_back({std::stoi(slabs.at(row, "k")), spec});
    }
    for (auto& [key, list] : specs) {
      std::sort(list.begin(), list.end(),
                [](const auto& a, const auto& b) { return a.first < b.first; });
      std::vector<test::SlabSpec> ordered;
      for (const auto& [k, spec] : list) ordered.push_back(spec);
      const auto& [mask, K, direction] = key;
      SlabImage& image = images_[{mask, K}];
      // cols are given in plain mask coordinates (README); d is invariant to the reference's
      // mirror, so they are used as they are.
      if (direction == "rows")
        image.rows = test::make_slab_set(Direction::rows, kImageSize, kImageSize, ordered);
      else
        image.cols = test::make_slab_set(Direction::cols, kImageSize, kImageSize, ordered);
    }
  }

  const SlabImage& image(int mask, int K) const { return images_.at({mask, K}); }

  std::filesystem::path dir_;
  std::map<std::pair<int, int>, SlabImage> images_;
};

TEST_F(BishVectors, EveryPairMatchesTheReference) {
  const Table pairs = read_table(dir_ / "pairs.tsv");
  ASSERT_EQ(pairs.rows.size(), 4692u);
  const BishOptions compat{true, true};
  int matched = 0, q9_directions = 0;
  for (const Row& row : pairs.rows) {
    const int test_id = std::stoi(pairs.at(row, "test_id"));
    const int data_id = std::stoi(pairs.at(row, "data_id"));
    const SlabImage& test = image(test_id, kTestSlabs);
    const SlabImage& data = image(data_id, kDataSlabs);
    SCOPED_TRACE("test " + std::to_string(test_id) + " data " + std::to_string(data_id));
    ASSERT_EQ(test.rows.count(), std::stoi(pairs.at(row, "m_rows")));
    ASSERT_EQ(data.rows.count(), std::stoi(pairs.at(row, "n_rows")));
    ASSERT_EQ(test.cols.count(), std::stoi(pairs.at(row, "m_cols")));
    ASSERT_EQ(data.cols.count(), std::stoi(pairs.at(row, "n_cols")));

    const BishMatch match = bish_match(test, data, compat);
    const int value = bish(test, data, compat);
    bool ok = true;
    auto check = [&ok](bool condition) {
      EXPECT_TRUE(condition);
      ok = ok && condition;
    };
    check(match.rows.cost == std::stoi(pairs.at(row, "bish_rows")));
    check(match.cols.cost == std::stoi(pairs.at(row, "bish_cols")));
    check(match.total == std::stoi(pairs.at(row, "bish")));
    check(value == match.total);
    check(test::reference_path(match.rows) == parse_path(pairs.at(row, "path_rows")));
    check(test::reference_path(match.cols) == parse_path(pairs.at(row, "path_cols")));
    for (const auto& [pairing, column] :
         {std::pair{&match.rows, "sigma_rows"}, std::pair{&match.cols, "sigma_cols"}}) {
      const std::string sigma = pairs.at(row, column);
      if (sigma == "-") {
        ++q9_directions;
        continue;
      }
      const std::vector<int> expected = parse_ints(sigma);
      check(int(expected.size()) == pairing->m);
      for (int i = 0; i < pairing->m && i < int(expected.size()); ++i)
        check(pairing->assignment[i] == expected[i]);
    }
    check(bish_lower_bound(test, data, compat) <= value);
    if (ok) ++matched;
  }
  std::printf("bish-vectors: %d of %zu pairs match (values, paths, σ); %d Q9 directions\n", matched,
              pairs.rows.size(), q9_directions);
  EXPECT_EQ(matched, 4692);
  EXPECT_EQ(q9_directions, 386 + 416 + 2 * 324);  // README: m < n in rows, cols, both
}

TEST_F(BishVectors, NearestImageMatchesSearchTsv) {
  const Table search = read_table(dir_ / "search.tsv");
  ASSERT_EQ(search.rows.size(), 20u);
  std::vector<const SlabImage*> bank;
  for (int id = 0; id < 40; ++id) bank.push_back(&image(id, kDataSlabs));
  for (const Row& row : search.rows) {
    const int test_id = std::stoi(search.at(row, "test_id"));
    const int best_id = std::stoi(search.at(row, "best_data_id"));
    const int best_value = std::stoi(search.at(row, "bish"));
    const SlabImage& query = image(test_id, kTestSlabs);
    for (const bool prune : {true, false})
      for (const bool parallel : {true, false}) {
        SearchOptions options;
        options.bish = {true, true};
        options.prune = prune;
        options.parallel = parallel;
        SearchStats stats;
        const NearestImage found = nearest_image(query, bank, options, &stats);
        EXPECT_EQ(found.index, best_id) << "test " << test_id;
        EXPECT_EQ(found.value, best_value) << "test " << test_id;
        EXPECT_EQ(stats.candidates, 40);
        EXPECT_LE(stats.evaluated, 40);
      }
    // The runner-up and the tie count, from every value.
    std::vector<int> values;
    for (const SlabImage* data : bank) values.push_back(bish(query, *data, {true, true}));
    std::sort(values.begin(), values.end());
    EXPECT_EQ(values[0], best_value);
    EXPECT_EQ(values[1], std::stoi(search.at(row, "second_bish"))) << "test " << test_id;
    EXPECT_EQ(std::count(values.begin(), values.end(), best_value),
              std::stoi(search.at(row, "n_tied")));
  }
}

}  // namespace
}  // namespace partgrasp
