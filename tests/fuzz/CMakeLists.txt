# libFuzzer harnesses for the readers (docs/fuzzing.md; scripts/fuzz.sh builds and runs them).
# Configure with clang and -DPARTGRASP_FUZZ=ON. The readers are compiled once more here, on their
# own, with coverage instrumentation and ASan + UBSan: they depend on nothing heavier than zlib
# and Eigen, so the fuzz build takes a minute, not the whole engine.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PARTGRASP_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(_engine ${PROJECT_SOURCE_DIR}/engine)
set(_kernels ${PROJECT_SOURCE_DIR}/kernels)
set(_pipeline ${PROJECT_SOURCE_DIR}/pipeline)
set(_sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(partgrasp_fuzz_readers STATIC
  ${_engine}/src/mesh_io.cpp ${_engine}/src/cloud_io.cpp ${_engine}/src/ply_format.cpp
  ${_engine}/src/io_common.cpp ${_engine}/src/file_bytes.cpp ${_engine}/src/atomic_file.cpp
  ${_engine}/src/mapped_file.cpp
  ${_engine}/src/error.cpp ${_engine}/src/tri_mesh.cpp ${_engine}/src/surfel_cloud.cpp
  ${_engine}/src/psb.cpp ${_engine}/src/depth_png.cpp ${_engine}/src/camera.cpp
  ${_engine}/src/mesh_builder.cpp ${_engine}/src/view_set.cpp ${_engine}/src/convex_piece.cpp
  ${_kernels}/src/slabs.cpp ${_kernels}/src/runs.cpp ${_kernels}/src/label_transfer.cpp
  ${_kernels}/src/mask_view.cpp ${_kernels}/src/row_distance.cpp
  ${_pipeline}/src/motion/trajectory.cpp ${_pipeline}/src/synth/scene.cpp
  ${_pipeline}/src/synth/object_families.cpp ${_pipeline}/src/synth/piece_builder.cpp
  ${_pipeline}/src/scan/scan_path.cpp
  ${_pipeline}/src/recognition/dataset_file.cpp ${_pipeline}/src/recognition/bish_pa_params.cpp
  ${_pipeline}/src/version.cpp ${_pipeline}/src/motion/urdf_robot.cpp
  ${_pipeline}/src/motion/builtin_robot.cpp ${_pipeline}/src/motion/robot_model.cpp
  ${_pipeline}/src/motion/kinematics.cpp ${_pipeline}/src/motion/ur_kinematics.cpp)
target_include_directories(partgrasp_fuzz_readers PUBLIC ${_engine}/include ${_kernels}/include
                           ${_pipeline}/include PRIVATE ${_engine}/src)
# The dataset reader skips its checksum comparison in this build (part_dataset_fuzz.cpp).
target_compile_definitions(partgrasp_fuzz_readers PRIVATE FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
                           PARTGRASP_VERSION="${PROJECT_VERSION}")
target_include_directories(partgrasp_fuzz_readers SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# OpenCV (the PNG decoder of depth_png) is linked as Debian built it, not instrumented.
# urdfdom too: the URDF harness covers partgrasp's loader, not urdfdom's own parser.
target_link_libraries(partgrasp_fuzz_readers PUBLIC Eigen3::Eigen ZLIB::ZLIB ${OpenCV_LIBS}
                      nlohmann_json::nlohmann_json urdfdom::urdfdom_model PkgConfig::TINYXML)
target_compile_options(partgrasp_fuzz_readers PUBLIC ${_sanitize} -g -O1
                       PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(partgrasp_fuzz_readers PUBLIC ${_sanitize})

set(PARTGRASP_FUZZ_TARGETS mesh_off mesh_obj mesh_ply cloud_pcd cloud_ply gzip lzf psb_labels
    depth_png trajectory_json trajectory_csv scene_json pose_text part_dataset urdf)
foreach(t IN LISTS PARTGRASP_FUZZ_TARGETS)
  add_executable(fuzz_${t} ${t}_fuzz.cpp)
  target_link_libraries(fuzz_${t} PRIVATE partgrasp_fuzz_readers)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE partgrasp_fuzz_readers)
add_custom_target(fuzz_targets DEPENDS fuzz_make_seeds)
foreach(t IN LISTS PARTGRASP_FUZZ_TARGETS)
  add_dependencies(fuzz_targets fuzz_${t})
endforeach()
