//! Settling the initial layout before the clock starts (`[particles]
//! settle_time`; see [`crate::scene::Settle`] for why a scene needs it).

use super::{Solver, SolverError};
use crate::particles::Vec2;
use crate::scene::{Scene, SceneError};

impl Solver {
    /// The solver a run of `scene` starts from: its layout, settled for the
    /// scene's `settle_time` if it has one. A settling that diverges is an
    /// error of that key.
    pub fn start(scene: &Scene) -> Result<Solver, SceneError> {
        let mut solver = Solver::from_scene(scene)?;
        if scene.settle.time > 0.0 {
            solver
                .settle(scene.settle.time, scene.settle.relaxation)
                .map_err(|e| {
                    let (line, column) = scene.settle.place;
                    SceneError {
                        file: scene.source.clone(),
                        line,
                        column,
                        field: "particles.settle_time".into(),
                        message: format!(
                            "settling the layout before t = 0 diverged: {e} (the fluid \
                             must come to rest against walls; a shorter \
                             particles.settle_relaxation damps it harder)"
                        ),
                    }
                })?;
        }
        Ok(solver)
    }

    /// Steps the fluid from t = −`duration` to 0 \[s\] with the moving walls
    /// held at their t = 0 place, scaling the velocities by
    /// `1 − Δt / relaxation` after each step (`relaxation` \[s\]), then starts
    /// the clock at rest: t = 0, step 0, zero velocities. The pressures of
    /// the last settling step stay, so the first output row already has the
    /// settled pressure.
    pub fn settle(&mut self, duration: f64, relaxation: f64) -> Result<(), SolverError> {
        let walls = std::mem::take(&mut self.moving_walls);
        self.time = -duration;
        let mut damped_steps = || {
            // The last step lands on t = 0 up to rounding.
            while self.time < -1e-9 * duration {
                let report = self.step_at_most(-self.time)?;
                let keep = (1.0 - report.dt / relaxation).max(0.0);
                self.update_fluid(|_, u, _| *u *= keep);
            }
            Ok(())
        };
        let outcome = damped_steps();
        self.moving_walls = walls;
        outcome?;
        self.update_fluid(|_, u, _| *u = Vec2::zeros());
        self.time = 0.0;
        self.step = 0;
        self.last_report = None;
        self.times = Default::default();
        Ok(())
    }
}
