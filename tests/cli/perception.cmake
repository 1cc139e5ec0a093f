# Perception as a user runs it: perceive a generated scene (simulated scan), export and re-read
# its depth frames, perceive a ready cloud, eval scans; and bad recorded input.
# Run by CTest as: cmake -DEXE=... -DWORK=... -P perception.cmake
set(W ${WORK}/cli_perception)
file(REMOVE_RECURSE ${W})
file(MAKE_DIRECTORY ${W})

include(${CMAKE_CURRENT_LIST_DIR}/run_helper.cmake)

run("synth scene" 0 synth scene --objects 2 --categories cup,hammer --seed 2 --out ${W}/scene.json)
run("dataset" 0 dataset build --from synth:3 --categories cup,hammer --out ${W}/ds.pgds)
run("perceive scene" 0 perceive --scene ${W}/scene.json --dataset ${W}/ds.pgds --save-frames
    --out ${W}/scan)
foreach(f map.ply map.pcd octree.bt cluster_0.ply cluster_1.pcd cluster_0_views.png perceive.json
          frames/depth.txt frames/groundtruth.txt)
  if(NOT EXISTS ${W}/scan/${f})
    message(FATAL_ERROR "perceive did not write ${f}")
  endif()
endforeach()
file(READ ${W}/scan/perceive.json j)
string(JSON n_objects LENGTH "${j}" objects)
string(JSON fusion_s GET "${j}" times_s fusion)
string(JSON filter_s GET "${j}" times_s viewpoint_filter)
string(JSON truth0 GET "${j}" objects 0 truth object)
string(JSON category0 GET "${j}" objects 0 category)
if(NOT n_objects EQUAL 2)
  message(FATAL_ERROR "perceive: ${n_objects} clusters for a 2-object scene")
endif()
message(STATUS "perceive: cluster 0 is ${truth0}, recognised as ${category0}; fusion ${fusion_s} s, filter ${filter_s} s")

# The exported frames read back as a recorded scan (TUM layout), half of it.
run("perceive frames" 0 perceive --frames ${W}/scan/frames --completeness 0.5 --out ${W}/recorded)
file(READ ${W}/recorded/perceive.json j)
string(JSON frames GET "${j}" frames)
if(NOT frames EQUAL 16)
  message(FATAL_ERROR "perceive --frames --completeness 0.5: ${frames} frames, expected 16 of 32")
endif()

# A ready cloud with its scan path.
run("perceive cloud" 0 perceive --cloud ${W}/scan/map.pcd --poses ${W}/scan/frames/groundtruth.txt
    --out ${W}/cloud)
file(READ ${W}/cloud/perceive.json j)
string(JSON n_objects LENGTH "${j}" objects)
if(NOT n_objects EQUAL 2)
  message(FATAL_ERROR "perceive --cloud: ${n_objects} clusters")
endif()

# A broken pose line is named with its file and line; nothing is written.
file(COPY ${W}/scan/frames/ DESTINATION ${W}/broken)
file(READ ${W}/broken/groundtruth.txt poses)
string(REGEX REPLACE "\n[^\n]*\n" "\n0.5 1 2 three 0 0 0 1\n" poses "${poses}")
file(WRITE ${W}/broken/groundtruth.txt "${poses}")
run("bad pose file" 3 perceive --frames ${W}/broken --out ${W}/broken_out)
if(NOT err MATCHES "partgrasp: bad input: [^\n]*groundtruth.txt line 2: tz: 'three', expected a number")
  message(FATAL_ERROR "bad pose file: the message does not name the file and line: ${err}")
endif()
if(EXISTS ${W}/broken_out/perceive.json)
  message(FATAL_ERROR "bad pose file: output was written")
endif()
run("two inputs" 3 perceive --scene ${W}/scene.json --cloud ${W}/scan/map.pcd --out ${W}/x)

run("eval scans" 0 eval scans --scenes 1 --categories cup,hammer --train-per-category 2
    --json ${W}/scans.json)
file(READ ${W}/scans.json j)
string(JSON levels LENGTH "${j}" levels)
string(JSON found GET "${j}" levels 6 objects_found_fraction)
string(JSON octree_s GET "${j}" stage_times_s octree)
if(NOT levels EQUAL 8)
  message(FATAL_ERROR "eval scans: ${levels} levels, expected 4 completeness x filter on/off")
endif()
message(STATUS "eval scans: full scan found ${found} of the objects; octree ${octree_s} s")
