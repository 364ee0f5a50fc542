// The acting step's largest product, x W^T for 16 env rows and a recurrent weight [G H, H],
// three ways: Eigen as built (this target's flags), and the BLAS the build links (OpenBLAS,
// which picks the CPU's kernels at run time). bench/CMakeLists.txt builds it twice: with the
// baseline flags (Eigen on SSE2 on x86-64) and, where the compiler takes them, with
// -mavx2 -mfma (bench_acting_products_avx2): Eigen built for the CPU's vector units.
//   ./build/bench/bench_acting_products [rows]
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "agents/blas/gemm.h"

namespace {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <typename F>
double seconds_per_call(F&& f) {
  for (int i = 0; i < 200; ++i) f();  // warm up
  int calls = 0;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0;
  while (elapsed < 0.5) {
    for (int i = 0; i < 200; ++i) f();
    calls += 200;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return elapsed / calls;
}

}  // namespace

int main(int argc, char** argv) {
  const int rows = argc > 1 ? std::atoi(argv[1]) : 16;
#if defined(__AVX2__) && defined(__FMA__)
  const char* build = "Eigen with AVX2+FMA";
#else
  const char* build = "Eigen with the baseline flags";
#endif
  std::printf("%s | %d rows | one thread\n%-10s %-6s %14s %14s %14s %8s\n", build, rows, "weight", "", "Eigen us",
              "BLAS us", "BLAS W^T us", "BLAS x");
  for (int gates : {1, 3})
    for (int hidden : {64, 256}) {
      const Matrix x = Matrix::Random(rows, hidden), w = Matrix::Random(gates * hidden, hidden);
      Matrix out(rows, gates * hidden);
      const double eigen = seconds_per_call([&] { out.noalias() = x * w.transpose(); });
      const double blas = seconds_per_call([&] {
        metarl::gemm_rows<float>(rows, gates * hidden, hidden, x.data(), hidden, w.data(), hidden, true, 0.0F,
                                 out.data(), gates * hidden);
      });
      // The same product from a weight transposed beforehand ([in, out]): BLAS's other layout.
      const Matrix wt = w.transpose();
      const double blas_t = seconds_per_call([&] {
        metarl::gemm_rows<float>(rows, gates * hidden, hidden, x.data(), hidden, wt.data(), gates * hidden, false, 0.0F,
                                 out.data(), gates * hidden);
      });
      std::printf("%4dx%-5d %-6s %14.2f %14.2f %14.2f %7.2fx\n", gates * hidden, hidden, gates == 1 ? "rnn" : "gru",
                  eigen * 1e6, blas * 1e6, blas_t * 1e6, eigen / blas);
    }
  return 0;
}
