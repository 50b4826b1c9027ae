//! The EKF against a small truth simulator: a rigid body with full attitude (yaw included),
//! thrust along body z, linear drag, a 1 kHz integrator, and IMU (200 Hz, averaged over its
//! interval, with noise and bias), flow (50 Hz, body axes, noise growing with height) and
//! downward range (50 Hz) generated from it with a seeded deterministic RNG.
//!
//! Scenarios: convergence from wrong initial states, steady hover, pitch-forward
//! acceleration with a turn, range outliers and floor steps, NaN and bad-dt injection.
//! RMS errors are printed (`cargo test --test estimator_flight -- --nocapture`).
#![allow(clippy::needless_range_loop)] // 3x3 and 9x9 matrix loops read as the formulas

use subt_core::estimator::{
    Ekf, EstimatorSettings, FlowFrame, PredictOutcome, Prior, Rejection, UpdateOutcome, N_STATES,
};

// ---------------------------------------------------------------- deterministic RNG
use subt_core::rng::SplitMix64 as Rng;

/// Box-Muller normals from the shared SplitMix64 (`subt_core::rng`).
trait Normal {
    /// A standard normal sample.
    fn normal(&mut self) -> f64;
}

impl Normal for Rng {
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

// ---------------------------------------------------------------- truth rigid body
type M3 = [[f64; 3]; 3];

fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    o
}

fn mat_vec(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

fn mat_t_vec(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2])
}

/// `exp([w]x)` by Rodrigues.
fn so3_exp(w: &[f64; 3]) -> M3 {
    let th = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if th < 1e-15 {
        return r;
    }
    let k = [w[0] / th, w[1] / th, w[2] / th];
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let kx2 = mat_mul(&kx, &kx);
    let (s, c) = th.sin_cos();
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += s * kx[i][j] + (1.0 - c) * kx2[i][j];
        }
    }
    r
}

/// ZYX Euler angles `(phi, theta, psi)` of `R_wb = R_z(psi) R_y(theta) R_x(phi)`.
fn euler(r: &M3) -> (f64, f64, f64) {
    (
        r[2][1].atan2(r[2][2]),
        -r[2][0].clamp(-1.0, 1.0).asin(),
        r[1][0].atan2(r[0][0]),
    )
}

fn euler_to_r(phi: f64, theta: f64, psi: f64) -> M3 {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sy, cy) = psi.sin_cos();
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]];
    mat_mul(&rz, &mat_mul(&ry, &rx))
}

const G_TRUE: f64 = 9.81;
const DRAG: [f64; 3] = [0.1, 0.1, 0.2];

/// What the flight profile asks of the truth controller.
#[derive(Clone, Copy)]
struct Command {
    roll_rad: f64,
    pitch_rad: f64,
    yaw_rate_rps: f64,
    z_m: f64,
}

struct Truth {
    p: [f64; 3],
    v: [f64; 3],
    r: M3,
}

impl Truth {
    /// Body rates and thrust from the command (true-state attitude and altitude loops).
    fn control(&self, cmd: &Command) -> ([f64; 3], f64) {
        let (phi, theta, _) = euler(&self.r);
        let dphi = 4.0 * (cmd.roll_rad - phi);
        let dtheta = 4.0 * (cmd.pitch_rad - theta);
        let dpsi = cmd.yaw_rate_rps;
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let w = [
            dphi - dpsi * st,
            dtheta * cp + dpsi * sp * ct,
            -dtheta * sp + dpsi * cp * ct,
        ];
        let az = 4.0 * (cmd.z_m - self.p[2]) - 3.0 * self.v[2];
        let thrust = (G_TRUE + az + DRAG[2] * self.v[2]) / (cp * ct);
        (w, thrust)
    }

    /// Specific force in body axes: thrust minus drag (what an accelerometer reads).
    fn specific_force(&self, thrust: f64) -> [f64; 3] {
        let drag_w = [0, 1, 2].map(|i| -DRAG[i] * self.v[i]);
        let drag_b = mat_t_vec(&self.r, &drag_w);
        [drag_b[0], drag_b[1], thrust + drag_b[2]]
    }

    fn step(&mut self, w: &[f64; 3], f_b: &[f64; 3], dt: f64) {
        let a_w = mat_vec(&self.r, f_b);
        for i in 0..3 {
            self.v[i] += (a_w[i] - if i == 2 { G_TRUE } else { 0.0 }) * dt;
            self.p[i] += self.v[i] * dt;
        }
        self.r = mat_mul(&self.r, &so3_exp(&[w[0] * dt, w[1] * dt, w[2] * dt]));
    }

    /// `[z, vx, vy, vz, phi, theta]` in the estimator's frames (yaw-aligned velocity).
    fn model_state(&self, floor_m: f64) -> [f64; 6] {
        let (phi, theta, psi) = euler(&self.r);
        let (sy, cy) = psi.sin_cos();
        [
            self.p[2] - floor_m,
            cy * self.v[0] + sy * self.v[1],
            -sy * self.v[0] + cy * self.v[1],
            self.v[2],
            phi,
            theta,
        ]
    }
}

// ---------------------------------------------------------------- scenario runner
struct Scenario {
    seed: u64,
    duration_s: f64,
    start: Truth,
    profile: fn(f64) -> Command,
    /// Floor height under world `(x, y)`.
    floor: fn(f64, f64) -> f64,
    /// Probability that a range reading is replaced by a spike.
    range_spike_prob: f64,
    /// Every n-th sample of each sensor (and IMU) replaced by NaN / a bad dt.
    poison_every: Option<usize>,
    /// At this time, one absurd (but finite and in-range) gyro sample of 30 rad/s over 0.1 s.
    kick_at_s: Option<f64>,
    /// The IMU stops during `[t0, t1)`: the filter is not propagated (nor told).
    imu_outage_s: Option<(f64, f64)>,
    /// `(truth steps per IMU sample, IMU samples per flow/range reading)`.
    rates: (usize, usize),
    flow_frame: FlowFrame,
    prior: Prior,
}

fn hover_start(z: f64) -> Truth {
    Truth {
        p: [0.0, 0.0, z],
        v: [0.0; 3],
        r: euler_to_r(0.0, 0.0, 0.3),
    }
}

fn flat(_x: f64, _y: f64) -> f64 {
    0.0
}

fn hover_profile(_t: f64) -> Command {
    Command {
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rate_rps: 0.0,
        z_m: 1.0,
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            seed: 1,
            duration_s: 20.0,
            start: hover_start(1.0),
            profile: hover_profile,
            floor: flat,
            range_spike_prob: 0.0,
            poison_every: None,
            kick_at_s: None,
            imu_outage_s: None,
            rates: (IMU_DIV, AIDING_DIV),
            flow_frame: FlowFrame::Body,
            prior: Prior {
                z_m: 1.0,
                ..Default::default()
            },
        }
    }
}

// Sensor truth parameters (deliberately not the filter's defaults).
const GYRO_BIAS: [f64; 3] = [0.01, -0.008, 0.005];
const ACCEL_BIAS: [f64; 3] = [0.03, -0.02, 0.15];
const GYRO_DENSITY: f64 = 0.001;
const ACCEL_DENSITY: f64 = 0.05;
const RANGE_STD: f64 = 0.02;
const TRUTH_HZ: usize = 1000;
const IMU_DIV: usize = 5; // 200 Hz by default
const AIDING_DIV: usize = 4; // flow and range every 4th IMU sample (50 Hz) by default

/// One row of the log, at the IMU rate.
#[derive(Clone, Copy)]
struct Row {
    t: f64,
    truth: [f64; 6],
    est: [f64; 6],
    var: [f64; N_STATES],
    /// Floor height under the vehicle [m] (truth `z` is above the nominal floor, 0).
    floor_m: f64,
}

#[derive(Default, Debug)]
struct Counts {
    predict_rejected: usize,
    flow_fused: usize,
    flow_gated: usize,
    flow_rejected: usize,
    flow_reinit: usize,
    range_fused: usize,
    range_gated: usize,
    range_rejected: usize,
    range_reinit: usize,
    resets: usize,
    spikes: usize,
}

struct Log {
    rows: Vec<Row>,
    counts: Counts,
    /// Time of each range re-initialization.
    reinit_t: Vec<f64>,
}

impl Log {
    /// RMS error of model-state component `i` over `t in [t0, t1]`.
    fn rms(&self, i: usize, t0: f64, t1: f64) -> f64 {
        let (mut s, mut n) = (0.0, 0usize);
        for r in self.rows.iter().filter(|r| r.t >= t0 && r.t <= t1) {
            s += (r.est[i] - r.truth[i]).powi(2);
            n += 1;
        }
        (s / n as f64).sqrt()
    }

    fn max_err(&self, i: usize, t0: f64, t1: f64) -> f64 {
        self.rows
            .iter()
            .filter(|r| r.t >= t0 && r.t <= t1)
            .map(|r| (r.est[i] - r.truth[i]).abs())
            .fold(0.0, f64::max)
    }

    fn at(&self, t: f64) -> &Row {
        self.rows.iter().find(|r| r.t >= t).unwrap()
    }

    /// Mean of `error^2 / variance` per model state over `[t0, t1]` (about 1 if consistent).
    fn nees(&self, t0: f64, t1: f64) -> [f64; 6] {
        let rows: Vec<&Row> = self.rows.iter().filter(|r| r.t >= t0 && r.t <= t1).collect();
        [0, 1, 2, 3, 4, 5].map(|i| {
            rows.iter()
                .map(|r| (r.est[i] - r.truth[i]).powi(2) / r.var[i])
                .sum::<f64>()
                / rows.len() as f64
        })
    }

    fn report(&self, name: &str, t0: f64, t1: f64) {
        let n = ["z", "vx", "vy", "vz", "phi", "theta"];
        let parts: Vec<String> = (0..6)
            .map(|i| format!("{}={:.4}", n[i], self.rms(i, t0, t1)))
            .collect();
        println!(
            "RMS {name} [{t0:.0}, {t1:.0}] s: {}  ({:?})",
            parts.join(" "),
            self.counts
        );
    }
}

fn fly(sc: &Scenario, settings: &EstimatorSettings) -> Log {
    let mut rng = Rng(sc.seed);
    let mut truth = Truth {
        p: sc.start.p,
        v: sc.start.v,
        r: sc.start.r,
    };
    let mut ekf = Ekf::new(settings, 9.8).unwrap();
    ekf.reset(&sc.prior).unwrap();
    let dt = 1.0 / TRUTH_HZ as f64;
    let (imu_div, aiding_div) = sc.rates;
    let imu_dt = dt * imu_div as f64;
    let steps = (sc.duration_s * TRUTH_HZ as f64).round() as usize;
    let mut log = Log {
        rows: Vec::with_capacity(steps / imu_div + 1),
        counts: Counts::default(),
        reinit_t: Vec::new(),
    };
    let (mut w_acc, mut f_acc) = ([0.0; 3], [0.0; 3]);
    let mut imu_count = 0usize;
    let poison = |k: usize| sc.poison_every.is_some_and(|n| (k + 1).is_multiple_of(n));
    for k in 0..steps {
        let t = k as f64 * dt;
        let cmd = (sc.profile)(t);
        let (w, thrust) = truth.control(&cmd);
        let f_b = truth.specific_force(thrust);
        for i in 0..3 {
            w_acc[i] += w[i] / imu_div as f64;
            f_acc[i] += f_b[i] / imu_div as f64;
        }
        truth.step(&w, &f_b, dt);
        if !(k + 1).is_multiple_of(imu_div) {
            continue;
        }
        // IMU sample over the last interval.
        let gs = GYRO_DENSITY / imu_dt.sqrt();
        let as_ = ACCEL_DENSITY / imu_dt.sqrt();
        let mut gyro = [0, 1, 2].map(|i| w_acc[i] + GYRO_BIAS[i] + gs * rng.normal());
        let accel = [0, 1, 2].map(|i| f_acc[i] + ACCEL_BIAS[i] + as_ * rng.normal());
        w_acc = [0.0; 3];
        f_acc = [0.0; 3];
        imu_count += 1;
        let mut imu_dt_fed = imu_dt;
        if poison(imu_count) {
            // Alternate between a NaN gyro and a bad dt; the sample is lost either way.
            if (imu_count / sc.poison_every.unwrap()).is_multiple_of(2) {
                gyro[1] = f64::NAN;
            } else {
                imu_dt_fed = -imu_dt;
            }
        }
        if sc.kick_at_s.is_some_and(|tk| (t - tk).abs() < 0.5 * imu_dt) {
            let out = ekf.predict([0.0, 30.0, 0.0], accel, 0.1);
            assert!(matches!(out, PredictOutcome::Reset(_)), "{out:?}");
            log.reinit_t.push(t);
        }
        let in_outage = sc.imu_outage_s.is_some_and(|(t0, t1)| t >= t0 && t < t1);
        match if in_outage {
            PredictOutcome::Propagated
        } else {
            ekf.predict(gyro, accel, imu_dt_fed)
        } {
            PredictOutcome::Propagated => {}
            PredictOutcome::Rejected(_) => log.counts.predict_rejected += 1,
            PredictOutcome::Reset(_) => log.counts.resets += 1,
        }
        let floor = (sc.floor)(truth.p[0], truth.p[1]);
        if imu_count.is_multiple_of(aiding_div) {
            let aid_k = imu_count / aiding_div;
            // Flow.
            let v_b = mat_t_vec(&truth.r, &truth.v);
            let (_, _, psi) = euler(&truth.r);
            let (sy, cy) = psi.sin_cos();
            let v_meas_frame = match sc.flow_frame {
                FlowFrame::Body => [v_b[0], v_b[1]],
                FlowFrame::Heading => [
                    cy * truth.v[0] + sy * truth.v[1],
                    -sy * truth.v[0] + cy * truth.v[1],
                ],
            };
            let height = truth.p[2] - floor;
            let std = 0.03 + 0.04 * height;
            let mut flow = [
                v_meas_frame[0] + std * rng.normal(),
                v_meas_frame[1] + std * rng.normal(),
            ];
            if poison(aid_k) {
                flow[0] = f64::NAN;
            }
            count_flow(&mut log.counts, ekf.update_flow(flow, std));
            // Range along body -z to the floor below.
            let tilt_cos = truth.r[2][2];
            let mut range = height / tilt_cos + RANGE_STD * rng.normal();
            if sc.range_spike_prob > 0.0 && rng.uniform() < sc.range_spike_prob {
                range = 0.05 + rng.uniform() * 3.0;
                log.counts.spikes += 1;
            }
            if poison(aid_k + 1) {
                range = f64::NAN;
            }
            let out = ekf.update_range_down(range);
            if out == UpdateOutcome::Reinitialized {
                log.reinit_t.push(t);
            }
            count_range(&mut log.counts, out);
        }
        let e = ekf.estimate();
        let est = e.model_state();
        assert!(
            est.iter().chain(e.variance.iter()).all(|v| v.is_finite()),
            "non-finite at t={t}"
        );
        log.rows.push(Row {
            t: t + dt,
            truth: truth.model_state(0.0),
            floor_m: floor,
            est,
            var: e.variance,
        });
        let p = ekf.covariance();
        if imu_count.is_multiple_of(200) {
            assert!(
                symmetric_positive(&p),
                "covariance lost symmetry/definiteness at t={t}"
            );
        }
    }
    log
}

fn count_flow(c: &mut Counts, o: UpdateOutcome) {
    match o {
        UpdateOutcome::Fused { .. } => c.flow_fused += 1,
        UpdateOutcome::Gated { .. } => c.flow_gated += 1,
        UpdateOutcome::Rejected(_) => c.flow_rejected += 1,
        UpdateOutcome::Reinitialized => c.flow_reinit += 1,
        UpdateOutcome::Reset(_) => c.resets += 1,
    }
}

fn count_range(c: &mut Counts, o: UpdateOutcome) {
    match o {
        UpdateOutcome::Fused { .. } => c.range_fused += 1,
        UpdateOutcome::Gated { .. } => c.range_gated += 1,
        UpdateOutcome::Rejected(_) => c.range_rejected += 1,
        UpdateOutcome::Reinitialized => c.range_reinit += 1,
        UpdateOutcome::Reset(_) => c.resets += 1,
    }
}

/// Symmetric, and a Cholesky factorization exists.
fn symmetric_positive(p: &[[f64; N_STATES]; N_STATES]) -> bool {
    let mut l = [[0.0; N_STATES]; N_STATES];
    for i in 0..N_STATES {
        for j in 0..N_STATES {
            if p[i][j] != p[j][i] {
                return false;
            }
        }
    }
    for j in 0..N_STATES {
        let d = p[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in (j + 1)..N_STATES {
            l[i][j] = (p[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    true
}

const Z: usize = 0;
const VX: usize = 1;
const VY: usize = 2;
const VZ: usize = 3;
const PHI: usize = 4;
const THETA: usize = 5;

// ---------------------------------------------------------------- scenarios
#[test]
fn hover_converges_from_wrong_initial_states() {
    let settings = EstimatorSettings::default();
    let priors = [
        Prior {
            z_m: 0.3,
            v_body_mps: [0.4, -0.3, 0.2],
            roll_rad: 0.08,
            pitch_rad: -0.1,
        },
        Prior {
            z_m: 2.0,
            v_body_mps: [-0.5, 0.5, -0.3],
            roll_rad: -0.15,
            pitch_rad: 0.15,
        },
        Prior::default(),
    ];
    for (n, prior) in priors.iter().enumerate() {
        let sc = Scenario {
            seed: 10 + n as u64,
            duration_s: 30.0,
            prior: *prior,
            ..Default::default()
        };
        let log = fly(&sc, &settings);
        log.report(&format!("converge#{n}"), 10.0, 30.0);
        assert_eq!(log.counts.resets, 0);
        // Converged within 5 s ...
        let r = log.at(5.0);
        assert!(
            (r.est[Z] - r.truth[Z]).abs() < 0.05,
            "z at 5 s: {} vs {}",
            r.est[Z],
            r.truth[Z]
        );
        for i in [PHI, THETA] {
            assert!(
                (r.est[i] - r.truth[i]).abs() < 0.02,
                "att[{i}] at 5 s: {}",
                r.est[i] - r.truth[i]
            );
        }
        // ... and stays tight in steady hover.
        assert!(log.rms(Z, 10.0, 30.0) < 0.02, "z rms {}", log.rms(Z, 10.0, 30.0));
        // Velocity is limited by the sensors (flow ~0.07 m/s, range 2 cm, both at 50 Hz).
        for i in [VX, VY, VZ] {
            assert!(
                log.rms(i, 10.0, 30.0) < 0.045,
                "v[{i}] rms {}",
                log.rms(i, 10.0, 30.0)
            );
        }
        for i in [PHI, THETA] {
            assert!(
                log.rms(i, 10.0, 30.0) < 0.006,
                "att[{i}] rms {}",
                log.rms(i, 10.0, 30.0)
            );
        }
        // The reported uncertainty shrank from the prior.
        let last = log.rows.last().unwrap();
        assert!(
            last.var[Z].sqrt() < 0.03 && last.var[PHI].sqrt() < 0.02,
            "{:?}",
            last.var
        );
    }
}

fn pitch_forward_profile(t: f64) -> Command {
    // Hover 5 s, pitch forward 0.15 rad for 3 s, cruise level, turn left at 0.5 rad/s with a
    // little roll, then brake.
    let (roll, pitch, yaw_rate) = match t {
        t if t < 5.0 => (0.0, 0.0, 0.0),
        t if t < 8.0 => (0.0, 0.15, 0.0),
        t if t < 11.0 => (0.0, 0.0, 0.0),
        t if t < 14.0 => (-0.05, 0.03, 0.5),
        t if t < 17.0 => (0.0, -0.12, 0.0),
        _ => (0.0, 0.0, 0.0),
    };
    Command {
        roll_rad: roll,
        pitch_rad: pitch,
        yaw_rate_rps: yaw_rate,
        z_m: 1.0,
    }
}

#[test]
fn pitch_forward_acceleration_grows_vx() {
    let settings = EstimatorSettings::default();
    for frame in [FlowFrame::Body, FlowFrame::Heading] {
        let sc = Scenario {
            seed: 3,
            duration_s: 22.0,
            profile: pitch_forward_profile,
            flow_frame: frame,
            ..Default::default()
        };
        let s = EstimatorSettings {
            flow_frame: frame,
            ..settings.clone()
        };
        let log = fly(&sc, &s);
        log.report(&format!("pitch-forward ({frame:?} flow)"), 5.0, 22.0);
        // Consistency: the reported variance covers the actual error (the filter's noise is
        // deliberately above the truth's, so this is below 1, but not by orders of magnitude).
        let nees = log.nees(5.0, 22.0);
        println!("NEES per state [z, vx, vy, vz, phi, theta]: {nees:.2?}");
        assert!(nees.iter().all(|n| *n > 0.05 && *n < 3.0), "{nees:?}");
        assert_eq!(log.counts.resets, 0);
        // vx grows during the pitch phase, by about g tan(0.15) ~ 1.5 m/s^2 less drag.
        let (a, b) = (log.at(5.5), log.at(8.0));
        assert!(
            b.truth[VX] - a.truth[VX] > 3.0,
            "truth vx {} -> {}",
            a.truth[VX],
            b.truth[VX]
        );
        assert!(
            b.est[VX] - a.est[VX] > 3.0,
            "est vx {} -> {}",
            a.est[VX],
            b.est[VX]
        );
        let mut prev = f64::NEG_INFINITY;
        for r in log.rows.iter().filter(|r| r.t > 5.6 && r.t < 8.0).step_by(40) {
            assert!(r.est[VX] > prev, "vx estimate not growing at {}", r.t);
            prev = r.est[VX];
        }
        for i in [VX, VY, VZ] {
            assert!(
                log.rms(i, 5.0, 22.0) < 0.08,
                "v[{i}] rms {}",
                log.rms(i, 5.0, 22.0)
            );
            assert!(
                log.max_err(i, 5.0, 22.0) < 0.3,
                "v[{i}] max {}",
                log.max_err(i, 5.0, 22.0)
            );
        }
        assert!(log.rms(Z, 5.0, 22.0) < 0.03, "z rms {}", log.rms(Z, 5.0, 22.0));
        for i in [PHI, THETA] {
            assert!(
                log.rms(i, 5.0, 22.0) < 0.015,
                "att[{i}] rms {}",
                log.rms(i, 5.0, 22.0)
            );
        }
    }
}

fn cruise_profile(t: f64) -> Command {
    Command {
        roll_rad: 0.0,
        pitch_rad: if t < 2.0 { 0.05 } else { 0.01 },
        yaw_rate_rps: 0.0,
        z_m: 1.0,
    }
}

/// A 0.3 m box on the floor between world x = 6 and 6.5 m (about 0.5 s of flight at 1 m/s),
/// and from x = 14 m on a floor 0.4 m higher for good.
fn floor_with_box_and_step(x: f64, _y: f64) -> f64 {
    if (6.0..6.5).contains(&x) {
        0.3
    } else if x >= 14.0 {
        0.4
    } else {
        0.0
    }
}

#[test]
fn range_spikes_and_a_short_floor_step_are_gated_a_lasting_one_followed() {
    let sc = Scenario {
        seed: 5,
        duration_s: 25.0,
        profile: cruise_profile,
        floor: floor_with_box_and_step,
        range_spike_prob: 0.05,
        ..Default::default()
    };
    let log = fly(&sc, &EstimatorSettings::default());
    let t_step = log.rows.iter().find(|r| r.floor_m > 0.35).unwrap().t;
    log.report("range outliers (before the lasting step)", 2.0, t_step);
    let c = &log.counts;
    assert_eq!(c.resets, 0);
    // Most spikes are far from the truth and gated; the box is gated too (about 25 readings).
    assert!(c.spikes > 40, "{c:?}");
    assert!(c.range_gated as f64 > 0.8 * c.spikes as f64 + 15.0, "{c:?}");
    // z (height above the nominal floor) is not wrecked by the spikes or the box.
    let z_rms = log.rms(Z, 2.0, t_step);
    let z_max = log.max_err(Z, 2.0, t_step);
    println!("z over spikes and box: rms {z_rms:.4} m, max {z_max:.4} m");
    assert!(z_rms < 0.02 && z_max < 0.08, "z rms {z_rms} max {z_max}");
    // The lasting step re-initializes z once, about 1 s after it (50 gated readings at 50 Hz).
    assert_eq!(log.reinit_t.len(), 1, "{:?}", log.reinit_t);
    let dt_reinit = log.reinit_t[0] - t_step;
    assert!(
        dt_reinit > 0.9 && dt_reinit < 1.6,
        "re-init {dt_reinit} s after the step"
    );
    // ... after which z is the height above the new floor.
    let after: Vec<&Row> = log.rows.iter().filter(|r| r.t > log.reinit_t[0] + 1.0).collect();
    let rms_after = (after
        .iter()
        .map(|r| (r.est[Z] - (r.truth[Z] - r.floor_m)).powi(2))
        .sum::<f64>()
        / after.len() as f64)
        .sqrt();
    println!("z above the new floor after the re-init: rms {rms_after:.4} m");
    assert!(rms_after < 0.03, "{rms_after}");
}

#[test]
fn nan_and_bad_dt_are_refused_and_the_state_stays_finite() {
    let sc = Scenario {
        seed: 7,
        duration_s: 22.0,
        profile: pitch_forward_profile,
        poison_every: Some(7),
        ..Default::default()
    };
    let log = fly(&sc, &EstimatorSettings::default());
    log.report("poisoned (1 in 7 inputs NaN or bad dt)", 5.0, 22.0);
    let c = &log.counts;
    assert_eq!(c.resets, 0);
    assert!(
        c.predict_rejected > 500 && c.flow_rejected > 100 && c.range_rejected > 100,
        "{c:?}"
    );
    // Losing 1 sample in 7 costs accuracy but not the estimate (a lost IMU sample is lost
    // time: the filter does not integrate it).
    assert!(log.rms(Z, 5.0, 22.0) < 0.05, "z rms {}", log.rms(Z, 5.0, 22.0));
    for i in [VX, VY] {
        assert!(
            log.rms(i, 5.0, 22.0) < 0.25,
            "v[{i}] rms {}",
            log.rms(i, 5.0, 22.0)
        );
    }
}

#[test]
fn an_ekf_fed_only_garbage_keeps_its_state() {
    let mut ekf = Ekf::new(&EstimatorSettings::default(), 9.8).unwrap();
    ekf.reset(&Prior {
        z_m: 1.0,
        ..Default::default()
    })
    .unwrap();
    let before = ekf.state();
    let mut rng = Rng(99);
    let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for k in 0..3000 {
        let bad = specials[k % 3];
        let mut g = [rng.normal(), rng.normal(), rng.normal()];
        g[k % 3] = bad;
        assert_eq!(
            ekf.predict(g, [0.0, 0.0, 9.8], 0.005),
            PredictOutcome::Rejected(Rejection::NonFinite)
        );
        let dt = [0.0, -1.0, bad, 1.0][k % 4];
        assert_eq!(
            ekf.predict([0.0; 3], [0.0, 0.0, 9.8], dt),
            PredictOutcome::Rejected(Rejection::BadDt)
        );
        assert!(matches!(
            ekf.update_flow([bad, 0.0], 0.1),
            UpdateOutcome::Rejected(_)
        ));
        assert!(matches!(
            ekf.update_flow([0.0, 0.0], bad),
            UpdateOutcome::Rejected(_)
        ));
        assert!(matches!(ekf.update_range_down(bad), UpdateOutcome::Rejected(_)));
    }
    assert_eq!(ekf.state(), before);
    assert_eq!(ekf.estimate().resets, 0);
}

#[test]
fn a_diverged_filter_resets_itself_and_recovers() {
    let sc = Scenario {
        seed: 11,
        duration_s: 20.0,
        kick_at_s: Some(6.0),
        ..Default::default()
    };
    let log = fly(&sc, &EstimatorSettings::default());
    log.report("after a divergence reset at 6 s", 12.0, 20.0);
    assert_eq!(log.reinit_t.len(), 1);
    // Right after the reset: the safe prior (level, at rest, at the last range altitude).
    let r = log.at(6.01);
    assert!(r.est[PHI].abs() < 0.05 && r.est[THETA].abs() < 0.05 && (r.est[Z] - 1.0).abs() < 0.1);
    assert!(
        r.var[THETA].sqrt() > 0.1,
        "the prior's covariance is back: {:?}",
        r.var
    );
    // ... and converged again.
    assert!(log.rms(Z, 12.0, 20.0) < 0.02);
    for i in [PHI, THETA] {
        assert!(
            log.rms(i, 12.0, 20.0) < 0.01,
            "att[{i}] rms {}",
            log.rms(i, 12.0, 20.0)
        );
    }
}

#[test]
fn velocity_lost_in_an_imu_outage_is_recovered_from_flow() {
    // The IMU goes silent for 1 s during the pitch-forward acceleration: the filter misses
    // about 1.4 m/s of vx while its covariance does not grow, so every flow reading is an
    // outlier until the run of them re-initializes vx, vy. Without the re-init the filter
    // only creeps back as its covariance grows, several times slower.
    let mut vx_rms = [0.0; 2];
    let mut gated = [0; 2];
    for (n, reinit_after) in [25, 0].into_iter().enumerate() {
        let sc = Scenario {
            seed: 13,
            duration_s: 22.0,
            profile: pitch_forward_profile,
            imu_outage_s: Some((5.5, 6.5)),
            ..Default::default()
        };
        let settings = EstimatorSettings {
            flow_reinit_after_gated: reinit_after,
            ..Default::default()
        };
        let log = fly(&sc, &settings);
        log.report(
            &format!("IMU outage, flow re-init after {reinit_after}"),
            8.0,
            22.0,
        );
        let c = &log.counts;
        assert_eq!(c.resets, 0);
        assert_eq!(c.flow_reinit, if reinit_after > 0 { 1 } else { 0 }, "{c:?}");
        vx_rms[n] = log.rms(VX, 8.0, 22.0);
        gated[n] = c.flow_gated;
    }
    assert!(vx_rms[0] < 0.05, "vx rms with re-init {}", vx_rms[0]);
    assert!(vx_rms[1] > 3.0 * vx_rms[0], "{vx_rms:?}");
    assert!(gated[0] <= 26 && gated[1] > 2 * gated[0], "{gated:?}");
}

#[test]
fn tuning_holds_at_a_100_hz_imu_and_25_hz_aiding() {
    // The noise settings are densities, so the same defaults fit another rate.
    let sc = Scenario {
        seed: 17,
        duration_s: 22.0,
        profile: pitch_forward_profile,
        rates: (10, 4),
        prior: Prior {
            z_m: 0.5,
            roll_rad: 0.1,
            ..Default::default()
        },
        ..Default::default()
    };
    let log = fly(&sc, &EstimatorSettings::default());
    log.report("100 Hz IMU, 25 Hz flow and range, pitch-forward", 5.0, 22.0);
    assert_eq!(log.counts.resets, 0);
    assert!(log.rms(Z, 5.0, 22.0) < 0.02, "z rms {}", log.rms(Z, 5.0, 22.0));
    for i in [VX, VY, VZ] {
        assert!(
            log.rms(i, 5.0, 22.0) < 0.08,
            "v[{i}] rms {}",
            log.rms(i, 5.0, 22.0)
        );
    }
    for i in [PHI, THETA] {
        assert!(
            log.rms(i, 5.0, 22.0) < 0.015,
            "att[{i}] rms {}",
            log.rms(i, 5.0, 22.0)
        );
    }
}
