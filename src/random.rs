//! The seeded random numbers of `simulate` and of `analyze --uncertainty`: SplitMix64
//! (Steele, Lea and Flood 2014), a 64-bit state advanced by a constant and mixed;
//! portable integer arithmetic, so the same seed gives the same stream everywhere.

/// A SplitMix64 stream, with the uniform and normal variates built on it.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
    /// [`SplitMix64::normal`]'s second value, for its next call.
    spare: Option<f64>,
}

impl SplitMix64 {
    /// A stream from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 {
            state: seed,
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (53 bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `(0, 1)`: the top 53 bits, offset by half a unit so never 0.
    pub fn uniform_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller, the second value kept for the next call).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// Standard normal by Box-Muller's cosine branch alone: one value per two
    /// [`SplitMix64::uniform_open`]s, so that each draw uses a fixed number of the
    /// stream's values (the uncertainty's common random numbers rely on it).
    pub fn normal_cosine(&mut self) -> f64 {
        let (u, v) = (self.uniform_open(), self.uniform_open());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}
