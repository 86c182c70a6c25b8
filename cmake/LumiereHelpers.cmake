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

# lumiere_layer(TARGET FOLDER [DEPS...]): TARGET is the code of FOLDER (a
# path under the source root: core/base, calib, ...), built on the lumiere
# targets DEPS. It may include the headers of its own folder and of its
# dependencies' folders, transitively, and no other folder of ours: its
# include root, build/include/TARGET, holds links to exactly those folders
# (and the source root is on no include path), so a forbidden include fails
# to compile. The allowed matrix is docs/architecture.md's; tests/layering.py
# checks every include against it too.
function(lumiere_layer target folder)
  set(folders ${folder})
  foreach(dep ${ARGN})
    get_target_property(dep_folders ${dep} LUMIERE_FOLDERS)
    list(APPEND folders ${dep_folders})
  endforeach()
  list(REMOVE_DUPLICATES folders)
  set_property(TARGET ${target} PROPERTY LUMIERE_FOLDERS ${folders})
  set(root ${PROJECT_BINARY_DIR}/include/${target})
  file(REMOVE_RECURSE ${root})
  foreach(f ${folders})
    get_filename_component(parent ${root}/${f} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${f} ${root}/${f} SYMBOLIC)
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${root})
    target_link_libraries(${target} INTERFACE ${ARGN})
  else()
    target_include_directories(${target} PUBLIC ${root})
    target_link_libraries(${target} PUBLIC ${ARGN})
  endif()
endfunction()
