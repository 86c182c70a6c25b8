# The one executable. main.cpp parses and dispatches; each command is a file
# of argument parsing and printing over the pipeline (pipeline/).
add_executable(lumiere
  main.cpp
  bench_command.cpp
  calibrate_command.cpp
  capture_command.cpp
  devices_command.cpp
  detect_command.cpp
  export_command.cpp
  info_command.cpp
  recover_command.cpp
  register_command.cpp
  render_command.cpp
  response_command.cpp
  flatfield_command.cpp
)
lumiere_layer(lumiere app lumiere_cli)
