# Benchmarks (Google Benchmark): speed targets as ratios within one run; ctest label `bench`.
find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)
add_executable(gazestab_bench bench_main.cpp cycle_replay.cpp)
gazestab_warnings(gazestab_bench)
target_link_libraries(gazestab_bench PRIVATE gazestab_app benchmark::benchmark fmt::fmt
  ${orocos_kdl_LIBRARIES})
target_compile_definitions(gazestab_bench PRIVATE GAZESTAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(gazestab_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_test(NAME benchmark_ratios COMMAND gazestab_bench --benchmark_repetitions=5 --benchmark_color=false
  --benchmark_min_time=0.05)
set_tests_properties(benchmark_ratios PROPERTIES LABELS bench TIMEOUT 300)
