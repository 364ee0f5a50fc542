#include "sms/simulation.h"

#include <cmath>

#include "core/error.h"

namespace metarl {

namespace {
int validation_begin(const ReferenceSet& train, double fraction) {
  const int episodes = train.episodes();
  if (episodes < 2)
    throw Error("state machine simulation: need at least 2 training episodes, got " + std::to_string(episodes));
  const int held_out = std::clamp(static_cast<int>(std::ceil(fraction * episodes)), 1, episodes - 1);
  return train.episode_start[episodes - held_out];
}
void check_rows(const MachineView& m, const ReferenceSet& train, const ReferenceSet& test) {
  if (m.train_states.rows() != train.steps() || m.test_states.rows() != test.steps())
    throw Error("state machine simulation: machine '" + m.name + "' has " + std::to_string(m.train_states.rows()) +
                "/" + std::to_string(m.test_states.rows()) + " states for " + std::to_string(train.steps()) + "/" +
                std::to_string(test.steps()) + " reference steps");
}
}  // namespace

MachineView bayes_machine_view(const BayesSolver& solver, const ReferenceSet& train, const ReferenceSet& test,
                               bool with_steps_to_go) {
  const int cols = with_steps_to_go ? static_cast<int>(train.bayes_states.cols()) : train.belief_dim();
  return {"bayes", train.bayes_states.leftCols(cols).cast<float>(), test.bayes_states.leftCols(cols).cast<float>(),
          [&solver, &test, cols](const Eigen::MatrixXf& states) {
            Eigen::MatrixXf full = test.bayes_states.cast<float>();  // columns not mapped: observed
            full.leftCols(cols) = states;
            return bayes_readout(solver, full, test);
          },
          with_steps_to_go ? train.belief_dim() : 0};
}

DirectionResult simulate(const MachineView& from, const MachineView& to, const ReferenceSet& train,
                         const ReferenceSet& test, const SimulationSettings& settings) {
  check_rows(from, train, test);
  check_rows(to, train, test);
  Mapper mapper(settings.mapper);
  DirectionResult r;
  r.fit = mapper.fit(from.train_states, to.train_states, validation_begin(train, settings.validation_fraction));
  const Eigen::MatrixXf mapped = mapper.predict(from.test_states);
  r.state = state_dissimilarity(mapped, to.test_states);
  if (to.belief_columns > 0 && to.belief_columns < to.test_states.cols())
    r.belief_state =
        state_dissimilarity(mapped.leftCols(to.belief_columns), to.test_states.leftCols(to.belief_columns));
  r.output = output_dissimilarity(test, to.test_readout(to.test_states), to.test_readout(mapped));
  return r;
}

nlohmann::json to_json(const DirectionResult& r) {
  nlohmann::json j;
  j["D_s"] = std::isfinite(r.state.normalized) ? nlohmann::json(r.state.normalized) : nlohmann::json(nullptr);
  j["D_s_raw"] = r.state.mse;
  if (r.belief_state)
    j["D_s_belief"] = std::isfinite(r.belief_state->normalized) ? nlohmann::json(r.belief_state->normalized)
                                                                : nlohmann::json(nullptr);
  j["D_o"] = r.output.D_o;
  j["disagreement"] = r.output.disagreement;
  j["mapper"] = {{"epochs", r.fit.epochs},
                 {"best_epoch", r.fit.best_epoch},
                 {"train_loss", r.fit.train_loss},
                 {"validation_loss", r.fit.validation_loss}};
  return j;
}

}  // namespace metarl
