// The parameters of BiSH-PA recognition: what a part dataset is rendered and cut with (stored in
// the dataset file, and applied unchanged to every test cloud), and the paper's sets P1-P5
// (paper.md Table II, spec §7).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/slabs.hpp"

namespace partgrasp {

struct BishPaParams {
  std::string name = "P1";     // the set these values came from ("custom" once edited)
  int image_size = 256;        // w_g: views are image_size² with f = w_g
  int dataset_slabs = 5;       // K_S
  int test_slabs = 10;         // K_T
  std::string views = "grid";  // K_vv: "grid" (40), "grid:90,45" (24), "grid:45,30" (60), ...
  CentreMode centre = CentreMode::paper;  // Q1
  // Mesh inputs: one surfel per vertex with this radius in the model's units; 0 = automatic
  // (1.5 sqrt(A / (π V)), so discs overlap and masks have no pin holes).
  float surfel_radius = 0.f;
  // compat/clean switches of spec §9 that change the stored images.
  bool drop_border = true;                           // Q5 (compat)
  SlabMethod slab_method = SlabMethod::persistence;  // Q7 (compat)
  // Q9: clean by default (the DP swaps roles when the test image has fewer slabs): +4.1 points
  // of PSB categorisation over compat with P1 (docs/recognition.md).
  bool dp_compat = false;
  // Q3 (compat): re-estimate normals (kNN 10) and enlarge radii by the reference renderer's 5-NN
  // rule from a base of `compat_base_radius` before projecting every cloud, dataset and query.
  bool surfels_compat = false;
  float compat_base_radius = 0.005f;
  // Q4 (compat): the reference's absolute clipping, camera depth < 0.1 or > 5 (model units).
  bool clip_compat = false;
  // Prototypes (spec §4): K_proto per category; clean = PAM (deterministic), compat = the
  // reference's random k-medoids with integer averages, seeded.
  int prototypes = 2;
  bool prototypes_compat = false;
  std::uint64_t seed = 1;

  BishOptions bish_options() const {
    BishOptions o;
    o.dp_compat = dp_compat;
    return o;
  }
  SlabOptions slab_options() const {
    SlabOptions o;
    o.method = slab_method;
    return o;
  }
};

// "P1" .. "P5" (Table II): w_g 256/512, slabs 5/10 or 10/20, K_vv 40/24/60. Throws InvalidInput
// for any other name, listing the accepted ones.
BishPaParams bish_pa_params(std::string_view name);
std::vector<std::string> bish_pa_param_names();

// Checks ranges (image size 16..2048, 1 <= slabs <= kMaxSlabs, prototypes >= 1, the view set
// parses); throws InvalidInput naming the field.
void validate(const BishPaParams& params);

// The parameters as a JSON object (every field, enums by name), and back. The dataset file,
// `dataset info` and evaluation reports all use this one form. from_json throws InvalidInput
// naming the missing or bad field; `what` names the source in the message.
std::string to_json(const BishPaParams& params);
BishPaParams bish_pa_params_from_json(std::string_view json, const std::string& what);

std::string_view to_string(SlabMethod method);
SlabMethod slab_method_from_string(std::string_view name);  // throws InvalidInput
std::string_view to_string(CentreMode mode);
CentreMode centre_mode_from_string(std::string_view name);  // throws InvalidInput

}  // namespace partgrasp
