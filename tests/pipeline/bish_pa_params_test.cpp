// BishPaParams: the paper's sets, range checks, and the JSON form every file and report uses.
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

TEST(BishPaParams, PaperSetsMatchTableII) {
  EXPECT_EQ(bish_pa_params("P1").image_size, 256);
  EXPECT_EQ(bish_pa_params("P2").image_size, 512);
  EXPECT_EQ(bish_pa_params("P3").dataset_slabs, 10);
  EXPECT_EQ(bish_pa_params("P3").test_slabs, 20);
  // K_vv: 40, 24 and 60 views.
  for (auto [name, views] : {std::pair{"P1", 40}, {"P4", 24}, {"P5", 60}}) {
    const BishPaParams p = bish_pa_params(name);
    SurfelCloud c;
    c.push_back({0, 0, 0}, {0, 0, 1}, 0.1f);
    c.push_back({1, 0, 0}, {0, 0, 1}, 0.1f);
    EXPECT_EQ(int(make_views(p.views, Intrinsics::square(p.image_size),
                             frame_cloud(c, Intrinsics::square(p.image_size), p.centre))
                      .size()),
              views)
        << name;
  }
  EXPECT_THROW(bish_pa_params("P6"), InvalidInput);
}

TEST(BishPaParams, JsonRoundTripKeepsEveryField) {
  BishPaParams p = bish_pa_params("P3");
  p.centre = CentreMode::ref;
  p.slab_method = SlabMethod::topology;
  p.surfel_radius = 0.02f;
  p.drop_border = false;
  p.dp_compat = true;
  p.prototypes = 3;
  p.prototypes_compat = true;
  p.seed = 99;
  p.surfels_compat = true;
  p.compat_base_radius = 0.004f;
  p.clip_compat = true;
  const BishPaParams q = bish_pa_params_from_json(to_json(p), "test");
  EXPECT_EQ(q.name, p.name);
  EXPECT_EQ(q.image_size, p.image_size);
  EXPECT_EQ(q.dataset_slabs, p.dataset_slabs);
  EXPECT_EQ(q.test_slabs, p.test_slabs);
  EXPECT_EQ(q.views, p.views);
  EXPECT_EQ(q.centre, p.centre);
  EXPECT_EQ(q.slab_method, p.slab_method);
  EXPECT_EQ(q.surfel_radius, p.surfel_radius);
  EXPECT_EQ(q.drop_border, p.drop_border);
  EXPECT_EQ(q.dp_compat, p.dp_compat);
  EXPECT_EQ(q.prototypes, p.prototypes);
  EXPECT_EQ(q.prototypes_compat, p.prototypes_compat);
  EXPECT_EQ(q.seed, p.seed);
  EXPECT_EQ(q.surfels_compat, p.surfels_compat);
  EXPECT_EQ(q.compat_base_radius, p.compat_base_radius);
  EXPECT_EQ(q.clip_compat, p.clip_compat);
}

TEST(BishPaParams, BadValuesAreNamed) {
  BishPaParams p;
  p.test_slabs = 0;
  try {
    validate(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("test_slabs"), std::string::npos) << e.what();
  }
  p = {};
  p.views = "cube:6";
  EXPECT_THROW(validate(p), InvalidInput);
  try {
    bish_pa_params_from_json(R"({"name": "P1"})", "ds.pgds");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("ds.pgds"), std::string::npos) << e.what();
  }
  EXPECT_THROW(slab_method_from_string("magic"), InvalidInput);
  EXPECT_THROW(centre_mode_from_string("middle"), InvalidInput);
}

TEST(BishPaParams, BadJsonValuesNameTheSourceAndTheValue) {
  const BishPaParams p1 = bish_pa_params("P1");
  const std::string good = to_json(p1);
  const std::string centre = R"("centre":")" + std::string(to_string(p1.centre)) + R"(")";
  const std::string size = R"("image_size":)" + std::to_string(p1.image_size);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from << " not in " << good;
    return s.replace(at, from.size(), to);
  };
  auto message = [](const std::string& json) {
    return test::error_of<InvalidInput>([&] { bish_pa_params_from_json(json, "ds.pgds"); });
  };
  // An unknown enumerator, and a value out of range: the source, the field, what was expected.
  std::string m = message(replaced(centre, R"("centre":"middle")"));
  EXPECT_TRUE(m.starts_with("ds.pgds: BiSH-PA parameters: ")) << m;
  EXPECT_NE(m.find("'middle'"), std::string::npos) << m;
  EXPECT_NE(m.find("paper"), std::string::npos) << m;  // the accepted names
  m = message(replaced(size, R"("image_size":8)"));
  EXPECT_TRUE(m.starts_with("ds.pgds: BiSH-PA parameters: ")) << m;
  EXPECT_NE(m.find("image_size"), std::string::npos) << m;
  m = message(replaced(size, R"("image_size":"big")"));
  EXPECT_NE(m.find("ds.pgds: BiSH-PA parameters: image_size: \"big\", expected an integer"),
            std::string::npos)
      << m;
  m = message(R"({"name": "P1"})");
  EXPECT_NE(m.find("ds.pgds: BiSH-PA parameters: missing key \"image_size\""), std::string::npos)
      << m;
}

}  // namespace
}  // namespace partgrasp
