# lumiere_cli: what the command-line front ends share (lumiere, lumiere-bench):
# exit codes, --json and --quiet, warnings, the terminal's progress line, the build's
# version and libraries.
set(LUMIERE_APRILTAG_VERSION "${APRILTAG_PC_VERSION}")
if(NOT LUMIERE_APRILTAG_VERSION)
  set(LUMIERE_APRILTAG_VERSION "${apriltag_VERSION}")
endif()
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)
add_library(lumiere_cli exit_codes.cpp flags.cpp output.cpp signals.cpp ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
lumiere_layer(lumiere_cli cli lumiere_pipeline)
target_link_libraries(lumiere_cli PUBLIC CLI11::CLI11)
