//! What calibration found, as config keys: the encoder's length error per cable, the
//! anchor offsets, the drift, and how the measurements were taken (`[measurement]`).
//! `fit -o` writes these keys, `simulate` reads them as truth and `analyze` uses those
//! that change the commanded lengths.
//!
//! Per `[[cables]]` entry (all optional, 0 when absent):
//!
//! ```text
//! length_offset = b      m     the encoder reads l_enc = (1 + s) l + q l^2 + b
//! length_scale  = s      -     for an unstretched length l (docs/model.md 6)
//! length_poly   = q      1/m   (winch spooling: the quadratic of a winch calibration)
//! anchor_offset = [x, y, z]  m, platform frame: added to `anchor`
//! drift         = d      m/s   the encoder reads d time more (measurement only)
//! ```
//!
//! `[measurement]` (all optional, 0 when absent; used by `fit` and `simulate` only):
//!
//! ```text
//! time_lag          = tau        s    the encoders read the lengths of tau seconds earlier
//! frame_rotation    = [rx, ry, rz]  rad  the rotation vector of R_f and
//! frame_translation = [tx, ty, tz]  m    t_f: robot frame = R_f measurement frame + t_f
//! body_offset       = [x, y, z]  m    the tracked body's origin in the platform frame
//! ```

/// The encoder's length error of one cable: `l_enc = (1 + scale) l + poly l^2 + offset`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LengthCalibration {
    /// `length_offset` (m).
    pub offset: f64,
    /// `length_scale` (relative).
    pub scale: f64,
    /// `length_poly`: the quadratic coefficient (1/m).
    pub poly: f64,
}

impl LengthCalibration {
    /// Whether the calibration leaves every length as it is.
    pub fn is_identity(&self) -> bool {
        self.offset == 0.0 && self.scale == 0.0 && self.poly == 0.0
    }

    /// The length the encoder reads (the commanded length) for an unstretched length
    /// `l` (m).
    ///
    /// ```
    /// use cdpr_wfw::config::LengthCalibration;
    /// let c = LengthCalibration { offset: 0.002, scale: 1e-3, poly: 1e-4 };
    /// // (1 + 1e-3) 2 + 1e-4 * 4 + 0.002
    /// assert!((c.commanded(2.0) - 2.0044).abs() < 1e-12);
    /// assert_eq!(LengthCalibration::default().commanded(2.0), 2.0);
    /// ```
    pub fn commanded(&self, l: f64) -> f64 {
        if self.is_identity() {
            return l;
        }
        (1.0 + self.scale) * l + self.poly * l * l + self.offset
    }
}

/// How the measurements were taken: `[measurement]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MeasurementSetup {
    /// `time_lag` (s).
    pub time_lag: f64,
    /// `frame_rotation` (rad) then `frame_translation` (m).
    pub frame: [f64; 6],
    /// `body_offset` (m, platform frame).
    pub body_offset: [f64; 3],
}

/// The calibration keys of a config.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Calibration {
    /// Per cable, in config order.
    pub lengths: Vec<LengthCalibration>,
    /// `anchor_offset` per cable (m, platform frame), already added to the routes'
    /// anchors; kept so that a fit can write the sum back.
    pub anchor_offsets: Vec<[f64; 3]>,
    /// `drift` per cable (m/s).
    pub drift: Vec<f64>,
    /// `[measurement]`.
    pub measurement: MeasurementSetup,
}

impl Calibration {
    /// Whether any cable has a length calibration.
    pub fn changes_lengths(&self) -> bool {
        self.lengths.iter().any(|c| !c.is_identity())
    }

    /// Replaces unstretched lengths (one per cable) by the commanded lengths the
    /// encoders read.
    pub fn commanded_lengths(&self, lengths: &mut [f64]) {
        if !self.changes_lengths() {
            return;
        }
        for (l, c) in lengths.iter_mut().zip(&self.lengths) {
            *l = c.commanded(*l);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Config;
    use crate::error::Error;

    const TWO: &str = r#"
[platform]
mass = 1.0
inertia = [0.1, 0.1, 0.1]
[cable]
diameter = 0.004
tension_min = 1.0
tension_max = 100.0
[[cables]]
name = "A"
pulley = [-1.0, 0.0, 1.0]
anchor = [-0.1, 0.0, 0.0]
[[cables]]
name = "B"
pulley = [1.0, 0.0, 1.0]
anchor = [0.1, 0.0, 0.0]
"#;

    fn load(extra_a: &str, tail: &str) -> crate::error::Result<Config> {
        let src = TWO.replacen(
            "anchor = [-0.1, 0.0, 0.0]",
            &format!("anchor = [-0.1, 0.0, 0.0]\n{extra_a}"),
            1,
        );
        Config::from_str_with_sets(&format!("{src}{tail}"), "c.toml", &[])
    }

    fn messages(e: Error) -> String {
        match e {
            Error::Config(c) => c
                .issues
                .iter()
                .map(|i| format!("`{}`: {}", i.key, i.message))
                .collect::<Vec<_>>()
                .join("\n"),
            e => panic!("not a config error: {e}"),
        }
    }

    #[test]
    fn keys_are_read_and_default_to_zero() {
        let c = load(
            "length_offset = 0.002\nlength_scale = 1e-3\nlength_poly = 1e-4\nanchor_offset = [0.01, 0.0, -0.02]\ndrift = 2e-6",
            "[measurement]\ntime_lag = 0.03\nframe_rotation = [0.0, 0.0, 0.01]\nframe_translation = [0.1, 0.2, 0.3]\nbody_offset = [0.0, 0.0, 0.05]\n",
        )
        .unwrap();
        let cal = &c.calibration;
        assert_eq!(cal.lengths[0].offset, 0.002);
        assert_eq!(cal.lengths[0].scale, 1e-3);
        assert_eq!(cal.lengths[0].poly, 1e-4);
        assert!(cal.lengths[1].is_identity());
        assert_eq!(cal.drift, vec![2e-6, 0.0]);
        // The anchor offset is in the anchor; the offset is kept for a fit's write-back.
        assert_eq!(c.routes[0].anchor.x, -0.1 + 0.01);
        assert_eq!(c.routes[0].anchor.z, -0.02);
        assert_eq!(cal.anchor_offsets[0], [0.01, 0.0, -0.02]);
        assert_eq!(cal.measurement.time_lag, 0.03);
        assert_eq!(cal.measurement.frame, [0.0, 0.0, 0.01, 0.1, 0.2, 0.3]);
        assert_eq!(cal.measurement.body_offset, [0.0, 0.0, 0.05]);
        let mut l = [2.0, 2.0];
        cal.commanded_lengths(&mut l);
        assert!((l[0] - (2.0 * 1.001 + 4e-4 + 0.002)).abs() < 1e-15, "{l:?}");
        assert_eq!(l[1], 2.0);
        let plain = load("", "").unwrap();
        assert!(!plain.calibration.changes_lengths());
        assert_eq!(plain.calibration.measurement, Default::default());
        assert_eq!(plain.cable.weight_per_length, 0.0);
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = load(
            "length_scale = -1.0\nlength_offset = nan\nanchor_offset = [0.0, inf, 0.0]",
            "[measurement]\ntime_lag = inf\n",
        )
        .unwrap_err();
        let m = messages(e);
        for needle in [
            "cables[0].length_scale`: must be > -1",
            "cables[0].length_offset`: must be a finite number",
            "cables[0].anchor_offset`: must be a finite number",
            "measurement.time_lag`: must be a finite number",
        ] {
            assert!(m.contains(needle), "{needle} not in\n{m}");
        }
        let heavy = TWO.replace(
            "tension_max = 100.0",
            "tension_max = 100.0\nweight_per_length = -0.1",
        );
        let e = Config::from_str_with_sets(&heavy, "c.toml", &[]).unwrap_err();
        assert!(messages(e)
            .contains("cable.weight_per_length`: must be a finite weight >= 0 (N/m), got -0.1"),);
        let e = load("", "[measurement]\ntime_shift = 0.1\n").unwrap_err();
        assert!(messages(e).contains("time_shift"));
    }
}
