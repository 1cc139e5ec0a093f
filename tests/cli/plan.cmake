# The end-to-end commands as a user runs them: plan on a generated scene (with a small dataset),
# demo, a tiny eval grasps, and the clear failures: unknown category or part (exit 3), a scene
# with no object of the category and an unreachable object (exit 1 with the cause), never a crash.
# Run by CTest as: cmake -DEXE=... -DWORK=... -P plan.cmake
cmake_policy(VERSION 3.25)  # quoted arguments are strings, never variable names
set(W ${WORK}/cli_plan)
file(REMOVE_RECURSE ${W})
file(MAKE_DIRECTORY ${W})
include(${CMAKE_CURRENT_LIST_DIR}/run_helper.cmake)

run("dataset" 0 dataset build --from synth:4 --categories cup,hammer,pan --out ${W}/ds.pgds)
run("scene" 0 synth scene --objects 2 --categories cup,pan --seed 1 --out ${W}/scene.json)

# plan: success or a stated failure cause (exit 0 or 1), and every output either way.
execute_process(COMMAND ${EXE} plan --scene ${W}/scene.json --task cup:handle --dataset ${W}/ds.pgds
                        --out ${W}/plan RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT (rc EQUAL 0 OR rc EQUAL 1))
  message(FATAL_ERROR "plan: exit ${rc}\n${out}\n${err}")
endif()
foreach(f plan.json target.png grasp.png)
  if(NOT EXISTS ${W}/plan/${f})
    message(FATAL_ERROR "plan did not write ${f}:\n${out}")
  endif()
endforeach()
file(READ ${W}/plan/plan.json j)
string(JSON success GET "${j}" success)
string(JSON category GET "${j}" task category)
string(JSON n_clusters LENGTH "${j}" clusters)
string(JSON planning_s GET "${j}" times_s planning)
string(JSON part_weight GET "${j}" parameters part_vote_weight)
if(NOT part_weight EQUAL 2)
  message(FATAL_ERROR "plan.json: parameters.part_vote_weight ${part_weight}, expected 2")
endif()
if(NOT category STREQUAL "cup" OR NOT n_clusters EQUAL 2)
  message(FATAL_ERROR "plan.json: task ${category}, ${n_clusters} clusters\n${j}")
endif()
if(success AND NOT rc EQUAL 0)
  message(FATAL_ERROR "plan.json says success but the exit code is ${rc}")
endif()
if(success)
  foreach(f trajectory.json trajectory.csv)
    if(NOT EXISTS ${W}/plan/${f})
      message(FATAL_ERROR "a successful plan did not write ${f}")
    endif()
  endforeach()
else()
  string(JSON cause GET "${j}" failure_cause)
  if(NOT err MATCHES "${cause}")
    message(FATAL_ERROR "failed plan: stderr does not state the cause '${cause}': ${err}")
  endif()
endif()
if(NOT out MATCHES "planning +[0-9.]+ s")
  message(FATAL_ERROR "plan: no time table:\n${out}")
endif()
message(STATUS "plan: success=${success}, planning ${planning_s} s")

# Bad tasks: named clearly, before any work.
run("unknown category" 3 plan --scene ${W}/scene.json --task teapot:spout --dataset ${W}/ds.pgds
    --out ${W}/bad)
if(NOT err MATCHES "unknown category 'teapot' \\(the dataset has cup, hammer, pan\\)")
  message(FATAL_ERROR "unknown category: ${err}")
endif()
run("unknown part" 3 plan --scene ${W}/scene.json --task cup:spout --dataset ${W}/ds.pgds
    --out ${W}/bad)
if(NOT err MATCHES "has no part 'spout' \\(its parts: body, handle\\)")
  message(FATAL_ERROR "unknown part: ${err}")
endif()
run("malformed task" 3 plan --scene ${W}/scene.json --task cup --dataset ${W}/ds.pgds --out ${W}/bad)
if(NOT err MATCHES "bad input: --task 'cup': expected CATEGORY:PART, e.g. cup:handle")
  message(FATAL_ERROR "malformed task: ${err}")
endif()
# No hammer in the scene: exit 1 and the cause.
run("no such object" 1 plan --scene ${W}/scene.json --task hammer:handle --dataset ${W}/ds.pgds
    --out ${W}/none)
if(NOT err MATCHES "no object of the category")
  message(FATAL_ERROR "no such object: ${err}")
endif()
file(READ ${W}/none/plan.json j)
string(JSON cause GET "${j}" failure_cause)
if(NOT cause STREQUAL "no object of the category")
  message(FATAL_ERROR "no such object: failure_cause ${cause}")
endif()
# An unreachable object: a robot URDF whose base stands 5 m away cannot reach anything.
run("export robot" 0 robot ur5 --export ${W}/ur5.urdf)
file(READ ${W}/ur5.urdf urdf)
string(REPLACE "<robot name=\"ur5_parallel_gripper\">"
       "<robot name=\"far_ur5\">\n  <link name=\"world\"/>\n  <joint name=\"far\" type=\"fixed\"><parent link=\"world\"/><child link=\"base_link\"/><origin xyz=\"5 0 0\"/></joint>"
       urdf "${urdf}")
file(WRITE ${W}/far.urdf "${urdf}")
execute_process(COMMAND ${EXE} plan --scene ${W}/scene.json --task cup:handle --dataset ${W}/ds.pgds
                        --robot ${W}/far.urdf --known-category --out ${W}/far
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "no (motion plan|grasp)|home configuration")
  message(FATAL_ERROR "unreachable object: exit ${rc}, expected 1 with the cause\n${out}\n${err}")
endif()

# The physics check: MuJoCo's verdict beside the paper's, with its frames; a cloud (no ground
# truth to simulate) is refused with the reason.
execute_process(COMMAND ${EXE} plan --scene ${W}/scene.json --task cup:handle --dataset ${W}/ds.pgds
                        --executor mujoco --out ${W}/plan_mj
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT (rc EQUAL 0 OR rc EQUAL 1))
  message(FATAL_ERROR "plan --executor mujoco: exit ${rc}\n${out}\n${err}")
endif()
file(READ ${W}/plan_mj/plan.json j)
string(JSON planned GET "${j}" motion found)
string(JSON physics_success GET "${j}" physics_success)
if(planned)
  string(JSON outcome GET "${j}" physics outcome)
  if(NOT outcome MATCHES "^(success|wrong_part|slipped|dropped|collided)$")
    message(FATAL_ERROR "plan --executor mujoco: physics outcome '${outcome}'\n${j}")
  endif()
  if(NOT out MATCHES "physics \\(MuJoCo" OR NOT EXISTS ${W}/plan_mj/physics.png
     OR NOT EXISTS ${W}/plan_mj/physics/frame_0000.png)
    message(FATAL_ERROR "plan --executor mujoco: no verdict or frames\n${out}")
  endif()
  if(physics_success AND NOT rc EQUAL 0)
    message(FATAL_ERROR "plan --executor mujoco: physics success but exit ${rc}")
  endif()
  message(STATUS "plan --executor mujoco: ${outcome}")
elseif(NOT physics_success STREQUAL "null" AND NOT physics_success STREQUAL "")
  message(FATAL_ERROR "nothing planned, but physics_success is ${physics_success}")
endif()
run("bad part weight" 2 plan --scene ${W}/scene.json --task cup:handle --dataset ${W}/ds.pgds
    --part-weight 0 --out ${W}/bad)
if(NOT err MATCHES "--part-weight: expected a finite number > 0 \\(1: the paper's rule\\), got '0'")
  message(FATAL_ERROR "bad part weight: ${err}")
endif()
run("mujoco without a scene" 3 plan --cloud ${W}/absent.pcd --task cup:handle --dataset ${W}/ds.pgds
    --executor mujoco --out ${W}/bad)
if(NOT err MATCHES "--executor mujoco needs --scene")
  message(FATAL_ERROR "mujoco without a scene: ${err}")
endif()

# A tiny eval grasps: the JSON has the trial fields.
run("eval grasps" 0 eval grasps --tasks cup:handle --scenes 1 --completeness 1 --train-per-category 3
    --json ${W}/grasps.json --plot ${W}/grasps.png)
file(READ ${W}/grasps.json j)
string(JSON n LENGTH "${j}" trials)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "eval grasps: ${n} trials, expected 2 (filter on and off)")
endif()
foreach(field category part completeness viewpoint_filter success failure_cause planning_time_s)
  string(JSON v ERROR_VARIABLE e GET "${j}" trials 0 ${field})
  if(e)
    message(FATAL_ERROR "eval grasps: trials[0] lacks ${field}: ${e}")
  endif()
endforeach()
if(NOT EXISTS ${W}/grasps.png)
  message(FATAL_ERROR "eval grasps did not write the plot")
endif()
string(JSON v GET "${j}" trials 0 physics_success)
if(NOT v STREQUAL "null" AND NOT v STREQUAL "")
  message(FATAL_ERROR "eval grasps without --executor mujoco: physics_success is ${v}")
endif()
run("physics frames without mujoco" 3 eval grasps --tasks cup:handle --scenes 1 --completeness 1
    --physics-frames ${W}/frames --json ${W}/none.json)
if(NOT err MATCHES "--physics-frames needs --executor mujoco")
  message(FATAL_ERROR "physics frames without mujoco: ${err}")
endif()
# With --executor mujoco every planned trial also has the physics verdict (scene 1 of seed 0
# plans with the filter on).
run("eval grasps mujoco" 0 eval grasps --tasks cup:handle --scenes 2 --completeness 1
    --executor mujoco --json ${W}/grasps_mj.json)
file(READ ${W}/grasps_mj.json j)
string(JSON n LENGTH "${j}" trials)
math(EXPR last "${n} - 1")
set(physics_runs 0)
foreach(i RANGE ${last})
  string(JSON planned GET "${j}" trials ${i} success)
  string(JSON cause GET "${j}" trials ${i} failure_cause)
  string(JSON outcome GET "${j}" trials ${i} physics_outcome)
  string(JSON wall GET "${j}" trials ${i} physics_wall_s)
  if(outcome MATCHES "^(success|wrong_part|slipped|dropped|collided)$")
    math(EXPR physics_runs "${physics_runs} + 1")
    if(NOT wall GREATER 0)
      message(FATAL_ERROR "eval grasps mujoco: trial ${i} ran physics in ${wall} s\n${j}")
    endif()
  elseif(planned OR cause MATCHES "^(collision|empty grasp|wrong object|wrong part)$")
    message(FATAL_ERROR "eval grasps mujoco: planned trial ${i} has no physics outcome\n${j}")
  elseif(NOT (wall STREQUAL "null" OR wall STREQUAL ""))
    message(FATAL_ERROR "eval grasps mujoco: trial ${i} did not run physics, wall ${wall}\n${j}")
  endif()
endforeach()
if(physics_runs EQUAL 0)
  message(FATAL_ERROR "eval grasps mujoco: no trial was planned, so physics never ran\n${j}")
endif()

# demo: the README's main job writes the JSON result (with success) and the pictures.
execute_process(COMMAND ${EXE} demo --out ${W}/demo RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT (rc EQUAL 0 OR rc EQUAL 1) OR NOT EXISTS ${W}/demo/plan.json OR NOT EXISTS ${W}/demo/scene.json)
  message(FATAL_ERROR "demo: exit ${rc}\n${out}\n${err}")
endif()
file(READ ${W}/demo/plan.json j)
string(JSON success GET "${j}" success)
message(STATUS "demo: success=${success}")

# demo --executor mujoco: the physics verdict in the JSON and on stdout, and its frames.
execute_process(COMMAND ${EXE} demo --executor mujoco --out ${W}/demo_mj RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT (rc EQUAL 0 OR rc EQUAL 1) OR NOT EXISTS ${W}/demo_mj/plan.json)
  message(FATAL_ERROR "demo --executor mujoco: exit ${rc}\n${out}\n${err}")
endif()
file(READ ${W}/demo_mj/plan.json j)
string(JSON outcome GET "${j}" physics outcome)
string(JSON physics_success GET "${j}" physics_success)
string(JSON n_frames LENGTH "${j}" physics frames)
if(NOT outcome MATCHES "^(success|wrong_part|slipped|dropped|collided)$" OR n_frames LESS 10
   OR NOT EXISTS ${W}/demo_mj/physics.png OR NOT out MATCHES "physics \\(MuJoCo")
  message(FATAL_ERROR "demo --executor mujoco: outcome '${outcome}', ${n_frames} frames\n${out}")
endif()
if(physics_success AND NOT rc EQUAL 0)
  message(FATAL_ERROR "demo --executor mujoco: physics success but exit ${rc}")
endif()
message(STATUS "demo --executor mujoco: ${outcome}")
# Without EGL (glvnd offered no vendor library) the physics run goes on, to the same verdict,
# without frames, and says why.
execute_process(COMMAND ${CMAKE_COMMAND} -E env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json
                        ${EXE} demo --executor mujoco --out ${W}/demo_noegl
                RESULT_VARIABLE rc2 OUTPUT_VARIABLE out2 ERROR_VARIABLE err2)
file(READ ${W}/demo_noegl/plan.json j2)
string(JSON outcome2 GET "${j2}" physics outcome)
string(JSON warnings2 GET "${j2}" physics warnings)
string(JSON n_frames2 LENGTH "${j2}" physics frames)
if(warnings2 STREQUAL "" AND n_frames2 GREATER 0)
  message(STATUS "demo --executor mujoco without EGL: not tested (libEGL is not glvnd's here)")
elseif(NOT rc2 EQUAL rc OR NOT outcome2 STREQUAL outcome OR NOT warnings2 MATCHES "^no frames: "
       OR NOT n_frames2 EQUAL 0 OR NOT out2 MATCHES "physics warning: no frames"
       OR EXISTS ${W}/demo_noegl/physics.png OR EXISTS ${W}/demo_noegl/physics)
  message(FATAL_ERROR "demo --executor mujoco without EGL: exit ${rc2}, outcome ${outcome2}, "
                      "warnings '${warnings2}'\n${out2}\n${err2}")
else()
  message(STATUS "demo --executor mujoco without EGL: ${outcome2}, ${warnings2}")
endif()

# batch plan: the same result as `plan` for the same scene (all but the stage times), a missing
# scene recorded as failed, and the task checked before anything runs.
run("batch plan" 3 batch plan --task cup:handle --dataset ${W}/ds.pgds --inputs ${W}/scene.json
    ${W}/missing.json --out ${W}/batch)
file(STRINGS ${W}/batch/summary.jsonl lines)
list(GET lines 0 first)
list(GET lines 1 second)
string(JSON result GET "${first}" result)
string(JSON batch_success GET "${first}" success)
string(JSON second_status GET "${second}" status)
string(JSON second_type GET "${second}" error type)
if(NOT second_status STREQUAL "failed" OR NOT second_type STREQUAL "ParseError")
  message(FATAL_ERROR "batch plan: the missing scene: ${second}")
endif()
file(READ ${W}/batch/${result} batched)
file(READ ${W}/plan/plan.json single)
string(JSON single_success GET "${single}" success)
string(JSON batched REMOVE "${batched}" times_s)
string(JSON single REMOVE "${single}" times_s)
if(NOT batched STREQUAL single OR NOT batch_success STREQUAL single_success)
  message(FATAL_ERROR "batch plan differs from plan:\n${batched}\n---\n${single}")
endif()
run("batch plan, unknown part" 3 batch plan --task cup:spout --dataset ${W}/ds.pgds --inputs
    ${W}/scene.json --out ${W}/batch_bad)
if(NOT err MATCHES "has no part 'spout' \\(its parts: body, handle\\)")
  message(FATAL_ERROR "batch plan, unknown part: ${err}")
endif()
run("batch plan, malformed task" 3 batch plan --task cup --dataset ${W}/ds.pgds --inputs
    ${W}/scene.json --out ${W}/batch_bad)
if(NOT err MATCHES "bad input: --task 'cup': expected CATEGORY:PART, e.g. cup:handle")
  message(FATAL_ERROR "batch plan, malformed task: ${err}")
endif()
