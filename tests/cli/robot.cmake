# `partgrasp robot`: the built-in URDF exports and loads back, FK then IK returns the original
# joint values, and bad robots and unreachable goals give their exit codes.
# Run by CTest as: cmake -DEXE=... -DWORK=... -P robot.cmake
set(W ${WORK}/cli_robot)
file(REMOVE_RECURSE ${W})
file(MAKE_DIRECTORY ${W})
include(${CMAKE_CURRENT_LIST_DIR}/run_helper.cmake)

run("export" 0 robot ur5 --export ${W}/ur5.urdf)
run("load the export" 0 robot ${W}/ur5.urdf --fk 10,-80,90,-100,-90,20)
string(REGEX MATCH "tool xyz ([-0-9.]+) ([-0-9.]+) ([-0-9.]+) m, rpy ([-0-9.]+) ([-0-9.]+) ([-0-9.]+) deg"
       pose "${out}")
if(NOT pose)
  message(FATAL_ERROR "no tool pose printed: ${out}")
endif()
set(goal "${CMAKE_MATCH_1},${CMAKE_MATCH_2},${CMAKE_MATCH_3},${CMAKE_MATCH_4},${CMAKE_MATCH_5},${CMAKE_MATCH_6}")
run("ik" 0 robot ur5 --ik ${goal})
# The pose was printed to 1e-6 m and 1e-4 deg, so the solution matches to about 0.01 deg.
if(NOT out MATCHES "10\\.0[0-9][0-9] +-80\\.0[0-9][0-9] +90\\.0[0-9][0-9] +-100\\.0[0-9][0-9] +-90\\.0[0-9][0-9] +20\\.0[0-9][0-9]"
   AND NOT out MATCHES " 9\\.99[0-9] +-79\\.99[0-9]")
  message(FATAL_ERROR "IK of the FK pose lacks the original joints 10,-80,90,-100,-90,20:\n${out}")
endif()

if(NOT out MATCHES "closed form")
  message(FATAL_ERROR "the UR5's IK should use the closed form:\n${out}")
endif()
# The numeric solver finds the same eight solutions.
string(REGEX MATCH "([0-9]+) IK solutions" count "${out}")
set(closed_form_count ${CMAKE_MATCH_1})
run("ik numeric" 0 robot ur5 --ik ${goal} --ik-method numeric)
string(REGEX MATCH "([0-9]+) IK solutions \\(deg, numeric\\)" count "${out}")
if(NOT CMAKE_MATCH_1 STREQUAL closed_form_count)
  message(FATAL_ERROR "numeric IK found '${CMAKE_MATCH_1}' solutions, the closed form ${closed_form_count}:\n${out}")
endif()
run("bad ik method" 2 robot ur5 --ik ${goal} --ik-method magic)

run("unknown robot" 3 robot ${W}/missing.urdf)
file(WRITE ${W}/bad.urdf "<robot name='r'><link name='a'/>\n<joint name='j' type='revolute'>")
run("malformed urdf" 3 robot ${W}/bad.urdf)
if(NOT err MATCHES "partgrasp: bad input: [^\n]*bad.urdf: not a valid URDF \\(not well-formed XML\\)")
  message(FATAL_ERROR "malformed URDF: the message does not name the file: ${err}")
endif()
# Where TinyXML knows the place (here a repeated attribute), the line and column are given.
file(WRITE ${W}/twice.urdf "<robot name='r'>\n\n<link name='a' name='b'/>\n</robot>\n")
run("repeated attribute" 3 robot ${W}/twice.urdf)
if(NOT err MATCHES "partgrasp: bad input: [^\n]*twice.urdf line 3: column 16: not a valid URDF \\(not well-formed XML\\): Error parsing Element")
  message(FATAL_ERROR "repeated attribute: the message does not give the file, line and column: ${err}")
endif()
run("out of reach" 1 robot ur5 --ik 3,0,0,0,0,0)
if(NOT err MATCHES "out of reach")
  message(FATAL_ERROR "unreachable goal: ${err}")
endif()
