//! `[interference]`, `[platform.shape]` and `[[obstacles]]`: the shapes and limits of
//! the interference checks (see [`crate::interference`]), validated.

use super::raw::{RawConfig, RawShape, V3};
use super::{Seg, Validator};
use crate::interference::{ConvexPolytope, Interference, Obstacle, SURFACE_EPS};
use crate::kinematics::CableRoute;
use nalgebra::Vector3;

impl Validator<'_> {
    pub(super) fn interference(
        &mut self,
        raw: &RawConfig,
        routes: &[CableRoute],
        warnings: &mut Vec<String>,
    ) -> Interference {
        use Seg::{Index, Key};
        let (cable_cable, clearance) = match &raw.interference {
            Some(i) => (i.cable_cable.unwrap_or(false), i.clearance.unwrap_or(0.0)),
            None => (false, 0.0),
        };
        let cpath = [Key("interference"), Key("clearance")];
        if self.finite(&cpath, &[clearance]) && clearance < 0.0 {
            self.issue(&cpath, format!("must be >= 0 (m), got {clearance}"));
        }
        if clearance > 0.0 && !cable_cable {
            warnings.push(
                "interference.clearance is used only with interference.cable_cable = true; ignored"
                    .into(),
            );
        }
        let platform = raw
            .platform
            .shape
            .as_ref()
            .and_then(|s| self.platform_shape(s, &[Key("platform"), Key("shape")]));
        if let Some(shape) = &platform {
            for (i, r) in routes.iter().enumerate() {
                let depth = shape.depth(&r.anchor);
                if depth > SURFACE_EPS {
                    self.issue(
                        &[Key("cables"), Index(i), Key("anchor")],
                        format!(
                            "lies {depth:.6} m inside [platform.shape]: every pose would have cable {} through the platform; an anchor must be on the shape's surface or outside it",
                            r.name
                        ),
                    );
                }
            }
        }
        let mut obstacles = Vec::with_capacity(raw.obstacles.len());
        let mut names = std::collections::HashSet::new();
        for (k, o) in raw.obstacles.iter().enumerate() {
            let at = |key| [Key("obstacles"), Index(k), Key(key)];
            let name = o.name.clone().unwrap_or_else(|| format!("{}", k + 1));
            if name.trim().is_empty() {
                self.issue(&at("name"), "must not be empty");
            } else if !names.insert(name.clone()) {
                self.issue(&at("name"), format!("duplicate obstacle name \"{name}\""));
            }
            let shape = match (o.centre, o.size, &o.vertices) {
                (Some(c), Some(s), None) => self.cuboid(&at("size"), Some(c), s),
                (None, None, Some(v)) => self.hull(&at("vertices"), v),
                (None, Some(_), None) | (Some(_), None, None) => {
                    let missing = if o.centre.is_none() { "centre" } else { "size" };
                    self.issue(
                        &at(missing),
                        format!("a box obstacle needs both `centre` and `size` (m); `{missing}` is missing"),
                    );
                    None
                }
                (None, None, None) => {
                    self.issue(
                        &[Key("obstacles"), Index(k)],
                        "an obstacle needs a box (`centre` and `size`, m) or `vertices` (m, world frame)",
                    );
                    None
                }
                _ => {
                    self.issue(
                        &at("vertices"),
                        "give a box (`centre` and `size`) or `vertices`, not both",
                    );
                    None
                }
            };
            if let Some(shape) = shape {
                obstacles.push(Obstacle { name, shape });
            }
        }
        let checks = Interference::new(
            routes,
            cable_cable,
            raw.cable.diameter + clearance,
            platform,
            obstacles,
        );
        if cable_cable {
            let n = routes.len();
            let skipped: Vec<String> = (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .filter(|p| !checks.pairs().contains(p))
                .map(|(i, j)| format!("{}-{}", routes[i].name, routes[j].name))
                .collect();
            if !skipped.is_empty() {
                warnings.push(format!(
                    "interference.cable_cable: cables with a common anchor or pulley point meet there at every pose, so their distance is not checked: {}",
                    skipped.join(", ")
                ));
            }
        }
        checks
    }

    /// `[platform.shape]`: `box = [lx, ly, lz]` centred on the platform frame, or
    /// `vertices` (platform frame).
    fn platform_shape(&mut self, s: &RawShape, path: &[Seg]) -> Option<ConvexPolytope> {
        let key = |k| [path[0], path[1], Seg::Key(k)];
        match (&s.cuboid, &s.vertices) {
            (Some(b), None) => self.cuboid(&key("box"), None, *b),
            (None, Some(v)) => self.hull(&key("vertices"), v),
            (None, None) => {
                self.issue(
                    path,
                    "give `box = [lx, ly, lz]` (m, centred on the platform frame) or `vertices = [[x, y, z], ...]` (m, platform frame)",
                );
                None
            }
            (Some(_), Some(_)) => {
                self.issue(&key("vertices"), "give `box` or `vertices`, not both");
                None
            }
        }
    }

    /// A box of edge lengths `size` (at `path`) centred on `centre` (the obstacle's
    /// `centre` key), or on the platform frame's origin when `None`.
    fn cuboid(&mut self, path: &[Seg], centre: Option<V3>, size: V3) -> Option<ConvexPolytope> {
        let centre = match centre {
            None => [0.0; 3],
            Some(c) => {
                let mut p = path.to_vec();
                *p.last_mut()? = Seg::Key("centre");
                if !self.finite(&p, &c.0) {
                    return None;
                }
                c.0
            }
        };
        if !self.finite(path, &size.0) {
            return None;
        }
        if size.0.iter().any(|&x| x <= 0.0) {
            self.issue(
                path,
                format!("edge lengths must be > 0 (m), got {:?}", size.0),
            );
            return None;
        }
        match ConvexPolytope::cuboid(Vector3::from(centre), Vector3::from(size.0)) {
            Ok(p) => Some(p),
            Err(e) => {
                self.issue(path, e.to_string());
                None
            }
        }
    }

    fn hull(&mut self, path: &[Seg], vertices: &[V3]) -> Option<ConvexPolytope> {
        let flat: Vec<f64> = vertices.iter().flat_map(|v| v.0).collect();
        if !self.finite(path, &flat) {
            return None;
        }
        let points: Vec<Vector3<f64>> = vertices.iter().map(|v| Vector3::from(v.0)).collect();
        match ConvexPolytope::hull(&points) {
            Ok(p) => Some(p),
            Err(e) => {
                self.issue(path, format!("{e}, got {} vertices", vertices.len()));
                None
            }
        }
    }
}
