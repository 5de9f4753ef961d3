//! The ping model: what one beam's profile looks like. The beam is several rays across its width
//! (so an oblique wall spreads in range), echoes weaken with incidence and range, rough walls
//! jitter the range, smooth walls add multipath ghosts behind them, every ping has near-field
//! ringing, speckle and background noise, and some pings drop out.

use serde::{Deserialize, Serialize};

use super::Rng;
use super::scene::{Scene, Segment};

/// Echo and noise levels (intensity units 0–255 at gain 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EchoModel {
    /// Background floor.
    pub background: f64,
    /// Background speckle: uniform spread above the floor.
    pub speckle: f64,
    /// Near-field ringing at bin 0.
    pub ringing_peak: f64,
    /// Range over which the ringing decays (m).
    pub ringing_range_m: f64,
    /// Echo peak at normal incidence, 1 m.
    pub echo_peak: f64,
    /// Echo length (standard deviation, m) before beam spreading.
    pub echo_width_m: f64,
    /// Absorption and spreading (fraction lost per metre).
    pub attenuation_per_m: f64,
    /// Multipath ghost strength behind smooth walls, relative to the echo.
    pub ghost_ratio: f64,
    /// Ghost range as a multiple of the wall range.
    pub ghost_range_factor: f64,
    /// Probability that a ping returns no echo.
    pub dropout: f64,
    /// Rays across the beam.
    pub rays: usize,
}

impl Default for EchoModel {
    fn default() -> Self {
        Self {
            background: 4.0,
            speckle: 14.0,
            ringing_peak: 230.0,
            ringing_range_m: 0.25,
            echo_peak: 190.0,
            echo_width_m: 0.03,
            attenuation_per_m: 0.02,
            ghost_ratio: 0.4,
            ghost_range_factor: 1.35,
            dropout: 0.01,
            rays: 5,
        }
    }
}

impl EchoModel {
    /// One beam's profile from (n, e) at a global bearing, with gain `gain` and beam width.
    #[allow(clippy::too_many_arguments)]
    pub fn profile(
        &self,
        scene: &Scene,
        segs: &[Segment],
        n: f64,
        e: f64,
        bearing_deg: f64,
        rng: &mut Rng,
    ) -> Vec<u8> {
        let s = &scene.sonar;
        let bl = s.bin_length_m();
        let mut v: Vec<f64> = (0..s.bins)
            .map(|b| {
                let r = b as f64 * bl;
                let ring = self.ringing_peak * (-r / (self.ringing_range_m / 3.0)).exp();
                self.background + self.speckle * rng.uniform() + ring
            })
            .collect();
        if rng.uniform() >= self.dropout {
            let rays = self.rays.max(1);
            for k in 0..rays {
                // Offsets across the beam with a Gaussian beam pattern.
                let f = if rays == 1 {
                    0.0
                } else {
                    k as f64 / (rays - 1) as f64 - 0.5
                };
                let w = (-0.5 * (f / 0.3).powi(2)).exp();
                let Some((r, inc, si)) = scene.ray(segs, n, e, bearing_deg + f * s.beam_width_deg)
                else {
                    continue;
                };
                let seg = &segs[si];
                let cos = inc.to_radians().cos();
                let amp = self.echo_peak * s.gain * w / rays as f64
                    * 2.2
                    * cos.powf(0.7)
                    * (1.0 - self.attenuation_per_m).powf(r)
                    * (0.6 + 0.8 * rng.uniform());
                let rr = r + seg.roughness_m * rng.gauss();
                add_echo(&mut v, bl, rr, amp, self.echo_width_m);
                if seg.smooth {
                    add_echo(
                        &mut v,
                        bl,
                        rr * self.ghost_range_factor,
                        amp * self.ghost_ratio,
                        self.echo_width_m * 1.5,
                    );
                }
            }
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
