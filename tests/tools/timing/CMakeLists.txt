# gazestab bench-loop's JSON and histogram, tools/timing/perf_report.py on them and on a real
# cyclictest's output, and the timing log through tools/timing/plot.py (host only: cyclictest and
# matplotlib are host packages).
add_test(NAME BenchLoop.JsonHistogramAndPerfReport
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_loop_outputs_test.sh $<TARGET_FILE:gazestab> ${PROJECT_SOURCE_DIR})
set_tests_properties(BenchLoop.JsonHistogramAndPerfReport PROPERTIES LABELS unit TIMEOUT 120)
add_test(NAME TimingLog.KeptAnchoredAndPlotted
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh $<TARGET_FILE:gazestab> ${PROJECT_SOURCE_DIR})
set_tests_properties(TimingLog.KeptAnchoredAndPlotted PROPERTIES LABELS unit TIMEOUT 120)
