//! Validation of `[orientation_set]` (see [`crate::orientation`]).

use super::raw::RawConfig;
use super::{one_of, Seg, Validator};
use crate::orientation::{OrientationSet, Require, MAX_ORIENTATIONS};

impl Validator<'_> {
    /// The orientation set of `raw`, if it has one: every list non-empty and finite, at
    /// most [`MAX_ORIENTATIONS`] orientations, `require` known, and no
    /// `platform.orientation` beside it (the set replaces it).
    pub(super) fn orientation_set(&mut self, raw: &RawConfig) -> Option<OrientationSet> {
        use Seg::Key;
        let s = raw.orientation_set.as_ref()?;
        if raw.platform.orientation.is_some() {
            self.issue(
                &[Key("orientation_set")],
                "give either `platform.orientation` or an [orientation_set] table, not both (the set replaces the fixed orientation)",
            );
        }
        let zero = [0.0];
        let mut ok = true;
        let mut list = |v: &mut Self, key: &'static str, l: &Option<Vec<f64>>| -> Vec<f64> {
            let l = l.as_deref().unwrap_or(&zero);
            let path = [Key("orientation_set"), Key(key)];
            if l.is_empty() {
                v.issue(
                    &path,
                    "must hold at least one angle (rad); leave it out for [0.0]",
                );
                ok = false;
            } else if !v.finite(&path, l) {
                ok = false;
            }
            l.to_vec()
        };
        let roll = list(self, "roll", &s.roll);
        let pitch = list(self, "pitch", &s.pitch);
        let yaw = list(self, "yaw", &s.yaw);
        let name = s.require.as_deref().unwrap_or(Require::All.name());
        let require = Require::from_name(name).unwrap_or_else(|| {
            self.issue(
                &[Key("orientation_set"), Key("require")],
                format!(
                    "must be {}, got \"{name}\"",
                    one_of(&Require::ALL.map(Require::name))
                ),
            );
            Require::All
        });
        let count = roll.len() as f64 * pitch.len() as f64 * yaw.len() as f64;
        if count > MAX_ORIENTATIONS as f64 {
            self.issue(
                &[Key("orientation_set")],
                format!(
                    "the set of {} roll x {} pitch x {} yaw angles has {count:.0} orientations; at most {MAX_ORIENTATIONS} are allowed",
                    roll.len(),
                    pitch.len(),
                    yaw.len()
                ),
            );
            ok = false;
        }
        ok.then(|| OrientationSet::product(&roll, &pitch, &yaw, require))
    }
}
