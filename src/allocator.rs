//! The process allocator: mimalloc, with freed memory kept instead of returned to the OS.
//!
//! Burn allocates a fresh output buffer for every op. With glibc's malloc, the ~1 MB buffers of a
//! MiniGrid PPO minibatch went back to the kernel and were page-faulted in again every step (about
//! 13 % of an update in kernel time under `perf`); mimalloc keeps them in user space. With its
//! default 10 ms purge delay it still returned the ~70 MB activations of a 64×64 IMPALA step, and
//! the kernel zero-filled them again each step (20 % of the step in `clear_page`); purging off made
//! that step 21 % faster (`benches/train_step.rs`). A training process reaches its peak footprint
//! in the first update, so holding on to it costs nothing extra.
//!
//! Shared by the binary and the benchmarks (`#[path]`), so that they measure the same thing.

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay`: entry 15 of `mi_option_e` in both mimalloc 2 and 3 (libmimalloc-sys
/// exports no constant for it).
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Turns off mimalloc's purging of freed memory. Call first thing in `main`.
pub fn keep_freed_memory() {
    // SAFETY: `mi_option_set` stores an integer option; mimalloc reads it at each purge decision.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) }
}
