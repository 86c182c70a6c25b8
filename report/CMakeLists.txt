# lumiere_report: the HTML report of a recovery and the log-log SVG charts
# (of the report and the benchmarks).
add_library(lumiere_report chart.cpp report.cpp)
lumiere_layer(lumiere_report report lumiere_core)

lumiere_test(lumiere_report_test SOURCES chart_test.cpp report_test.cpp DEPS lumiere_report)
