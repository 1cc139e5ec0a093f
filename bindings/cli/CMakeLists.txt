add_executable(partgrasp main.cpp recognition_commands.cpp synth_commands.cpp
  recognize_command.cpp perception_commands.cpp robot_command.cpp plan_commands.cpp
  batch_command.cpp)
target_link_libraries(partgrasp PRIVATE partgrasp::pipeline partgrasp::engine CLI11::CLI11
  nlohmann_json::nlohmann_json partgrasp_flags)
install(TARGETS partgrasp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
