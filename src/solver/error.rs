//! Why a run stopped: the solver's divergence checks.

use thiserror::Error;

/// A diverged step. Every variant names the step and time it happened at.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    #[error(
        "the {stage} pressure solve did not converge at step {step} (t = {time:.6} s): relative residual {residual:.3e} after {iterations} iterations ({})",
        not_converged_advice(.residual, .iterations)
    )]
    PressureNotConverged {
        /// `"liquid"` or `"gas"`.
        stage: &'static str,
        iterations: usize,
        residual: f64,
        step: u64,
        time: f64,
    },
    #[error(
        "particle {id} has a non-finite position, velocity or pressure at step {step} (t = {time:.6} s)"
    )]
    NonFinite { id: u32, step: u64, time: f64 },
    #[error(
        "particle {id} left the domain at step {step} (t = {time:.6} s): it is at ({x:.4}, {y:.4}) m"
    )]
    LeftDomain {
        id: u32,
        x: f64,
        y: f64,
        step: u64,
        time: f64,
    },
    #[error(
        "the time step {dt:.3e} s fell below solver.dt_min = {dt_min:.3e} s at step {step} (t = {time:.6} s): the flow is too fast for the resolution"
    )]
    TimeStepTooSmall {
        dt: f64,
        dt_min: f64,
        step: u64,
        time: f64,
    },
}

/// What to change after a failed solve. A residual that is not a number
/// before the first iteration means the system itself is not finite: no
/// iteration count or time step cures that, a scene value out of range does.
fn not_converged_advice(residual: &f64, iterations: &usize) -> &'static str {
    if residual.is_nan() && *iterations == 0 {
        "the pressure system is not finite before its first iteration: a scene value is far \
         out of range; check the densities, gravity, solver.compressibility and \
         solver.source_relaxation"
    } else {
        "raise solver.cg_max_iterations or lower solver.dt_max"
    }
}

#[cfg(test)]
mod tests {
    use super::SolverError;

    fn message(residual: f64, iterations: usize) -> String {
        SolverError::PressureNotConverged {
            stage: "liquid",
            iterations,
            residual,
            step: 0,
            time: 0.0,
        }
        .to_string()
    }

    #[test]
    fn a_system_that_is_not_finite_is_blamed_on_the_scene_not_the_solver() {
        let m = message(f64::NAN, 0);
        assert!(
            m.contains("not finite") && m.contains("solver.compressibility"),
            "{m}"
        );
        assert!(!m.contains("cg_max_iterations"), "{m}");
        let m = message(1e-3, 2000);
        assert!(m.contains("raise solver.cg_max_iterations"), "{m}");
        // A NaN reached after some iterations is a breakdown of the solve.
        assert!(message(f64::NAN, 12).contains("lower solver.dt_max"));
    }
}
