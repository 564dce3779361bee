//! Particle data as struct-of-arrays.
//!
//! Every particle of a scene lives in one [`Particles`] set. The kinds follow
//! method.md §1: liquid and gas move; wall particles are prescribed and take part
//! in the pressure solve; dummy particles only fill the kernel support behind a
//! wall. Whether a gas particle is *reacting* is decided anew each step and kept
//! by the two-phase coupling, not here.

use nalgebra::Vector2;

/// A 2D vector in metres (positions) or metres per second (velocities).
pub type Vec2 = Vector2<f64>;

/// What a particle is. The discriminant is the code written to VTK frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    Liquid = 0,
    Gas = 1,
    Wall = 2,
    Dummy = 3,
}

impl Kind {
    /// Moves with the flow (liquid or gas).
    pub fn is_fluid(self) -> bool {
        matches!(self, Kind::Liquid | Kind::Gas)
    }

    /// Position prescribed by the scene (wall or dummy).
    pub fn is_boundary(self) -> bool {
        matches!(self, Kind::Wall | Kind::Dummy)
    }

    /// Code written to output files (`kind` point data).
    pub fn code(self) -> i32 {
        self as i32
    }

    /// Lower-case name used in summaries and diagnostics.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Liquid => "liquid",
            Kind::Gas => "gas",
            Kind::Wall => "wall",
            Kind::Dummy => "dummy",
        }
    }
}

/// All particles of a scene, one vector per field; index `i` is the same
/// particle in every vector.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Position \[m\].
    pub position: Vec<Vec2>,
    /// Velocity \[m/s\].
    pub velocity: Vec<Vec2>,
    /// Pressure relative to atmospheric \[Pa\].
    pub pressure: Vec<f64>,
    pub kind: Vec<Kind>,
    /// Stable identifier: the particle's index when the scene was built.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle at rest with zero pressure; its id is its index.
    pub fn push(&mut self, kind: Kind, position: Vec2) {
        self.id.push(self.position.len() as u32);
        self.position.push(position);
        self.velocity.push(Vec2::zeros());
        self.pressure.push(0.0);
        self.kind.push(kind);
    }

    /// `index[id]`: where the particle with `id` is now (`usize::MAX` for an
    /// id not present). The solver may renumber its particles as it runs
    /// (`reorder_interval`), so whatever follows particles across steps keeps
    /// their ids and looks them up here.
    pub fn index_by_id(&self) -> Vec<usize> {
        let mut index = vec![usize::MAX; self.len()];
        for (i, &id) in self.id.iter().enumerate() {
            if let Some(slot) = index.get_mut(id as usize) {
                *slot = i;
            }
        }
        index
    }

    /// How many particles are of `kind`.
    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Mean position of the particles of one kind \[m\]; NaN if there are none.
    pub fn centroid(&self, kind: Kind) -> Vec2 {
        self.centroid_of(|i| self.kind[i] == kind)
    }

    /// Mean position of the particles `i` with `select(i)` \[m\]; NaN if
    /// there are none.
    pub fn centroid_of(&self, select: impl Fn(usize) -> bool) -> Vec2 {
        let (mut sum, mut n) = (Vec2::zeros(), 0usize);
        for (i, r) in self.position.iter().enumerate() {
            if select(i) {
                sum += r;
                n += 1;
            }
        }
        if n == 0 {
            Vec2::repeat(f64::NAN)
        } else {
            sum / n as f64
        }
    }
}
