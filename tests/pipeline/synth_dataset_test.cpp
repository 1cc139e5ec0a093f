#include "partgrasp/pipeline/synth/synth_dataset.hpp"

#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/labelled_folder.hpp"
#include "partgrasp/engine/mesh_components.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/recognition/query_input.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

TEST(SynthSource, ParsesTheThreeFormsAndRefusesTheRest) {
  int count = -1;
  std::uint64_t seed = 99;
  EXPECT_FALSE(parse_synth_source("builtin", count, seed));
  EXPECT_FALSE(parse_synth_source("/data/psb", count, seed));
  ASSERT_TRUE(parse_synth_source("synth", count, seed));
  EXPECT_EQ(count, 10);
  EXPECT_EQ(seed, 0u);
  ASSERT_TRUE(parse_synth_source("synth:4", count, seed));
  EXPECT_EQ(count, 4);
  EXPECT_EQ(seed, 0u);
  ASSERT_TRUE(parse_synth_source("synth:3:100", count, seed));
  EXPECT_EQ(count, 3);
  EXPECT_EQ(seed, 100u);
  for (const char* bad : {"synth:", "synth:0", "synth:-2", "synth:x", "synth:3:", "synth:3:y",
                          "synth:3:4:5", "synthetic"}) {
    try {
      parse_synth_source(bad, count, seed);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("synth:N:S"), std::string::npos) << e.what();
    }
  }
}

void expect_same_cloud(const SurfelCloud& a, const SurfelCloud& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.radii, b.radii);
  EXPECT_EQ(a.labels, b.labels);
}

TEST(SynthClouds, CategoryMajorNamedBySeedAndIndependentOfThreads) {
  set_thread_count(1);
  const std::vector<LabelledCloud> one = synth_clouds({"hammer", "cup"}, 7, 3);
  set_thread_count(2);
  const std::vector<LabelledCloud> two = synth_clouds({"hammer", "cup"}, 7, 3);
  set_thread_count(0);
  ASSERT_EQ(one.size(), 6u);
  ASSERT_EQ(two.size(), 6u);
  const char* names[] = {"hammer_7", "hammer_8", "hammer_9", "cup_7", "cup_8", "cup_9"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(one[i].name, names[i]);
    EXPECT_EQ(one[i].category, i < 3 ? "hammer" : "cup");
    EXPECT_EQ(one[i].label_names, synth_parts(one[i].category));
    expect_same_cloud(one[i].cloud, two[i].cloud);
    // One surfel per vertex of the generated mesh that no other part of it encloses, in vertex
    // order, every surfel labelled.
    const TriMesh mesh = make_synth_object(one[i].category, 7 + i % 3);
    const std::vector<std::uint8_t> hidden = vertices_inside_other_components(mesh);
    std::size_t j = 0;
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
      if (hidden[v]) continue;
      ASSERT_LT(j, one[i].cloud.size());
      EXPECT_EQ(one[i].cloud.position(j), mesh.vertices[v]) << one[i].name << " vertex " << v;
      ++j;
    }
    EXPECT_EQ(j, one[i].cloud.size());
    for (std::int32_t l : one[i].cloud.labels) {
      EXPECT_GE(l, 0);
      EXPECT_LT(l, int(one[i].label_names.size()));
    }
  }
  EXPECT_THROW(synth_clouds({"teapot"}, 0, 1), InvalidInput);
}

TEST(SynthFolder, WritesTheReferenceLayoutThatTheFolderReaderNamesByParts) {
  test::TempDir dir;
  SynthFolderOptions o;
  o.categories = {"cup", "jug"};
  o.count = 2;
  o.first_seed = 5;
  const SynthFolderReport report = write_synth_folder(dir.path(), o);
  EXPECT_EQ(report.objects, 4);
  for (const auto& f : report.files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  EXPECT_TRUE(std::filesystem::exists(dir / "cup" / "cup_5.pcd"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cup" / "cup_5.ply"));
  EXPECT_TRUE(std::filesystem::exists(dir / "jug" / "parts.tsv"));

  std::string layout;
  const std::vector<LabelledCloud> back =
      load_training_clouds(dir.path().string(), {}, {}, BishPaParams{}, &layout);
  EXPECT_EQ(layout, "labelled-folder");
  ASSERT_EQ(back.size(), 4u);
  for (const LabelledCloud& c : back) {
    const std::uint64_t seed = std::stoull(c.name.substr(c.name.find('_') + 1));
    const LabelledCloud truth = synth_cloud(c.category, seed);
    EXPECT_EQ(c.name, truth.name);
    ASSERT_EQ(c.cloud.size(), truth.cloud.size());
    EXPECT_EQ(c.cloud.positions, truth.cloud.positions);
    EXPECT_EQ(c.cloud.radii, truth.cloud.radii);
    // Labels come back from colours; parts.tsv gives them their part names.
    for (std::size_t j = 0; j < c.cloud.size(); ++j)
      ASSERT_EQ(c.label_names[c.cloud.labels[j]], truth.label_names[truth.cloud.labels[j]])
          << c.name << " point " << j;
  }
  EXPECT_THROW(write_synth_folder(dir.path(), {{"cup"}, 0, 0, false}), InvalidInput);
}

TEST(SynthFolder, PartsFileFixesTheLabelOrderAndRefusesUnlistedColours) {
  test::TempDir dir;
  SynthFolderOptions o;
  o.categories = {"fourleg"};
  o.count = 1;
  o.write_meshes = false;
  write_synth_folder(dir.path(), o);
  const std::vector<LabelledCloud> back =
      load_labelled_folder_clouds(dir.path(), {}, /*colors_compat=*/false);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].label_names, synth_parts("fourleg"));  // parts.tsv order, not first seen

  // A parts file that lacks the tail's colour: the cloud's tail points are unknown labels.
  LabelSet partial = make_synth_object("fourleg", 0).label_set;
  partial.entries.pop_back();
  write_part_names(dir / "fourleg", partial);
  try {
    load_labelled_folder_clouds(dir.path(), {}, false);
    ADD_FAILURE() << "a colour missing from parts.tsv was accepted";
  } catch (const ParseError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("fourleg_0.pcd: point "), std::string::npos) << m;
    EXPECT_NE(m.find(") is not in the label table"), std::string::npos) << m;
  }
}

TEST(SynthTrainingSource, DatasetBuildReadsSynthSpecs) {
  std::string layout;
  const std::vector<LabelledCloud> clouds =
      load_training_clouds("synth:2:5", {"pan"}, {}, BishPaParams{}, &layout);
  EXPECT_EQ(layout, "synth");
  ASSERT_EQ(clouds.size(), 2u);
  EXPECT_EQ(clouds[0].name, "pan_5");
  EXPECT_EQ(clouds[1].name, "pan_6");
  EXPECT_EQ(load_training_clouds("synth", {}, {}, BishPaParams{}).size(),
            10 * synth_categories().size());
}

TEST(SynthQuery, LoadsAGeneratedObjectWithoutLabels) {
  const LoadedInput in = load_query("synth:bottle:12", BishPaParams{});
  EXPECT_EQ(in.kind, "synth");
  EXPECT_EQ(in.cloud.size(), synth_cloud("bottle", 12).cloud.size());
  EXPECT_LT(in.cloud.size(), make_synth_object("bottle", 12).num_vertices());  // neck top hidden
  EXPECT_FALSE(in.cloud.has_labels());
  EXPECT_GT(in.surfel_radius, 0.f);
  for (const char* bad : {"synth:bottle", "synth:bottle:", "synth:bottle:x", "synth::3"})
    EXPECT_THROW(load_query(bad, BishPaParams{}), InvalidInput) << bad;
  try {
    load_query("synth:teapot:1", BishPaParams{});
    ADD_FAILURE();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("cup"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace partgrasp
