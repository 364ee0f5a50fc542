# Benchmarks print figures; they are not tests and assert nothing about time.
add_executable(bench_train bench_train.cpp)
target_link_libraries(bench_train PRIVATE metarl_agents CLI11::CLI11)
target_precompile_headers(bench_train REUSE_FROM metarl_agents)
target_compile_definitions(bench_train PRIVATE METARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_update_split bench_update_split.cpp)
target_link_libraries(bench_update_split PRIVATE metarl_agents CLI11::CLI11)
target_precompile_headers(bench_update_split REUSE_FROM metarl_agents)

# The acting step's products: Eigen (baseline flags, and built for AVX2+FMA) against BLAS.
add_executable(bench_acting_products bench_acting_products.cpp ${PROJECT_SOURCE_DIR}/agents/blas/gemm.cpp)
target_include_directories(bench_acting_products PRIVATE ${CMAKE_BINARY_DIR}/layers/agents)
target_link_libraries(bench_acting_products PRIVATE Eigen3::Eigen BLAS::BLAS)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx2 -mfma" METARL_HAS_AVX2_FLAGS)
if(METARL_HAS_AVX2_FLAGS)
  add_executable(bench_acting_products_avx2 bench_acting_products.cpp ${PROJECT_SOURCE_DIR}/agents/blas/gemm.cpp)
  target_include_directories(bench_acting_products_avx2 PRIVATE ${CMAKE_BINARY_DIR}/layers/agents)
  target_link_libraries(bench_acting_products_avx2 PRIVATE Eigen3::Eigen BLAS::BLAS)
  target_compile_options(bench_acting_products_avx2 PRIVATE -mavx2 -mfma)
endif()

# The general path (a network's own forward while acting and in the update) against the packed one.
add_executable(bench_general_path bench_general_path.cpp)
target_link_libraries(bench_general_path PRIVATE metarl_agents CLI11::CLI11)
target_precompile_headers(bench_general_path REUSE_FROM metarl_agents)
