# bench/: the benchmark suite behind `lumiere bench` (lumiere-bench, beside
# lumiere: suite/, one file per item) and the Google Benchmark micro-benchmarks (ratios
# against a baseline measured in the same run; never run as tests;
# scripts/bench runs them). bench/ may use anything of ours but app/.
add_library(lumiere_bench_metrics INTERFACE)
lumiere_layer(lumiere_bench_metrics bench lumiere_core)

add_executable(lumiere-bench suite/main.cpp suite/common.cpp suite/detection.cpp suite/form_factor_rows.cpp
                             suite/form_factors.cpp suite/forward_vs_cycles.cpp suite/radiosity.cpp
                             suite/recovery_budget.cpp suite/scaling.cpp suite/serve.cpp suite/tessellation.cpp
                             suite/family.cpp)
lumiere_layer(lumiere-bench bench lumiere_cli lumiere_bench_metrics)
target_link_libraries(lumiere-bench PRIVATE opencv_core opencv_imgproc PkgConfig::HTTPLIB)
set_target_properties(lumiere-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
# The default --fixtures: the source tree's fixtures/.
target_compile_definitions(lumiere-bench PRIVATE LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(lumiere lumiere-bench)

if(LUMIERE_TESTS)
  add_executable(lumiere_bench detect_bench.cpp form_factor_bench.cpp forward_bench.cpp ray_bench.cpp
                               replay_bench.cpp)
  lumiere_layer(lumiere_bench bench lumiere_calib lumiere_capture lumiere_report)
  target_link_libraries(lumiere_bench PRIVATE apriltag::apriltag OpenImageIO::OpenImageIO embree
                        benchmark::benchmark_main)
  target_compile_definitions(lumiere_bench PRIVATE LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  # The aliasing chart (CSV + SVG) and the Cornell comparison per form-factor
  # method: lumiere_form_factor_chart OUT_DIR (docs/form_factors.md).
  add_executable(lumiere_form_factor_chart form_factor_bench.cpp)
  lumiere_layer(lumiere_form_factor_chart bench lumiere_report)
  target_compile_definitions(lumiere_form_factor_chart PRIVATE LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             LUMIERE_FORM_FACTOR_CHART)
endif()
