include(GoogleTest)

# Where the optional real data lives (the PSB copy in ../shared); tests skip, saying so,
# when it is absent. Override with -DPARTGRASP_SHARED_DIR=... or the env var of the same name.
set(PARTGRASP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Optional shared data folder")

add_library(partgrasp_test_support STATIC support/test_support.cpp)
target_include_directories(partgrasp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(partgrasp_test_support PUBLIC partgrasp::engine GTest::gtest PRIVATE partgrasp_flags)
target_compile_definitions(partgrasp_test_support PRIVATE
  PARTGRASP_SHARED_DIR="${PARTGRASP_SHARED_DIR}"
  PARTGRASP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# Built without EGL, the EGL tests skip (saying why) instead of failing.
set(_test_env "")
if(NOT PARTGRASP_WITH_EGL)
  set(_test_env "PARTGRASP_ALLOW_NO_EGL=1")
endif()

# One test program per file: tests/<layer>/<name>_test.cpp -> <layer>_<name>_test.
foreach(layer kernels engine pipeline)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cpp)
  foreach(_src IN LISTS _tests)
    get_filename_component(_name ${_src} NAME_WE)
    set(_exe ${layer}_${_name})
    add_executable(${_exe} ${_src})
    target_link_libraries(${_exe} PRIVATE partgrasp::${layer} partgrasp_test_support
      GTest::gtest_main partgrasp_flags)
    gtest_discover_tests(${_exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer}
      ENVIRONMENT "${_test_env}")
  endforeach()
endforeach()

# The programs that run Mesa's EGL driver: no leak check under AddressSanitizer (the file says why).
foreach(_exe engine_projector_egl_test engine_projector_agreement_test)
  target_sources(${_exe} PRIVATE support/mesa_leak_check_off.cpp)
endforeach()

# pcl_convert.hpp is the one engine header that exposes PCL types, so its test (like any user of
# it) needs PCL's headers itself; the engine keeps PCL private.
if(TARGET engine_pcl_convert_test)
  target_include_directories(engine_pcl_convert_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(engine_pcl_convert_test PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(engine_pcl_convert_test PRIVATE ${PCL_LIBRARIES})
endif()

# The CLI, run as a user would.
set(_cli_backends "cpu;embree")
if(PARTGRASP_WITH_EGL)
  list(APPEND _cli_backends egl)
endif()
string(REPLACE ";" "," _cli_backends "${_cli_backends}")
add_test(NAME cli.render_builtin
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -DBACKENDS=${_cli_backends}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/render_builtin.cmake)
add_test(NAME cli.bad_input
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.cmake)
add_test(NAME cli.recognition
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -DPSB=${PARTGRASP_SHARED_DIR}/data/psb
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/recognition.cmake)
set_tests_properties(cli.recognition PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
add_test(NAME cli.synth
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/synth.cmake)
add_test(NAME cli.perception
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/perception.cmake)
add_test(NAME cli.robot
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/robot.cmake)
add_test(NAME cli.plan
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/plan.cmake)
add_test(NAME cli.batch
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:partgrasp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/batch.cmake)
set_tests_properties(cli.render_builtin cli.bad_input cli.recognition cli.synth cli.perception
  cli.robot cli.plan cli.batch PROPERTIES LABELS cli)

# The Python module, tested with pytest by the interpreter it was built for (Debian's, which has
# numpy and pytest), from the build tree.
if(TARGET partgrasp_python)
  add_test(NAME python.pytest
    COMMAND ${CMAKE_COMMAND} -E env
            PYTHONPATH=$<TARGET_FILE_DIR:partgrasp_python> PYTHONDONTWRITEBYTECODE=1
            ${PARTGRASP_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.pytest PROPERTIES LABELS python TIMEOUT 300)
endif()

# The installed package, used by a separate project (bindings/examples/segment_cloud).
add_test(NAME cli.install_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install_package -DGENERATOR=${CMAKE_GENERATOR}
          -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/install_package.cmake)
set_tests_properties(cli.install_package PROPERTIES LABELS cli TIMEOUT 300)

# The plan viewer page drawn by a real browser: headless Chromium with software WebGL loads the
# fixture page offline, and check_page.mjs checks the viewer's counts, the console, and the
# picture against tests/data/viewer/reference.png. Skips, saying why, without chromium or
# bindings/viewer/node_modules (scripts/setup.sh --tests installs both).
if(PARTGRASP_WITH_VIEWER)
  add_executable(viewer_make_fixture_page ${CMAKE_CURRENT_SOURCE_DIR}/viewer/make_fixture_page.cpp)
  target_link_libraries(viewer_make_fixture_page PRIVATE partgrasp::pipeline partgrasp_flags)
  add_test(NAME viewer.chromium
    COMMAND ${CMAKE_COMMAND} -DFIXTURE=$<TARGET_FILE:viewer_make_fixture_page>
            -DNODE=${PARTGRASP_NODE_EXECUTABLE}
            -DVIEWER_DIR=${PROJECT_SOURCE_DIR}/bindings/viewer
            -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/viewer/check_page.mjs
            -DREFERENCE=${CMAKE_CURRENT_SOURCE_DIR}/data/viewer/reference.png
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/viewer_chromium
            -P ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.cmake)
  set_tests_properties(viewer.chromium PROPERTIES LABELS viewer TIMEOUT 240
    SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# The renderer's test reaches into the pipeline's private header (pipeline/src/execution) and
# MuJoCo itself.
if(TARGET pipeline_execution_mujoco_render_test)
  target_include_directories(pipeline_execution_mujoco_render_test PRIVATE
    ${PROJECT_SOURCE_DIR}/pipeline/src)
  target_link_libraries(pipeline_execution_mujoco_render_test PRIVATE mujoco::mujoco)
  target_sources(pipeline_execution_mujoco_render_test PRIVATE support/mesa_leak_check_off.cpp)
endif()

# The GPU check's programs (tests/gpu; scripts/gpu-check.sh builds them standalone on the GPU
# machine). Here: the exporter of PSB slab images, the benchmark (its CPU half is the 2-core
# figure the GPU is compared with) and the PSB search test, which skips without a GPU.
add_executable(gpu_export_psb_bank gpu/export_psb_bank.cpp)
target_include_directories(gpu_export_psb_bank PRIVATE gpu)
target_link_libraries(gpu_export_psb_bank PRIVATE partgrasp::pipeline partgrasp_flags)
add_executable(gpu_bench gpu/gpu_bench.cpp)
target_include_directories(gpu_bench PRIVATE gpu kernels)
target_link_libraries(gpu_bench PRIVATE partgrasp::engine partgrasp_test_support partgrasp_flags)
add_executable(gpu_psb_search_test gpu/psb_search_test.cpp)
target_include_directories(gpu_psb_search_test PRIVATE gpu kernels)
target_link_libraries(gpu_psb_search_test PRIVATE partgrasp::kernels GTest::gtest_main partgrasp_flags)
gtest_discover_tests(gpu_psb_search_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS kernels)
