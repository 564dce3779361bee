//! Speed of the full time step against particle count, phase count and
//! threads (issue 6, "speed against error").
//!
//! Scenes: a dam break (a water column a wide and 2a high, a = 0.146 m, at
//! the left end of a tank 4a long), single-phase, and the same with air
//! filling the rest of the tank up to 0.4 m, as in `cases/dam_break_air.toml`.
//! For each scene the spacing is chosen so that the particle count (all
//! kinds: fluid, wall and dummy) is about 10^4, 3·10^4 and 10^5; single- and
//! two-phase are compared at equal particle count, not equal spacing. Each
//! solver first runs [`WARM_UP`] steps, so the flow, not the initial lattice,
//! is measured. One iteration is one `Solver::step`; the throughput is in
//! particle-steps per second. Everything runs on two threads (a local rayon
//! pool).
//!
//! Every case runs with two preconditioners of the pressure solves: the
//! default, IC(0) reordered for two threads (`ic0`), and smoothed-aggregation
//! multigrid (`multigrid`).
//!
//! After each case the wall time of the measured steps is printed by pass
//! (ms per step) with the mean CG iterations of both stages.
//!
//! The group `threads` ([`thread_rounds`]) compares one thread with two
//! (multigrid at all three sizes, IC(0) at 3·10^4): the same steps from the
//! same saved state, timed on one thread, on two, and as two one-thread
//! copies at once, in rotation, round after round, so that all three see
//! the machine in the same condition. Each round first measures how long
//! the two cores take to hand a value back and forth
//! ([`core_round_trip_ns`]): on a virtual machine that moves with the
//! host's placement of the cores, and the ratio with it, so the rounds are
//! reported by that state too.
//!
//! The scene `scene/breaking_wave` times the seed's own scene
//! (`cases/breaking_wave.toml`) the same way, on two threads.
//!
//! A last group, `order`, times the two-phase 3·10^4 case in four particle
//! orders (see [`particle_order`]), and the two-phase 10^4 case from a mixed
//! state at t = 0.3 s without and with renumbering ([`mixed_flow_order`]).
//!
//! Run: `cargo bench --bench step` (about fifteen minutes on two cores); one
//! preconditioner: `cargo bench --bench step -- multigrid`; one case:
//! `cargo bench --bench step -- multigrid/two_phase/3e4`; the thread rounds
//! alone: `cargo bench --bench step -- threads` (the default's alone:
//! `-- threads/multigrid`, about five minutes).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mps::scene::Scene;
use mps::solver::settings::Preconditioner;
use mps::solver::{Solver, StageTimes};
use std::path::Path;
use std::time::{Duration, Instant};

/// Steps run before measuring.
const WARM_UP: usize = 20;

/// The cases' labels and their particle counts (all kinds, about).
const SIZES: &[(&str, usize)] = &[("1e4", 10_000), ("3e4", 30_000), ("1e5", 100_000)];

/// Rounds of [`thread_rounds`]; each times one thread, two threads and two
/// one-thread copies at once.
const ROUNDS: usize = 7;
/// Steps run untimed after restoring the saved state (the first steps
/// after a restore allocate their buffers) and steps then timed.
const ROUND_SETTLE: usize = 2;
const ROUND_STEPS: usize = 8;
/// Batches of [`handover`] per measurement and loops per batch.
const HANDOVER_BATCHES: usize = 9;
const HANDOVER_LOOPS: usize = 500;

#[derive(Clone, Copy, PartialEq)]
enum Phases {
    Single,
    Two,
}

impl Phases {
    fn label(self) -> &'static str {
        match self {
            Phases::Single => "single_phase",
            Phases::Two => "two_phase",
        }
    }
}

fn scene_text(phases: Phases, spacing: f64) -> String {
    let air = match phases {
        Phases::Single => "",
        Phases::Two => {
            r#"
[[fluid]]
phase = "gas"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.584, 0.4]

[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.146, 0.292]
"#
        }
    };
    format!(
        r#"
name = "step bench"

[domain]
min = [-0.02, -0.02]
max = [0.604, 0.6]

[particles]
spacing = {spacing}

[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.146, 0.292]
{air}
[[wall]]
type = "tank"
min = [0.0, 0.0]
max = [0.584, 0.5]

[output]
end_time = 1.0
"#
    )
}

fn scene(phases: Phases, spacing: f64) -> Scene {
    Scene::parse(&scene_text(phases, spacing), Path::new("benches/step.rs")).expect("bench scene")
}

fn particle_count(phases: Phases, spacing: f64) -> usize {
    scene(phases, spacing)
        .build_particles()
        .expect("bench particles")
        .len()
}

/// A spacing giving about `target` particles: the count goes as `l0⁻²` in
/// the bulk, so a few secant-like corrections on that law converge.
fn spacing_for(phases: Phases, target: usize) -> f64 {
    let mut spacing = 0.004;
    for _ in 0..4 {
        let n = particle_count(phases, spacing);
        spacing *= (n as f64 / target as f64).sqrt();
    }
    // Round to 0.01 mm so the scene text stays readable.
    (spacing * 1e5).round() / 1e5
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn report(id: &str, solver: &Solver, gas_iterations: u64) {
    let t = solver.times;
    let steps = t.steps.max(1) as f64;
    let ms = |d: Duration| d.as_secs_f64() * 1e3 / steps;
    println!(
        "{id}: {} particles, {} steps: ms/step {:.1} = neighbours {:.1}, explicit {:.1}, density {:.1}, pressure stages {:.1} (assembly {:.1}, solve {:.1}, gas stage {:.1}), correction {:.1}; CG iterations liquid {:.1}, gas {:.1}",
        solver.particles.len(),
        t.steps,
        ms(t.total()),
        ms(t.neighbours),
        ms(t.explicit),
        ms(t.density),
        ms(t.pressure_stages),
        ms(t.assembly),
        ms(t.solve),
        ms(t.gas_stage),
        ms(t.correction),
        t.cg_iterations as f64 / steps,
        gas_iterations as f64 / steps,
    );
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let two = pool(2);
    for (name, preconditioner) in PRECONDITIONERS {
        for phases in [Phases::Single, Phases::Two] {
            for &(label, target) in SIZES {
                let case = format!("{name}/{}/{label}", phases.label());
                if !wanted(&case) {
                    continue;
                }
                let spacing = spacing_for(phases, target);
                let mut solver = Solver::from_scene(&scene(phases, spacing)).expect("bench solver");
                solver.settings.preconditioner = preconditioner;
                warm_up(&two, &mut solver);
                println!(
                    "{case}: l0 = {:.2} mm, {} particles",
                    spacing * 1e3,
                    solver.particles.len()
                );
                time_steps(&mut group, &case, &two, &mut solver);
            }
        }
    }
    breaking_wave(&mut group, &two);
    particle_order(&mut group, &two);
    group.finish();
}

/// The seed's scene itself, `cases/breaking_wave.toml` (about 24,000
/// particles of all kinds, water and air), from its first steps (no
/// settling) on two threads: what a step of the main job costs, by pass,
/// in its first steps (the paddle starting, before any breaking).
fn breaking_wave(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    two: &rayon::ThreadPool,
) {
    let case = "scene/breaking_wave";
    if !wanted(case) {
        return;
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/breaking_wave.toml");
    let scene = Scene::load(&path).expect("the breaking wave's scene");
    let mut solver = Solver::from_scene(&scene).expect("bench solver");
    warm_up(two, &mut solver);
    println!("{case}: {} particles", solver.particles.len());
    time_steps(group, case, two, &mut solver);
}

const PRECONDITIONERS: [(&str, Preconditioner); 2] = [
    ("ic0", Preconditioner::ParallelIncompleteCholesky),
    ("multigrid", Preconditioner::Multigrid),
];

/// Whether the command line asks for `case`. Criterion's own filter (the
/// first free argument) would skip a case only after its solver was built
/// and warmed up: the bench skips it before.
fn wanted(case: &str) -> bool {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    filter
        .as_deref()
        .is_none_or(|f| case.contains(f) || f.contains(case))
}

/// One thread against two, for both scenes: with multigrid (the default)
/// at 10^4, 3·10^4 and 10^5 particles, with IC(0) at 3·10^4. The solver
/// is warmed up and saved once; each round restores that state three
/// times and runs the same steps on one thread, on two, and as two copies
/// on one thread each at once, rotating which goes first. Printed per
/// case: the medians of the ms per step on one and two threads, the
/// median of the rounds' ratios and their range, and the CPU time the
/// hypervisor took (steal, from `/proc/stat`, all cores) while the
/// two-thread steps ran, the two copies' throughput against one thread's
/// (how much they slow each other through shared cache, memory and host
/// bounds what two threads on one copy can gain, whatever the code), the
/// core-to-core round trip and the ratio in the rounds with the cores near
/// and far apart ([`core_round_trip_ns`]), and the ratio and the ms per
/// step by pass for each state (in a two-phase step the liquid stage's
/// assembly and solve run beside the gas stage, so on two threads their
/// times are those of a stage sharing the cores with the other).
fn thread_rounds(_: &mut Criterion) {
    let (one, one_more, two) = (pool(1), pool(1), pool(2));
    for (name, preconditioner) in PRECONDITIONERS {
        // The default preconditioner at every size; IC(0) at 3·10^4 only,
        // which keeps the whole group under ten minutes.
        let sizes = if preconditioner == Preconditioner::Multigrid {
            SIZES
        } else {
            &SIZES[1..2]
        };
        for (phases, &(label, target)) in [Phases::Single, Phases::Two]
            .into_iter()
            .flat_map(|phases| sizes.iter().map(move |size| (phases, size)))
        {
            let case = format!("threads/{name}/{}/{label}", phases.label());
            if !wanted(&case) {
                continue;
            }
            let spacing = spacing_for(phases, target);
            let scene = scene(phases, spacing);
            let mut solver = Solver::from_scene(&scene).expect("bench solver");
            solver.settings.preconditioner = preconditioner;
            warm_up(&two, &mut solver);
            let saved = SavedState::of(&solver, &scene);
            let restore = || saved.restore();
            let (mut one_ms, mut two_ms, mut pair_ms) = (vec![], vec![], vec![]);
            let (mut ratios, mut ceilings, mut steal) = (vec![], vec![], vec![]);
            let mut round_trips = vec![];
            // By state of the cores (near, far apart), then one and two threads.
            let mut passes = [[StageTimes::default(); 2]; 2];
            for round in 0..ROUNDS {
                let trip = core_round_trip_ns();
                round_trips.push(trip);
                let state = usize::from(trip > FAR_APART_NS);
                // Rotate which measurement goes first.
                let (mut one_step, mut two_step, mut pair_step) = (0.0, 0.0, 0.0);
                for k in 0..3 {
                    match (round + k) % 3 {
                        0 => {
                            let (ms, times) = settle_then_time(&one, restore());
                            one_step = ms;
                            passes[state][0] += times;
                        }
                        1 => {
                            let ticks = cpu_ticks();
                            let (ms, times) = settle_then_time(&two, restore());
                            if let (Some(a), Some(b)) = (ticks, cpu_ticks()) {
                                steal.push(100.0 * (b.0 - a.0) as f64 / (b.1 - a.1).max(1) as f64);
                            }
                            two_step = ms;
                            passes[state][1] += times;
                        }
                        _ => {
                            let (first, second) = (restore(), restore());
                            let (a, b) = std::thread::scope(|scope| {
                                let other = scope.spawn(|| settle_then_time(&one_more, second).0);
                                let mine = settle_then_time(&one, first).0;
                                (mine, other.join().expect("second copy"))
                            });
                            pair_step = 0.5 * (a + b);
                        }
                    }
                }
                one_ms.push(one_step);
                two_ms.push(two_step);
                pair_ms.push(pair_step);
                ratios.push(one_step / two_step);
                ceilings.push(2.0 * one_step / pair_step);
            }
            let steal = if steal.is_empty() {
                "steal not measured".to_string()
            } else {
                format!("steal {:.1} % (median)", median(&mut steal))
            };
            let (low, high) = range(&ratios);
            let by_state = [("near", false), ("far apart", true)]
                .map(|(state, far)| {
                    let mut these: Vec<f64> = ratios
                        .iter()
                        .zip(&round_trips)
                        .filter(|&(_, &t)| (t > FAR_APART_NS) == far)
                        .map(|(&r, _)| r)
                        .collect();
                    match these.len() {
                        0 => format!("no rounds with the cores {state}"),
                        k => format!(
                            "{k} with the cores {state}: ratio {:.2}x",
                            median(&mut these)
                        ),
                    }
                })
                .join(", ");
            let (trip_low, trip_high) = range(&round_trips);
            println!(
                "{case}: core-to-core round trip {:.0} ns (median of rounds, range {trip_low:.0}-{trip_high:.0}); rounds {by_state}",
                median(&mut round_trips)
            );
            println!(
                "{case}: {} particles, {ROUNDS} rounds of {ROUND_STEPS} steps: 1 thread {:.1} ms, 2 threads {:.1} ms per step (medians); ratio {:.2}x (median of rounds, range {low:.2}-{high:.2}); two 1-thread copies at once {:.1} ms per step each, so the machine's two-core throughput is {:.2}x one (median); {steal}",
                solver.particles.len(),
                median(&mut one_ms),
                median(&mut two_ms),
                median(&mut ratios),
                median(&mut pair_ms),
                median(&mut ceilings),
            );
            let ratio = |a: Duration, b: Duration| a.as_secs_f64() / b.as_secs_f64().max(1e-12);
            for ([one, two], state) in passes.iter().zip(["near", "far apart"]) {
                if two.solve.is_zero() {
                    continue;
                }
                println!(
                    "{case}: 1 -> 2 threads by pass, rounds with the cores {state}: neighbours {:.2}x, explicit {:.2}x, density {:.2}x, pressure stages {:.2}x (assembly {:.2}x, solve {:.2}x, gas stage {:.2}x), correction {:.2}x",
                    ratio(one.neighbours, two.neighbours),
                    ratio(one.explicit, two.explicit),
                    ratio(one.density, two.density),
                    ratio(one.pressure_stages, two.pressure_stages),
                    ratio(one.assembly, two.assembly),
                    ratio(one.solve, two.solve),
                    ratio(one.gas_stage, two.gas_stage),
                    ratio(one.correction, two.correction),
                );
                let ms =
                    |t: &StageTimes, d: Duration| d.as_secs_f64() * 1e3 / t.steps.max(1) as f64;
                let by_pass = |pass: fn(&StageTimes) -> Duration| {
                    format!("{:.2}/{:.2}", ms(one, pass(one)), ms(two, pass(two)))
                };
                println!(
                    "{case}: ms per step by pass, 1/2 threads, cores {state}: neighbours {}, explicit {}, density {}, assembly {}, solve {}, gas stage {}, correction {}; CG iterations per step {:.1}",
                    by_pass(|t| t.neighbours),
                    by_pass(|t| t.explicit),
                    by_pass(|t| t.density),
                    by_pass(|t| t.assembly),
                    by_pass(|t| t.solve),
                    by_pass(|t| t.gas_stage),
                    by_pass(|t| t.correction),
                    one.cg_iterations as f64 / one.steps.max(1) as f64,
                );
            }
        }
    }
}

/// Runs [`WARM_UP`] steps of `solver` on `pool`.
fn warm_up(pool: &rayon::ThreadPool, solver: &mut Solver) {
    pool.install(|| {
        for _ in 0..WARM_UP {
            solver.step().expect("warm-up step");
        }
    });
}

/// A solver's state as checkpoint bytes, to start several runs from.
struct SavedState {
    bytes: Vec<u8>,
    /// Where the bytes were written (a temporary folder, gone since);
    /// names them in errors.
    path: std::path::PathBuf,
}

impl SavedState {
    fn of(solver: &Solver, scene: &Scene) -> SavedState {
        let dir = tempfile::tempdir().expect("bench temp folder");
        let path = dir.path().join("bench.checkpoint");
        mps::checkpoint::save(&path, solver, scene, None).expect("save the bench state");
        let bytes = std::fs::read(&path).expect("read the bench state");
        SavedState { bytes, path }
    }

    fn restore(&self) -> Solver {
        mps::checkpoint::decode(&self.bytes, &self.path)
            .expect("restore the bench state")
            .solver
    }
}

/// Runs [`ROUND_SETTLE`] steps of `solver` on `pool`, then times
/// [`ROUND_STEPS`]: ms per step and the solver's times of those steps.
fn settle_then_time(pool: &rayon::ThreadPool, mut solver: Solver) -> (f64, StageTimes) {
    pool.install(|| {
        for _ in 0..ROUND_SETTLE {
            solver.step().expect("settling step");
        }
    });
    solver.times = StageTimes::default();
    let start = Instant::now();
    pool.install(|| {
        for _ in 0..ROUND_STEPS {
            solver.step().expect("timed step");
        }
    });
    let ms = start.elapsed().as_secs_f64() * 1e3 / ROUND_STEPS as f64;
    (ms, solver.times)
}

/// `(smallest, largest)` of `values`.
fn range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        })
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The time \[ns\] for a value written by one thread to be seen and
/// answered by another: the median over [`TRIP_BATCHES`] batches of
/// [`TRIPS_PER_BATCH`] exchanges (a median, so that a batch the scheduler
/// interrupts does not count). It is the cost of the hand-overs a parallel
/// loop makes, and it is measured because the host of a virtual machine
/// may place its two cores near each other or far apart, and move them
/// while a benchmark runs.
fn core_round_trip_ns() -> f64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    let turn = AtomicU64::new(0);
    let trips = (TRIP_BATCHES * TRIPS_PER_BATCH) as u64;
    std::thread::scope(|scope| {
        scope.spawn(|| {
            for k in 0..trips {
                while turn.load(Ordering::Acquire) != 2 * k + 1 {
                    std::hint::spin_loop();
                }
                turn.store(2 * k + 2, Ordering::Release);
            }
        });
        let mut batches = Vec::with_capacity(TRIP_BATCHES);
        for batch in 0..TRIP_BATCHES as u64 {
            let start = Instant::now();
            for k in batch * TRIPS_PER_BATCH as u64..(batch + 1) * TRIPS_PER_BATCH as u64 {
                turn.store(2 * k + 1, Ordering::Release);
                while turn.load(Ordering::Acquire) != 2 * k + 2 {
                    std::hint::spin_loop();
                }
            }
            batches.push(start.elapsed().as_secs_f64() * 1e9 / TRIPS_PER_BATCH as f64);
        }
        median(&mut batches)
    })
}

/// Batches of [`core_round_trip_ns`], and exchanges per batch (all of
/// them take a few milliseconds).
const TRIP_BATCHES: usize = 41;
const TRIPS_PER_BATCH: usize = 500;

/// Round trips above this \[ns\] mark a round as run with the cores far
/// apart (this machine's two states by this probe: about 60–130 ns and
/// 370–470 ns).
const FAR_APART_NS: f64 = 300.0;

/// Steal and total CPU ticks of all cores so far (the `cpu` line of
/// `/proc/stat`); `None` where there is no such file.
fn cpu_ticks() -> Option<(u64, u64)> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let fields: Vec<u64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .take(8)
        .map(|f| f.parse().ok())
        .collect::<Option<_>>()?;
    // user nice system idle iowait irq softirq steal
    (fields.len() == 8).then(|| (fields[7], fields.iter().sum()))
}

/// Times `solver.step()` on `pool` as the benchmark `id` (throughput in
/// particle-steps), then prints the split of the timed steps by pass.
fn time_steps(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    id: &str,
    pool: &rayon::ThreadPool,
    solver: &mut Solver,
) {
    group.throughput(Throughput::Elements(solver.particles.len() as u64));
    solver.times = StageTimes::default();
    let mut gas_iterations = 0;
    group.bench_function(id, |b| {
        b.iter(|| {
            let report = pool.install(|| solver.step()).expect("bench step");
            gas_iterations += report.gas_cg_iterations.unwrap_or(0) as u64;
        })
    });
    report(id, solver, gas_iterations);
}

/// The two-phase 3·10^4 case with multigrid on two threads, in four
/// particle orders: the scene's own (fluid row by row, walls last) and the
/// same renumbered in cell order (`reorder_interval = 50`), and the
/// particles shuffled before the first step, left so or renumbered. The
/// shuffle stands for a flow that has mixed its particles thoroughly; the
/// scene's order stands for none at all, and on an unmoved lattice it
/// flatters the passes (every particle sees its neighbours in the same
/// pattern), so the true cost of a mixed flow lies between.
fn particle_order(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    pool: &rayon::ThreadPool,
) {
    let spacing = spacing_for(Phases::Two, 30_000);
    let variants = [
        ("scene", false, 0),
        ("scene_renumbered", false, 50),
        ("shuffled", true, 0),
        ("shuffled_renumbered", true, 50),
    ];
    for (label, shuffled, interval) in variants {
        let id = format!("order/two_phase/3e4/{label}");
        if !wanted(&id) {
            continue;
        }
        let mut solver = Solver::from_scene(&scene(Phases::Two, spacing)).expect("bench solver");
        solver.settings.preconditioner = Preconditioner::Multigrid;
        solver.settings.reorder_interval = interval;
        if shuffled {
            shuffle(&mut solver.particles);
        }
        warm_up(pool, &mut solver);
        time_steps(group, &id, pool, &mut solver);
    }
    mixed_flow_order(group, pool);
}

/// The two-phase 10^4 case with multigrid on two threads, run to
/// t = 0.3 s in the scene's order (the water column has collapsed and
/// entrained air) and then timed from that same state without and with
/// renumbering (the first timed step renumbers).
fn mixed_flow_order(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    pool: &rayon::ThreadPool,
) {
    let labels = [("mixed", 0), ("mixed_renumbered", 1)];
    if !labels
        .iter()
        .any(|(l, _)| wanted(&format!("order/two_phase/1e4/{l}")))
    {
        return;
    }
    let scene = scene(Phases::Two, spacing_for(Phases::Two, 10_000));
    let mut solver = Solver::from_scene(&scene).expect("bench solver");
    solver.settings.preconditioner = Preconditioner::Multigrid;
    solver.settings.reorder_interval = 0;
    pool.install(|| {
        while solver.time < 0.3 {
            solver.step().expect("step to the mixed state");
        }
    });
    let saved = SavedState::of(&solver, &scene);
    for (label, interval) in labels {
        let id = format!("order/two_phase/1e4/{label}");
        if !wanted(&id) {
            continue;
        }
        let mut solver = saved.restore();
        // Renumber once, at the first step (interval 1), then keep that
        // order for the timed steps.
        solver.settings.reorder_interval = interval;
        if interval > 0 {
            pool.install(|| solver.step()).expect("renumbering step");
            solver.settings.reorder_interval = 0;
        }
        time_steps(group, &id, pool, &mut solver);
    }
}

/// Puts the particles of a solver at rest in a fixed pseudo-random order
/// (Fisher–Yates with a xorshift generator). Only the particle fields need
/// to move: before the first step every other per-particle state is uniform.
fn shuffle(particles: &mut mps::particles::Particles) {
    let n = particles.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for i in (1..n).rev() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        order.swap(i, (x % (i as u64 + 1)) as usize);
    }
    let p = particles;
    p.position = order.iter().map(|&k| p.position[k]).collect();
    p.velocity = order.iter().map(|&k| p.velocity[k]).collect();
    p.pressure = order.iter().map(|&k| p.pressure[k]).collect();
    p.kind = order.iter().map(|&k| p.kind[k]).collect();
    p.id = order.iter().map(|&k| p.id[k]).collect();
}

/// What one parallel loop costs on two threads, by the state of the cores:
/// `x += c y` over 10^4 values (about the work of one of the CG's vector
/// updates at 10^4 unknowns) timed one thread, two threads as the solver
/// splits it (rayon, a grain of 256), two threads in two halves, and on
/// two threads after 50 µs of work on the calling thread alone (the idle
/// worker has gone to sleep by then and must be woken). Medians of
/// [`HANDOVER_BATCHES`] batches of [`HANDOVER_LOOPS`] loops per round.
fn handover(_: &mut Criterion) {
    use rayon::prelude::*;
    if !wanted("handover") {
        return;
    }
    let (one, two) = (pool(1), pool(2));
    let n = 10_000;
    let y: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut x = vec![0.0; n];
    let time_loop = |pool: &rayon::ThreadPool, x: &mut [f64], grain: usize, gap: Duration| {
        let mut batches = Vec::with_capacity(HANDOVER_BATCHES);
        for _ in 0..HANDOVER_BATCHES {
            let mut spent = Duration::ZERO;
            pool.install(|| {
                for _ in 0..HANDOVER_LOOPS {
                    let idle = Instant::now();
                    while idle.elapsed() < gap {
                        std::hint::spin_loop();
                    }
                    let start = Instant::now();
                    x.par_iter_mut()
                        .zip(&y)
                        .with_min_len(grain)
                        .for_each(|(x, y)| *x += 1e-3 * y);
                    spent += start.elapsed();
                }
            });
            batches.push(spent.as_secs_f64() * 1e6 / HANDOVER_LOOPS as f64);
        }
        median(&mut batches)
    };
    let mut by_state: [Vec<[f64; 4]>; 2] = [vec![], vec![]];
    for _ in 0..ROUNDS {
        let trip = core_round_trip_ns();
        let gap = Duration::from_micros(50);
        let costs = [
            time_loop(&one, &mut x, 256, Duration::ZERO),
            time_loop(&two, &mut x, 256, Duration::ZERO),
            time_loop(&two, &mut x, n / 2, Duration::ZERO),
            time_loop(&two, &mut x, 256, gap),
        ];
        by_state[usize::from(trip > FAR_APART_NS)].push(costs);
    }
    for (rounds, state) in by_state.iter().zip(["near", "far apart"]) {
        if rounds.is_empty() {
            continue;
        }
        let column = |k: usize| median(&mut rounds.iter().map(|c| c[k]).collect::<Vec<_>>());
        println!(
            "handover: cores {state} ({} rounds): x += c y over 10^4 values, µs per loop: one thread {:.2}; two threads {:.2} as the solver splits it, {:.2} in halves, {:.2} after 50 µs on one thread",
            rounds.len(),
            column(0),
            column(1),
            column(2),
            column(3),
        );
    }
    std::hint::black_box(&x);
}

criterion_group!(benches, step, thread_rounds, handover);
criterion_main!(benches);
