partgrasp_layer_sources(pipeline_sources ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(partgrasp_pipeline ${pipeline_sources})
add_library(partgrasp::pipeline ALIAS partgrasp_pipeline)
set_target_properties(partgrasp_pipeline PROPERTIES EXPORT_NAME pipeline OUTPUT_NAME partgrasp_pipeline)
target_include_directories(partgrasp_pipeline PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# PCL (kd-trees, RANSAC, clustering), OctoMap, FCL, OMPL, urdfdom, maxflow, JSON, OpenCV (the
# evaluation plots' drawing and text) and MuJoCo stay private to .cpp files.
target_link_libraries(partgrasp_pipeline PUBLIC partgrasp::engine
  PRIVATE partgrasp_flags ${PCL_LIBRARIES} octomap fcl ${OMPL_LIBRARIES} urdfdom::urdfdom_model
          PkgConfig::MAXFLOW PkgConfig::TINYXML nlohmann_json::nlohmann_json ${OpenCV_LIBS} ZLIB::ZLIB
          mujoco::mujoco)
# MuJoCo's renderer draws the physics runs' frames into a windowless EGL context.
if(PARTGRASP_WITH_EGL)
  target_link_libraries(partgrasp_pipeline PRIVATE OpenGL::EGL)
  target_compile_definitions(partgrasp_pipeline PRIVATE PARTGRASP_HAVE_EGL=1)
endif()
target_include_directories(partgrasp_pipeline SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS}
  ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(partgrasp_pipeline PRIVATE ${PCL_DEFINITIONS})
target_compile_definitions(partgrasp_pipeline PRIVATE PARTGRASP_VERSION="${PROJECT_VERSION}")

install(TARGETS partgrasp_pipeline EXPORT partgraspTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
