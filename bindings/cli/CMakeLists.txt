add_executable(partgrasp main.cpp recognition_commands.cpp synth_commands.cpp
  recognize_command.cpp perception_commands.cpp robot_command.cpp plan_commands.cpp
  batch_command.cpp)
target_link_libraries(partgrasp PRIVATE partgrasp::pipeline partgrasp::engine CLI11::CLI11
  nlohmann_json::nlohmann_json partgrasp_flags)
# Under AddressSanitizer, LeakSanitizer's fast unwinder misreports a few kB of Mesa's EGL driver
# state as leaks (tests/support/mesa_leak_check_off.cpp says more), and `render --backend egl`
# runs that driver: no leak check in the CLI there. The libraries' leaks are checked by their
# own test programs.
if(PARTGRASP_SANITIZE MATCHES "address" AND PARTGRASP_WITH_EGL)
  target_sources(partgrasp PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/mesa_leak_check_off.cpp)
endif()
install(TARGETS partgrasp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
