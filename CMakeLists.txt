cmake_minimum_required(VERSION 3.25)
# C is enabled as well: PCL's VTK config needs MPI::MPI_C (see docs, debian-notes).
project(partgrasp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PARTGRASP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PARTGRASP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PARTGRASP_WITH_EGL "Build the EGL/OpenGL projection backend" ON)
option(PARTGRASP_NATIVE "Tune for this machine (-march=native). Off: Debian's PCL is built without it, and mixing breaks Eigen alignment" OFF)
set(PARTGRASP_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined or thread")
option(PARTGRASP_FUZZ "Build the libFuzzer harnesses of the readers (clang; scripts/fuzz.sh)" OFF)
# The CUDA paths (issue 12: the nearest-image search, the label transfer and the splatter): on by
# default when CMake finds a CUDA compiler. They are built for Hopper (sm_90, with PTX for newer
# GPUs) and Ampere (sm_80); without a GPU at run time the GPU path reports itself unavailable and
# the CPU path runs.
if(NOT DEFINED PARTGRASP_CUDA)
  if(NOT DEFINED CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX}
     AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)  # the toolkit's place, often not on PATH
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  set(_cuda_default OFF)
  if(CMAKE_CUDA_COMPILER)
    set(_cuda_default ON)
  endif()
endif()
option(PARTGRASP_CUDA "Build the CUDA search, label transfer and splatter (needs nvcc)"
  ${_cuda_default})
include(cmake/partgrasp_cuda.cmake)
if(PARTGRASP_CUDA)
  partgrasp_enable_cuda()
  message(STATUS "partgrasp: CUDA on (${CMAKE_CUDA_COMPILER}, architectures ${CMAKE_CUDA_ARCHITECTURES})")
else()
  message(STATUS "partgrasp: CUDA off")
endif()

include(cmake/partgrasp_options.cmake)
# Install layout (bin, lib, include) for the layers' install() rules and the package below.
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL 1.13 REQUIRED COMPONENTS common io features search kdtree filters
  sample_consensus segmentation)
find_package(octomap REQUIRED)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Boykov-Kolmogorov max-flow (libmaxflow-dev) for the graph-cut label optimisation; it ships
# only a pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)
# TinyXML, the XML parser urdfdom uses: the URDF loader parses with it first, for the line of a
# malformed file (urdfdom reports the error without it).
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
# MuJoCo (libmujoco-dev 2.2): the physics-checked executor (pipeline/execution/mujoco_executor).
find_package(mujoco 2.2 REQUIRED)
if(PARTGRASP_WITH_EGL)
  find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(pipeline)
add_subdirectory(bindings)

# The installed CMake package: find_package(partgrasp) gives partgrasp::kernels, ::engine and
# ::pipeline. The libraries are static, so their private dependencies are in the exported link
# interface as $<LINK_ONLY:...>; partgraspConfig.cmake finds them again. partgrasp_flags is
# exported too (as partgrasp::flags): through LINK_ONLY a consumer gets only its link options,
# which a sanitizer build needs.
set_target_properties(partgrasp_flags PROPERTIES EXPORT_NAME flags)
install(TARGETS partgrasp_flags EXPORT partgraspTargets)
set(PARTGRASP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/partgrasp)
install(EXPORT partgraspTargets NAMESPACE partgrasp:: DESTINATION ${PARTGRASP_INSTALL_CMAKEDIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/partgraspConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/partgraspConfig.cmake
  INSTALL_DESTINATION ${PARTGRASP_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/partgraspConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/partgraspConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/partgraspConfigVersion.cmake
        DESTINATION ${PARTGRASP_INSTALL_CMAKEDIR})

if(PARTGRASP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PARTGRASP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PARTGRASP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
