#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {

std::vector<std::string> bish_pa_param_names() {
  return {"P1", "P2", "P3", "P4", "P5"};
}

BishPaParams bish_pa_params(std::string_view name) {
  // paper.md Table II. K_vv 24 and 60 as the grids (θy 90°, θz 45°) and (θy 45°, θz 30°):
  // the spec's inferred reading (§1.4).
  BishPaParams p;
  p.name = std::string(name);
  if (name == "P1") return p;
  if (name == "P2") {
    p.image_size = 512;
    return p;
  }
  if (name == "P3") {
    p.dataset_slabs = 10;
    p.test_slabs = 20;
    return p;
  }
  if (name == "P4") {
    p.views = "grid:90,45";
    return p;
  }
  if (name == "P5") {
    p.views = "grid:45,30";
    return p;
  }
  throw InvalidInput("unknown parameter set '" + std::string(name) +
                     "' (expected P1, P2, P3, P4 or P5)");
}

void validate(const BishPaParams& p) {
  auto fail = [](const std::string& what) { throw InvalidInput("BiSH-PA parameters: " + what); };
  if (p.image_size < 16 || p.image_size > 2048)
    fail("image_size " + std::to_string(p.image_size) + " outside [16, 2048]");
  if (p.dataset_slabs < 1 || p.dataset_slabs > kMaxSlabs)
    fail("dataset_slabs " + std::to_string(p.dataset_slabs) + " outside [1, " +
         std::to_string(kMaxSlabs) + "]");
  if (p.test_slabs < 1 || p.test_slabs > kMaxSlabs)
    fail("test_slabs " + std::to_string(p.test_slabs) + " outside [1, " +
         std::to_string(kMaxSlabs) + "]");
  if (p.prototypes < 1) fail("prototypes must be >= 1");
  if (!(p.surfel_radius >= 0.f)) fail("surfel_radius must be >= 0");
  if (!(p.compat_base_radius > 0.f) || !std::isfinite(p.compat_base_radius))
    fail("compat_base_radius must be finite and > 0");
  // The view set must parse: frame a dummy centre.
  ViewFraming framing{Eigen::Vector3f::Zero(), 1.f};
  const auto views = make_views(p.views, Intrinsics::square(p.image_size), framing);
  if (views.empty()) fail("view set '" + p.views + "' is empty");
}

std::string to_json(const BishPaParams& p) {
  const nlohmann::json j = {{"name", p.name},
                            {"image_size", p.image_size},
                            {"dataset_slabs", p.dataset_slabs},
                            {"test_slabs", p.test_slabs},
                            {"views", p.views},
                            {"centre", to_string(p.centre)},
                            {"surfel_radius", p.surfel_radius},
                            {"drop_border", p.drop_border},
                            {"slab_method", to_string(p.slab_method)},
                            {"dp_compat", p.dp_compat},
                            {"prototypes", p.prototypes},
                            {"prototypes_compat", p.prototypes_compat},
                            {"seed", p.seed},
                            {"surfels_compat", p.surfels_compat},
                            {"compat_base_radius", p.compat_base_radius},
                            {"clip_compat", p.clip_compat}};
  return j.dump();
}

BishPaParams bish_pa_params_from_json(std::string_view json, const std::string& what) {
  BishPaParams p;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    p.name = j.at("name").get<std::string>();
    p.image_size = j.at("image_size").get<int>();
    p.dataset_slabs = j.at("dataset_slabs").get<int>();
    p.test_slabs = j.at("test_slabs").get<int>();
    p.views = j.at("views").get<std::string>();
    p.centre = centre_mode_from_string(j.at("centre").get<std::string>());
    p.surfel_radius = j.at("surfel_radius").get<float>();
    p.drop_border = j.at("drop_border").get<bool>();
    p.slab_method = slab_method_from_string(j.at("slab_method").get<std::string>());
    p.dp_compat = j.at("dp_compat").get<bool>();
    p.prototypes = j.at("prototypes").get<int>();
    p.prototypes_compat = j.at("prototypes_compat").get<bool>();
    p.seed = j.at("seed").get<std::uint64_t>();
    p.surfels_compat = j.value("surfels_compat", false);
    p.compat_base_radius = j.value("compat_base_radius", 0.005f);
    p.clip_compat = j.value("clip_compat", false);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput(what + ": BiSH-PA parameters: " + e.what());
  }
  validate(p);
  return p;
}

std::string_view to_string(SlabMethod method) {
  switch (method) {
    case SlabMethod::persistence:
      return "persistence";
    case SlabMethod::persistence_clean:
      return "persistence-clean";
    case SlabMethod::topology:
      return "topology";
  }
  return "?";
}

SlabMethod slab_method_from_string(std::string_view name) {
  if (name == "persistence") return SlabMethod::persistence;
  if (name == "persistence-clean") return SlabMethod::persistence_clean;
  if (name == "topology") return SlabMethod::topology;
  throw InvalidInput("unknown slab method '" + std::string(name) +
                     "' (expected persistence, persistence-clean or topology)");
}

std::string_view to_string(CentreMode mode) {
  return mode == CentreMode::paper ? "paper" : "ref";
}

CentreMode centre_mode_from_string(std::string_view name) {
  if (name == "paper") return CentreMode::paper;
  if (name == "ref") return CentreMode::ref;
  throw InvalidInput("unknown centre mode '" + std::string(name) + "' (expected paper or ref)");
}

}  // namespace partgrasp
