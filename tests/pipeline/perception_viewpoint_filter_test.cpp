// The viewpoint-aware filter (paper.md §III-B) against its definition: conditions (1)-(3) by
// acos of normalised dot products on random poses, condition (4) by brute-force segment-disc
// tests over a wall of surfels, and the geometric facts of a scan around a ball on a table
// (full ring, half ring, poses under the table, the range limits).
#include "partgrasp/pipeline/perception/viewpoint_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using Vec3d = Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180.0;

// --- Scenes ---------------------------------------------------------------------------------

// A ball of radius 0.1 m resting on the table top z = 0 (centre at z = 0.1), with normals tilted
// at random by up to ~40 deg as in a noisy scan, so that discs stick out of the sphere of
// centres by several millimetres.
const Eigen::Vector3f kBallCentre(0.f, 0.f, 0.1f);
SurfelCloud ball() {
  SurfelCloud c = test::sphere_cloud(2000, 0.1f, 0.012f, kBallCentre);
  SplitMix64 rng(7);
  for (std::size_t j = 0; j < c.size(); ++j) {
    const Eigen::Vector3f jitter(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.6)),
                                 float(rng.uniform(-0.6, 0.6)));
    const Eigen::Vector3f n = (c.normal(j) + jitter).normalized();
    for (int a = 0; a < 3; ++a) c.normals[3 * j + a] = n[a];
  }
  return c;
}

// Square table top at z = 0, half side `half`, surfels `spacing` apart with overlapping discs.
SurfelCloud table(float half = 1.5f, float spacing = 0.03f) {
  SurfelCloud c;
  const int n = int(std::lround(2 * half / spacing)) + 1;
  c.reserve(std::size_t(n) * n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      c.push_back({-half + a * spacing, -half + b * spacing, 0.f}, Eigen::Vector3f::UnitZ(),
                  0.85f * spacing);
  return c;
}

// A wall in the plane x = x0, y in [-y_half, y_half], z in [0, height], normal -x.
SurfelCloud wall(float x0, float y_half, float height, float spacing = 0.02f) {
  SurfelCloud c;
  for (float y = -y_half; y <= y_half + 1e-6f; y += spacing)
    for (float z = 0.f; z <= height + 1e-6f; z += spacing)
      c.push_back({x0, y, z}, -Eigen::Vector3f::UnitX(), 0.8f * spacing);
  return c;
}

SurfelCloud concat(std::initializer_list<const SurfelCloud*> parts) {
  SurfelCloud all;
  for (const SurfelCloud* p : parts)
    for (std::size_t j = 0; j < p->size(); ++j)
      all.push_back(p->position(j), p->normal(j), p->radii[j]);
  return all;
}

// Sensor poses at `distance` from `target` looking at it (OpenCV axes, world +z up in the
// image), one per (elevation, azimuth) pair, elevations outermost; degrees.
std::vector<Eigen::Isometry3f> ring(const Eigen::Vector3f& target, float distance,
                                    const std::vector<double>& elevations_deg,
                                    const std::vector<double>& azimuths_deg) {
  std::vector<Eigen::Isometry3f> poses;
  for (double e : elevations_deg)
    for (double a : azimuths_deg) {
      const Eigen::Vector3f dir(float(std::cos(e * kDeg) * std::cos(a * kDeg)),
                                float(std::cos(e * kDeg) * std::sin(a * kDeg)),
                                float(std::sin(e * kDeg)));
      const Eigen::Vector3f up =
          std::fabs(dir.z()) > 0.999f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitZ();
      poses.push_back(look_at(Intrinsics{}, target + distance * dir, target, up).X_WC);
    }
  return poses;
}

std::vector<double> steps(double from, double to, double step) {
  std::vector<double> v;
  for (double x = from; x <= to + 1e-9; x += step) v.push_back(x);
  return v;
}

// The 40 reference-grid views around the ball (elevation -90, -45, 0, 45, 90; 8 each).
std::vector<Camera> grid_views(const SurfelCloud& object) {
  const Intrinsics K = Intrinsics::square(128);
  return reference_grid_views(K, frame_cloud(object, K, CentreMode::paper));
}

// A view's direction from the centre: w = -z (the header's convention), as degrees.
double elevation_deg(const Camera& c) {
  return std::asin(std::clamp(double(-c.axis_W().z()), -1.0, 1.0)) / kDeg;
}
double azimuth_deg(const Camera& c) {
  const Eigen::Vector3f w = -c.axis_W();
  return std::atan2(double(w.y()), double(w.x())) / kDeg;
}
bool is_pole(const Camera& c) {
  return std::fabs(std::fabs(elevation_deg(c)) - 90.0) < 1e-3;
}
// Angular distance between two azimuths, degrees in [0, 180].
double azimuth_gap(double a, double b) {
  const double d = std::fmod(std::fabs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

std::vector<int> indices_where(const std::vector<Camera>& views,
                               const std::function<bool(const Camera&)>& pred) {
  std::vector<int> out;
  for (int k = 0; k < int(views.size()); ++k)
    if (pred(views[k])) out.push_back(k);
  return out;
}

// --- The definition, written directly -------------------------------------------------------

// How many of (1), (2), (3) hold in order for view k and pose i, with the angles by acos. Sets
// `borderline` when a quantity lies within 1e-9 of its threshold, where rounding may decide.
int brute_stage(const Camera& view, const ObjectSphere& s, const Eigen::Isometry3f& X_WS,
                const ViewpointFilterOptions& opt, bool* borderline = nullptr) {
  const Vec3d z_A = view.axis_W().cast<double>().normalized();
  const Vec3d O_A = s.centre_W.cast<double>() - double(s.rho_max) * z_A;
  const Vec3d O_P = X_WS.translation().cast<double>();
  const Vec3d z_P = X_WS.linear().col(2).cast<double>().normalized();
  const Vec3d o = O_A - O_P;
  const double len = o.norm();
  const double alpha = std::acos(std::clamp(o.dot(z_P) / len, -1.0, 1.0));
  const double beta = std::acos(std::clamp(o.dot(z_A) / len, -1.0, 1.0));
  if (borderline != nullptr)
    *borderline = std::fabs(alpha - opt.alpha_max) < 1e-9 ||
                  std::fabs(beta - opt.beta_max) < 1e-9 || std::fabs(len - opt.r_min) < 1e-9 ||
                  std::fabs(len - opt.r_max) < 1e-9;
  if (!(alpha < opt.alpha_max)) return 0;
  if (!(beta < opt.beta_max)) return 1;
  if (!(opt.r_min < len && len < opt.r_max)) return 2;
  return 3;
}

// Does the segment a-b meet some disc of `cloud` (double-sided, boundary included)?
bool segment_hits_discs(const Vec3d& a, const Vec3d& b, const SurfelCloud& cloud) {
  const Vec3d d = b - a;
  for (std::size_t j = 0; j < cloud.size(); ++j) {
    const Vec3d c = cloud.position(j).cast<double>(), n = cloud.normal(j).cast<double>();
    const double dn = d.dot(n);
    if (std::fabs(dn) < 1e-12) continue;
    const double t = (c - a).dot(n) / dn;
    if (t <= 0 || t >= 1) continue;
    if ((a + t * d - c).norm() <= double(cloud.radii[j])) return true;
  }
  return false;
}

// A random rotation from a uniform quaternion (rejection in the unit 4-ball).
Eigen::Matrix3f random_rotation(SplitMix64& rng) {
  for (;;) {
    const Eigen::Vector4d q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                            rng.uniform(-1, 1));
    const double n = q.norm();
    if (n > 1.0 || n < 0.1) continue;
    return Eigen::Quaterniond(q / n).toRotationMatrix().cast<float>();
  }
}

template <class F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidInput mentioning '" << needle << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << needle << "'";
  }
}

// --- Tests ----------------------------------------------------------------------------------

TEST(ViewpointFilter, ConditionsOneToThreeMatchTheDefinition) {
  SplitMix64 rng(20240611);
  int pairs = 0, skipped = 0;
  int stage_count[5] = {0, 0, 0, 0, 0};
  for (int trial = 0; trial < 6; ++trial) {
    ObjectSphere s;
    s.centre_W = Eigen::Vector3f(float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)),
                                 float(rng.uniform(0, 1)));
    s.rho_max = float(rng.uniform(0.05, 0.3));
    ViewpointFilterOptions opt;
    if (trial % 2 == 1) {  // other thresholds, to show they are honoured
      opt.alpha_max = rng.uniform(0.2, 1.2);
      opt.beta_max = rng.uniform(0.3, 1.5);
      opt.r_min = rng.uniform(0.1, 0.8);
      opt.r_max = opt.r_min + rng.uniform(0.3, 1.5);
    }
    const Intrinsics K = Intrinsics::square(64);
    const std::vector<Camera> views =
        sphere_views(K, ViewFraming{s.centre_W, 2.4f * s.rho_max}, 60);
    std::vector<Eigen::Isometry3f> poses;
    for (int i = 0; i < 80; ++i) {
      Eigen::Isometry3f X = Eigen::Isometry3f::Identity();
      const Eigen::Vector3f offset(float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-1.5, 1.5)),
                                   float(rng.uniform(-1.5, 1.5)));
      if (i % 2 == 0) {
        X.linear() = random_rotation(rng);  // anywhere, any way
      } else {
        // Aimed near the object, so that all conditions are exercised.
        const Eigen::Vector3f aim(float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.2, 0.2)),
                                  float(rng.uniform(-0.2, 0.2)));
        X = look_at(K, s.centre_W + offset, s.centre_W + aim, random_rotation(rng).col(0)).X_WC;
      }
      X.translation() = s.centre_W + offset;
      poses.push_back(X);
    }
    const ViewpointFilterResult r = filter_viewpoints(views, s, poses, nullptr, opt);
    ASSERT_EQ(r.stage.size(), views.size() * poses.size());
    ASSERT_EQ(r.pose_count, int(poses.size()));
    EXPECT_EQ(r.occlusion_queries, 0);
    std::vector<int> expected_accepted;
    for (std::size_t k = 0; k < views.size(); ++k) {
      bool any = false, unsure = false;
      for (std::size_t i = 0; i < poses.size(); ++i) {
        bool borderline = false;
        const int want = brute_stage(views[k], s, poses[i], opt, &borderline);
        // Without an occluder scene, passing (1)-(3) means compatible.
        const int want_stage = want == 3 ? 4 : want;
        ++pairs;
        if (borderline) {
          ++skipped;
          unsure = true;
          continue;
        }
        EXPECT_EQ(int(r.stage[k * poses.size() + i]), want_stage) << "view " << k << " pose " << i;
        ++stage_count[want_stage];
        any = any || want_stage == 4;
      }
      if (!unsure && any) expected_accepted.push_back(int(k));
      if (unsure) {
        // Keep the comparison exact: take the filter's word for this view only.
        if (r.reason[k] == ViewRejection::accepted) expected_accepted.push_back(int(k));
      }
    }
    EXPECT_EQ(r.accepted, expected_accepted) << "trial " << trial;
    // accepted and rejected partition the views, both increasing.
    std::vector<int> all = r.accepted;
    all.insert(all.end(), r.rejected.begin(), r.rejected.end());
    std::sort(all.begin(), all.end());
    std::vector<int> iota(views.size());
    std::iota(iota.begin(), iota.end(), 0);
    EXPECT_EQ(all, iota);
    EXPECT_TRUE(std::is_sorted(r.rejected.begin(), r.rejected.end()));
    for (int k : r.accepted) EXPECT_GT(r.compatible_pose_count(k), 0);
    for (int k : r.rejected) {
      EXPECT_EQ(r.compatible_pose_count(k), 0);
      const auto first = r.stage.begin() + std::ptrdiff_t(k) * r.pose_count;
      const int best = *std::max_element(first, first + r.pose_count);
      const ViewRejection want = best == 0   ? ViewRejection::field_of_view
                                 : best == 1 ? ViewRejection::orientation
                                             : ViewRejection::range;
      EXPECT_EQ(r.reason[k], want) << "view " << k;
    }
  }
  // The random set really exercised every outcome, and rounding decided almost nothing.
  for (int st : {0, 1, 2, 4}) EXPECT_GT(stage_count[st], 20) << "stage " << st;
  EXPECT_LT(skipped, pairs / 1000 + 1);
}

TEST(ViewpointFilter, FullRingKeepsUpperViewsAndDropsViewsFromBelowTheTable) {
  const SurfelCloud object = ball();
  const SurfelCloud top = table();
  const SurfelCloud map = concat({&top, &object});
  // The whole map, the ball's own surfels included: the shell rule keeps them from occluding.
  const RayScene scene = make_occluder_scene(map);
  const ObjectSphere s = object_sphere(object);
  EXPECT_NEAR(s.rho_max, 0.1f, 1e-4f);
  EXPECT_FLOAT_EQ(s.shell, 0.012f);

  const std::vector<Camera> views = grid_views(object);
  ASSERT_EQ(views.size(), 40u);
  auto poses = ring(s.centre_W, 1.f, {10, 40, 70}, steps(0, 350, 10));
  const auto top_down = ring(s.centre_W, 1.f, {90}, {0});
  poses.insert(poses.end(), top_down.begin(), top_down.end());

  const ViewpointFilterResult r = filter_viewpoints(views, s, poses, &scene);
  const std::vector<int> upper =
      indices_where(views, [](const Camera& c) { return elevation_deg(c) > -1.0; });
  ASSERT_EQ(upper.size(), 24u);
  EXPECT_EQ(r.accepted, upper);
  for (int k : r.rejected) {
    EXPECT_LT(elevation_deg(views[k]), -44.0);
    // A view from below would need the sensor below the object: (2) fails for every pose.
    EXPECT_LE(int(r.reason[k]), int(ViewRejection::orientation)) << to_string(r.reason[k]);
  }
  // The scene was queried, and neither the table nor the ball itself occluded any pair.
  EXPECT_GT(r.occlusion_queries, 0);
  EXPECT_EQ(std::count(r.stage.begin(), r.stage.end(), std::uint8_t{3}), 0);

  // A scene without the ball's surfels (and no shell) gives the same answer.
  std::vector<int> ball_indices(object.size());
  std::iota(ball_indices.begin(), ball_indices.end(), int(top.size()));
  const RayScene scene_without_ball = make_occluder_scene(map, ball_indices);
  ObjectSphere bare = s;
  bare.shell = 0.f;
  const ViewpointFilterResult r2 = filter_viewpoints(views, bare, poses, &scene_without_ball);
  EXPECT_EQ(r2.accepted, r.accepted);
  EXPECT_EQ(r2.stage, r.stage);

  // Without the shell the ball's tilted outer discs cross the segments near their ends: the
  // rule, not RayScene's end epsilon, is what keeps them from hiding the ball's own views.
  const ViewpointFilterResult r3 = filter_viewpoints(views, bare, poses, &scene);
  EXPECT_GT(std::count(r3.stage.begin(), r3.stage.end(), std::uint8_t{3}), 0);
}

TEST(ViewpointFilter, TheTableHidesViewsFromSensorsBelowIt) {
  const SurfelCloud object = ball();
  const SurfelCloud top = table();
  const SurfelCloud map = concat({&top, &object});
  const RayScene with_table = make_occluder_scene(map);
  const RayScene ball_only = make_occluder_scene(object);
  const ObjectSphere s = object_sphere(object);
  const std::vector<Camera> views = grid_views(object);
  // An impossible scan under the table top, looking up at the ball.
  const auto poses = ring(s.centre_W, 1.f, {-40}, steps(0, 350, 10));

  const auto low = indices_where(
      views, [](const Camera& c) { return std::fabs(elevation_deg(c) + 45.0) < 1e-3; });
  ASSERT_EQ(low.size(), 8u);
  const ViewpointFilterResult seen = filter_viewpoints(views, s, poses, &ball_only);
  const ViewpointFilterResult hidden = filter_viewpoints(views, s, poses, &with_table);
  for (int k : low) {
    EXPECT_EQ(seen.reason[k], ViewRejection::accepted) << "view " << k;
    EXPECT_EQ(hidden.reason[k], ViewRejection::occluded) << "view " << k;
  }
  for (int k : hidden.accepted) EXPECT_GT(elevation_deg(views[k]), -1.0) << "view " << k;
}

TEST(ViewpointFilter, HalfRingKeepsOnlyTheScannedSide) {
  const SurfelCloud object = ball();
  const SurfelCloud top = table();
  const RayScene scene = make_occluder_scene(concat({&top, &object}));
  const ObjectSphere s = object_sphere(object);
  const std::vector<Camera> views = grid_views(object);
  // The arc |azimuth| <= 60 deg at low and middle heights. (From high poses the views at
  // elevation 45 are within beta_max over a wider azimuth range: azimuth gaps shrink by cos e.)
  const auto poses = ring(s.centre_W, 1.f, {10, 40}, steps(-60, 60, 10));
  const ViewpointFilterResult r = filter_viewpoints(views, s, poses, &scene);

  int kept_side = 0, far_side = 0;
  for (int k = 0; k < int(views.size()); ++k) {
    if (is_pole(views[k]) || elevation_deg(views[k]) < -1.0) continue;
    const double gap = azimuth_gap(azimuth_deg(views[k]), 0.0);
    if (gap <= 60.0 + 1e-6) {
      EXPECT_EQ(r.reason[k], ViewRejection::accepted)
          << "view " << k << " azimuth " << azimuth_deg(views[k]);
      ++kept_side;
    } else if (gap >= 135.0 - 1e-6) {
      EXPECT_NE(r.reason[k], ViewRejection::accepted)
          << "view " << k << " azimuth " << azimuth_deg(views[k]);
      EXPECT_LE(int(r.reason[k]), int(ViewRejection::orientation)) << to_string(r.reason[k]);
      ++far_side;
    }
  }
  EXPECT_EQ(kept_side, 6);  // azimuths -45, 0, 45 at elevations 0 and 45
  EXPECT_EQ(far_side, 6);   // azimuths 135, 180, 225
  // No accepted view lies beyond the arc by more than the 45 deg grid step.
  for (int k : r.accepted)
    if (!is_pole(views[k])) {
      EXPECT_LE(azimuth_gap(azimuth_deg(views[k]), 0.0), 90.0 + 1e-6) << "view " << k;
    }
  // The full ring keeps the far side: it is the scan, not the object, that drops it.
  const auto full = ring(s.centre_W, 1.f, {10, 40}, steps(0, 350, 10));
  const ViewpointFilterResult all = filter_viewpoints(views, s, full, &scene);
  for (int k = 0; k < int(views.size()); ++k)
    if (!is_pole(views[k]) && elevation_deg(views[k]) > -1.0) {
      EXPECT_EQ(all.reason[k], ViewRejection::accepted) << "view " << k;
    }
}

TEST(ViewpointFilter, AWallDropsExactlyTheViewsSeenOnlyFromBehindIt) {
  const SurfelCloud object = ball();
  const SurfelCloud top = table();
  const SurfelCloud screen = wall(0.45f, 0.35f, 0.6f);
  const RayScene open = make_occluder_scene(concat({&top, &object}));
  const RayScene walled = make_occluder_scene(concat({&top, &object, &screen}));
  const ObjectSphere s = object_sphere(object);
  const ViewpointFilterOptions opt;
  const Intrinsics K = Intrinsics::square(64);
  // Grid views and a denser sphere set, so that some views depend on a few poses only.
  std::vector<Camera> views = grid_views(object);
  const auto more = sphere_views(K, frame_cloud(object, K, CentreMode::paper), 60);
  views.insert(views.end(), more.begin(), more.end());
  const auto poses = ring(s.centre_W, 1.f, {10, 40, 70}, steps(0, 350, 10));

  const ViewpointFilterResult before = filter_viewpoints(views, s, poses, &open, opt);
  const ViewpointFilterResult after = filter_viewpoints(views, s, poses, &walled, opt);

  // The definition: a view stays if some pose passes (1)-(3) with a segment O_P -> O_A that no
  // wall disc meets (the table and the ball hide nothing from these poses, see the full-ring
  // test, and the wall is far from the ball, so the whole segment is tested).
  std::vector<int> expected;
  int borderline_pairs = 0;
  for (std::size_t k = 0; k < views.size(); ++k) {
    bool any = false;
    for (std::size_t i = 0; i < poses.size() && !any; ++i) {
      bool borderline = false;
      if (brute_stage(views[k], s, poses[i], opt, &borderline) < 3) continue;
      borderline_pairs += borderline;
      const Vec3d O_P = poses[i].translation().cast<double>();
      const Vec3d O_A =
          s.centre_W.cast<double>() - double(s.rho_max) * views[k].axis_W().cast<double>();
      any = !segment_hits_discs(O_P, O_A, screen);
    }
    if (any) expected.push_back(int(k));
  }
  EXPECT_EQ(borderline_pairs, 0);
  EXPECT_EQ(after.accepted, expected);

  // The wall did something: it dropped views the open scene kept, and only those, as occluded.
  EXPECT_LT(after.accepted.size(), before.accepted.size());
  for (int k : after.accepted)
    EXPECT_TRUE(std::binary_search(before.accepted.begin(), before.accepted.end(), k));
  for (int k : before.accepted)
    if (!std::binary_search(after.accepted.begin(), after.accepted.end(), k)) {
      EXPECT_EQ(after.reason[k], ViewRejection::occluded) << "view " << k;
    }
  // Views facing away from the wall keep their compatible poses.
  for (int k : before.accepted)
    if (azimuth_gap(azimuth_deg(views[k]), 180.0) < 60.0 && !is_pole(views[k])) {
      EXPECT_EQ(after.reason[k], ViewRejection::accepted) << "view " << k;
    }
}

TEST(ViewpointFilter, RangeIsMeasuredToTheSpherePointAndRespected) {
  const SurfelCloud object = ball();
  const ObjectSphere s = object_sphere(object);
  const std::vector<Camera> views = grid_views(object);
  // The elevation-0, azimuth-0 view: O_A = centre + rho_max x.
  const auto front = indices_where(views, [](const Camera& c) {
    return std::fabs(elevation_deg(c)) < 1e-3 && azimuth_gap(azimuth_deg(c), 0) < 1e-3;
  });
  ASSERT_EQ(front.size(), 1u);
  const int k = front[0];
  const auto stage_at = [&](float distance, const ViewpointFilterOptions& opt) {
    const auto pose = ring(s.centre_W, distance, {0}, {0});
    return int(filter_viewpoints(views, s, pose, nullptr, opt).stage[std::size_t(k)]);
  };
  const ViewpointFilterOptions defaults;
  // |o| = distance - rho_max (0.1 m).
  EXPECT_EQ(stage_at(0.55f, defaults), 2);  // |o| = 0.45 < r_min
  EXPECT_EQ(stage_at(0.65f, defaults), 4);  // 0.55
  EXPECT_EQ(stage_at(2.05f, defaults), 4);  // 1.95
  EXPECT_EQ(stage_at(2.15f, defaults), 2);  // 2.05 > r_max
  ViewpointFilterOptions narrow;
  narrow.r_min = 0.2;
  narrow.r_max = 1.5;
  EXPECT_EQ(stage_at(0.35f, narrow), 4);  // 0.25
  EXPECT_EQ(stage_at(1.7f, narrow), 2);   // 1.6
  const auto pose = ring(s.centre_W, 2.15f, {0}, {0});
  EXPECT_EQ(filter_viewpoints(views, s, pose, nullptr, defaults).reason[std::size_t(k)],
            ViewRejection::range);
}

TEST(ViewpointFilter, EmptyScanPathAcceptsNothing) {
  const SurfelCloud object = ball();
  const std::vector<Camera> views = grid_views(object);
  const ViewpointFilterResult r = filter_viewpoints(views, object_sphere(object),
                                                    std::span<const Eigen::Isometry3f>{}, nullptr);
  EXPECT_TRUE(r.accepted.empty());
  EXPECT_EQ(r.rejected.size(), views.size());
  for (ViewRejection why : r.reason) EXPECT_EQ(why, ViewRejection::no_scan_poses);
  EXPECT_TRUE(r.stage.empty());
  EXPECT_EQ(r.compatible_pose_count(0), 0);
}

TEST(ViewpointFilter, IsDeterministic) {
  const SurfelCloud object = ball();
  const SurfelCloud top = table();
  const SurfelCloud screen = wall(0.45f, 0.35f, 0.6f);
  const RayScene scene = make_occluder_scene(concat({&top, &object, &screen}));
  const ObjectSphere s = object_sphere(object);
  const std::vector<Camera> views = grid_views(object);
  const auto poses = ring(s.centre_W, 1.f, {10, 40, 70}, steps(0, 350, 10));
  const ViewpointFilterResult a = filter_viewpoints(views, s, poses, &scene);
  for (int run = 0; run < 3; ++run) {
    const ViewpointFilterResult b = filter_viewpoints(views, s, poses, &scene);
    EXPECT_EQ(a.stage, b.stage);
    EXPECT_EQ(a.accepted, b.accepted);
  }
}

TEST(ViewpointFilter, RejectsBadInputNamingIt) {
  const SurfelCloud object = ball();
  const std::vector<Camera> views = grid_views(object);
  const ObjectSphere s = object_sphere(object);
  const auto poses = ring(s.centre_W, 1.f, {10}, {0, 90});
  const auto run = [&](ObjectSphere sphere, std::vector<Eigen::Isometry3f> p,
                       ViewpointFilterOptions opt = {}) {
    filter_viewpoints(views, sphere, p, nullptr, opt);
  };
  ObjectSphere bad = s;
  bad.centre_W.x() = std::numeric_limits<float>::quiet_NaN();
  expect_invalid([&] { run(bad, poses); }, "sphere centre");
  bad = s;
  bad.rho_max = 0.f;
  expect_invalid([&] { run(bad, poses); }, "rho_max");
  bad.rho_max = -1.f;
  expect_invalid([&] { run(bad, poses); }, "rho_max");
  bad = s;
  bad.shell = -0.1f;
  expect_invalid([&] { run(bad, poses); }, "shell");

  auto skewed = poses;
  skewed[1].linear() *= 1.1f;
  expect_invalid([&] { run(s, skewed); }, "scan pose 1: rotation");
  auto mirrored = poses;
  mirrored[0].linear().col(0) *= -1.f;
  expect_invalid([&] { run(s, mirrored); }, "scan pose 0: rotation");
  auto nan_pose = poses;
  nan_pose[1].translation().z() = std::numeric_limits<float>::infinity();
  expect_invalid([&] { run(s, nan_pose); }, "scan pose 1: not finite");

  ViewpointFilterOptions opt;
  opt.alpha_max = 0;
  expect_invalid([&] { run(s, poses, opt); }, "alpha_max");
  opt = {};
  opt.beta_max = 4;
  expect_invalid([&] { run(s, poses, opt); }, "beta_max");
  opt = {};
  opt.r_min = 2.5;
  expect_invalid([&] { run(s, poses, opt); }, "r_min");
  opt = {};
  opt.occlusion_epsilon = -1.f;
  expect_invalid([&] { run(s, poses, opt); }, "occlusion_epsilon");

  std::vector<Camera> bad_views = views;
  bad_views[3].X_WC.linear() *= 0.5f;
  expect_invalid([&] { filter_viewpoints(bad_views, s, poses, nullptr); }, "virtual view 3");

  const std::vector<int> out_of_range = {0, int(object.size())};
  expect_invalid([&] { make_occluder_scene(object, out_of_range); }, "exclude[1]");
  expect_invalid([&] { object_sphere(SurfelCloud{}); }, "empty");

  RayScene open;
  open.add_surfels(object);
  EXPECT_THROW(filter_viewpoints(views, s, poses, &open), Error);  // not committed
}

}  // namespace
}  // namespace partgrasp
