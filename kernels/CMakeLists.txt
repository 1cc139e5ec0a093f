partgrasp_layer_sources(kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The CUDA search and label transfer (issue 12): cuda_*.cu with CUDA, else cuda_*_off.cpp, which
# report the GPU path unavailable. -fmad=false: the transfer's double arithmetic must round as
# the host's does (label_fill.hpp).
if(PARTGRASP_CUDA)
  list(FILTER kernel_sources EXCLUDE REGEX "cuda_[a-z_]*_off\\.cpp$")
  list(APPEND kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda_search.cu
    ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda_label_transfer.cu)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/cuda_label_transfer.cu PROPERTIES
    COMPILE_OPTIONS "-fmad=false")
endif()
add_library(partgrasp_kernels ${kernel_sources})
add_library(partgrasp::kernels ALIAS partgrasp_kernels)
set_target_properties(partgrasp_kernels PROPERTIES EXPORT_NAME kernels OUTPUT_NAME partgrasp_kernels)
target_include_directories(partgrasp_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(partgrasp_kernels PUBLIC TBB::tbb PRIVATE partgrasp_flags)
if(PARTGRASP_CUDA)
  partgrasp_link_cuda_search(partgrasp_kernels)
endif()

install(TARGETS partgrasp_kernels EXPORT partgraspTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
