#include "partgrasp/engine/projector.hpp"

#include <cmath>
#include <iterator>
#include <string>

#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp {

namespace {

// Every backend by name, in the order projector_names() lists them.
struct Backend {
  std::string_view name;
  std::unique_ptr<Projector> (*make)();
};
constexpr Backend kBackends[] = {{"cpu", detail::make_cpu_projector},
                                 {"embree", detail::make_embree_projector},
                                 {"egl", detail::make_egl_projector},
                                 {"cuda", detail::make_cuda_projector}};

}  // namespace

std::unique_ptr<Projector> make_projector(std::string_view name) {
  for (const Backend& b : kBackends)
    if (b.name == name) return b.make();
  // "expected cpu, embree, egl or cuda"
  std::string expected;
  for (std::size_t i = 0; i < std::size(kBackends); ++i)
    expected += std::string(i == 0                          ? ""
                            : i + 1 == std::size(kBackends) ? " or "
                                                            : ", ") +
                std::string(kBackends[i].name);
  throw InvalidInput("projector '" + std::string(name) + "': unknown, expected " + expected);
}

std::vector<std::string> projector_names() {
  std::vector<std::string> names;
  for (const Backend& b : kBackends) names.emplace_back(b.name);
  return names;
}

bool surfel_culled(const Eigen::Vector3f& p_C, const Eigen::Vector3f& n_C,
                   const ProjectOptions& options) {
  if (!(p_C.z() > 0.f)) return true;  // behind the camera (or on its plane)
  if (p_C.z() < options.near_clip || p_C.z() > options.far_clip) return true;  // Q4 clips
  if (!n_C.allFinite()) return true;
  // spec §1.5 step 1, clean form (Q4): normalised dot product of normal and viewing ray.
  const float cos_view = n_C.dot(p_C) / (n_C.norm() * p_C.norm());
  if (options.back_face_culling) return -cos_view <= 0.01f;
  return std::fabs(cos_view) <= 0.01f;
}

namespace detail {

bool size_batch(const SurfelCloud& cloud, std::span<const Camera> cameras, std::string_view backend,
                int max_side, ImageBatch& out) {
  validate(cloud);
  const auto [w, h] = common_image_size(cameras);
  const int V = static_cast<int>(cameras.size());
  if (V == 0 || cloud.empty()) {
    out.reset(V, w, h, cloud.has_labels());
    return false;
  }
  if (w > max_side || h > max_side)
    throw InvalidInput("camera 0: image size " + std::to_string(w) + "x" + std::to_string(h) +
                       ", the " + std::string(backend) + " backend takes at most " +
                       std::to_string(max_side) + " pixels a side");
  out.resize_uncleared(V, w, h, cloud.has_labels());
  return true;
}

}  // namespace detail

std::pair<int, int> common_image_size(std::span<const Camera> cameras) {
  if (cameras.empty()) return {0, 0};
  const int w = cameras[0].K.width, h = cameras[0].K.height;
  if (w <= 0 || h <= 0)
    throw InvalidInput("camera 0: image size " + std::to_string(w) + "x" + std::to_string(h) +
                       ", expected positive");
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Camera& c = cameras[i];
    const bool finite = c.X_WC.matrix().allFinite() && std::isfinite(c.K.cx) &&
                        std::isfinite(c.K.cy) && std::isfinite(c.K.fx) && std::isfinite(c.K.fy);
    if (!finite || !(c.K.fx > 0.f) || !(c.K.fy > 0.f))
      throw InvalidInput("camera " + std::to_string(i) +
                         ": expected a finite pose and intrinsics with fx, fy > 0");
  }
  for (std::size_t i = 1; i < cameras.size(); ++i)
    if (cameras[i].K.width != w || cameras[i].K.height != h)
      throw InvalidInput("camera " + std::to_string(i) + ": image size " +
                         std::to_string(cameras[i].K.width) + "x" +
                         std::to_string(cameras[i].K.height) + ", expected " + std::to_string(w) +
                         "x" + std::to_string(h) + " like camera 0");
  return {w, h};
}

}  // namespace partgrasp
