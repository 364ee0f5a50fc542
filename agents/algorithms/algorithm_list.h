// The registered RL algorithms, one line each: METARL_ALGORITHM(name, f) with
// `std::unique_ptr<Algorithm> f(const RunConfig&, const TaskSpec&);` defined in the
// algorithm's own folder. Included only by algorithm.cpp.
METARL_ALGORITHM(a2c, make_a2c)
METARL_ALGORITHM(ppo, make_ppo)
