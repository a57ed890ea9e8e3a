//! Orientation sets: a position is analysed over several platform orientations instead
//! of one. The set is the product of a list of roll, pitch and yaw angles; a position
//! belongs to the total orientation workspace when every orientation of the set is
//! feasible there ([`Require::All`]) and to the maximal workspace when at least one is
//! ([`Require::Any`]).

use nalgebra::Rotation3;

/// Largest number of orientations a set may hold: each costs one whole evaluation of
/// the point, so a set past this is almost certainly a mistake in the lists.
pub const MAX_ORIENTATIONS: usize = 10_000;

/// Which orientations of the set a feasible position needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Require {
    /// Every orientation (the total orientation workspace); the evaluation of a position
    /// stops at its first infeasible orientation.
    All,
    /// At least one orientation (the maximal workspace); every orientation is evaluated.
    Any,
}

impl Require {
    /// Every value, in the order of the documentation.
    pub const ALL: [Require; 2] = [Require::All, Require::Any];

    /// The name used in config files.
    pub fn name(self) -> &'static str {
        match self {
            Require::All => "all",
            Require::Any => "any",
        }
    }

    /// The value named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.name() == name)
    }
}

/// A finite set of platform orientations, in evaluation order: roll fastest, then
/// pitch, then yaw (the order of the CSV's failing-orientation columns).
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSet {
    /// Roll, pitch and yaw of each orientation (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: Vec<[f64; 3]>,
    /// The rotation of each orientation.
    pub rotations: Vec<Rotation3<f64>>,
    /// Which orientations a feasible position needs.
    pub require: Require,
}

impl OrientationSet {
    /// The product of the three lists, roll fastest.
    pub fn product(roll: &[f64], pitch: &[f64], yaw: &[f64], require: Require) -> Self {
        let mut rpy = Vec::with_capacity(roll.len() * pitch.len() * yaw.len());
        for &y in yaw {
            for &p in pitch {
                for &r in roll {
                    rpy.push([r, p, y]);
                }
            }
        }
        let rotations = rpy
            .iter()
            .map(|a| Rotation3::from_euler_angles(a[0], a[1], a[2]))
            .collect();
        OrientationSet {
            rpy,
            rotations,
            require,
        }
    }

    /// The number of orientations.
    pub fn len(&self) -> usize {
        self.rpy.len()
    }

    /// Whether the set has no orientation (never, for a validated config).
    pub fn is_empty(&self) -> bool {
        self.rpy.is_empty()
    }
}

/// How a position fared over an orientation set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OrientationTally {
    /// Orientations found feasible. Under [`Require::All`] the evaluation stops at the
    /// first failure, so this counts the feasible orientations before it (the whole set
    /// when the position is feasible).
    pub feasible: u32,
    /// Under [`Require::All`], the index in the set of the first orientation that is not
    /// feasible, if any.
    pub first_failing: Option<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_runs_roll_fastest_and_matches_the_config_convention() {
        let s = OrientationSet::product(&[-0.1, 0.1], &[0.0], &[0.2, 0.3], Require::All);
        assert_eq!(
            s.rpy,
            vec![
                [-0.1, 0.0, 0.2],
                [0.1, 0.0, 0.2],
                [-0.1, 0.0, 0.3],
                [0.1, 0.0, 0.3]
            ]
        );
        let expected = Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.3)
            * Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.1);
        assert!((s.rotations[3].matrix() - expected.matrix()).amax() < 1e-15);
        assert_eq!(s.len(), 4);
    }

    #[test]
    fn require_names_round_trip() {
        for r in Require::ALL {
            assert_eq!(Require::from_name(r.name()), Some(r));
        }
        assert_eq!(Require::from_name("most"), None);
    }
}
