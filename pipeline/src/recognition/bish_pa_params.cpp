#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

#include <cmath>
#include <string>

#include <optional>
#include <type_traits>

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

namespace {

// The value of `key` as a T, or InvalidInput naming the key and what it must be.
template <typename T>
T field(const nlohmann::json& j, const char* key, std::optional<T> fallback = std::nullopt) {
  const auto it = j.find(key);
  if (it == j.end()) {
    if (fallback) return *fallback;
    throw InvalidInput(std::string("missing key \"") + key + "\"");
  }
  const bool ok = std::is_same_v<T, bool>          ? it->is_boolean()
                  : std::is_same_v<T, std::string> ? it->is_string()
                  : std::is_integral_v<T>          ? it->is_number_integer()
                                                   : it->is_number();
  if (!ok) {
    const char* kind = std::is_same_v<T, bool>          ? "true or false"
                       : std::is_same_v<T, std::string> ? "a string"
                       : std::is_integral_v<T>          ? "an integer"
                                                        : "a number";
    throw InvalidInput(std::string(key) + ": " + it->dump() + ", expected " + kind);
  }
  return it->get<T>();
}

}  // namespace

BishPaParams bish_pa_params_from_json(std::string_view json, const std::string& what) {
  BishPaParams p;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    if (!j.is_object()) throw InvalidInput("expected a JSON object");
    p.name = field<std::string>(j, "name");
    p.image_size = field<int>(j, "image_size");
    p.dataset_slabs = field<int>(j, "dataset_slabs");
    p.test_slabs = field<int>(j, "test_slabs");
    p.views = field<std::string>(j, "views");
    p.centre = centre_mode_from_string(field<std::string>(j, "centre"));
    p.surfel_radius = field<float>(j, "surfel_radius");
    p.drop_border = field<bool>(j, "drop_border");
    p.slab_method = slab_method_from_string(field<std::string>(j, "slab_method"));
    p.dp_compat = field<bool>(j, "dp_compat");
    p.prototypes = field<int>(j, "prototypes");
    p.prototypes_compat = field<bool>(j, "prototypes_compat");
    p.seed = field<std::uint64_t>(j, "seed");
    p.surfels_compat = field<bool>(j, "surfels_compat", false);
    p.compat_base_radius = field<float>(j, "compat_base_radius", 0.005f);
    p.clip_compat = field<bool>(j, "clip_compat", false);
    validate(p);
  } catch (const nlohmann::json::exception& e) {  // not JSON, or a number out of its type's range
    throw InvalidInput(what + ": BiSH-PA parameters: " + e.what());
  } catch (const InvalidInput& e) {  // a key missing or of a wrong type, an unknown name, a range
    throw InvalidInput(what + ": BiSH-PA parameters: " + e.what());
  }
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
