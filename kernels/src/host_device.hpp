// PARTGRASP_HD marks the functions that both the host and the CUDA kernels run (flat_bish.hpp,
// label_fill.hpp): host-and-device force-inlined under nvcc, plain inline otherwise.
#pragma once

#if defined(__CUDACC__)
#define PARTGRASP_HD __host__ __device__ __forceinline__
#else
#define PARTGRASP_HD inline
#endif
