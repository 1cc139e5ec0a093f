# A separate project that uses an installed partgrasp, the way an application would:
#
#   cmake --install build --prefix /opt/partgrasp
#   cmake -S bindings/examples/segment_cloud -B build-example -DCMAKE_PREFIX_PATH=/opt/partgrasp
#   cmake --build build-example && build-example/segment_cloud builtin:mug
#
# It is not part of the main build; tests/cli/install_package.cmake builds it against a fresh
# install.
cmake_minimum_required(VERSION 3.25)
project(segment_cloud CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(partgrasp REQUIRED)

add_executable(segment_cloud main.cpp)
target_link_libraries(segment_cloud PRIVATE partgrasp::pipeline)
