find_package(GTest REQUIRED)
include(GoogleTest)

# Env and core tests never touch LibTorch: they build in seconds.
add_executable(test_core core/test_config.cpp core/test_rng.cpp core/test_files.cpp)
target_link_libraries(test_core PRIVATE metarl_envs GTest::gtest_main)
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60)

add_executable(test_envs envs/test_tiger.cpp envs/test_bandits.cpp envs/test_registry.cpp envs/test_vec_env.cpp
                         envs/test_pomdp.cpp envs/test_coin.cpp conformance/test_conformance.cpp analysis/test_pictures.cpp
                         analysis/test_compare.cpp)
target_link_libraries(test_envs PRIVATE metarl_analysis GTest::gtest_main)
target_compile_definitions(test_envs PRIVATE METARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_envs DISCOVERY_TIMEOUT 60)

add_executable(test_agents agents/test_a2c.cpp agents/test_ppo.cpp agents/test_checkpoint.cpp agents/test_training.cpp agents/test_recipe_options.cpp
                           agents/test_predictive.cpp agents/test_flat_parameters.cpp agents/test_acting_step.cpp
                           agents/test_general_path.cpp
                           agents/test_network_init.cpp agents/test_packed_recurrence.cpp
                           agents/test_update_kernels.cpp agents/test_flop_count.cpp)
target_link_libraries(test_agents PRIVATE metarl_agents GTest::gtest_main)
target_include_directories(test_agents PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_precompile_headers(test_agents REUSE_FROM metarl_agents)
target_compile_definitions(test_agents PRIVATE METARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_agents DISCOVERY_TIMEOUT 120)

add_executable(test_sms analysis/test_sms.cpp)
target_link_libraries(test_sms PRIVATE metarl_sms GTest::gtest_main)
target_precompile_headers(test_sms REUSE_FROM metarl_agents)
gtest_discover_tests(test_sms DISCOVERY_TIMEOUT 120)

# Sweeps and their report: no LibTorch include (links the agents for config validation).
add_executable(test_sweep sweep/test_sweep.cpp)
target_link_libraries(test_sweep PRIVATE metarl_sweep GTest::gtest_main)
target_compile_definitions(test_sweep PRIVATE METARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_sweep DISCOVERY_TIMEOUT 60)

# The CLI's error cases and the docs that must match the code, run against the built binary.
add_test(NAME cli.errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_errors.sh $<TARGET_FILE:metarl>
                                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli.train_eval COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_train_eval.sh
                                          $<TARGET_FILE:metarl> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_resume.sh $<TARGET_FILE:metarl>
                                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli.sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_sweep.sh $<TARGET_FILE:metarl>
                                     ${PROJECT_SOURCE_DIR})
add_test(NAME cli.park_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_park_runs.sh $<TARGET_FILE:metarl>
                                         ${PROJECT_SOURCE_DIR})
# A real single-node Slurm cluster (needs root for slurmd and munged; skipped otherwise).
add_test(NAME cli.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_slurm.sh $<TARGET_FILE:metarl>
                                     ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.slurm PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
add_test(NAME cli.analyse COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_analyse.sh $<TARGET_FILE:metarl>
                                       ${PROJECT_SOURCE_DIR})
add_test(NAME cli.pomdp COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_pomdp.sh $<TARGET_FILE:metarl>
                                     ${PROJECT_SOURCE_DIR})
add_test(NAME cli.extend COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_extend.sh $<TARGET_FILE:metarl>
                                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli.plot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_plot.sh $<TARGET_FILE:metarl>
                                    ${PROJECT_SOURCE_DIR})
add_test(NAME cli.solverless COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_solverless.sh
                                          $<TARGET_FILE:metarl> ${PROJECT_SOURCE_DIR})
add_test(NAME scripts.time_to_solve COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_time_to_solve.sh
                                                ${PROJECT_SOURCE_DIR} $<TARGET_FILE:metarl>)
add_test(NAME cli.version COMMAND $<TARGET_FILE:metarl> --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "^metarl [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit ([0-9a-f]+(-dirty)?|unknown)\\)")
add_test(NAME docs.config_table COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_config_docs.sh
                                           $<TARGET_FILE:metarl> ${PROJECT_SOURCE_DIR})
# scripts/claims.py (the paper's claims from sweep reports) on synthetic reports with known verdicts.
add_test(NAME scripts.claims COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_claims.py
                                     ${PROJECT_SOURCE_DIR}/scripts/claims.py)
# scripts/ppo_table.py (issue [5/6]'s table from a report of both sweeps) on a synthetic report.
add_test(NAME scripts.ppo_table COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_ppo_table.py
                                        ${PROJECT_SOURCE_DIR}/scripts/ppo_table.py)
# Folders are layers (the list METARL_LAYERS in CMakeLists.txt): no include climbs one, and the
# checker finds one that does.
add_test(NAME layering COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering.finds_climbs COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/test_check_layering.py
                                            ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py)

# Every relative link of the Markdown files (README, docs/, the sweep records) resolves, headings too;
# and the checker itself finds a broken one.
add_test(NAME docs.links COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs.check_links_finds_broken COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_check_links.py
                                                    ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py)

# scripts/recommended_table.py (the table of docs/results/recommended-configs.md) on synthetic archives.
add_test(NAME scripts.recommended_table COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_recommended_table.py
                                                ${PROJECT_SOURCE_DIR}/scripts/recommended_table.py)

# The fuzz targets (fuzz/) replayed over their committed corpora: every input libFuzzer kept,
# including any that once found a bug, must still end in a result or a metarl::Error.
foreach(target pomdp_reader task_string run_config sweep_spec checkpoint_seal)
  add_executable(fuzz_replay_${target} ${PROJECT_SOURCE_DIR}/fuzz/${target}.cpp ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE metarl_sweep)
  add_test(NAME fuzz.replay_${target} COMMAND fuzz_replay_${target} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${target})
endforeach()

# `cmake --install`: the CLI, the configs and data, the Python module when it is built.
add_test(NAME install.layout COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_install.sh ${CMAKE_BINARY_DIR}
                                      "$<$<BOOL:${METARL_BUILD_PYTHON}>:${Python_EXECUTABLE}>")

# The Python module under Debian's python3 and numpy: its envs, filters and Bayes agents
# against the CLI, and a trained policy's outputs against the network's C++ forward.
if(METARL_BUILD_PYTHON)
  add_executable(policy_trace python/policy_trace.cpp)
  target_link_libraries(policy_trace PRIVATE metarl_agents)
  target_precompile_headers(policy_trace REUSE_FROM metarl_agents)
  add_test(NAME python.module COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_metarl.py)
  # Gymnasium's environment checks on every task, and the vector env's autoreset.
  add_test(NAME python.gym_api COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_gym_api.py)
  set_tests_properties(python.gym_api PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OPENBLAS_NUM_THREADS=1")
  set_tests_properties(python.module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;METARL_CLI=$<TARGET_FILE:metarl>;METARL_POLICY_TRACE=$<TARGET_FILE:policy_trace>;METARL_SOURCE_DIR=${PROJECT_SOURCE_DIR};OPENBLAS_NUM_THREADS=1")
endif()
