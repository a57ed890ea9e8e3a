//! The length of a sagging cable: exact catenary and its first order in `w^2`
//! (`w = rho g`, weight per length), the `cable_sag` effect. Extends docs/model.md 2, which
//! takes the free cable as straight.
//!
//! A cable of weight `w` per length hangs between two points a horizontal span `h` and
//! a height `v` apart (chord `L = sqrt(h^2 + v^2)`) with horizontal tension `H`. With
//! `a = H / w` the catenary's arc length is exactly
//!
//! ```text
//! S = sqrt(v^2 + (2 a sinh(h / (2 a)))^2).
//! ```
//!
//! Expanding `2 a sinh(h / 2a) = h + h^3 / (24 a^2) + O(a^-4)` gives
//! `S^2 = L^2 + h^4 / (12 a^2) + ...`, so to first order in `w^2`
//!
//! ```text
//! S - L = w^2 h^4 / (24 H^2 L) = w^2 h^2 L / (24 T^2)
//! ```
//!
//! with `T = H L / h` the tension along the chord (the tension anywhere on the cable
//! differs from it by `O(w L)`, a higher order). A parabola with `y'' = w / H` would
//! give `w^2 h^6 / (24 H^2 L^3)` instead: for an inclined cable (chord angle `alpha`)
//! the catenary has `y'' = (w / H) sqrt(1 + y'^2) = w / (H cos alpha)`, and that factor
//! restores the result above.

/// Exact arc length of a catenary of weight `w` (N/m) and horizontal tension `H` (N)
/// between points a horizontal span `h` and a height `v` apart (m).
pub fn catenary_length(w: f64, horizontal_tension: f64, h: f64, v: f64) -> f64 {
    if w <= 0.0 || h <= 0.0 {
        return (h * h + v * v).sqrt();
    }
    let a = horizontal_tension / w;
    let x = 2.0 * a * (h / (2.0 * a)).sinh();
    (v * v + x * x).sqrt()
}

/// First-order sag lengthening `S - L = w^2 h^2 L / (24 T^2)` of a cable with chord
/// length `L`, horizontal span `h`, tension `T` along the chord and weight `w` per
/// length. Zero for a slack or compressed cable (`T <= 0`), where the expansion fails.
pub fn sag_lengthening(w: f64, tension: f64, h: f64, chord: f64) -> f64 {
    if tension <= 0.0 {
        return 0.0;
    }
    w * w * h * h * chord / (24.0 * tension * tension)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_matches_the_exact_catenary() {
        // A SCAMPI-like cable: 9 m, 0.1 N/m, 15 N; and inclined and horizontal cases.
        for &(h, v, t, w) in &[
            (6.9f64, 6.2f64, 15.0f64, 0.1035f64),
            (2.0, 0.0, 20.0, 0.5),
            (1.0, 3.0, 10.0, 0.3),
            (5.0, -2.0, 8.0, 0.2),
        ] {
            let chord = (h * h + v * v).sqrt();
            let big_h = t * h / chord;
            let exact = catenary_length(w, big_h, h, v) - chord;
            let approx = sag_lengthening(w, t, h, chord);
            // The next order is (w L / T)^2 relative.
            let rel = (approx - exact).abs() / exact;
            let bound = 2.0 * (w * chord / t).powi(2);
            assert!(
                rel < bound,
                "h {h} v {v}: exact {exact} approx {approx} rel {rel}"
            );
            assert!(exact > 0.0);
        }
        // Halving w quarters the lengthening (first order in w^2).
        let e1 = catenary_length(0.2, 10.0, 3.0, 1.0) - 10f64.sqrt();
        let e2 = catenary_length(0.1, 10.0, 3.0, 1.0) - 10f64.sqrt();
        assert!((e1 / e2 - 4.0).abs() < 1e-3, "{}", e1 / e2);
    }

    #[test]
    fn no_weight_is_the_chord() {
        assert_eq!(catenary_length(0.0, 5.0, 3.0, 4.0), 5.0);
        assert_eq!(sag_lengthening(0.1, 0.0, 3.0, 5.0), 0.0);
    }
}
