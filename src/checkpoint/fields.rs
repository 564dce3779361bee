//! The checkpoint payload, field by field.
//!
//! Every settings struct is taken apart with an exhaustive pattern and built
//! again with an exhaustive literal: adding a field to one of them stops this
//! file from compiling until the field is stored (and [`super::FORMAT_VERSION`]
//! bumped), instead of silently resuming with its default.

use super::RunProgress;
use super::bytes::{Reader, Result, Writer};
use crate::output::vtk::VtkFormat;
use crate::particles::{Kind, Particles, Vec2};
use crate::scene::{Aabb, FluidProperties, Scene};
use crate::solver::settings::{
    Coupling, GasLaw, GasSettings, GradientForm, Physics, Preconditioner, ReactingMotion,
    SolverSettings, SourceTerm, SurfaceTensionModel, TwoPhaseSettings,
};
use crate::solver::{Solver, StageTimes, StepReport};
use std::path::PathBuf;
use std::time::Duration;

pub struct Decoded {
    pub scene_source: PathBuf,
    pub scene_text: String,
    pub solver: Solver,
    pub progress: Option<RunProgress>,
}

pub fn encode(solver: &Solver, scene: &Scene, progress: Option<&RunProgress>) -> Vec<u8> {
    let mut w = Writer::default();
    // Absolute, so that a run resumed from another folder still finds the
    // files the scene names beside itself (a wall's motion file).
    let source = std::path::absolute(&scene.source).unwrap_or_else(|_| scene.source.clone());
    w.str(&source.to_string_lossy());
    w.str(&scene.text);
    w.f64(solver.time);
    w.u64(solver.step);
    w.f64(solver.spacing);
    for v in [solver.domain.min, solver.domain.max, solver.gravity] {
        vec2(&mut w, &v);
    }
    w.f64(solver.liquid.density);
    w.f64(solver.liquid.viscosity);
    let Physics {
        viscosity,
        collision,
        surface_tension,
        surface_tension_radius,
        surface_tension_model,
    } = solver.physics;
    w.bool(viscosity);
    w.bool(collision);
    w.f64(surface_tension);
    w.f64(surface_tension_radius);
    w.u8(match surface_tension_model {
        SurfaceTensionModel::Count => 0,
        SurfaceTensionModel::Normals => 1,
    });
    settings(&mut w, &solver.settings);
    let TwoPhaseSettings {
        coupling,
        beta_at,
        n0_a2,
        reacting_hold,
        reacting_motion,
        sealed_gas_pressure,
    } = solver.two_phase;
    w.u8(match coupling {
        Coupling::Improved => 0,
        Coupling::Koshizuka1999 => 1,
    });
    w.f64(beta_at);
    w.f64(n0_a2);
    w.f64(reacting_hold);
    w.u8(match reacting_motion {
        ReactingMotion::GasStage => 0,
        ReactingMotion::LiquidStage => 1,
    });
    w.bool(sealed_gas_pressure);
    report(&mut w, solver.last_report);
    times(&mut w, &solver.times);
    particles(&mut w, &solver.particles);
    w.seq(&solver.number_density, |w, &v| w.f64(v));
    // The gas stage warm-starts from, and linearises eq. 12 about, the
    // previous gas pressure: it is state, like the liquid pressure.
    w.bool(solver.gas.is_some());
    if let Some(gas) = &solver.gas {
        gas_settings(&mut w, &gas.settings);
        w.seq(&gas.pressure, |w, &v| w.f64(v));
        w.seq(&gas.reacting, |w, &v| w.bool(v));
        // The next liquid stage reads the sealed-body pressures (NaN: none).
        w.seq(&gas.sealed_pressure, |w, &v| w.f64(v));
    }
    w.bool(progress.is_some());
    if let Some(p) = progress {
        run_progress(&mut w, p);
    }
    w.bytes
}

fn vec2(w: &mut Writer, v: &Vec2) {
    w.f64(v.x);
    w.f64(v.y);
}

fn settings(w: &mut Writer, s: &SolverSettings) {
    let SolverSettings {
        re_density,
        re_laplacian,
        surface_beta,
        surface_count_beta,
        cg_tolerance,
        cg_max_iterations,
        preconditioner,
        courant,
        dt_max,
        dt_min,
        source,
        source_relaxation,
        compressibility,
        collision_distance,
        restitution,
        clamp_negative_pressure,
        gradient,
        gradient_min_distance,
        density_min_distance,
        velocity_smoothing,
        gas_velocity_smoothing,
        domain_margin,
        reorder_interval,
    } = *s;
    for v in [re_density, re_laplacian, surface_beta, surface_count_beta] {
        w.f64(v);
    }
    w.f64(cg_tolerance);
    w.u64(cg_max_iterations as u64);
    w.u8(match preconditioner {
        Preconditioner::Jacobi => 0,
        Preconditioner::IncompleteCholesky => 1,
        Preconditioner::ParallelIncompleteCholesky => 2,
        Preconditioner::Multigrid => 3,
    });
    for v in [courant, dt_max, dt_min] {
        w.f64(v);
    }
    w.u8(match source {
        SourceTerm::Density => 0,
        SourceTerm::Mixed => 1,
    });
    for v in [
        source_relaxation,
        compressibility,
        collision_distance,
        restitution,
        gradient_min_distance,
        density_min_distance,
    ] {
        w.f64(v);
    }
    w.bool(clamp_negative_pressure);
    w.u8(match gradient {
        GradientForm::MinNeighbour => 0,
        GradientForm::Own => 1,
    });
    w.f64(velocity_smoothing);
    w.f64(gas_velocity_smoothing);
    w.f64(domain_margin);
    w.u64(reorder_interval);
}

fn gas_settings(w: &mut Writer, g: &GasSettings) {
    let GasSettings {
        density,
        viscosity,
        law,
        gamma,
        atmospheric_pressure,
        surface_beta,
        voids_are_free_surface,
    } = *g;
    w.f64(density);
    w.f64(viscosity);
    w.u8(match law {
        GasLaw::Isothermal => 0,
        GasLaw::Adiabatic => 1,
        GasLaw::Incompressible => 2,
    });
    w.f64(gamma);
    w.f64(atmospheric_pressure);
    w.f64(surface_beta);
    w.bool(voids_are_free_surface);
}

fn read_gas_settings(r: &mut Reader) -> Result<GasSettings> {
    let g = GasSettings {
        density: r.f64("gas.density")?,
        viscosity: r.f64("gas.viscosity")?,
        law: match r.u8("gas.law")? {
            0 => GasLaw::Isothermal,
            1 => GasLaw::Adiabatic,
            2 => GasLaw::Incompressible,
            c => return Err(format!("gas.law: unknown code {c}")),
        },
        gamma: r.f64("gas.gamma")?,
        atmospheric_pressure: r.f64("gas.atmospheric_pressure")?,
        surface_beta: r.f64("gas.surface_beta")?,
        voids_are_free_surface: r.bool("gas.voids_are_free_surface")?,
    };
    g.validate()
        .map_err(|(field, why)| format!("gas.{field}: {why}"))?;
    Ok(g)
}

fn report(w: &mut Writer, r: Option<StepReport>) {
    w.bool(r.is_some());
    let StepReport {
        dt,
        cg_iterations,
        cg_residual,
        unknowns,
        gas_cg_iterations,
        gas_cg_residual,
    } = r.unwrap_or(StepReport {
        dt: 0.0,
        cg_iterations: 0,
        cg_residual: 0.0,
        unknowns: 0,
        gas_cg_iterations: None,
        gas_cg_residual: None,
    });
    w.f64(dt);
    w.u64(cg_iterations as u64);
    w.f64(cg_residual);
    w.u64(unknowns as u64);
    w.opt_f64(gas_cg_iterations.map(|n| n as f64));
    w.opt_f64(gas_cg_residual);
}

fn times(w: &mut Writer, t: &StageTimes) {
    let StageTimes {
        neighbours,
        explicit,
        density,
        assembly,
        solve,
        correction,
        gas_stage,
        pressure_stages,
        steps,
        cg_iterations,
    } = *t;
    for d in [
        neighbours,
        explicit,
        density,
        assembly,
        solve,
        correction,
        gas_stage,
        pressure_stages,
    ] {
        w.u64(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    }
    w.u64(steps);
    w.u64(cg_iterations);
}

fn particles(w: &mut Writer, p: &Particles) {
    let Particles {
        position,
        velocity,
        pressure,
        kind,
        id,
    } = p;
    w.seq(position, vec2);
    w.seq(velocity, vec2);
    w.seq(pressure, |w, &v| w.f64(v));
    w.seq(kind, |w, &k| w.u8(k as u8));
    w.seq(id, |w, &v| w.u32(v));
}

fn run_progress(w: &mut Writer, p: &RunProgress) {
    let RunProgress {
        until,
        interval,
        next_row,
        vtk_every,
        next_frame,
        vtk_format,
        checkpoint_every,
        next_checkpoint,
        frames,
        csv_rows,
        pvd_entries,
        wall_seconds,
    } = *p;
    w.f64(until);
    w.f64(interval);
    w.f64(next_row);
    w.opt_f64(vtk_every);
    w.opt_f64(next_frame);
    w.u8(match vtk_format {
        VtkFormat::Binary => 0,
        VtkFormat::Ascii => 1,
    });
    w.opt_f64(checkpoint_every);
    w.opt_f64(next_checkpoint);
    w.u64(frames);
    w.u64(csv_rows);
    w.u64(pvd_entries);
    w.f64(wall_seconds);
}

pub fn decode(payload: &[u8]) -> Result<Decoded> {
    let r = &mut Reader::new(payload);
    let scene_source = PathBuf::from(r.str("the scene path")?);
    let scene_text = r.str("the scene text")?;
    let time = finite(r.f64("time")?, "time")?;
    let step = r.u64("step")?;
    let spacing = r.f64("spacing")?;
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(format!("spacing {spacing} is not a positive length"));
    }
    let domain = Aabb {
        min: read_vec2(r, "domain")?,
        max: read_vec2(r, "domain")?,
    };
    let gravity = read_vec2(r, "gravity")?;
    let liquid = FluidProperties {
        density: r.f64("liquid density")?,
        viscosity: r.f64("liquid viscosity")?,
    };
    if !(liquid.density > 0.0 && liquid.viscosity >= 0.0) {
        return Err(format!("liquid properties {liquid:?} are not physical"));
    }
    let physics = Physics {
        viscosity: r.bool("physics.viscosity")?,
        collision: r.bool("physics.collision")?,
        surface_tension: r.f64("physics.surface_tension")?,
        surface_tension_radius: r.f64("physics.surface_tension_radius")?,
        surface_tension_model: match r.u8("physics.surface_tension_model")? {
            0 => SurfaceTensionModel::Count,
            1 => SurfaceTensionModel::Normals,
            m => return Err(format!("physics.surface_tension_model: unknown code {m}")),
        },
    };
    physics
        .validate()
        .map_err(|(field, why)| format!("physics.{field}: {why}"))?;
    let settings = read_settings(r)?;
    settings
        .validate()
        .map_err(|(field, why)| format!("solver.{field}: {why}"))?;
    let two_phase = TwoPhaseSettings {
        coupling: match r.u8("two_phase.coupling")? {
            0 => Coupling::Improved,
            1 => Coupling::Koshizuka1999,
            c => return Err(format!("two_phase.coupling: unknown code {c}")),
        },
        beta_at: r.f64("two_phase.beta_at")?,
        n0_a2: r.f64("two_phase.n0_a2")?,
        reacting_hold: r.f64("two_phase.reacting_hold")?,
        reacting_motion: match r.u8("two_phase.reacting_motion")? {
            0 => ReactingMotion::GasStage,
            1 => ReactingMotion::LiquidStage,
            c => return Err(format!("two_phase.reacting_motion: unknown code {c}")),
        },
        sealed_gas_pressure: r.bool("two_phase.sealed_gas_pressure")?,
    };
    two_phase
        .validate()
        .map_err(|(field, why)| format!("two_phase.{field}: {why}"))?;
    let last_report = read_report(r)?;
    let times = read_times(r)?;
    let particles = read_particles(r)?;
    let number_density = r.seq(8, "number densities", |r| r.f64("number density"))?;
    if number_density.len() != particles.len() {
        return Err(format!(
            "{} number densities for {} particles",
            number_density.len(),
            particles.len()
        ));
    }
    let gas = if r.bool("the gas flag")? {
        let settings = read_gas_settings(r)?;
        let pressure = r.seq(8, "gas pressures", |r| {
            finite(r.f64("a gas pressure")?, "a gas pressure")
        })?;
        let reacting = r.seq(1, "reacting marks", |r| r.bool("a reacting mark"))?;
        let sealed = r.seq(8, "sealed-gas pressures", |r| {
            let p = r.f64("a sealed-gas pressure")?;
            if p.is_nan() {
                Ok(p)
            } else {
                finite(p, "a sealed-gas pressure")
            }
        })?;
        Some((settings, pressure, reacting, sealed))
    } else {
        None
    };
    let progress = if r.bool("the run progress flag")? {
        Some(read_progress(r)?)
    } else {
        None
    };
    if r.remaining() != 0 {
        return Err(format!("{} bytes left after the last field", r.remaining()));
    }

    let mut solver = Solver::new(
        particles, spacing, domain, gravity, liquid, physics, settings,
    )
    .with_two_phase(two_phase);
    solver.time = time;
    solver.step = step;
    solver.last_report = last_report;
    solver.times = times;
    solver.number_density = number_density;
    let has_gas = solver.particles.count(Kind::Gas) > 0;
    match gas {
        Some((settings, pressure, reacting, sealed)) => {
            let n = solver.particles.len();
            if pressure.len() != n || reacting.len() != n || sealed.len() != n {
                return Err(format!(
                    "{} gas pressures, {} reacting marks and {} sealed-gas pressures \
                     for {n} particles",
                    pressure.len(),
                    reacting.len(),
                    sealed.len()
                ));
            }
            solver = solver.with_gas(settings);
            let Some(state) = solver.gas.as_mut() else {
                return Err("gas state stored for a set without gas particles".into());
            };
            state.pressure = pressure;
            state.reacting = reacting;
            state.sealed_pressure = sealed;
        }
        None if has_gas => return Err("gas particles but no gas state".into()),
        None => {}
    }
    Ok(Decoded {
        scene_source,
        scene_text,
        solver,
        progress,
    })
}

fn finite(v: f64, what: &str) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} is {v}"))
    }
}

fn read_vec2(r: &mut Reader, what: &str) -> Result<Vec2> {
    Ok(Vec2::new(
        finite(r.f64(what)?, what)?,
        finite(r.f64(what)?, what)?,
    ))
}

fn read_settings(r: &mut Reader) -> Result<SolverSettings> {
    let f = |r: &mut Reader, name: &str| r.f64(&format!("solver.{name}"));
    Ok(SolverSettings {
        re_density: f(r, "re_density")?,
        re_laplacian: f(r, "re_laplacian")?,
        surface_beta: f(r, "surface_beta")?,
        surface_count_beta: f(r, "surface_count_beta")?,
        cg_tolerance: f(r, "cg_tolerance")?,
        cg_max_iterations: usize::try_from(r.u64("solver.cg_max_iterations")?)
            .map_err(|_| "solver.cg_max_iterations does not fit this machine".to_string())?,
        preconditioner: match r.u8("solver.preconditioner")? {
            0 => Preconditioner::Jacobi,
            1 => Preconditioner::IncompleteCholesky,
            2 => Preconditioner::ParallelIncompleteCholesky,
            3 => Preconditioner::Multigrid,
            c => return Err(format!("solver.preconditioner: unknown code {c}")),
        },
        courant: f(r, "courant")?,
        dt_max: f(r, "dt_max")?,
        dt_min: f(r, "dt_min")?,
        source: match r.u8("solver.source")? {
            0 => SourceTerm::Density,
            1 => SourceTerm::Mixed,
            c => return Err(format!("solver.source: unknown code {c}")),
        },
        source_relaxation: f(r, "source_relaxation")?,
        compressibility: f(r, "compressibility")?,
        collision_distance: f(r, "collision_distance")?,
        restitution: f(r, "restitution")?,
        gradient_min_distance: f(r, "gradient_min_distance")?,
        density_min_distance: f(r, "density_min_distance")?,
        clamp_negative_pressure: r.bool("solver.clamp_negative_pressure")?,
        gradient: match r.u8("solver.gradient")? {
            0 => GradientForm::MinNeighbour,
            1 => GradientForm::Own,
            c => return Err(format!("solver.gradient: unknown code {c}")),
        },
        velocity_smoothing: f(r, "velocity_smoothing")?,
        gas_velocity_smoothing: f(r, "gas_velocity_smoothing")?,
        domain_margin: f(r, "domain_margin")?,
        reorder_interval: r.u64("solver.reorder_interval")?,
    })
}

fn read_report(r: &mut Reader) -> Result<Option<StepReport>> {
    let present = r.bool("the step report flag")?;
    let report = StepReport {
        dt: r.f64("the last dt")?,
        cg_iterations: r.u64("the last CG iterations")? as usize,
        cg_residual: r.f64("the last CG residual")?,
        unknowns: r.u64("the last unknowns")? as usize,
        gas_cg_iterations: r.opt_f64("the last gas CG iterations")?.map(|n| n as usize),
        gas_cg_residual: r.opt_f64("the last gas CG residual")?,
    };
    Ok(present.then_some(report))
}

fn read_times(r: &mut Reader) -> Result<StageTimes> {
    let mut d = || r.u64("stage times").map(Duration::from_nanos);
    Ok(StageTimes {
        neighbours: d()?,
        explicit: d()?,
        density: d()?,
        assembly: d()?,
        solve: d()?,
        correction: d()?,
        gas_stage: d()?,
        pressure_stages: d()?,
        steps: r.u64("stage times")?,
        cg_iterations: r.u64("stage times")?,
    })
}

fn read_particles(r: &mut Reader) -> Result<Particles> {
    let p = Particles {
        position: r.seq(16, "positions", |r| read_vec2(r, "a position"))?,
        velocity: r.seq(16, "velocities", |r| read_vec2(r, "a velocity"))?,
        pressure: r.seq(8, "pressures", |r| {
            finite(r.f64("a pressure")?, "a pressure")
        })?,
        kind: r.seq(1, "kinds", |r| match r.u8("a kind")? {
            0 => Ok(Kind::Liquid),
            1 => Ok(Kind::Gas),
            2 => Ok(Kind::Wall),
            3 => Ok(Kind::Dummy),
            c => Err(format!("unknown particle kind {c}")),
        })?,
        id: r.seq(4, "ids", |r| r.u32("an id"))?,
    };
    let n = p.len();
    let lengths = [p.velocity.len(), p.pressure.len(), p.kind.len(), p.id.len()];
    if lengths.iter().any(|&l| l != n) {
        return Err(format!(
            "particle arrays of different lengths: {n} positions, {lengths:?} velocities, pressures, kinds, ids"
        ));
    }
    Ok(p)
}

fn read_progress(r: &mut Reader) -> Result<RunProgress> {
    let p = RunProgress {
        until: r.f64("run.until")?,
        interval: r.f64("run.interval")?,
        next_row: r.f64("run.next_row")?,
        vtk_every: r.opt_f64("run.vtk_every")?,
        next_frame: r.opt_f64("run.next_frame")?,
        vtk_format: match r.u8("run.vtk_format")? {
            0 => VtkFormat::Binary,
            1 => VtkFormat::Ascii,
            c => return Err(format!("run.vtk_format: unknown code {c}")),
        },
        checkpoint_every: r.opt_f64("run.checkpoint_every")?,
        next_checkpoint: r.opt_f64("run.next_checkpoint")?,
        frames: r.u64("run.frames")?,
        csv_rows: r.u64("run.csv_rows")?,
        pvd_entries: r.u64("run.pvd_entries")?,
        wall_seconds: r.f64("run.wall_seconds")?,
    };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let times = [
        Some(p.until),
        Some(p.interval),
        p.vtk_every,
        p.checkpoint_every,
    ];
    let marks = [Some(p.next_row), p.next_frame, p.next_checkpoint];
    if !times.into_iter().flatten().all(positive)
        || !marks.into_iter().flatten().all(f64::is_finite)
        || p.vtk_every.is_some() != p.next_frame.is_some()
        || p.checkpoint_every.is_some() != p.next_checkpoint.is_some()
    {
        return Err(format!("the run schedule is inconsistent: {p:?}"));
    }
    Ok(p)
}
