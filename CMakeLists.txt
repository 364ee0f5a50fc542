cmake_minimum_required(VERSION 3.18)
project(metarl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(METARL_BUILD_TESTS "Build the test suite" ON)
option(METARL_BUILD_BENCH "Build the benchmarks" ON)
option(METARL_BUILD_PYTHON "Build the Python module metarl (pybind11, Debian's /usr/bin/python3)" ON)
if(METARL_BUILD_PYTHON)
  # The module links the static libraries into a shared object, so they are -fPIC; so is every
  # other target, or the precompiled torch header (built -fPIC) would be refused by the
  # executables' -fPIE. No semantic interposition: calls between the libraries' own functions
  # stay as direct (and inlinable) as without -fPIC.
  add_compile_options(-fPIC -fno-semantic-interposition)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Torch REQUIRED)
find_package(BLAS REQUIRED)  # the acting step multiplies through it (OpenBLAS at run time)

add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)

# `metarl --version` and metarl.__commit__: the commit the build was made from, written into
# generated/metarl_version.h at every build (rewritten only when it changes).
set(METARL_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(metarl_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${METARL_GENERATED_DIR}/metarl_version.h -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${METARL_GENERATED_DIR}/metarl_version.h)

# The layers, lowest first: a folder's code includes its own headers and those of the folders
# before it, never one after (the ctest test `layering` reads this list and checks every
# include; each layer's target sees only its own folder and, through what it links, the lower
# ones). Includes name the folder: "core/files.h", "envs/tiger/tiger.h", "sms/analyse.h".
set(METARL_LAYERS core envs analysis agents sms app)
set(METARL_LAYERS_WITHOUT_LIBTORCH core envs analysis)
# Each layer's public include path holds that layer alone: a directory in the build tree with
# one entry, a link named after the folder to the folder itself.
function(metarl_layer_include target folder)
  set(dir ${CMAKE_BINARY_DIR}/layers/${folder})
  file(MAKE_DIRECTORY ${dir})
  file(REMOVE ${dir}/${folder})  # the link (a build directory may outlive its source's path)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${folder} ${dir}/${folder} SYMBOLIC)
  target_include_directories(${target} PUBLIC ${dir})
endfunction()

# Layer 0, core/: config, RNG, files, errors (no Eigen, no LibTorch).
file(GLOB METARL_CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp)
add_library(metarl_core STATIC ${METARL_CORE_SOURCES})
metarl_layer_include(metarl_core core)
target_link_libraries(metarl_core PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog)

# Layer 1, envs/: tasks, belief filters, Bayes solvers, VecEnv (Eigen only; never LibTorch).
file(GLOB_RECURSE METARL_ENV_SOURCES CONFIGURE_DEPENDS envs/*.cpp)
add_library(metarl_envs STATIC ${METARL_ENV_SOURCES})
metarl_layer_include(metarl_envs envs)
target_link_libraries(metarl_envs PUBLIC metarl_core Eigen3::Eigen)

# Layer 2, analysis/: comparisons and statistics over evaluations, PCA, SVG charts (no LibTorch).
file(GLOB_RECURSE METARL_ANALYSIS_SOURCES CONFIGURE_DEPENDS analysis/*.cpp)
add_library(metarl_analysis STATIC ${METARL_ANALYSIS_SOURCES})
metarl_layer_include(metarl_analysis analysis)
target_link_libraries(metarl_analysis PUBLIC metarl_envs)

# Layer 3, agents/: networks, agent kinds, A2C and PPO, the trainer (LibTorch). Precompiled
# torch header: each torch TU otherwise spends ~20-40 s parsing it.
file(GLOB_RECURSE METARL_AGENT_SOURCES CONFIGURE_DEPENDS agents/*.cpp)
add_library(metarl_agents STATIC ${METARL_AGENT_SOURCES})
metarl_layer_include(metarl_agents agents)
target_link_libraries(metarl_agents PUBLIC metarl_analysis ${TORCH_LIBRARIES} BLAS::BLAS)
target_compile_options(metarl_agents PUBLIC ${TORCH_CXX_FLAGS_LIST})
target_precompile_headers(metarl_agents PRIVATE <torch/torch.h>)

# Layer 4, sms/: state machine simulation (LibTorch for the mapping MLPs and the agents).
file(GLOB METARL_SMS_SOURCES CONFIGURE_DEPENDS sms/*.cpp)
add_library(metarl_sms STATIC ${METARL_SMS_SOURCES})
metarl_layer_include(metarl_sms sms)
target_link_libraries(metarl_sms PUBLIC metarl_agents)
target_precompile_headers(metarl_sms REUSE_FROM metarl_agents)

# Layer 5, app/: the sweep engine (spec files, a process pool, Slurm scripts, reports; no
# LibTorch include) and the CLI (argument parsing and printing only).
file(GLOB METARL_SWEEP_SOURCES CONFIGURE_DEPENDS app/sweep/*.cpp)
add_library(metarl_sweep STATIC ${METARL_SWEEP_SOURCES})
metarl_layer_include(metarl_sweep app)
target_link_libraries(metarl_sweep PUBLIC metarl_sms)

file(GLOB METARL_CLI_SOURCES CONFIGURE_DEPENDS app/cli/*.cpp)
add_executable(metarl ${METARL_CLI_SOURCES})
target_link_libraries(metarl PRIVATE metarl_sms metarl_sweep CLI11::CLI11)
add_dependencies(metarl metarl_version)
target_include_directories(metarl PRIVATE ${METARL_GENERATED_DIR})
target_precompile_headers(metarl REUSE_FROM metarl_agents)

if(METARL_BUILD_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, with python3-numpy (not a pyenv shim)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
endif()
if(METARL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(METARL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# `cmake --install build [--prefix P]`: the CLI, the Python module, and the configs and the
# classic .POMDP files (paths in configs are relative to the working directory: run from
# P/share/metarl to use them as they are).
include(GNUInstallDirs)
install(TARGETS metarl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(METARL_BUILD_PYTHON)
  # Debian's site directory for any prefix (GNUInstallDirs' libdir is multiarch under /usr).
  install(TARGETS metarl_python LIBRARY DESTINATION lib/python3/dist-packages)
endif()
install(DIRECTORY configs data DESTINATION ${CMAKE_INSTALL_DATADIR}/metarl)
install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/metarl)
