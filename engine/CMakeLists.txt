partgrasp_layer_sources(engine_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Exactly one of the two EGL files is built.
if(PARTGRASP_WITH_EGL)
  list(FILTER engine_sources EXCLUDE REGEX "egl_unavailable\\.cpp$")
else()
  list(FILTER engine_sources EXCLUDE REGEX "(projector_egl|egl_context)\\.cpp$")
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
