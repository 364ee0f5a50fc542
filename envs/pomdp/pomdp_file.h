#pragma once
// Cassandra's `.POMDP` text format (read by pomdp-solve, SARSOP, POMDPs.jl), parsed into
// dense arrays. Every malformed input is a metarl::Error naming the file, the line and what
// was expected; nothing else is thrown and no input makes the reader loop or allocate
// without bound (sizes are capped before anything is allocated).
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace metarl {

struct PomdpModel {
  std::string file;  // where it was read from (for messages)
  double discount = 1.0;
  std::vector<std::string> states, actions, observations;  // names ("0", "1", ... for counts)
  Eigen::VectorXd start;                                   // initial state distribution
  std::vector<Eigen::MatrixXd> transition;                 // [a](s, s') = T(s' | s, a)
  std::vector<Eigen::MatrixXd> observation;                // [a](s', o) = O(o | s', a)
  // [a][s](s', o): the reward of taking a in s, landing in s' and seeing o. A file that
  // declares `values: cost` is stored negated, so larger is always better here.
  std::vector<std::vector<Eigen::MatrixXd>> reward;

  int num_states() const { return static_cast<int>(states.size()); }
  int num_actions() const { return static_cast<int>(actions.size()); }
  int num_observations() const { return static_cast<int>(observations.size()); }
  // E[r | s, a]: S x A.
  Eigen::MatrixXd expected_reward() const;
};

// Rows of T, O and `start` must sum to 1 within this tolerance; they are then renormalized.
constexpr double kPomdpSumTolerance = 1e-4;
// Largest dense model the reader builds (entries of the reward array A*S*S*O).
constexpr double kPomdpMaxEntries = 2e7;
// Largest file the reader opens (only regular files: a device or FIFO is refused unread),
// and longest token: a model within kPomdpMaxEntries written out in full takes a few
// hundred MB at most; no name or number needs more than a few dozen characters.
constexpr uintmax_t kPomdpMaxFileBytes = 256ull << 20;
constexpr size_t kPomdpMaxTokenChars = 1024;

// `name` is used in messages only.
PomdpModel parse_pomdp(const std::string& text, const std::string& name);
PomdpModel load_pomdp_file(const std::string& path);

}  // namespace metarl
