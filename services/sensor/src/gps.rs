//! The simulated GPS receiver (`[gps]`, [`padnav_config::Gps`]): fixes of the true IMU
//! position and velocity (the antenna is taken at the IMU) through the error model of
//! `[gps]` — white position and velocity noise and a first-order Gauss-Markov position
//! bias per axis of the true position's NED, drawn at every fix epoch from the run's seed
//! on their own stream, with outage windows (no-fix messages) — published on `gps/fix`
//! `latency_s` after their epoch.
//!
//! The fix epochs are the IMU samples `k` with `k ≡ 0 (mod imu.rate_hz / gps.rate_hz)`,
//! from power-on (sample 0): a receiver that has its fix before the countdown, as a
//! launch vehicle's does (the pad's fixes show the pad's survey to the GPS's accuracy). A
//! fix waits in a fixed ring ([`padnav_config::gps::MAX_PENDING_FIXES`]) until its
//! publication sample: the 100 Hz step allocates nothing.

use crate::truth::TruthState;
use nalgebra::Vector3;
use padnav_config::gps::MAX_PENDING_FIXES;
use padnav_frames::earth::{c_n_e, ecef_to_geodetic};
use padnav_messages::status::GpsFixQuality;
use padnav_messages::{GpsFix, Header, Message};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The GPS draws' own seed stream (the IMU's, the theodolite's and the GPS's are apart).
pub const STREAM_GPS: u64 = 0x94d0_49bb_1331_11eb;

/// The simulated receiver.
pub struct GpsSim {
    every: u64,
    latency_samples: u64,
    dt_ns: i64,
    sigma_w_m: f64,
    sigma_v_mps: f64,
    sigma_b_m: f64,
    phi: f64,
    satellites: u32,
    outages: Vec<[f64; 2]>,
    rng: ChaCha8Rng,
    bias_ned_m: Option<Vector3<f64>>,
    /// Pending fixes and the sample each is published at, oldest first.
    ring: [(u64, GpsFix); MAX_PENDING_FIXES],
    head: usize,
    len: usize,
    /// Fixes published so far (the next one's `header.seq`).
    published: u64,
    /// The last fix's error against the truth (ECEF position m, ECEF velocity m/s), for
    /// tests.
    last_error: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl GpsSim {
    /// The receiver of a validated `[gps]`, at the IMU rate `imu_rate_hz`, seeded by `seed`.
    pub fn new(cfg: &padnav_config::Gps, imu_rate_hz: f64, seed: u64) -> GpsSim {
        let every = (imu_rate_hz / cfg.rate_hz).round().max(1.0) as u64;
        let dt_s = 1.0 / imu_rate_hz;
        // published with the first sample at or after epoch + latency
        let latency_samples = (cfg.latency_s / dt_s - 1e-9).ceil().max(0.0) as u64;
        let fix_dt_s = every as f64 * dt_s;
        GpsSim {
            every,
            latency_samples,
            dt_ns: (1e9 / imu_rate_hz).round() as i64,
            sigma_w_m: cfg.position_noise_m,
            sigma_v_mps: cfg.velocity_noise_mps,
            sigma_b_m: cfg.position_bias_m,
            phi: (-fix_dt_s / cfg.position_bias_tau_s).exp(),
            satellites: cfg.satellites,
            outages: cfg.outages.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ STREAM_GPS),
            bias_ned_m: None,
            ring: [(0, GpsFix::default()); MAX_PENDING_FIXES],
            head: 0,
            len: 0,
            published: 0,
            last_error: None,
        }
    }

    /// The error of the last fix made (position, velocity; ECEF), `None` before the first
    /// or when it was a no-fix.
    pub fn last_error(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.last_error
    }

    fn normal3(&mut self, sigma: f64) -> Vector3<f64> {
        let mut n = || -> f64 { StandardNormal.sample(&mut self.rng) };
        Vector3::new(n(), n(), n()) * sigma
    }

    /// The fix of epoch sample `k` from the truth at it.
    fn make_fix(&mut self, k: u64, truth: &TruthState) -> GpsFix {
        // every epoch draws its 9 normals, outage or not: later fixes do not depend on it
        let n_b = self.normal3(1.0);
        let w = self.normal3(self.sigma_w_m);
        let u = self.normal3(self.sigma_v_mps);
        let b = match self.bias_ned_m {
            None => n_b * self.sigma_b_m,
            Some(b) => b * self.phi + n_b * ((1.0 - self.phi * self.phi).sqrt() * self.sigma_b_m),
        };
        self.bias_ned_m = Some(b);
        let t_ns = k as i64 * self.dt_ns;
        let t_s = t_ns as f64 * 1e-9;
        let mut m = GpsFix {
            header: Header::valid(0, k, t_ns),
            t_fix_ns: t_ns,
            ..Default::default()
        };
        if self.outages.iter().any(|o| t_s >= o[0] && t_s < o[1]) {
            m.quality = GpsFixQuality::NoFix as u32;
            m.pos_sigma_ned_m = [f64::INFINITY; 3];
            m.vel_sigma_ned_mps = [f64::INFINITY; 3];
            self.last_error = None;
            return m;
        }
        let g = ecef_to_geodetic(&truth.r_e_m);
        let c = c_n_e(g.lat_rad, g.lon_rad);
        let dr = c * (b + w);
        let dv = c * u;
        let r = truth.r_e_m + dr;
        let v = truth.v_e_mps + dv;
        let gf = ecef_to_geodetic(&r);
        let v_ned = c_n_e(gf.lat_rad, gf.lon_rad).transpose() * v;
        self.last_error = Some((dr, dv));
        let s_r = self.sigma_w_m.hypot(self.sigma_b_m);
        m.quality = GpsFixQuality::Fix3d as u32;
        m.satellites = self.satellites;
        m.r_e_m = r.into();
        m.lat_rad = gf.lat_rad;
        m.lon_rad = gf.lon_rad;
        m.h_m = gf.h_m;
        m.v_e_mps = v.into();
        m.v_ned_mps = v_ned.into();
        m.pos_sigma_ned_m = [s_r; 3];
        m.vel_sigma_ned_mps = [self.sigma_v_mps; 3];
        m
    }

    /// One IMU sample `k` with the truth at it: makes the epoch's fix (if `k` is one) and
    /// returns the fix due for publication at `k`, if any (one at most: epochs are at
    /// least 5 samples apart).
    pub fn step(&mut self, k: u64, truth: &TruthState) -> Option<GpsFix> {
        if k.is_multiple_of(self.every) && self.len < MAX_PENDING_FIXES {
            let mut m = self.make_fix(k, truth);
            m.seal();
            let at = (self.head + self.len) % MAX_PENDING_FIXES;
            self.ring[at] = (k + self.latency_samples, m);
            self.len += 1;
        }
        if self.len > 0 && self.ring[self.head].0 <= k {
            let (_, mut m) = self.ring[self.head];
            self.head = (self.head + 1) % MAX_PENDING_FIXES;
            self.len -= 1;
            m.header.seq = self.published;
            self.published += 1;
            m.seal();
            return Some(m);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use padnav_frames::earth::{geodetic_to_ecef, Geodetic};

    fn still_truth() -> TruthState {
        let site = Geodetic {
            lat_rad: 34.43_f64.to_radians(),
            lon_rad: 127.53_f64.to_radians(),
            h_m: 10.0,
        };
        TruthState {
            t_s: 0.0,
            r_e_m: geodetic_to_ecef(&site),
            v_e_mps: Vector3::zeros(),
            a_e_mps2: Vector3::zeros(),
            c_b_e: Matrix3::identity(),
            f_b_mps2: Vector3::zeros(),
        }
    }

    /// The error model's statistics over 20,000 fixes at 10 Hz with a 1 s bias correlation
    /// time (so that the sample has many independent bias values): per axis, the position
    /// error's variance is σw² + σb², its lag-1 covariance φσb² (φ = exp(−0.1/1)), the
    /// velocity error's variance σv²; every fix is published `latency_s` after its epoch,
    /// with geodetic, ECEF and NED consistent; an outage publishes no-fix messages.
    #[test]
    fn fixes_follow_the_error_model_latency_and_outages() {
        let cfg = padnav_config::Gps {
            rate_hz: 10.0,
            latency_s: 0.1,
            position_noise_m: 10.0,
            velocity_noise_mps: 0.1,
            position_bias_m: 20.0,
            position_bias_tau_s: 1.0,
            outages: vec![[100.0, 110.0]],
            ..Default::default()
        };
        let mut g = GpsSim::new(&cfg, 100.0, 7);
        let truth = still_truth();
        let tg = ecef_to_geodetic(&truth.r_e_m);
        let c_e_n = c_n_e(tg.lat_rad, tg.lon_rad).transpose();
        let mut pos: Vec<Vector3<f64>> = Vec::new();
        let mut vel: Vec<Vector3<f64>> = Vec::new();
        let mut no_fix = 0;
        let n_samples = 200_000u64;
        for k in 0..=n_samples {
            let Some(m) = g.step(k, &truth) else {
                continue;
            };
            // published 10 samples (0.1 s) after its epoch, epochs every 10 samples
            assert_eq!(m.header.sample_seq + 10, k);
            assert_eq!(m.header.sample_seq % 10, 0);
            assert!(m.crc_ok());
            let t = m.t_fix_ns as f64 * 1e-9;
            if (100.0..110.0).contains(&t) {
                assert_eq!(m.quality, GpsFixQuality::NoFix as u32);
                assert!(m.pos_sigma_ned_m.iter().all(|s| s.is_infinite()));
                no_fix += 1;
                continue;
            }
            assert_eq!(m.quality, GpsFixQuality::Fix3d as u32);
            let r = Vector3::from(m.r_e_m);
            let back = geodetic_to_ecef(&Geodetic {
                lat_rad: m.lat_rad,
                lon_rad: m.lon_rad,
                h_m: m.h_m,
            });
            assert!((back - r).norm() < 1e-3, "geodetic and ECEF agree");
            let v_ned = c_n_e(m.lat_rad, m.lon_rad).transpose() * Vector3::from(m.v_e_mps);
            assert!((v_ned - Vector3::from(m.v_ned_mps)).norm() < 1e-9);
            pos.push(c_e_n * (r - truth.r_e_m));
            vel.push(c_e_n * Vector3::from(m.v_e_mps));
        }
        // 100 epochs in [100, 110) s
        assert_eq!(no_fix, 100);
        let n = pos.len() as f64;
        let phi = (-0.1_f64).exp();
        for i in 0..3 {
            let var: f64 = pos.iter().map(|p| p[i] * p[i]).sum::<f64>() / n;
            // σw² + σb² = 500 m²; the estimate's sd ≈ √(2σb⁴(1+φ²)/((1−φ²)N) + 2σw⁴/N)
            // = 13 m² at N = 20,000: 5σ = 65 m²
            assert!((var - 500.0).abs() < 65.0, "axis {i}: variance {var} m²");
            let lag1: f64 = pos.windows(2).map(|w| w[0][i] * w[1][i]).sum::<f64>() / (n - 1.0);
            // φσb² = 362 m², the same sd: 5σ = 65 m²
            assert!(
                (lag1 - phi * 400.0).abs() < 65.0,
                "axis {i}: lag-1 covariance {lag1} m²"
            );
            let vv: f64 = vel.iter().map(|v| v[i] * v[i]).sum::<f64>() / n;
            // σv² = 0.01 m²/s²; sd √(2/N)·σv² = 1e-4: 5σ = 5e-4
            assert!((vv - 0.01).abs() < 5e-4, "axis {i}: velocity variance {vv}");
        }
    }

    #[test]
    fn the_draws_do_not_depend_on_an_outage() {
        let a = padnav_config::Gps::default();
        let b = padnav_config::Gps {
            outages: vec![[3.0, 8.0]],
            ..Default::default()
        };
        let (mut ga, mut gb) = (GpsSim::new(&a, 100.0, 3), GpsSim::new(&b, 100.0, 3));
        let truth = still_truth();
        for k in 0..2000 {
            let (fa, fb) = (ga.step(k, &truth), gb.step(k, &truth));
            if let (Some(fa), Some(fb)) = (fa, fb) {
                let t = fb.t_fix_ns as f64 * 1e-9;
                if !(3.0..8.0).contains(&t) {
                    assert_eq!(fa.r_e_m, fb.r_e_m, "fix at {t} s");
                }
            }
        }
    }
}
