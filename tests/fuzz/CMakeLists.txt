# libFuzzer targets (clang, -DLUMIERE_FUZZ=ON). tests/fuzz/run runs them.
foreach(target obj_fuzz json_fuzz image_fuzz)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE lumiere_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# image_fuzz sets OpenImageIO's threads itself (the reader's module links it).
target_link_libraries(image_fuzz PRIVATE OpenImageIO::OpenImageIO)
