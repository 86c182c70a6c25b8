# Benchmarks (Google Benchmark): ratios against a baseline measured in the
# same run; never run as tests. scripts/bench runs them.
add_executable(lumiere_bench detect_bench.cpp form_factor_bench.cpp forward_bench.cpp ray_bench.cpp replay_bench.cpp)
target_link_libraries(lumiere_bench PRIVATE lumiere_calib lumiere_capture lumiere_core apriltag::apriltag
                      OpenImageIO::OpenImageIO embree benchmark::benchmark_main)
target_compile_definitions(lumiere_bench PRIVATE LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The aliasing chart (CSV + SVG) and the Cornell comparison per form-factor
# method: lumiere_form_factor_chart OUT_DIR (docs/form_factors.md).
add_executable(lumiere_form_factor_chart form_factor_bench.cpp)
target_link_libraries(lumiere_form_factor_chart PRIVATE lumiere_core lumiere_chart nlohmann_json::nlohmann_json)
target_compile_definitions(lumiere_form_factor_chart PRIVATE LUMIERE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           LUMIERE_FORM_FACTOR_CHART)
