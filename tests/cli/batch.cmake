# `partgrasp batch` as a user runs it, on built-in shapes and a bad file: one result per input
# and a summary, failures recorded and the batch going on, the same results as the single
# command and on any thread count, shards that partition the inputs, and a batch killed after
# two results (or in the middle of writing one) that resumes without a partial, lost or
# duplicated result.
# Run by CTest as: cmake -DEXE=... -DWORK=... -P batch.cmake
cmake_policy(VERSION 3.25)  # quoted arguments are strings, never variable names
include(${CMAKE_CURRENT_LIST_DIR}/run_helper.cmake)
set(W ${WORK}/cli_batch)
file(REMOVE_RECURSE ${W})
file(MAKE_DIRECTORY ${W})

# The fields of a result that do not depend on the run (the stage times do).
function(result_without_times file var)
  file(READ ${file} j)
  string(JSON j REMOVE "${j}" times_s)
  set(${var} "${j}" PARENT_SCOPE)
endfunction()

function(expect_lines file count)
  file(STRINGS ${file} lines)
  list(LENGTH lines n)
  if(NOT n EQUAL count)
    message(FATAL_ERROR "${file}: ${n} lines, expected ${count}")
  endif()
endfunction()

function(expect_results dir count)
  file(GLOB results ${dir}/results/*.json)
  list(FILTER results EXCLUDE REGEX "\\.error\\.json$")
  list(LENGTH results n)
  if(NOT n EQUAL count)
    message(FATAL_ERROR "${dir}: ${n} results, expected ${count}: ${results}")
  endif()
  foreach(r IN LISTS results)  # every one complete JSON
    file(READ ${r} j)
    string(JSON category ERROR_VARIABLE bad GET "${j}" category)
    if(bad)
      message(FATAL_ERROR "${r}: not a complete result: ${bad}")
    endif()
  endforeach()
endfunction()

run("dataset build" 0 dataset build --from builtin --out ${W}/ds.pgds)
file(WRITE ${W}/truncated.off "OFF\n3 1 0\n0 0 0\n1 0 0\n")
file(WRITE ${W}/inputs.txt "# four shapes and a truncated mesh\nbuiltin:mug\nbuiltin:torus\n"
           "${W}/truncated.off\nbuiltin:box\n")

# A failed input is recorded, the batch goes on, and the exit status says so.
run("batch segment" 3 batch segment --dataset ${W}/ds.pgds --inputs ${W}/inputs.txt builtin:sphere
    --out ${W}/b1 --threads 1)
expect_lines(${W}/b1/summary.jsonl 5)
expect_results(${W}/b1 4)
file(STRINGS ${W}/b1/summary.jsonl lines)
list(GET lines 2 failed_line)
string(JSON status GET "${failed_line}" status)
string(JSON type GET "${failed_line}" error type)
string(JSON message GET "${failed_line}" error message)
if(NOT status STREQUAL "failed" OR NOT type STREQUAL "ParseError" OR
   NOT message MATCHES "truncated.off line 2: the counts")
  message(FATAL_ERROR "summary line 3: ${failed_line}")
endif()
list(GET lines 0 first)
string(JSON input GET "${first}" input)
string(JSON category GET "${first}" category)
string(JSON mug_result GET "${first}" result)
if(NOT input STREQUAL "builtin:mug" OR NOT category STREQUAL "mug")
  message(FATAL_ERROR "summary line 1: ${first}")
endif()
if(NOT err MATCHES "truncated.off: ParseError")
  message(FATAL_ERROR "batch segment: the failure is not on stderr: ${err}")
endif()

# The same result as `partgrasp segment --json`, and the same on two threads.
run("segment" 0 segment --dataset ${W}/ds.pgds builtin:mug --json ${W}/mug.json)
result_without_times(${W}/mug.json single)
result_without_times(${W}/b1/${mug_result} batched)
if(NOT single STREQUAL batched)
  message(FATAL_ERROR "batch result differs from `partgrasp segment`:\n${batched}\n---\n${single}")
endif()
# --device cuda gives the same result; without a usable GPU it says why and runs on the CPU
# (and the JSON says where the search ran).
run("segment, cuda" 0 segment --dataset ${W}/ds.pgds builtin:mug --device cuda
    --json ${W}/mug_cuda.json)
file(READ ${W}/mug_cuda.json j)
string(JSON used GET "${j}" options search_device)
if(used STREQUAL "cpu" AND NOT err MATCHES "--device cuda: cuda unavailable \\(.+\\); running on the CPU")
  message(FATAL_ERROR "segment --device cuda ran on the CPU without saying why: ${err}")
endif()
if(NOT used MATCHES "^(cpu|cuda)$")
  message(FATAL_ERROR "segment --device cuda: options.search_device is '${used}'")
endif()
result_without_times(${W}/mug_cuda.json on_cuda)
string(JSON on_cuda REMOVE "${on_cuda}" options search_device)
string(JSON on_cpu REMOVE "${single}" options search_device)
if(NOT on_cuda STREQUAL on_cpu)
  message(FATAL_ERROR "segment --device cuda differs from the CPU:\n${on_cuda}\n---\n${on_cpu}")
endif()
run("unknown device" 2 segment --dataset ${W}/ds.pgds builtin:mug --device gpu)
if(NOT err MATCHES "--device: gpu not in")
  message(FATAL_ERROR "--device gpu: ${err}")
endif()
run("batch segment, 2 threads" 3 batch segment --dataset ${W}/ds.pgds --inputs ${W}/inputs.txt
    builtin:sphere --out ${W}/b2 --threads 2)
file(GLOB results RELATIVE ${W}/b1/results ${W}/b1/results/*.json)
list(FILTER results EXCLUDE REGEX "\\.error\\.json$")
foreach(r IN LISTS results)
  result_without_times(${W}/b1/results/${r} one)
  result_without_times(${W}/b2/results/${r} two)
  if(NOT one STREQUAL two)
    message(FATAL_ERROR "${r} differs between 1 and 2 threads")
  endif()
endforeach()

# Shards into one folder: disjoint, and together every input.
foreach(shard 0 1)
  run("shard ${shard}/2" 0 batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug
      builtin:torus builtin:box builtin:sphere synth:cup:3 --out ${W}/shards --shard ${shard}/2)
endforeach()
expect_lines(${W}/shards/summary-0-of-2.jsonl 3)
expect_lines(${W}/shards/summary-1-of-2.jsonl 2)
expect_results(${W}/shards 5)

# Killed after its second result (as `kill -9` would): two complete results, nothing partial;
# resumed, the rest are added and the two are not run again.
set(ENV{PARTGRASP_TEST_ABORT_AFTER_RESULTS} 2)
execute_process(COMMAND ${EXE} batch segment --dataset ${W}/ds.pgds --inputs builtin:mug
                builtin:torus builtin:box builtin:sphere --out ${W}/killed --threads 1
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
unset(ENV{PARTGRASP_TEST_ABORT_AFTER_RESULTS})
if(rc EQUAL 0 OR rc EQUAL 3)
  message(FATAL_ERROR "the test hook did not abort the batch (exit ${rc})")
endif()
expect_results(${W}/killed 2)
if(EXISTS ${W}/killed/summary.jsonl)
  message(FATAL_ERROR "a killed batch wrote its summary")
endif()
run("resume" 0 batch segment --dataset ${W}/ds.pgds --inputs builtin:mug builtin:torus builtin:box
    builtin:sphere --out ${W}/killed --threads 1 --resume)
expect_results(${W}/killed 4)
file(STRINGS ${W}/killed/summary.jsonl lines)
set(resumed 0)
foreach(line IN LISTS lines)
  string(JSON r GET "${line}" resumed)
  if(r)
    math(EXPR resumed "${resumed} + 1")
  endif()
endforeach()
if(NOT resumed EQUAL 2)
  message(FATAL_ERROR "resume: ${resumed} inputs resumed, expected 2:\n${lines}")
endif()

# Killed in the middle of writing its first result: no result file at all, only the temporary;
# resumed, every result is there.
set(ENV{PARTGRASP_TEST_ABORT_AFTER_BYTES} 100)
execute_process(COMMAND ${EXE} batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug
                builtin:box --out ${W}/midwrite --threads 1 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
unset(ENV{PARTGRASP_TEST_ABORT_AFTER_BYTES})
if(rc EQUAL 0)
  message(FATAL_ERROR "the write hook did not abort the batch")
endif()
expect_results(${W}/midwrite 0)
run("resume after a torn write" 0 batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug
    builtin:box --out ${W}/midwrite --threads 1 --resume)
expect_results(${W}/midwrite 2)

# Usage and input errors before anything runs.
run("bad shard" 3 batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug --out ${W}/x
    --shard 2/2)
if(NOT err MATCHES "--shard '2/2': expected I/N with 0 <= I < N")
  message(FATAL_ERROR "bad shard: ${err}")
endif()
run("no match" 3 batch categorize --dataset ${W}/ds.pgds --inputs "${W}/nothing/*.off" --out ${W}/x)
if(NOT err MATCHES "bad input: inputs '${W}/nothing/\\*.off': no file matches")
  message(FATAL_ERROR "no match: ${err}")
endif()
run("twice" 3 batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug builtin:mug --out ${W}/x)
if(NOT err MATCHES "'builtin:mug' is listed twice \\(entries 1 and 2\\)")
  message(FATAL_ERROR "twice: ${err}")
endif()
run("missing dataset" 3 batch categorize --dataset ${W}/none.pgds --inputs builtin:mug --out ${W}/x)
if(NOT err MATCHES "none.pgds: cannot open")
  message(FATAL_ERROR "missing dataset: ${err}")
endif()

# On a terminal (script(1) gives it one): the progress line with the count, rate and ETA.
find_program(SCRIPT script)
if(SCRIPT)
  execute_process(COMMAND ${SCRIPT} -qec "${EXE} batch categorize --dataset ${W}/ds.pgds --inputs builtin:mug builtin:box --out ${W}/tty" /dev/null
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "2 / 2 inputs, 0 failed, [0-9.]+ per s, ETA [0-9]+ s")
    message(FATAL_ERROR "no progress line on a terminal (exit ${rc}):\n${out}\n${err}")
  endif()
else()
  message(STATUS "script(1) not found: the terminal progress line is not checked")
endif()
