// libFuzzer harness: the PSB per-face label reader (load_psb_model, engine/psb.hpp). A scratch
// PSB folder holds one category of two labels and one model, a square pyramid of 6 faces; the
// input is its .seg file. Every 4th input goes to the .vseg file instead (5 vertices), with a
// valid .seg beside it.
#include "fuzz_support.hpp"
#include "partgrasp/engine/psb.hpp"

namespace {

const partgrasp::PsbIndex& index() {
  static const partgrasp::PsbIndex psb = [] {
    using partgrasp::fuzz::write_scratch;
    write_scratch("psb/categories.tsv", "category\tsemantic\tlabels\nPyramid\t1\tbase,side\n");
    write_scratch("psb/folds.tsv", "model\tcategory\tfold\n1\tPyramid\t0\n");
    write_scratch("psb/Pyramid/1.off",
                  "OFF\n5 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 0.8\n3 0 2 1\n3 0 3 2\n"
                  "3 0 1 4\n3 1 2 4\n3 2 3 4\n3 3 0 4\n");
    return partgrasp::read_psb_index(partgrasp::fuzz::scratch_dir() / "psb");
  }();
  return psb;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const partgrasp::PsbIndex& psb = index();
  const std::filesystem::path dir = partgrasp::fuzz::scratch_dir() / "psb";
  const bool vertex_labels = size % 4 == 3;
  std::filesystem::remove(dir / "Pyramid/1.vseg");
  if (vertex_labels) {
    partgrasp::fuzz::write_scratch("psb/Pyramid/1.seg", "0\n0\n1\n1\n1\n1\n");
    partgrasp::fuzz::write_scratch("psb/Pyramid/1.vseg", partgrasp::fuzz::as_text(data, size));
  } else {
    partgrasp::fuzz::write_scratch("psb/Pyramid/1.seg", partgrasp::fuzz::as_text(data, size));
  }
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::load_psb_model(psb, dir, "Pyramid", 1); });
  return 0;
}
