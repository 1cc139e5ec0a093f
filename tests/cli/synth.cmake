# The generated-data workflow as a user runs it: objects -> dataset -> segment; scene ->
# recognize; eval synth; and the errors of bad scene files and over-full tables.
# Run by CTest as: cmake -DEXE=... -DWORK=... -P synth.cmake
set(W ${WORK}/cli_synth)
file(REMOVE_RECURSE ${W})
file(MAKE_DIRECTORY ${W})

include(${CMAKE_CURRENT_LIST_DIR}/run_helper.cmake)

run("synth objects" 0 synth objects --category cup,hammer --count 3 --seed 0 --out ${W}/objects)
foreach(f cup/cup_0.pcd cup/cup_2.ply cup/parts.tsv hammer/hammer_1.pcd)
  if(NOT EXISTS ${W}/objects/${f})
    message(FATAL_ERROR "synth objects did not write ${f}")
  endif()
endforeach()

# The reference layout reads back with the part names of parts.tsv.
run("dataset build" 0 dataset build --from ${W}/objects --out ${W}/objects.pgds)
run("dataset info" 0 dataset info ${W}/objects.pgds)
if(NOT out MATCHES "cup: 3 clouds, labels body handle" OR NOT out MATCHES "hammer: 3 clouds, labels head handle")
  message(FATAL_ERROR "dataset info lacks the part names:\n${out}")
endif()

run("segment synth:cup" 0 segment --dataset ${W}/objects.pgds synth:cup:50 --json ${W}/cup.json)
file(READ ${W}/cup.json cup_json)
string(JSON category GET "${cup_json}" category)
if(NOT category STREQUAL "cup")
  message(FATAL_ERROR "synth:cup:50 categorised as ${category}")
endif()

run("synth scene" 0 synth scene --objects 2 --categories cup,hammer --seed 1 --out ${W}/scene.json
    --preview ${W}/scene.png)
if(NOT EXISTS ${W}/scene.png)
  message(FATAL_ERROR "synth scene did not write the preview")
endif()
run("recognize" 0 recognize ${W}/scene.json --dataset ${W}/objects.pgds --out ${W}/rec)
file(READ ${W}/rec/recognize.json rec_json)
string(JSON objects LENGTH "${rec_json}" objects)
string(JSON accuracy GET "${rec_json}" categorization_accuracy)
if(NOT objects EQUAL 2 OR NOT EXISTS ${W}/rec/truth_vs_recognized.png OR NOT EXISTS ${W}/rec/recognized.ply)
  message(FATAL_ERROR "recognize: ${objects} objects, or missing outputs in ${W}/rec")
endif()
if(accuracy LESS 50)
  message(FATAL_ERROR "recognize: categorisation ${accuracy} %")
endif()

# A typo in a scene file is named, with exit code 3.
file(READ ${W}/scene.json scene_text)
string(REPLACE "\"xyz\"" "\"xzy\"" bad_text "${scene_text}")
file(WRITE ${W}/bad_scene.json "${bad_text}")
run("bad scene" 3 recognize ${W}/bad_scene.json --dataset ${W}/objects.pgds)
if(NOT err MATCHES "partgrasp: bad input: [^\n]*bad_scene.json: objects\\[0\\].pose: unknown key 'xzy' \\(expected xyz, rpy_deg, quaternion_wxyz\\)")
  message(FATAL_ERROR "bad scene: the message does not name the file and the key: ${err}")
endif()
file(WRITE ${W}/broken.json "{\"partgrasp_scene\": 1,\n \"objects\": [\n")
run("truncated scene" 3 recognize ${W}/broken.json --dataset ${W}/objects.pgds)
if(NOT err MATCHES "partgrasp: bad input: [^\n]*broken.json line 3: column 1: syntax error while parsing value")
  message(FATAL_ERROR "truncated scene: no file and line in: ${err}")
endif()

# Thirty objects do not fit on a 30 cm table: no solution (exit 1), and no scene file.
run("over-full table" 1 synth scene --objects 30 --table 0.3,0.3 --out ${W}/full.json)
if(EXISTS ${W}/full.json)
  message(FATAL_ERROR "over-full table: a scene file was written")
endif()

run("eval synth" 0 eval synth --categories cup,pan --train-per-category 2 --test-per-category 1
    --json ${W}/eval.json)
file(READ ${W}/eval.json eval_json)
string(JSON clouds GET "${eval_json}" clouds)
string(JSON seg GET "${eval_json}" segmentation_accuracy)
if(NOT clouds EQUAL 2)
  message(FATAL_ERROR "eval synth: ${clouds} test clouds, expected 2")
endif()
message(STATUS "synth CLI workflow passed; eval synth segmentation ${seg} %")
