add_executable(partgrasp main.cpp)
target_link_libraries(partgrasp PRIVATE partgrasp::pipeline partgrasp::engine CLI11::CLI11 partgrasp_flags)
