// The registered RL algorithms, one line each: METARL_ALGORITHM(f) names the function
// `AlgorithmEntry f();` that the algorithm's own folder defines. Included only by
// algorithm_registry.cpp.
METARL_ALGORITHM(a2c_algorithm)
METARL_ALGORITHM(ppo_algorithm)
