# Benchmarks print figures; they are not tests and assert nothing about time.
add_executable(bench_train bench_train.cpp)
target_link_libraries(bench_train PRIVATE metarl_agents CLI11::CLI11)
target_precompile_headers(bench_train REUSE_FROM metarl_agents)
target_compile_definitions(bench_train PRIVATE METARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_update_split bench_update_split.cpp)
target_link_libraries(bench_update_split PRIVATE metarl_agents CLI11::CLI11)
target_precompile_headers(bench_update_split REUSE_FROM metarl_agents)
