# The GPU check (issue 12, scripts/gpu-check.sh): a standalone build of what runs on the GPU, for
# a machine that has CUDA and a GPU but none of partgrasp's other dependencies (no PCL, Embree,
# OctoMap...). It compiles, from the same sources as the main build:
#   - the kernels library with the CUDA search and label transfer (all of kernels/),
#   - the projection part of the engine (the CPU splatter, the EGL backend and the CUDA
#     splatter),
# and the tests and the benchmark that need a GPU:
#   - kernels_cuda_search_test, kernels_flat_bank_test, kernels_label_transfer_test
#     (tests/kernels),
#   - gpu_psb_search_test: CUDA = CPU search and label transfer on PSB images (a bank exported by
#     the main build),
#   - engine_projector_egl_test (tests/engine): EGL device platform against the CPU splatter,
#   - engine_projector_cuda_test (tests/engine): the CUDA splatter against its passes on the
#     host (bit for bit) and against the CPU splatter,
#   - gpu_bench: the issue's speed ratios, as a table and JSON.
# Dependencies: TBB, Eigen 3.4, EGL + OpenGL headers and glvnd, GoogleTest's source
# (-DGTEST_SOURCE_DIR), CUDA. gpu-check.sh brings Debian's packages of the first four along.
# 3.18: CUDA architectures with -real; the GPU machine's CMake may be older than the main build's.
cmake_minimum_required(VERSION 3.18)
project(partgrasp_gpu_check LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

set(GTEST_SOURCE_DIR /usr/src/googletest CACHE PATH "GoogleTest's source tree")
option(GPU_CHECK_CUDA "Build the CUDA search" ON)

find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(${GTEST_SOURCE_DIR} googletest EXCLUDE_FROM_ALL)

add_library(gpu_check_flags INTERFACE)
target_compile_options(gpu_check_flags INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

file(GLOB kernel_sources ${ROOT}/kernels/src/*.cpp)
include(${ROOT}/cmake/partgrasp_cuda.cmake)
if(GPU_CHECK_CUDA)
  partgrasp_enable_cuda()
  list(FILTER kernel_sources EXCLUDE REGEX "cuda_[a-z_]*_off\\.cpp$")
  list(APPEND kernel_sources ${ROOT}/kernels/src/cuda_search.cu
    ${ROOT}/kernels/src/cuda_label_transfer.cu)
  set_source_files_properties(${ROOT}/kernels/src/cuda_label_transfer.cu PROPERTIES
    COMPILE_OPTIONS "-fmad=false")
endif()
add_library(partgrasp_kernels STATIC ${kernel_sources})
target_include_directories(partgrasp_kernels PUBLIC ${ROOT}/kernels/include)
target_link_libraries(partgrasp_kernels PUBLIC TBB::tbb PRIVATE gpu_check_flags)
if(GPU_CHECK_CUDA)
  partgrasp_link_cuda_search(partgrasp_kernels)
endif()

set(engine_names camera error image_batch projector projector_cpu projector_egl egl_context
    projector_cuda splat_passes surfel_cloud threads view_set)
set(engine_sources ${CMAKE_CURRENT_SOURCE_DIR}/embree_absent.cpp)
foreach(name IN LISTS engine_names)
  list(APPEND engine_sources ${ROOT}/engine/src/${name}.cpp)
endforeach()
if(GPU_CHECK_CUDA)
  list(APPEND engine_sources ${ROOT}/engine/src/cuda_splatter.cu)
  set_source_files_properties(${ROOT}/engine/src/cuda_splatter.cu PROPERTIES
    COMPILE_OPTIONS "-fmad=false")
endif()
add_library(partgrasp_projection STATIC ${engine_sources})
target_include_directories(partgrasp_projection PUBLIC ${ROOT}/engine/include
  PRIVATE ${ROOT}/engine/src)
target_link_libraries(partgrasp_projection PUBLIC partgrasp_kernels Eigen3::Eigen TBB::tbb
  PRIVATE OpenGL::EGL OpenGL::OpenGL gpu_check_flags)
target_compile_definitions(partgrasp_projection PRIVATE PARTGRASP_HAVE_EGL=1
  PARTGRASP_VERSION="gpu-check")
set_source_files_properties(${ROOT}/engine/src/projector_cpu.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
if(GPU_CHECK_CUDA)
  partgrasp_link_cuda_search(partgrasp_projection)
endif()

add_library(gpu_check_support STATIC ${ROOT}/tests/support/test_support.cpp)
target_include_directories(gpu_check_support PUBLIC ${ROOT}/tests/support)
target_link_libraries(gpu_check_support PUBLIC partgrasp_projection GTest::gtest)
target_compile_definitions(gpu_check_support PRIVATE
  PARTGRASP_SHARED_DIR="${ROOT}/../shared" PARTGRASP_TEST_DATA_DIR="${ROOT}/tests/data")

function(gpu_check_test name source)
  add_executable(${name} ${source} ${ARGN})
  target_link_libraries(${name} PRIVATE gpu_check_support GTest::gtest_main gpu_check_flags)
endfunction()
gpu_check_test(kernels_cuda_search_test ${ROOT}/tests/kernels/cuda_search_test.cpp)
gpu_check_test(kernels_flat_bank_test ${ROOT}/tests/kernels/flat_bank_test.cpp)
gpu_check_test(kernels_label_transfer_test ${ROOT}/tests/kernels/label_transfer_test.cpp)
gpu_check_test(gpu_psb_search_test ${CMAKE_CURRENT_SOURCE_DIR}/psb_search_test.cpp)
gpu_check_test(engine_projector_egl_test ${ROOT}/tests/engine/projector_egl_test.cpp)
gpu_check_test(engine_projector_cuda_test ${ROOT}/tests/engine/projector_cuda_test.cpp)
target_include_directories(kernels_cuda_search_test PRIVATE ${ROOT}/tests/kernels)
target_include_directories(kernels_flat_bank_test PRIVATE ${ROOT}/tests/kernels)
target_include_directories(kernels_label_transfer_test PRIVATE ${ROOT}/tests/kernels)
target_include_directories(gpu_psb_search_test PRIVATE ${ROOT}/tests/kernels)

add_executable(gpu_bench ${CMAKE_CURRENT_SOURCE_DIR}/gpu_bench.cpp)
target_include_directories(gpu_bench PRIVATE ${ROOT}/tests/kernels ${ROOT}/tests/support)
target_link_libraries(gpu_bench PRIVATE gpu_check_support gpu_check_flags)
