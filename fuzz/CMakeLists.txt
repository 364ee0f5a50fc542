# The libFuzzer build of the fuzz targets (clang 14: -fsanitize=fuzzer,address,undefined),
# a project of its own (LibTorch only for the run-config and sweep-spec targets):
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
#   build-fuzz/fuzz_pomdp_reader -runs=1000000 fuzz/corpus/pomdp_reader   (scripts/fuzz.sh)
# The main build replays every target's corpus under ctest (tests/CMakeLists.txt).
cmake_minimum_required(VERSION 3.18)
project(metarl_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)

set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
file(GLOB_RECURSE ENV_SOURCES ${ROOT}/envs/*.cpp)
file(GLOB CORE_SOURCES ${ROOT}/core/*.cpp)
# The tasks and files (no LibTorch): the .POMDP reader, task strings, the checkpoint seal.
add_library(fuzz_metarl STATIC ${CORE_SOURCES} ${ENV_SOURCES})
# Includes name their layer's folder ("core/files.h"), so the repository is the include root.
target_include_directories(fuzz_metarl PUBLIC ${ROOT})
target_link_libraries(fuzz_metarl PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog Eigen3::Eigen)
target_compile_options(fuzz_metarl PUBLIC ${SANITIZE} -fsanitize=fuzzer-no-link)
target_link_options(fuzz_metarl PUBLIC ${SANITIZE})
foreach(target pomdp_reader task_string checkpoint_seal)
  add_executable(fuzz_${target} ${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE fuzz_metarl)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# Run configs and sweep specs: their validation reads the agent kinds' registry, which lives
# with the kinds (LibTorch), so these two link the agents too, instrumented like the rest
# (LibTorch itself is not).
find_package(Torch QUIET)
if(Torch_FOUND)
  file(GLOB_RECURSE AGENT_SOURCES ${ROOT}/agents/*.cpp)
  file(GLOB_RECURSE ANALYSIS_SOURCES ${ROOT}/analysis/*.cpp)
  add_library(fuzz_metarl_config STATIC ${AGENT_SOURCES} ${ANALYSIS_SOURCES} ${ROOT}/app/sweep/sweep.cpp)
  find_package(BLAS REQUIRED)
  target_link_libraries(fuzz_metarl_config PUBLIC fuzz_metarl ${TORCH_LIBRARIES} BLAS::BLAS)
  target_compile_options(fuzz_metarl_config PUBLIC ${TORCH_CXX_FLAGS_LIST})
  target_precompile_headers(fuzz_metarl_config PRIVATE <torch/torch.h>)
  foreach(target run_config sweep_spec)
    add_executable(fuzz_${target} ${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE fuzz_metarl_config)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
else()
  message(WARNING "LibTorch not found: fuzz_run_config and fuzz_sweep_spec are not built")
endif()

# LibTorch's archive reader behind our check (optional: needs LibTorch; findings are listed,
# not fixed). Only our code is instrumented.
if(Torch_FOUND)
  add_executable(fuzz_libtorch_archive libtorch_archive.cpp ${ROOT}/core/sealed_archive.cpp)
  target_include_directories(fuzz_libtorch_archive PRIVATE ${ROOT})
  target_link_libraries(fuzz_libtorch_archive PRIVATE ${TORCH_LIBRARIES})
  target_compile_options(fuzz_libtorch_archive PRIVATE -fsanitize=fuzzer,address -fno-omit-frame-pointer)
  target_link_options(fuzz_libtorch_archive PRIVATE -fsanitize=fuzzer,address)
endif()
