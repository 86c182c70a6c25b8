# lumiere_library(NAME SOURCES ... DEPS ...): a folder's library.
# lumiere_test(NAME SOURCES ... DEPS ...): a gtest binary registered with CTest.
function(lumiere_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT LUMIERE_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "LUMIERE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
