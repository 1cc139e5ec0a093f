# The CLI on bad input: a clear message naming the file and the problem, exit code 3, and no
# half-written output. Run by CTest as: cmake -DEXE=... -DWORK=... -P bad_input.cmake
file(MAKE_DIRECTORY ${WORK}/cli_bad)
file(WRITE ${WORK}/cli_bad/truncated.off "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
execute_process(COMMAND ${EXE} render ${WORK}/cli_bad/truncated.off --out ${WORK}/cli_bad/out
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 3)
  message(FATAL_ERROR "truncated OFF: exit code ${rc}, expected 3; stderr: ${err}")
endif()
# A typed error (the "bad input:" prefix; any other exception says "error:"), the file, the
# line and what was expected.
if(NOT err MATCHES "partgrasp: bad input: [^\n]*truncated.off line 2: the counts \\(4 vertices, 2 faces\\) are more than the 26 bytes left can hold \\(wrong counts or truncated file\\)")
  message(FATAL_ERROR "truncated OFF: the message does not name the file, line and counts: ${err}")
endif()
if(EXISTS ${WORK}/cli_bad/out/contact_sheet.png)
  message(FATAL_ERROR "truncated OFF: output was written")
endif()

execute_process(COMMAND ${EXE} render builtin:teapot --out ${WORK}/cli_bad/out2
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 3 OR NOT err MATCHES "mug")
  message(FATAL_ERROR "unknown built-in: exit ${rc}, expected 3 and the known names; stderr: ${err}")
endif()

execute_process(COMMAND ${EXE} render builtin:mug --out ${WORK}/cli_bad/out3 --backend vulkan
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 3 OR NOT err MATCHES "expected cpu, embree, egl or cuda")
  message(FATAL_ERROR "unknown backend: exit ${rc}, expected 3; stderr: ${err}")
endif()

execute_process(COMMAND ${EXE} render --views 40 RESULT_VARIABLE rc ERROR_QUIET OUTPUT_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "missing arguments: exit ${rc}, expected 2 (usage)")
endif()
