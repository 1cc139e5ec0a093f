#include "partgrasp/pipeline/perception/perceive.hpp"

#include <chrono>
#include <map>

#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

namespace partgrasp {

namespace {

// Table, clusters, then the filter per cluster against one occluder scene of Σ.
void find_objects(Perception& p, std::span<const Eigen::Isometry3f> scan_poses,
                  const BishPaParams& params, const PerceptionOptions& options) {
  auto t0 = std::chrono::steady_clock::now();
  ObjectClusters clusters = extract_objects(p.map.cloud, options.objects);
  p.times.clusters = seconds_since(t0);
  p.table = clusters.table;
  p.table_sigma = clusters.table_sigma;
  p.objects_min_height = clusters.min_height;

  t0 = std::chrono::steady_clock::now();
  const bool filter = options.viewpoint_filter && !scan_poses.empty();
  std::optional<RayScene> occluders;
  if (filter && !clusters.clusters.empty()) occluders = make_occluder_scene(p.map.cloud);
  p.times.occluders = seconds_since(t0);
  for (std::size_t c = 0; c < clusters.clusters.size(); ++c) {
    PerceivedObject object;
    object.cloud = std::move(clusters.clusters[c]);
    object.indices = std::move(clusters.indices[c]);
    const std::vector<Camera> views = make_param_views(object.cloud, params);
    if (filter) {
      object.views = filter_viewpoints(views, object_sphere(object.cloud), scan_poses, &*occluders,
                                       options.filter);
      p.times.viewpoint_filter += object.views.seconds;
    } else {
      object.views.reason.assign(views.size(), ViewRejection::accepted);
      for (int k = 0; k < int(views.size()); ++k) object.views.accepted.push_back(k);
    }
    if (p.map.has_truth()) {
      std::map<int, int> votes;
      for (std::int32_t i : object.indices) ++votes[p.map.object[i]];
      int best = -1, best_votes = 0;
      for (const auto& [id, n] : votes)
        if (n > best_votes) best = id, best_votes = n;  // ties: the lower id (map order)
      object.truth_object = best;
      object.truth_fraction = double(best_votes) / double(object.indices.size());
    }
    p.objects.push_back(std::move(object));
  }
}

}  // namespace

WorldBox table_workspace(const Table& table) {
  const Eigen::Vector2f half = 0.5f * table.size.cast<float>();
  const float top = float(table.height);
  return WorldBox{{-half.x() - 0.05f, -half.y() - 0.05f, top - 0.05f},
                  {half.x() + 0.05f, half.y() + 0.05f, top + 0.6f}};
}

Perception perceive(std::span<const DepthFrame> frames, const BishPaParams& params,
                    const PerceptionOptions& options) {
  Perception p;
  auto t0 = std::chrono::steady_clock::now();
  p.map = fuse(frames, options.fusion);
  p.times.fusion = seconds_since(t0);
  if (options.build_octree) {
    t0 = std::chrono::steady_clock::now();
    p.octree.emplace(options.octree);
    p.octree->insert(frames, options.octree_insert);
    p.times.octree = seconds_since(t0);
  }
  std::vector<Eigen::Isometry3f> poses;
  for (const DepthFrame& f : frames) poses.push_back(f.camera.X_WC);
  find_objects(p, poses, params, options);
  return p;
}

Perception perceive_cloud(SurfelCloud scene, std::span<const Eigen::Isometry3f> scan_poses,
                          const BishPaParams& params, const PerceptionOptions& options) {
  Perception p;
  p.map.cloud = std::move(scene);
  find_objects(p, scan_poses, params, options);
  return p;
}

}  // namespace partgrasp
