# The plan viewer (README.md): the JavaScript in src/ and three.js (npm) bundled by esbuild into
# one script, embedded into the pipeline library as partgrasp::viewer_bundle_js(), which
# viewer_page_html() inlines into each page. Bundling runs in the build tree; node_modules comes
# from `npm ci` (scripts/setup.sh), never from the build.
option(PARTGRASP_WITH_VIEWER "Embed the three.js plan viewer (needs node and bindings/viewer/node_modules)" ON)
if(NOT PARTGRASP_WITH_VIEWER)
  return()
endif()

set(_viewer_src ${CMAKE_CURRENT_LIST_DIR})
set(_viewer_hint "run bash scripts/setup.sh, which runs npm ci in bindings/viewer, or configure with -DPARTGRASP_WITH_VIEWER=OFF")
find_program(PARTGRASP_NODE_EXECUTABLE NAMES node nodejs DOC "node, which bundles the plan viewer")
if(NOT PARTGRASP_NODE_EXECUTABLE)
  message(FATAL_ERROR "PARTGRASP_WITH_VIEWER: node not found; ${_viewer_hint}")
endif()
if(NOT EXISTS ${_viewer_src}/node_modules/three/package.json OR
   NOT EXISTS ${_viewer_src}/node_modules/esbuild/package.json)
  message(FATAL_ERROR "PARTGRASP_WITH_VIEWER: ${_viewer_src}/node_modules is missing or incomplete; ${_viewer_hint}")
endif()

file(GLOB _viewer_js CONFIGURE_DEPENDS ${_viewer_src}/src/*.js)
set(_bundle ${CMAKE_CURRENT_BINARY_DIR}/viewer.js)
set(_bundle_cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cpp)
add_custom_command(OUTPUT ${_bundle}
  COMMAND ${PARTGRASP_NODE_EXECUTABLE} ${_viewer_src}/build.mjs --outfile ${_bundle}
  WORKING_DIRECTORY ${_viewer_src}
  DEPENDS ${_viewer_js} ${_viewer_src}/build.mjs ${_viewer_src}/package-lock.json
  COMMENT "Bundling the plan viewer (three.js, esbuild)"
  VERBATIM)
add_custom_command(OUTPUT ${_bundle_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${_bundle} -DOUT=${_bundle_cpp} -P ${_viewer_src}/embed.cmake
  DEPENDS ${_bundle} ${_viewer_src}/embed.cmake
  COMMENT "Embedding the plan viewer bundle"
  VERBATIM)
# The library is defined in pipeline/, so the custom commands' rule is attached through this
# target: pipeline waits for it, and the generated source is listed with the library.
add_custom_target(partgrasp_viewer_bundle DEPENDS ${_bundle_cpp})
target_sources(partgrasp_pipeline PRIVATE ${_bundle_cpp})
add_dependencies(partgrasp_pipeline partgrasp_viewer_bundle)
# Only viewer_page.cpp needs to know, so switching the option recompiles that one file.
set_source_files_properties(${PROJECT_SOURCE_DIR}/pipeline/src/plan/viewer_page.cpp
  TARGET_DIRECTORY partgrasp_pipeline PROPERTIES COMPILE_DEFINITIONS PARTGRASP_HAVE_VIEWER=1)
