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
        solver.settle_for(scene, &mut |_| true)?;
        Ok(solver)
    }

    /// Settles for the scene's `settle_time` (if any), calling `go_on`
    /// after every step; returns `Ok(false)` if it returned false (the
    /// settling is then unfinished and the solver not to be run).
    pub fn settle_for(
        &mut self,
        scene: &Scene,
        go_on: &mut dyn FnMut(&Solver) -> bool,
    ) -> Result<bool, SceneError> {
        let mut finished = true;
        if scene.settle.time > 0.0 {
            finished = self
                .settle_while(scene.settle.time, scene.settle.relaxation, go_on)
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
        Ok(finished)
    }

    /// Steps the fluid from t = −`duration` to 0 \[s\] with the moving walls
    /// held at their t = 0 place, scaling the velocities by
    /// `1 − Δt / relaxation` after each step (`relaxation` \[s\]), then starts
    /// the clock at rest: t = 0, step 0, zero velocities. The pressures of
    /// the last settling step stay, so the first output row already has the
    /// settled pressure. `go_on` is called after every step but the last;
    /// where it returns false the settling stops (`Ok(false)`; the clock
    /// then still reads before 0, so a stopped settling cannot pass for a
    /// finished one).
    pub fn settle_while(
        &mut self,
        duration: f64,
        relaxation: f64,
        go_on: &mut dyn FnMut(&Solver) -> bool,
    ) -> Result<bool, SolverError> {
        let walls = std::mem::take(&mut self.moving_walls);
        self.time = -duration;
        let mut damped_steps = || {
            // The last step lands on t = 0 up to rounding.
            while self.time < -1e-9 * duration {
                let report = self.step_at_most(-self.time)?;
                let keep = (1.0 - report.dt / relaxation).max(0.0);
                self.update_fluid(|_, u, _| *u *= keep);
                // After the last step the settling is done, whatever go_on says.
                if self.time < -1e-9 * duration && !go_on(self) {
                    return Ok(false);
                }
            }
            Ok(true)
        };
        let outcome = damped_steps();
        self.moving_walls = walls;
        if !outcome? {
            return Ok(false);
        }
        self.update_fluid(|_, u, _| *u = Vec2::zeros());
        self.time = 0.0;
        self.step = 0;
        self.last_report = None;
        self.times = Default::default();
        Ok(true)
    }
}
