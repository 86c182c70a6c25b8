# End-to-end tests: the real command line on bundles written by other code.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(info_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_info.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${info_test} - list
                OUTPUT_VARIABLE info_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${info_cases})
  add_test(NAME info.${case} COMMAND ${Python3_EXECUTABLE} ${info_test} $<TARGET_FILE:lumiere> ${case})
endforeach()

# The default fixture, as the README's main job runs it.
add_test(NAME info.cornell_fixture
         COMMAND lumiere info ${PROJECT_SOURCE_DIR}/fixtures/cornell/bundle --json)

set(detect_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_detect.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${detect_test} - - list
                OUTPUT_VARIABLE detect_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${detect_cases})
  add_test(NAME detect.${case}
           COMMAND ${Python3_EXECUTABLE} ${detect_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()

set(register_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_register.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${register_test} - - list
                OUTPUT_VARIABLE register_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${register_cases})
  add_test(NAME register.${case}
           COMMAND ${Python3_EXECUTABLE} ${register_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()

set(fixtures_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_fixtures.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${fixtures_test} - - list
                OUTPUT_VARIABLE fixtures_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${fixtures_cases})
  add_test(NAME fixtures.${case}
           COMMAND ${Python3_EXECUTABLE} ${fixtures_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()

lumiere_test(fixture_checks_test SOURCES fixture_checks_test.cpp DEPS lumiere_core nlohmann_json::nlohmann_json)

set(recover_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_recover.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${recover_test} - - list
                OUTPUT_VARIABLE recover_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${recover_cases})
  add_test(NAME recover.${case}
           COMMAND ${Python3_EXECUTABLE} ${recover_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()
lumiere_test(forward_vs_cycles_test SOURCES forward_vs_cycles_test.cpp DEPS lumiere_core nlohmann_json::nlohmann_json)

set(render_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_render.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${render_test} - - list
                OUTPUT_VARIABLE render_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${render_cases})
  add_test(NAME render.${case}
           COMMAND ${Python3_EXECUTABLE} ${render_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()

add_test(NAME report.chromium
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_report.py $<TARGET_FILE:lumiere>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(report.chromium PROPERTIES SKIP_RETURN_CODE 77)

set(export_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_export.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${export_test} - - list
                OUTPUT_VARIABLE export_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${export_cases})
  add_test(NAME export.${case}
           COMMAND ${Python3_EXECUTABLE} ${export_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
  set_tests_properties(export.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

set(capture_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_capture.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${capture_test} - - list
                OUTPUT_VARIABLE capture_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${capture_cases})
  add_test(NAME capture.${case}
           COMMAND ${Python3_EXECUTABLE} ${capture_test} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
endforeach()
