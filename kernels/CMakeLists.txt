partgrasp_layer_sources(kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The CUDA search (issue 12): cuda_search.cu with CUDA, else cuda_search_off.cpp, which reports
# the GPU path unavailable.
if(PARTGRASP_CUDA)
  list(FILTER kernel_sources EXCLUDE REGEX "cuda_search_off\\.cpp$")
  list(APPEND kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda_search.cu)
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
