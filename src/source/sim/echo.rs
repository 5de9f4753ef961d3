//! The ping model: what one beam's profile looks like for a wall at a given range and incidence.

use super::{Rng, Scene};

/// Echo and noise levels of the simulated sonar (intensity units 0–255).
#[derive(Debug, Clone, PartialEq)]
pub struct EchoModel {
    /// Mean background level.
    pub background: f64,
    /// Background speckle amplitude (uniform spread above the mean).
    pub speckle: f64,
    /// Peak of the near-field ringing at bin 0.
    pub ringing_peak: f64,
    /// Range over which the ringing decays (m).
    pub ringing_range_m: f64,
    /// Peak of a wall echo at normal incidence.
    pub echo_peak: f64,
    /// Echo width (standard deviation, m).
    pub echo_width_m: f64,
    /// Range jitter of the echo (standard deviation, m): wall roughness.
    pub range_jitter_m: f64,
    /// Strength of the multipath ghost relative to the echo.
    pub ghost_ratio: f64,
    /// Ghost range as a multiple of the wall range.
    pub ghost_range_factor: f64,
    /// Probability that a ping returns no echo at all.
    pub dropout: f64,
}

impl Default for EchoModel {
    fn default() -> Self {
        Self {
            background: 18.0,
            speckle: 22.0,
            ringing_peak: 230.0,
            ringing_range_m: 0.25,
            echo_peak: 200.0,
            echo_width_m: 0.035,
            range_jitter_m: 0.015,
            ghost_ratio: 0.4,
            ghost_range_factor: 1.35,
            dropout: 0.01,
        }
    }
}

impl EchoModel {
    /// One beam's profile from (n, e) at a global bearing.
    pub fn profile(
        &self,
        scene: &Scene,
        n: f64,
        e: f64,
        bearing_deg: f64,
        rng: &mut Rng,
    ) -> Vec<u8> {
        let bl = scene.bin_length_m;
        let mut v: Vec<f64> = (0..scene.bins)
            .map(|b| {
                let r = b as f64 * bl;
                let ring = self.ringing_peak * (-r / (self.ringing_range_m / 3.0)).exp();
                self.background + self.speckle * rng.uniform() + ring
            })
            .collect();
        if rng.uniform() >= self.dropout
            && let Some((r, inc, _)) = scene.ray(n, e, bearing_deg)
        {
            let amp =
                self.echo_peak * inc.to_radians().cos().powf(0.7) * (0.8 + 0.2 * rng.uniform());
            let r = r + self.range_jitter_m * rng.gauss();
            add_echo(&mut v, bl, r, amp, self.echo_width_m);
            add_echo(
                &mut v,
                bl,
                r * self.ghost_range_factor,
                amp * self.ghost_ratio,
                self.echo_width_m * 1.3,
            );
        }
        v.into_iter().map(|x| x.clamp(0.0, 255.0) as u8).collect()
    }
}

fn add_echo(v: &mut [f64], bin_length: f64, range: f64, amp: f64, width_m: f64) {
    let c = range / bin_length;
    let w = (width_m / bin_length).max(0.5);
    let lo = (c - 4.0 * w).floor().max(0.0) as usize;
    let hi = ((c + 4.0 * w).ceil().max(0.0) as usize).min(v.len());
    for (b, x) in v.iter_mut().enumerate().take(hi).skip(lo) {
        let d = (b as f64 - c) / w;
        *x += amp * (-0.5 * d * d).exp();
    }
}
