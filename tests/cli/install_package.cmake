# The installed CMake package works for another project: install the build into a fresh prefix,
# configure and build bindings/examples/segment_cloud against it (find_package(partgrasp)), run
# it on builtin:mug and expect the category "mug" with a point count per part.
#
#   cmake -DBUILD_DIR=<build> -DSOURCE_DIR=<repo> -DWORK=<scratch> [-DGENERATOR=Ninja]
#         [-DMAKE_PROGRAM=...] [-DCXX_COMPILER=...] [-DLAUNCHER=ccache] -P install_package.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_package.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT GENERATOR)
  set(GENERATOR Ninja)
endif()

set(prefix ${WORK}/prefix)
set(example_build ${WORK}/segment_cloud)
file(REMOVE_RECURSE ${WORK})

# Runs a step, failing the test with its output when it fails.
function(run_step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

# What is installed must be up to date: a no-op under ctest after a build, a rebuild when the
# test is run on its own after an edit.
run_step("building the installed targets" ${CMAKE_COMMAND} --build ${BUILD_DIR}
         --target partgrasp_kernels partgrasp_engine partgrasp_pipeline partgrasp)
run_step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f lib/cmake/partgrasp/partgraspConfig.cmake lib/cmake/partgrasp/partgraspConfigVersion.cmake
          lib/cmake/partgrasp/partgraspTargets.cmake lib/libpartgrasp_pipeline.a bin/partgrasp
          include/partgrasp/pipeline/recognition/segmenter.hpp)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()

set(configure_args -S ${SOURCE_DIR}/bindings/examples/segment_cloud -B ${example_build}
    -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
if(MAKE_PROGRAM)
  list(APPEND configure_args -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM})
endif()
if(CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
if(LAUNCHER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
run_step("configuring the example" ${CMAKE_COMMAND} ${configure_args})
run_step("building the example" ${CMAKE_COMMAND} --build ${example_build})

run_step("segment_cloud builtin:mug" ${example_build}/segment_cloud builtin:mug)
# builtin:mug: mug, then "  body: N points" and "  handle: N points".
if(NOT step_output MATCHES "^builtin:mug: mug\n"
   OR NOT step_output MATCHES "\n  body: [0-9]+ points\n"
   OR NOT step_output MATCHES "\n  handle: [0-9]+ points\n")
  message(FATAL_ERROR "segment_cloud printed, expected the category mug and its two parts:\n"
          "${step_output}")
endif()
message(STATUS "segment_cloud: ${step_output}")
