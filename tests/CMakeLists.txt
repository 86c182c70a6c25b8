# End-to-end tests: the real command line on bundles written by other code.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# lumiere_e2e(PREFIX SCRIPT): one CTest test per case_* of tests/e2e/SCRIPT,
# run as `SCRIPT LUMIERE SOURCE_DIR CASE`; exit code 77 means skipped.
function(lumiere_e2e prefix script)
  set(path ${CMAKE_CURRENT_SOURCE_DIR}/e2e/${script})
  execute_process(COMMAND ${Python3_EXECUTABLE} ${path} - - list
                  OUTPUT_VARIABLE cases OUTPUT_STRIP_TRAILING_WHITESPACE)
  foreach(case ${cases})
    add_test(NAME ${prefix}.${case}
             COMMAND ${Python3_EXECUTABLE} ${path} $<TARGET_FILE:lumiere> ${PROJECT_SOURCE_DIR} ${case})
    set_tests_properties(${prefix}.${case} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endfunction()

set(info_test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_info.py)
execute_process(COMMAND ${Python3_EXECUTABLE} ${info_test} - list
                OUTPUT_VARIABLE info_cases OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(case ${info_cases})
  add_test(NAME info.${case} COMMAND ${Python3_EXECUTABLE} ${info_test} $<TARGET_FILE:lumiere> ${case})
endforeach()

# A bundle with a known pose and no tags.
add_test(NAME info.cornell_fixture
         COMMAND lumiere info ${PROJECT_SOURCE_DIR}/fixtures/cornell/bundle --json)

lumiere_e2e(detect test_detect.py)
lumiere_e2e(register test_register.py)
lumiere_e2e(calibrate test_calibrate.py)
lumiere_e2e(fixtures test_fixtures.py)
lumiere_e2e(recover test_recover.py)
lumiere_e2e(render test_render.py)
lumiere_e2e(export test_export.py)
lumiere_e2e(clients test_clients.py)
lumiere_e2e(capture test_capture.py)
lumiere_e2e(stability test_stability.py)
lumiere_e2e(response test_response.py)
lumiere_e2e(cli test_cli.py)
lumiere_e2e(bench test_bench.py)
lumiere_e2e(adversarial test_adversarial.py)
lumiere_e2e(scenes test_scenes.py)
lumiere_e2e(serve test_serve.py)
lumiere_e2e(browser test_browser.py)

# Checks against the fixtures' closed forms and Cycles renders, in C++.
lumiere_test(fixture_checks_test SOURCES fixture_checks_test.cpp DEPS lumiere_core nlohmann_json::nlohmann_json)
lumiere_test(forward_vs_cycles_test SOURCES forward_vs_cycles_test.cpp DEPS lumiere_core lumiere_bench_metrics nlohmann_json::nlohmann_json)
lumiere_test(response_fixture_test SOURCES response_fixture_test.cpp DEPS lumiere_calib nlohmann_json::nlohmann_json)

add_test(NAME report.chromium
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_report.py $<TARGET_FILE:lumiere>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(report.chromium PROPERTIES SKIP_RETURN_CODE 77)

# The layers (docs/architecture.md): every include against the allowed
# matrix, the check's own test, and the build's include roots at work: a
# forbidden include fails to compile, an allowed one compiles.
add_test(NAME layering.includes COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering.self_test COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering.py --self-test)
add_test(NAME layering.forbidden_include_fails_to_compile
         COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_BINARY_DIR}/include/lumiere_calib
                 ${CMAKE_CURRENT_SOURCE_DIR}/layering/calib_includes_capture.cpp)
set_tests_properties(layering.forbidden_include_fails_to_compile PROPERTIES
                     PASS_REGULAR_EXPRESSION "capture/frame_source.h: No such file or directory")
add_test(NAME layering.allowed_include_compiles
         COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_BINARY_DIR}/include/lumiere_calib
                 ${CMAKE_CURRENT_SOURCE_DIR}/layering/calib_includes_core.cpp)

# The code's form (docs/architecture.md, "Style"): clang-format on every
# source, no function over 120 lines (clang-tidy's readability-function-size)
# but those listed in tests/function_size_allowlist.txt, and the checks' own test.
add_test(NAME style.format COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/style.py format ${PROJECT_SOURCE_DIR})
add_test(NAME style.function_size
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/style.py function-size ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR})
add_test(NAME style.self_test COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/style.py --self-test)
