// The CUDA label transfer of a build without CUDA: it reports itself unavailable, so callers
// transfer on the CPU (cuda_label_transfer.cu is the real one).
#include "partgrasp/kernels/cuda_label_transfer.hpp"

#include <string>

namespace partgrasp {

namespace {
constexpr const char* kNotBuilt =
    "partgrasp was built without CUDA (PARTGRASP_CUDA=OFF, or CMake found no CUDA compiler)";
}

struct CudaLabelBank::Impl {};

CudaLabelBank::CudaLabelBank(std::span<const LabelRunImage* const>) {
  throw CudaUnavailable(std::string("cuda label transfer: ") + kNotBuilt);
}
CudaLabelBank::~CudaLabelBank() = default;
CudaLabelBank::CudaLabelBank(CudaLabelBank&&) noexcept = default;
CudaLabelBank& CudaLabelBank::operator=(CudaLabelBank&&) noexcept = default;

int CudaLabelBank::size() const {
  throw CudaUnavailable(kNotBuilt);
}
std::size_t CudaLabelBank::device_bytes() const {
  throw CudaUnavailable(kNotBuilt);
}
void CudaLabelBank::transfer_labels(std::span<const LabelTransferJob>, const TransferOptions&,
                                    std::span<std::int16_t>) const {
  throw CudaUnavailable(kNotBuilt);
}

}  // namespace partgrasp
