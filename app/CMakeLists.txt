# The one executable. main.cpp parses and dispatches; each command is a file
# of argument parsing and printing over the pipeline (pipeline/).
add_executable(lumiere
  main.cpp
  bench_command.cpp
  exec_beside.cpp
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
  serve_command.cpp
)
lumiere_layer(lumiere app lumiere_cli)
add_dependencies(lumiere lumiere-serve)  # `lumiere serve` runs it

# `cmake --install`: the executables in bin/ (lumiere and lumiere-serve, which
# `lumiere serve` runs), its modules in lib/lumiere/
# (core/base/module_loader.h looks there), the service's systemd unit
# (service/CMakeLists.txt).
install(TARGETS lumiere lumiere-serve RUNTIME DESTINATION bin)
install(TARGETS lumiere_image_codecs LIBRARY DESTINATION lib/lumiere)
if(TARGET lumiere_libcamera)
  install(TARGETS lumiere_libcamera LIBRARY DESTINATION lib/lumiere)
endif()
