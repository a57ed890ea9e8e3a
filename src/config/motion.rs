//! Validation of `platform.motion` (see [`crate::motion`]).

use super::raw::RawConfig;
use super::{one_of, Seg, Validator};
use crate::grid::Grid;
use crate::kinematics::CableRoute;
use crate::motion::MotionPattern;
use crate::wrench::Platform;

impl Validator<'_> {
    /// The motion pattern of `raw` (6D when not given). A planar pattern needs the whole
    /// robot in the x-z plane: every pulley and anchor, the centre of mass and the grid
    /// at y = 0, and gravity in that plane (its y component is a row the pattern does
    /// not balance).
    pub(super) fn motion(
        &mut self,
        raw: &RawConfig,
        routes: &[CableRoute],
        platform: &Platform,
        gravity: &nalgebra::Vector3<f64>,
        grid: Option<&Grid>,
    ) -> MotionPattern {
        use Seg::{Index, Key};
        let Some(name) = raw.platform.motion.as_deref() else {
            return MotionPattern::SixD;
        };
        let Some(motion) = MotionPattern::from_name(name) else {
            self.issue(
                &[Key("platform"), Key("motion")],
                format!(
                    "must be {}, got \"{name}\"",
                    one_of(&MotionPattern::ALL.map(MotionPattern::name))
                ),
            );
            return MotionPattern::SixD;
        };
        if !motion.is_planar() {
            return motion;
        }
        let planar = format!(
            "must lie in the x-z plane (y = 0) for platform.motion = \"{}\"",
            motion.name()
        );
        for (i, r) in routes.iter().enumerate() {
            for (key, y) in [("pulley", r.pulley.point.y), ("anchor", r.anchor.y)] {
                if y != 0.0 {
                    let path = [Key("cables"), Index(i), Key(key)];
                    self.issue(&path, format!("{planar}, got y = {y}"));
                }
            }
        }
        if gravity.y != 0.0 {
            self.issue(
                &[Key("gravity")],
                format!("{planar}, got y = {}", gravity.y),
            );
        }
        if platform.com.y != 0.0 {
            let path = [Key("platform"), Key("com")];
            self.issue(&path, format!("{planar}, got y = {}", platform.com.y));
        }
        if let Some(g) = grid {
            if g.lo[1] != 0.0 || g.counts[1] != 1 {
                let hi = g.coordinate(1, g.counts[1] - 1);
                self.issue(
                    &[Key("grid"), Key("y")],
                    format!("{planar}: expected [0.0, 0.0], got [{}, {hi}]", g.lo[1]),
                );
            }
        }
        motion
    }
}
