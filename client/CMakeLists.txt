add_executable(isocorr
  src/main.cpp
  src/mesh_loading.cpp
  src/exit_codes.cpp
  src/match_command.cpp
  src/eval_command.cpp
  src/event_lines.cpp
  src/generate_command.cpp
  src/render_command.cpp
  src/remote_client.cpp
  src/server_targets.cpp
  src/remote_commands.cpp
  src/terminal_progress.cpp
)
target_link_libraries(isocorr PRIVATE isocorr::core isocorr::schema CLI11::CLI11 nlohmann_json::nlohmann_json
                                      isocorr_warnings)
install(TARGETS isocorr RUNTIME DESTINATION bin)
