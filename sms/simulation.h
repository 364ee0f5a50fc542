#pragma once
// State machine simulation between two machines (method §4.3-4.5), whatever they are: the
// Bayes-optimal agent, a layer of a meta-RL agent, or a synthetic machine in a test.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "sms/dissimilarity.h"
#include "sms/mapper.h"
#include "sms/reference.h"

namespace metarl {

// One machine as the simulation sees it: its state at every step of the training and the
// test reference sets, and its readout: the greedy actions it takes from given states of its
// own kind at the test steps (its own states, or states mapped onto it).
struct MachineView {
  std::string name;
  Eigen::MatrixXf train_states, test_states;
  std::function<MachineActions(const Eigen::MatrixXf& states)> test_readout;
  // The Bayes machine: its first columns are the belief proper (the rest, the steps-to-go,
  // is observed, not inferred); D_s is also reported on them alone. 0: not split.
  int belief_columns = 0;
};

// The Bayes-optimal agent as a machine: its recorded states, read out by its own policy (with
// the projection onto valid beliefs); keeps references to `solver` and `test`. With
// `with_steps_to_go` false its state is the belief alone (the authors' code): a map onto it
// leaves out the steps-to-go, and its readout takes them from the reference row.
MachineView bayes_machine_view(const BayesSolver& solver, const ReferenceSet& train, const ReferenceSet& test,
                               bool with_steps_to_go = true);

struct SimulationSettings {
  MapperSettings mapper;
  double validation_fraction = 0.2;  // of the training episodes, the last ones
};

struct DirectionResult {
  StateDissimilarity state;
  std::optional<StateDissimilarity> belief_state;  // on the target's belief columns only
  OutputDissimilarity output;
  MapperFit fit;
};

// Fits a map from `from`'s states onto `to`'s on the training set; on the test set, D_s of the
// mapped states against `to`'s, and D_o of `to`'s readout of them against its readout of its
// own states.
DirectionResult simulate(const MachineView& from, const MachineView& to, const ReferenceSet& train,
                         const ReferenceSet& test, const SimulationSettings& settings);

// {"D_s", "D_s_raw", "D_o", "disagreement", "mapper": {...}}, and "D_s_belief" when the target
// is split; a D_s that is undefined (a constant target) is null.
nlohmann::json to_json(const DirectionResult& r);

}  // namespace metarl
