//! Shared helpers of the integration tests.
//!
//! `counting`: a global allocator that counts allocations made by the
//! current thread while enabled, for the no-allocation-per-step tests.
//! `resume`: a small scene and output comparisons for the checkpoint tests.
//! `paddle_flume`: a small flume with a moving paddle.

#![allow(dead_code)]

pub mod resume;

/// Scene text of a flume 0.3 m long with 0.06 m of water at spacing `l0`
/// \[m\], a paddle at x = 0 driven by `motion` (the body of a
/// `[wall.motion]` table) sliding over the bed, and `dt_max` \[s\] if given.
pub fn paddle_flume(l0: f64, dt_max: Option<f64>, motion: &str) -> String {
    let solver = dt_max.map_or(String::new(), |dt| format!("[solver]\ndt_max = {dt}\n"));
    format!(
        r#"name = "paddle"

[domain]
min = [-0.08, -0.05]
max = [0.35, 0.15]

[particles]
spacing = {l0}

{solver}
[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.3, 0.06]

[[wall]]
type = "polyline"
points = [[0.0, 0.12], [0.0, 0.0]]

[wall.motion]
{motion}

[[wall]]
type = "polyline"
points = [[-0.06, 0.0], [0.3, 0.0], [0.3, 0.12]]
"#
    )
}

pub mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    pub struct Counting;

    thread_local! {
        static ENABLED: Cell<bool> = const { Cell::new(false) };
        static COUNT: Cell<usize> = const { Cell::new(0) };
    }

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            if ENABLED.with(Cell::get) {
                COUNT.with(|c| c.set(c.get() + 1));
            }
            unsafe { System.alloc(layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    /// Allocations made by `f` on this thread.
    pub fn allocations(f: impl FnOnce()) -> usize {
        COUNT.with(|c| c.set(0));
        ENABLED.with(|e| e.set(true));
        f();
        ENABLED.with(|e| e.set(false));
        COUNT.with(Cell::get)
    }
}

/// Runs `f` in a fresh rayon pool of `threads` worker threads.
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// A one-thread pool that runs on the calling thread, so that an allocation
/// counter on this thread sees all the work.
pub fn current_thread_pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build()
        .expect("thread pool")
}
