#pragma once
// Gradient-norm clipping and Adam's step over a FlatParameters buffer as single passes over
// its floats, instead of LibTorch's ~15 ops (each with dispatch, a temporary and a pass over
// the buffer): at 64 units those ops were a twentieth of an update. The arithmetic is
// torch's (clip_grad_norm_: coefficient max_norm / (norm + 1e-6), at most 1; Adam with bias
// corrections, eps added to sqrt(v) / sqrt(1 - beta2^t)), its state the torch optimizer's
// own tensors, so checkpoints are unchanged. The norm is summed in double, where LibTorch
// sums float lanes: the two agree to float rounding (~1e-7 relative).
#include <torch/torch.h>

#include "agents/trainer/flat_parameters.h"

namespace metarl {

// Scales the flat gradient to norm at most max_norm (infinity: unchanged); returns the norm
// before clipping.
double clip_flat_gradient(const FlatParameters& flat, double max_norm);

// One Adam step of `optimizer`, whose only parameter is flat.tensor(). Options the single
// pass does not cover (weight decay, AMSGrad) and the first step (which creates the state)
// go through the optimizer's own step.
void adam_step_flat(torch::optim::Adam& optimizer, const FlatParameters& flat);

}  // namespace metarl
