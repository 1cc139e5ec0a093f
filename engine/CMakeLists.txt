partgrasp_layer_sources(engine_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Exactly one of the two EGL files is built.
if(PARTGRASP_WITH_EGL)
  list(FILTER engine_sources EXCLUDE REGEX "egl_unavailable\\.cpp$")
else()
  list(FILTER engine_sources EXCLUDE REGEX "(projector_egl|egl_context)\\.cpp$")
endif()
# The CUDA splatter (backend "cuda", docs/gpu.md) with CUDA; projector_cuda.cpp reports it
# unavailable otherwise. -fmad=false: its q_z must round as the CPU splatter's does.
if(PARTGRASP_CUDA)
  list(APPEND engine_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/cuda_splatter.cu)
  set_source_files_properties(src/cuda_splatter.cu PROPERTIES COMPILE_OPTIONS "-fmad=false")
endif()
add_library(partgrasp_engine ${engine_sources})
add_library(partgrasp::engine ALIAS partgrasp_engine)
set_target_properties(partgrasp_engine PROPERTIES EXPORT_NAME engine OUTPUT_NAME partgrasp_engine)
target_include_directories(partgrasp_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen is in public headers (poses); PCL, Embree, OpenCV, EGL stay private to .cpp files.
target_link_libraries(partgrasp_engine
  PUBLIC partgrasp::kernels Eigen3::Eigen TBB::tbb
  PRIVATE partgrasp_flags embree ${OpenCV_LIBS} ${PCL_LIBRARIES} ZLIB::ZLIB)
target_include_directories(partgrasp_engine SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(partgrasp_engine PRIVATE ${PCL_DEFINITIONS}
  PARTGRASP_VERSION="${PROJECT_VERSION}")
if(PARTGRASP_CUDA)
  partgrasp_link_cuda_search(partgrasp_engine)
endif()
if(PARTGRASP_WITH_EGL)
  target_link_libraries(partgrasp_engine PRIVATE OpenGL::EGL OpenGL::OpenGL)
  target_compile_definitions(partgrasp_engine PRIVATE PARTGRASP_HAVE_EGL=1)
endif()
# Lets the footprint loop vectorise: packed square roots (no errno is read) and if-converted
# selects (no floating-point trap is enabled).
set_source_files_properties(src/projector_cpu.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

install(TARGETS partgrasp_engine EXPORT partgraspTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
