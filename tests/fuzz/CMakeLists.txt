# libFuzzer targets (clang, -DLUMIERE_FUZZ=ON). tests/fuzz/run runs the
# readers' (obj, json, outputs, pixels) briefly in CI; tests/fuzz/run_bundles
# runs bundle_fuzz (whole bundles through recover) for an hour, outside CI.
foreach(target obj_fuzz json_fuzz image_fuzz outputs_fuzz pixels_fuzz bundle_fuzz)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE lumiere_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(outputs_fuzz PRIVATE lumiere_calib lumiere_export)
target_link_libraries(pixels_fuzz PRIVATE lumiere_report)
target_link_libraries(bundle_fuzz PRIVATE lumiere_pipeline)
# image_fuzz sets OpenImageIO's threads itself (the reader's module links it).
target_link_libraries(image_fuzz PRIVATE OpenImageIO::OpenImageIO)
