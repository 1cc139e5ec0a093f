// Command-line options shared by the recognition commands (categorize, segment, eval,
// recognize): the BiSH-PA parameter overrides and the query-time switches of spec §9.
#pragma once

#include <functional>
#include <iostream>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/eval/recognition_eval.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"

namespace partgrasp::cli {

// Options shared by categorize, segment and eval: every compat/clean switch of spec §9 that is
// chosen at query time.
struct QueryArgs {
  std::string bish_s = "oneway";
  std::string refine = "graphcut";
  std::string weights = "ref-clean";
  std::string transfer = "clean";
  std::string backend = "cpu";
  std::string device = "cpu";
  bool no_prune = false;
  bool all_images = false;
  double lambda = 4.0;
  int graph_k = 10;

  mutable bool device_note_said = false;

  void add_to(CLI::App* c) {
    c->add_option("--bish-s", bish_s,
                  "Category set distance: oneway (the reference) or symmetric (eq. 3)")
        ->capture_default_str();
    c->add_option("--refine", refine, "Label optimisation: graphcut, icm (the reference) or none")
        ->capture_default_str();
    c->add_option("--weights", weights, "Vote weights: ref-clean, ref (quirk Q14) or uniform")
        ->capture_default_str();
    c->add_option("--transfer", transfer, "Label transfer: clean or compat (quirk Q13)")
        ->capture_default_str();
    c->add_option("--backend", backend, "Projection backend: cpu, embree, egl or cuda")
        ->capture_default_str();
    c->add_option("--lambda", lambda, "Graph cut: weight of the smoothness term (spec §6)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    c->add_option("--graph-k", graph_k, "Graph cut: neighbours of the kNN graph")
        ->capture_default_str()
        ->check(CLI::Range(1, 100));
    c->add_option("--device", device,
                  "Where the BiSH searches and label transfers run: cpu or cuda (an NVIDIA GPU; "
                  "same results). Without a usable GPU, cuda says why and runs on the CPU")
        ->capture_default_str()
        ->check(CLI::IsMember({"cpu", "cuda"}));
    c->add_flag("--no-prune", no_prune, "Exhaustive search (no lower-bound pruning; same results)");
    c->add_flag("--all-images", all_images, "Categorise against every image, not only prototypes");
  }
  // --device, or cpu when cuda cannot run here; says so on stderr, once.
  SearchDevice search_device() const {
    std::string note;
    const SearchDevice d = usable_search_device(search_device_from_string(device), &note);
    if (!note.empty() && !device_note_said)
      std::cerr << "partgrasp: --device cuda: " << note << "\n";
    device_note_said = true;
    return d;
  }
  CategorizeOptions categorize() const {
    CategorizeOptions o;
    o.device = search_device();
    o.distance = set_distance_from_string(bish_s);
    o.prune = !no_prune;
    o.all_images = all_images;
    return o;
  }
  SegmentOptions segment() const {
    SegmentOptions o;
    o.refine = refinement_from_string(refine);
    o.weights = weight_mode_from_string(weights);
    if (transfer != "clean" && transfer != "compat")
      throw InvalidInput("--transfer '" + transfer + "': expected clean or compat");
    o.transfer.compat = transfer == "compat";
    o.graphcut.lambda = lambda;
    o.graphcut.neighbours = graph_k;
    o.prune = !no_prune;
    o.device = search_device();
    return o;
  }
};

// Dataset-side parameters that may override a named set.
struct ParamArgs {
  std::string set = "P1";
  std::string centre;
  std::string slabs;
  float radius = -1.f;
  bool prototypes_compat = false;
  bool keep_border = false;
  bool dp_compat = false;
  bool surfels_compat = false;
  bool clip_compat = false;

  void add_to(CLI::App* c) {
    c->add_option("--params", set, "Parameter set of Table II: P1..P5")->capture_default_str();
    c->add_option("--centre", centre, "Override: paper (centroid) or ref (box centre), quirk Q1");
    c->add_option("--slabs", slabs, "Override: persistence, persistence-clean or topology (Q7)");
    c->add_option("--radius", radius, "Override: mesh vertex surfel radius (0 = automatic)");
    c->add_flag("--prototypes-compat", prototypes_compat, "The reference's random k-medoids (Q12)");
    c->add_flag("--keep-border", keep_border, "Count border pixels (clean Q5)");
    c->add_flag("--surfels-compat", surfels_compat,
                "Re-estimate normals and enlarge radii as the reference renderer (Q3)");
    c->add_flag("--clip-compat", clip_compat, "The reference's near 0.1 / far 5 clipping (Q4)");
    c->add_flag("--dp-compat", dp_compat,
                "The reference's DP when the test image has fewer slabs (Q9; default: swap roles)");
  }
  BishPaParams params() const {
    BishPaParams p = bish_pa_params(set);
    const BishPaParams named = p;
    if (!centre.empty()) p.centre = centre_mode_from_string(centre);
    if (!slabs.empty()) p.slab_method = slab_method_from_string(slabs);
    if (radius >= 0) p.surfel_radius = radius;
    p.prototypes_compat = prototypes_compat;
    p.drop_border = !keep_border;
    p.dp_compat = dp_compat;
    p.surfels_compat = surfels_compat;
    p.clip_compat = clip_compat;
    // Any override makes it a custom set (the name is still equal, so the JSON compares the rest).
    if (to_json(p) != to_json(named)) p.name = set + "+custom";
    validate(p);
    return p;
  }
};

// The recognition switches of a run or an evaluation: `params` (the dataset's or the command
// line's) and the query options.
inline void set_recognition_options(const BishPaParams& params, const QueryArgs& query,
                                    RecognitionEvalOptions& o) {
  o.params = params;
  o.categorize = query.categorize();
  o.segment = query.segment();
  o.backend = query.backend;
}

// A progress line "\r<what> done / total" on a terminal, nothing when stderr is not one.
inline std::function<void(int, int)> progress_line(std::string what) {
  if (!isatty(STDERR_FILENO)) return {};
  return [what = std::move(what)](int done, int total) {
    std::cerr << "\r" << what << " " << done << " / " << total << std::flush;
    if (done == total) std::cerr << "\n";
  };
}

// An evaluation's outputs: the JSON and the Markdown to their files when asked for (atomically),
// the Markdown to stdout.
inline void write_eval_outputs(const std::string& json_path, const std::string& markdown_path,
                               const std::string& json, const std::string& markdown) {
  if (!json_path.empty())
    write_atomically(json_path, [&](std::ostream& out) { out << json << "\n"; });
  if (!markdown_path.empty())
    write_atomically(markdown_path, [&](std::ostream& out) { out << markdown; });
  std::cout << markdown;
}

}  // namespace partgrasp::cli
