# The CUDA search's build (issue 12, docs/gpu.md), shared by the main build and the standalone
# GPU check (tests/gpu/CMakeLists.txt).

# Enables CUDA for sm_80 and sm_90 (with sm_90 PTX for newer GPUs) unless
# CMAKE_CUDA_ARCHITECTURES says otherwise. The .cu files take C++20 like the rest, but CMake 3.25
# knows no C++20 flag for nvcc and refuses to configure: it is given here (nvcc 12 and later
# take it). A macro: enable_language() must run in the caller's scope.
macro(partgrasp_enable_cuda)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 80-real 90)
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  set(CMAKE_CUDA_STANDARD 20)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  if(NOT CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
    set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
    set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
  endif()
endmacro()

# Makes `target` (the kernels library, which lists kernels/src/cuda_search.cu) link the CUDA
# runtime statically: a program needs only the driver (libcuda) at run time, and runs, reporting
# the GPU path unavailable, where there is none.
function(partgrasp_link_cuda_search target)
  set_target_properties(${target} PROPERTIES CUDA_RUNTIME_LIBRARY Static)
  target_link_libraries(${target} PRIVATE CUDA::cudart_static)
  target_compile_definitions(${target} PUBLIC PARTGRASP_HAVE_CUDA=1)
endfunction()
