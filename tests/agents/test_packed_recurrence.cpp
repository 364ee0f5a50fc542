// The packed update's pieces against what they replace: PackedSteps against the padded
// layout, packed_recurrence's own backward against LibTorch's RNN/GRU modules under autograd
// (double precision), with episodes of different lengths in one batch and T = 1.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "agents/recurrence/packed_recurrence.h"
#include "agents/recurrence/packed_steps.h"

namespace metarl {
namespace {

TEST(PackedSteps, SortsByLengthAndKeepsLiveRowsOnly) {
  const PackedSteps p = pack_episodes(std::vector<int>{2, 4, 0, 4, 1});
  EXPECT_EQ(p.order, (std::vector<int64_t>{1, 3, 0, 4, 2}));  // longest first, ties in env order
  EXPECT_EQ(p.batch_sizes, (std::vector<int64_t>{4, 3, 2, 2}));
  EXPECT_EQ(p.offsets, (std::vector<int64_t>{0, 4, 7, 9}));
  EXPECT_EQ(p.rows(), 11);
  const std::vector<int64_t> index(p.index.data_ptr<int64_t>(), p.index.data_ptr<int64_t>() + p.rows());
  // (t, env) as t * 5 + env: step 0 envs 1, 3, 0, 4; step 1 envs 1, 3, 0; steps 2, 3 envs 1, 3.
  EXPECT_EQ(index, (std::vector<int64_t>{1, 3, 0, 4, 6, 8, 5, 11, 13, 16, 18}));
  const torch::Tensor prev = p.previous_rows();
  const std::vector<int64_t> prev_rows(prev.data_ptr<int64_t>(), prev.data_ptr<int64_t>() + prev.numel());
  EXPECT_EQ(prev_rows, (std::vector<int64_t>{0, 1, 2, 4, 5, 7, 8}));
}

TEST(PackedSteps, GatherAndScatterInvertEachOtherOnLiveRows) {
  const std::vector<int> lengths = {3, 1, 2};
  const PackedSteps p = pack_episodes(lengths);
  const torch::Tensor padded = torch::randn({4, 3, 2});
  const torch::Tensor packed = p.gather(padded);
  ASSERT_EQ(packed.size(0), 6);
  const torch::Tensor back = p.scatter(packed, -7.0);
  for (int t = 0; t < 3; ++t)
    for (int i = 0; i < 3; ++i) {
      if (t < lengths[i])
        EXPECT_TRUE(torch::equal(back[t][i], padded[t][i]));
      else
        EXPECT_TRUE(torch::all(back[t][i] == -7.0).item<bool>());
    }
  // shift = 1 reads the next step's row of the same env.
  EXPECT_TRUE(torch::equal(p.gather(padded, 1)[0], padded[1][0]));
  // The mask form gives the same packing.
  const torch::Tensor mask = torch::tensor({1, 1, 1, 1, 0, 1, 1, 0, 0}, torch::kFloat).view({3, 3});
  EXPECT_EQ(pack_episodes(mask).batch_sizes, p.batch_sizes);
  EXPECT_THROW(pack_episodes(torch::tensor({0, 1}, torch::kFloat).view({2, 1})), std::exception);
}

struct Case {
  bool gru;
  int T, N, H, in;
  std::vector<int> lengths;  // empty: all T
};

// Loss = sum over live steps of <state, R>, for a module under autograd (padded) and for
// packed_recurrence; their gradients with respect to weights, inputs and h0 must agree.
void expect_same_gradients(const Case& c) {
  torch::manual_seed(11);
  std::shared_ptr<torch::nn::Module> m;
  torch::nn::RNN rnn{nullptr};
  torch::nn::GRU gru{nullptr};
  if (c.gru) {
    gru = torch::nn::GRU(torch::nn::GRUOptions(c.in, c.H));
    gru->to(torch::kDouble);
    m = gru.ptr();
  } else {
    rnn = torch::nn::RNN(torch::nn::RNNOptions(c.in, c.H).nonlinearity(torch::kTanh));
    rnn->to(torch::kDouble);
    m = rnn.ptr();
  }
  const std::vector<int> lengths = c.lengths.empty() ? std::vector<int>(c.N, c.T) : c.lengths;
  const PackedSteps p = pack_episodes(lengths);
  const auto opt = torch::TensorOptions().dtype(torch::kDouble);
  const torch::Tensor x = torch::randn({c.T, c.N, c.in}, opt);
  const torch::Tensor h0 = torch::randn({1, c.N, c.H}, opt);
  const torch::Tensor R = torch::randn({c.T, c.N, c.H}, opt);
  torch::Tensor mask = torch::zeros({c.T, c.N, 1}, opt);
  for (int i = 0; i < c.N; ++i) mask.narrow(1, i, 1).narrow(0, 0, lengths[i]).fill_(1.0);

  // Reference: the module over the padded batch, padding masked out of the loss.
  const torch::Tensor x_ref = x.clone().requires_grad_(), h0_ref = h0.clone().requires_grad_();
  const torch::Tensor seq = c.gru ? std::get<0>(gru->forward(x_ref, h0_ref)) : std::get<0>(rnn->forward(x_ref, h0_ref));
  const torch::Tensor loss_ref = (seq * R * mask).sum();
  loss_ref.backward();
  std::vector<torch::Tensor> grads_ref;
  for (const auto& w : m->parameters()) grads_ref.push_back(w.grad().clone()), w.mutable_grad().zero_();

  // Packed: h0 in the packing's rank order, inputs and R gathered.
  const torch::Tensor order = torch::tensor(p.order);
  const torch::Tensor x_p = p.gather(x).requires_grad_();
  const torch::Tensor h0_p = h0[0].index_select(0, order).clone().requires_grad_();
  const RecurrentWeights w = recurrent_weights(*m, c.gru);
  const torch::Tensor states = packed_recurrence(w, x_p, h0_p, p);
  EXPECT_TRUE(torch::allclose(states, p.gather(seq.detach()), 1e-12, 1e-12));
  const torch::Tensor loss = (states * p.gather(R)).sum();
  EXPECT_NEAR(loss.item<double>(), loss_ref.item<double>(), 1e-9);
  loss.backward();
  const auto params = m->parameters();
  for (size_t k = 0; k < params.size(); ++k)
    EXPECT_TRUE(torch::allclose(params[k].grad(), grads_ref[k], 1e-10, 1e-10)) << "parameter " << k;
  EXPECT_TRUE(torch::allclose(x_p.grad(), p.gather(x_ref.grad()), 1e-10, 1e-10));
  // Envs with no step (length 0) are not in h0's packed rows; their gradient is zero.
  const torch::Tensor d_h0_ref = h0_ref.grad()[0].index_select(0, order);
  EXPECT_TRUE(torch::allclose(h0_p.grad(), d_h0_ref, 1e-10, 1e-10));

  // The same backward from states computed elsewhere (the acting step's, in the trainer).
  for (const auto& q : m->parameters()) q.mutable_grad().zero_();
  const torch::Tensor x_c = x_p.detach().clone().requires_grad_();
  const torch::Tensor again = packed_recurrence(w, x_c, h0_p.detach(), p, states.detach());
  (again * p.gather(R)).sum().backward();
  for (size_t k = 0; k < params.size(); ++k) EXPECT_TRUE(torch::allclose(params[k].grad(), grads_ref[k], 1e-10, 1e-10));
  EXPECT_TRUE(torch::allclose(x_c.grad(), x_p.grad(), 1e-12, 1e-12));
  if (!c.gru) return;

  // A GRU's record [K, 5 H]: each state with the gates the acting step computed for it
  // (r, z, n, W_hn h + b_hn, torch's formulas from the module's weights).
  const int64_t H = c.H;
  torch::Tensor prev = torch::empty_like(states);
  for (int64_t t = 0; t < p.steps(); ++t)
    prev.narrow(0, p.offsets[t], p.batch_sizes[t])
        .copy_(t == 0 ? h0_p.detach().narrow(0, 0, p.batch_sizes[0])
                      : states.detach().narrow(0, p.offsets[t - 1], p.batch_sizes[t]));
  const torch::Tensor gx = torch::addmm(w.b_ih, x_p.detach(), w.w_ih.t()).detach();
  const torch::Tensor gh = torch::addmm(w.b_hh, prev, w.w_hh.t()).detach();
  const torch::Tensor r = torch::sigmoid(gx.narrow(1, 0, H) + gh.narrow(1, 0, H));
  const torch::Tensor z = torch::sigmoid(gx.narrow(1, H, H) + gh.narrow(1, H, H));
  const torch::Tensor n = torch::tanh(gx.narrow(1, 2 * H, H) + r * gh.narrow(1, 2 * H, H));
  const torch::Tensor record = torch::cat({states.detach(), r, z, n, gh.narrow(1, 2 * H, H)}, 1);
  for (const auto& q : m->parameters()) q.mutable_grad().zero_();
  const torch::Tensor x_r = x_p.detach().clone().requires_grad_();
  const torch::Tensor from_record = packed_recurrence(w, x_r, h0_p.detach(), p, record);
  EXPECT_TRUE(torch::equal(from_record, states.detach()));
  (from_record * p.gather(R)).sum().backward();
  for (size_t k = 0; k < params.size(); ++k)
    EXPECT_TRUE(torch::allclose(params[k].grad(), grads_ref[k], 1e-10, 1e-10)) << "recorded gates, parameter " << k;
  EXPECT_TRUE(torch::allclose(x_r.grad(), x_p.grad(), 1e-10, 1e-12));
}

TEST(PackedRecurrence, GradientsEqualTheModulesUnderAutograd) {
  for (bool gru : {false, true}) {
    SCOPED_TRACE(gru ? "gru" : "rnn");
    expect_same_gradients({gru, 5, 3, 4, 2, {}});
    expect_same_gradients({gru, 1, 4, 6, 3, {}});               // T = 1
    expect_same_gradients({gru, 6, 5, 7, 4, {6, 2, 6, 1, 4}});  // different lengths
    expect_same_gradients({gru, 4, 4, 3, 5, {1, 4, 0, 3}});     // an empty episode
    expect_same_gradients({gru, 9, 16, 32, 11, {9, 9, 3, 7, 1, 2, 9, 8, 4, 4, 5, 6, 9, 1, 2, 3}});
  }
}

TEST(PackedRecurrence, OneStepCallsChainedThroughTheStateEqualOneCall) {
  for (bool gru : {false, true}) {
    torch::manual_seed(5);
    const int T = 4, N = 3, H = 5, in = 2;
    std::shared_ptr<torch::nn::Module> m;
    if (gru)
      m = torch::nn::GRU(torch::nn::GRUOptions(in, H)).ptr();
    else
      m = torch::nn::RNN(torch::nn::RNNOptions(in, H)).ptr();
    m->to(torch::kDouble);
    const RecurrentWeights w = recurrent_weights(*m, gru);
    const auto opt = torch::TensorOptions().dtype(torch::kDouble);
    const torch::Tensor x = torch::randn({T, N, in}, opt), R = torch::randn({T, N, H}, opt);
    const torch::Tensor h0 = torch::randn({N, H}, opt).requires_grad_();
    const PackedSteps whole = pack_episodes(std::vector<int>(N, T)), one = pack_episodes(std::vector<int>(N, 1));
    (packed_recurrence(w, x.view({T * N, in}), h0, whole) * R.view({T * N, H})).sum().backward();
    const torch::Tensor d_h0 = h0.grad().clone();
    std::vector<torch::Tensor> d_w;
    for (const auto& q : m->parameters()) d_w.push_back(q.grad().clone()), q.mutable_grad().zero_();
    h0.mutable_grad().zero_();
    torch::Tensor h = h0, loss = torch::zeros({}, opt);
    for (int t = 0; t < T; ++t) {
      h = packed_recurrence(w, x[t], h, one);
      loss = loss + (h * R[t]).sum();
    }
    loss.backward();
    EXPECT_TRUE(torch::allclose(h0.grad(), d_h0, 1e-12, 1e-12));
    const auto params = m->parameters();
    for (size_t k = 0; k < params.size(); ++k) EXPECT_TRUE(torch::allclose(params[k].grad(), d_w[k], 1e-12, 1e-12));
  }
}

TEST(PackedRecurrence, RefusesMismatchedShapes) {
  auto rnn = torch::nn::RNN(torch::nn::RNNOptions(3, 4));
  const RecurrentWeights w = recurrent_weights(*rnn, false);
  const PackedSteps p = pack_episodes(std::vector<int>{2, 1});
  EXPECT_THROW(packed_recurrence(w, torch::zeros({2, 3}), torch::zeros({2, 4}), p), std::exception);  // K is 3
  EXPECT_THROW(packed_recurrence(w, torch::zeros({3, 2}), torch::zeros({2, 4}), p), std::exception);
  EXPECT_THROW(packed_recurrence(w, torch::zeros({3, 3}), torch::zeros({2, 4}), p, torch::zeros({3, 5})),
               std::exception);
  // A record with gates is a GRU's only.
  EXPECT_THROW(packed_recurrence(w, torch::zeros({3, 3}), torch::zeros({2, 4}), p, torch::zeros({3, 20})),
               std::exception);
  // A tanh RNN's weights read as a GRU's: the gate count does not match.
  EXPECT_THROW(packed_recurrence(recurrent_weights(*rnn, true), torch::zeros({3, 3}), torch::zeros({2, 4}), p),
               std::exception);
}

}  // namespace
}  // namespace metarl
