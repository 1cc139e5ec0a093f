#include "partgrasp/engine/preview.hpp"

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

// A sphere of radius 5 cm, labelled by hemisphere (z > 0: label 1).
SurfelCloud labelled_sphere() {
  SurfelCloud cloud = test::sphere_cloud(4000, 0.05f, 0.004f, {0.f, 0.f, 0.05f});
  cloud.label_set.add("south", 200, 40, 40);
  cloud.label_set.add("north", 40, 40, 200);
  cloud.labels.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.labels[i] = cloud.position(i).z() > 0.05f;
  return cloud;
}

TEST(Preview, TheWholeCloudFitsAndPixelsAreShadedLabelColours) {
  const SurfelCloud cloud = labelled_sphere();
  PreviewOptions o;
  o.size = 128;
  const RgbImage img = render_preview(cloud, o);
  ASSERT_EQ(img.width, 128);
  ASSERT_EQ(img.height, 128);
  int foreground = 0, north = 0, south = 0;
  for (int r = 0; r < img.height; ++r)
    for (int c = 0; c < img.width; ++c) {
      const std::uint8_t* px = img.at(r, c);
      if (px[0] == 255 && px[1] == 255 && px[2] == 255) continue;
      ++foreground;
      EXPECT_TRUE(r > 2 && c > 2 && r < img.height - 3 && c < img.width - 3)
          << "object touches the border at " << r << "," << c;
      // A shade s in [0.35, 1] of one label's colour.
      if (px[2] > px[0]) {
        ++north;
        EXPECT_NEAR(px[0], px[1], 1);
        EXPECT_GE(px[2], 0.35 * 200 - 1);
      } else {
        ++south;
        EXPECT_NEAR(px[1], px[2], 1);
        EXPECT_GE(px[0], 0.35 * 200 - 1);
      }
    }
  // The sphere's disc covers a fair part of the image; from above, north shows more.
  EXPECT_GT(foreground, 128 * 128 / 10);
  EXPECT_GT(north, south);
  EXPECT_GT(south, 0);
}

TEST(Preview, CentrePixelFacesTheEyeAndIsBrightest) {
  const SurfelCloud cloud = labelled_sphere();
  const RgbImage img = render_preview(cloud, PreviewOptions{64});
  // At the image centre the sphere's normal points at the eye: shade close to 1.
  const std::uint8_t* px = img.at(32, 32);
  EXPECT_GE(std::max(px[0], px[2]), 190);
}

TEST(Preview, RefusesEmptyCloudsAndZeroDirections) {
  EXPECT_THROW(preview_camera(SurfelCloud{}), InvalidInput);
  PreviewOptions o;
  o.eye_direction_W = Eigen::Vector3f::Zero();
  EXPECT_THROW(preview_camera(labelled_sphere(), o), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
