# CTest driver of viewer.chromium: writes the fixture page and checks it in headless Chromium
# (check_page.mjs). Prints "SKIPPED: ..." and succeeds when chromium, node or the viewer's
# node_modules are absent (the test's SKIP_REGULAR_EXPRESSION); fails on any other problem.
#   cmake -DFIXTURE=<viewer_make_fixture_page> -DNODE=<node> -DVIEWER_DIR=<bindings/viewer>
#         -DCHECK=<check_page.mjs> -DREFERENCE=<reference.png> -DWORK=<dir> [-DCHROMIUM=<path>]
#         -P viewer.cmake
foreach(var FIXTURE VIEWER_DIR CHECK REFERENCE WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "viewer.cmake: -D${var}=... is required")
  endif()
endforeach()

if(CHROMIUM AND NOT EXISTS "${CHROMIUM}")
  message(FATAL_ERROR "viewer.cmake: -DCHROMIUM=${CHROMIUM} does not exist")
endif()
if(NOT CHROMIUM)
  find_program(CHROMIUM NAMES chromium chromium-browser)
endif()
if(NOT CHROMIUM)
  message("SKIPPED: no chromium on PATH (apt-get install chromium, see scripts/setup.sh)")
  return()
endif()
if(NOT NODE OR NOT EXISTS "${NODE}")
  find_program(NODE NAMES node nodejs)
endif()
if(NOT NODE)
  message("SKIPPED: node not found")
  return()
endif()
if(NOT EXISTS ${VIEWER_DIR}/node_modules/playwright-core/package.json)
  message("SKIPPED: ${VIEWER_DIR}/node_modules/playwright-core is missing (run npm ci there, see scripts/setup.sh)")
  return()
endif()

file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(page ${WORK}/plan.html)
execute_process(COMMAND ${FIXTURE} ${page} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR NOT EXISTS ${page})
  message(FATAL_ERROR "viewer_make_fixture_page failed (${rc})")
endif()

execute_process(
  COMMAND ${NODE} ${CHECK} --page ${page} --viewer-dir ${VIEWER_DIR} --reference ${REFERENCE}
          --out ${WORK} --chromium ${CHROMIUM}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_page.mjs failed (${rc}); pictures in ${WORK}")
endif()
