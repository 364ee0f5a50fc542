#pragma once
#include <atomic>
#include <string>

namespace metarl {
// Which BLAS provides libblas.so.3 in this process, for the start-up log line.
std::string loaded_blas();
// Keeps freed large blocks in the heap instead of returning them to the kernel. glibc maps
// every block above 128 KiB (a 256 x 256 weight gradient, an episode of 256-unit states) with
// mmap and unmaps it on free, so each update faulted its tensors in again: a quarter of a
// 256-unit training run went to page faults before this.
void keep_freed_memory();

// SIGTERM (Slurm's preemption and time limit) and SIGINT (Ctrl-C) set a flag that long work
// polls, so it can checkpoint and stop cleanly; a second signal ends the process at once.
void install_stop_handlers();
const std::atomic<bool>& stop_requested();
int received_stop_signal();  // the first signal received, 0 if none
}  // namespace metarl
