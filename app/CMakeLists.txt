# The one executable. main.cpp parses and dispatches; each command is a file.
set(LUMIERE_APRILTAG_VERSION "${APRILTAG_PC_VERSION}")
if(NOT LUMIERE_APRILTAG_VERSION)
  set(LUMIERE_APRILTAG_VERSION "${apriltag_VERSION}")
endif()
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)

# The log-log SVG charts of the bench command and bench/ (app/chart.h).
add_library(lumiere_chart STATIC chart.cpp)
target_include_directories(lumiere_chart PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lumiere_chart PUBLIC Eigen3::Eigen)

add_executable(lumiere
  main.cpp
  output.cpp
  bench_command.cpp
  calibrate_command.cpp
  capture_command.cpp
  detect_command.cpp
  export_command.cpp
  export_material.cpp
  info_command.cpp
  recover_command.cpp
  register_command.cpp
  render_command.cpp
  response_command.cpp
  flatfield_command.cpp
  report.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
)
target_include_directories(lumiere PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lumiere PRIVATE lumiere_core lumiere_calib lumiere_capture lumiere_chart CLI11::CLI11
                      opencv_core opencv_imgproc)
# bench's default --fixtures: the source tree's fixtures/.
set_source_files_properties(bench_command.cpp PROPERTIES
                            COMPILE_DEFINITIONS LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

lumiere_test(lumiere_chart_test SOURCES chart_test.cpp DEPS lumiere_chart)
