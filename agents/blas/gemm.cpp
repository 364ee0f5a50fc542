#include "agents/blas/gemm.h"

#include <algorithm>

extern "C" {
void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k, const float* alpha,
            const float* a, const int* lda, const float* b, const int* ldb, const float* beta, float* c,
            const int* ldc);
void dgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k, const double* alpha,
            const double* a, const int* lda, const double* b, const int* ldb, const double* beta, double* c,
            const int* ldc);
}

namespace metarl {
namespace {

void blas_gemm(const char* ta, const char* tb, const int* m, const int* n, const int* k, const float* alpha,
               const float* a, const int* lda, const float* b, const int* ldb, const float* beta, float* c,
               const int* ldc) {
  sgemm_(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
void blas_gemm(const char* ta, const char* tb, const int* m, const int* n, const int* k, const double* alpha,
               const double* a, const int* lda, const double* b, const int* ldb, const double* beta, double* c,
               const int* ldc) {
  dgemm_(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

}  // namespace

template <typename T>
void gemm_rows(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, int64_t ldb, bool b_transposed,
               T beta, T* c, int64_t ldc) {
  if (m == 0 || n == 0) return;
  // Column-major BLAS sees each row-major matrix transposed: C^T = op(B)^T A^T.
  const int M = static_cast<int>(n), N = static_cast<int>(m), K = static_cast<int>(k);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const T one = 1;
  blas_gemm(b_transposed ? "T" : "N", "N", &M, &N, &K, &one, b, &lb, a, &la, &beta, c, &lc);
}

template <typename T>
void affine_rows(int64_t m, int64_t n, int64_t k, const T* in, int64_t lda, const T* w_t, const T* bias, T* out,
                 int64_t ldc) {
  for (int64_t r = 0; r < m; ++r) std::copy(bias, bias + n, out + r * ldc);
  gemm_rows<T>(m, n, k, in, lda, w_t, n, false, T(1), out, ldc);
}

template <typename T>
void gemm_at_b(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, int64_t ldb, T beta, T* c,
               int64_t ldc) {
  if (m == 0 || n == 0) return;
  if (k == 0) {  // an empty sum (no rows): C = beta C, not left to the BLAS
    for (int64_t r = 0; r < m; ++r)
      for (int64_t j = 0; j < n; ++j) c[r * ldc + j] = beta == T(0) ? T(0) : beta * c[r * ldc + j];
    return;
  }
  // Column-major: C^T [n, m] = B^T [n, k] (B row-major as is) times A [k, m] (A^T column-major, transposed).
  const int M = static_cast<int>(n), N = static_cast<int>(m), K = static_cast<int>(k);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const T one = 1;
  blas_gemm("N", "T", &M, &N, &K, &one, b, &lb, a, &la, &beta, c, &lc);
}

template <typename T>
void column_sums(const T* a, int64_t rows, int64_t cols, int64_t lda, T* sums) {
  std::fill(sums, sums + cols, T(0));
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) sums[c] += a[r * lda + c];
}

template <typename T>
void linear_rows(int64_t m, int64_t n, int64_t k, const T* in, int64_t lda, const T* w, const T* bias, T* out,
                 int64_t ldc) {
  for (int64_t r = 0; r < m; ++r) std::copy(bias, bias + n, out + r * ldc);
  gemm_rows<T>(m, n, k, in, lda, w, k, true, T(1), out, ldc);
}

template void gemm_rows<float>(int64_t, int64_t, int64_t, const float*, int64_t, const float*, int64_t, bool, float,
                               float*, int64_t);
template void gemm_rows<double>(int64_t, int64_t, int64_t, const double*, int64_t, const double*, int64_t, bool, double,
                                double*, int64_t);
template void affine_rows<float>(int64_t, int64_t, int64_t, const float*, int64_t, const float*, const float*, float*,
                                 int64_t);
template void affine_rows<double>(int64_t, int64_t, int64_t, const double*, int64_t, const double*, const double*,
                                  double*, int64_t);

template void gemm_at_b<float>(int64_t, int64_t, int64_t, const float*, int64_t, const float*, int64_t, float, float*,
                               int64_t);
template void gemm_at_b<double>(int64_t, int64_t, int64_t, const double*, int64_t, const double*, int64_t, double,
                                double*, int64_t);
template void column_sums<float>(const float*, int64_t, int64_t, int64_t, float*);
template void column_sums<double>(const double*, int64_t, int64_t, int64_t, double*);
template void linear_rows<float>(int64_t, int64_t, int64_t, const float*, int64_t, const float*, const float*, float*,
                                 int64_t);
template void linear_rows<double>(int64_t, int64_t, int64_t, const double*, int64_t, const double*, const double*,
                                  double*, int64_t);

}  // namespace metarl
