# run(NAME EXPECTED_RC ARGS...): runs the partgrasp executable ${EXE} with ARGS, fails the test
# unless it exits with EXPECTED_RC, and leaves its stdout and stderr in `out` and `err`.
function(run name expected_rc)
  execute_process(COMMAND ${EXE} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL expected_rc)
    message(FATAL_ERROR "${name}: exit ${rc}, expected ${expected_rc}\nstdout: ${out}\nstderr: ${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()
