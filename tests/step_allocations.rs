//! A time step allocates nothing once the solver's buffers have grown to
//! their working size (design goal: no allocation per step in the steady
//! state), single-phase and two-phase.

mod common;
use common::counting;

#[global_allocator]
static ALLOCATOR: counting::Counting = counting::Counting;

use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

/// Allocations in 10 steps of `case` after `warm_up` steps, on one thread
/// (the current one, so that all the work is counted); `check` sees the
/// solver after the warm-up. The particles are renumbered in cell order at
/// the first step and again in the middle of the 10 (`reorder_interval`), so
/// a renumbering is counted too.
fn allocations_after(case: &str, warm_up: usize, check: impl FnOnce(&Solver) + Send) -> usize {
    let scene = Scene::load(Path::new(case)).unwrap();
    let pool = common::current_thread_pool();
    pool.install(|| {
        let mut solver = Solver::from_scene(&scene).unwrap();
        solver.settings.reorder_interval = warm_up as u64 + 5;
        for _ in 0..warm_up {
            solver.step().unwrap();
        }
        check(&solver);
        counting::allocations(|| {
            for _ in 0..10 {
                solver.step().unwrap();
            }
        })
    })
}

#[test]
fn steady_state_steps_do_not_allocate() {
    let count = allocations_after("cases/still_water.toml", 20, |_| {});
    assert_eq!(count, 0, "{count} allocations in 10 steady-state steps");
}

#[test]
fn steady_state_two_phase_steps_do_not_allocate() {
    // A sealed bubble under water: both pressure stages, reacting gas and
    // the sealed-body search every step. The liquid stage's unknowns (with
    // the reacting gas among them) grow for the first few dozen steps, and
    // the buffers with them, so the warm-up is longer than single-phase.
    let count = allocations_after("cases/bubble_at_rest.toml", 60, |solver| {
        let gas = solver.gas.as_ref().expect("the scene has gas");
        assert!(gas.reacting_count() > 0, "the bubble has reacting gas");
    });
    assert_eq!(count, 0, "{count} allocations in 10 steady-state steps");
}
