#pragma once
// Matrix products on row-major buffers through the BLAS the build links (OpenBLAS at run
// time, as LibTorch's): no LibTorch dispatch or tensor allocation per call, which dominated
// the per-step products of the acting step and of the backward through time, and the CPU's
// own vector kernels (Eigen is fixed to the build's baseline, SSE2 on x86-64).
#include <cstdint>

namespace metarl {

// C[m, n] = A[m, k] op(B) + beta C, row-major with row strides lda, ldb, ldc. op(B) = B^T for
// B stored [n, k] (b_transposed: a Linear layer's weight), B for B stored [k, n].
template <typename T>
void gemm_rows(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, int64_t ldb, bool b_transposed,
               T beta, T* c, int64_t ldc);

// C[m, n] = A^T B + beta C for A stored [k, m] and B stored [k, n], row-major (a weight's
// gradient: the output gradients' transpose times the layer's inputs, summed over rows).
template <typename T>
void gemm_at_b(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, int64_t ldb, T beta, T* c,
               int64_t ldc);

// sums[c] = sum over the rows of a[r, c] for a [rows, cols] with row stride lda (a bias's
// gradient).
template <typename T>
void column_sums(const T* a, int64_t rows, int64_t cols, int64_t lda, T* sums);

// out[m, n] = in[m, k] W^T + bias for W stored [n, k] (a Linear layer's own layout), over
// many rows (the update's): BLAS's own transposition, no copy of W.
template <typename T>
void linear_rows(int64_t m, int64_t n, int64_t k, const T* in, int64_t lda, const T* w, const T* bias, T* out,
                 int64_t ldc);

// out[m, n] = in[m, k] W^T + bias. w_t is W^T stored [k, n] (a Linear weight transposed once):
// for a few rows, BLAS multiplies this layout 1.3-2.5x faster than W's own [n, k]
// (bench_acting_products, OpenBLAS 0.3.21).
template <typename T>
void affine_rows(int64_t m, int64_t n, int64_t k, const T* in, int64_t lda, const T* w_t, const T* bias, T* out,
                 int64_t ldc);

}  // namespace metarl
