partgrasp_layer_sources(pipeline_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(partgrasp_pipeline ${pipeline_sources})
add_library(partgrasp::pipeline ALIAS partgrasp_pipeline)
set_target_properties(partgrasp_pipeline PROPERTIES EXPORT_NAME pipeline OUTPUT_NAME partgrasp_pipeline)
target_include_directories(partgrasp_pipeline PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(partgrasp_pipeline PUBLIC partgrasp::engine PRIVATE partgrasp_flags)
target_compile_definitions(partgrasp_pipeline PRIVATE PARTGRASP_VERSION="${PROJECT_VERSION}")
