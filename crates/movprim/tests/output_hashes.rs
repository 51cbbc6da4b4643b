//! Output fingerprints of every generator: trajectories, velocities and distributions for
//! seeded random parameters over several configurations, on the batch and the single-
//! trajectory paths (default grid, shifted grid, irregular grid), hashed with every value
//! formatted to 12 significant digits. A change of the numbers changes the hash; the
//! formatting keeps last-bit libm differences between CPUs from mattering.

use movprim::{MovementPrimitive, MpConfig, NdpDmpConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// FNV-1a over the formatted values.
struct Fingerprint(u64);

impl Fingerprint {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn text(&mut self, s: &str) {
        self.bytes(s.as_bytes());
        self.bytes(b";");
    }

    fn values(&mut self, label: &str, xs: &[f64]) {
        self.text(label);
        self.text(&xs.len().to_string());
        for &x in xs {
            // Values below 1e-12 in magnitude are rounding residue (a cancellation to 0
            // whose sign and digits depend on the instructions used); they hash as 0.
            let x = if x.abs() < 1e-12 { 0.0 } else { x };
            self.text(&format!("{x:.11e}"));
        }
    }

    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// Builds a configuration from its JSON form, with the weight scale set to `scale`. The
/// weight-scale key is found in the serialised defaults (the one key starting with
/// "weight"), so the test reads the same numbers whatever that key is spelt.
fn config(mut value: Value, scale: f64) -> MovementPrimitive {
    let defaults: MpConfig = serde_json::from_value(json!({ "kind": value["kind"].clone() }))
        .expect("a kind alone is a valid configuration");
    let wire = serde_json::to_value(&defaults).expect("configurations serialise");
    let keys: Vec<&String> = wire
        .as_object()
        .expect("an object")
        .keys()
        .filter(|k| k.starts_with("weight"))
        .collect();
    assert_eq!(keys.len(), 1, "one weight-scale key in {wire}");
    value[keys[0].as_str()] = json!(scale);
    let config: MpConfig = serde_json::from_value(value).expect("valid configuration");
    config.build().expect("valid configuration")
}

fn params(mp: &MovementPrimitive, rng: &mut ChaCha8Rng, batch: usize) -> Vec<f64> {
    let (lo, hi) = mp.param_bounds();
    (0..batch * mp.num_params())
        .map(|j| {
            let i = j % mp.num_params();
            if lo[i].is_finite() {
                rng.random_range(lo[i]..=hi[i])
            } else {
                rng.random_range(-2.0..2.0)
            }
        })
        .collect()
}

fn uniform(rng: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// Hashes the layout, clipping, batch and single trajectories on three grids, and (for
/// ProMP/ProDMP) the trajectory distribution and a log-likelihood.
fn hash_primitive(fp: &mut Fingerprint, mp: &MovementPrimitive, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (np, d) = (mp.num_params(), mp.num_dof());
    fp.text(&format!(
        "np {np} dof {d} phase {} wpd {} T {}",
        mp.num_phase_params(),
        mp.weights_per_dof(),
        mp.num_times()
    ));
    let (lo, hi) = mp.param_bounds();
    fp.values("lower", &lo);
    fp.values("upper", &hi);
    fp.values("grid", mp.default_times());

    let batch = 5;
    let p = params(mp, &mut rng, batch);
    let mut clipped = vec![0.0; np];
    let wide: Vec<f64> = p[..np].iter().map(|x| 3.0 * x).collect();
    mp.clip_params(&wide, &mut clipped).expect("valid lengths");
    fp.values("clipped", &clipped);

    let moving = !mp.learns_delay() && mp.delay(&[]) == 0.0;
    let y0 = uniform(&mut rng, batch * d, -1.0, 1.0);
    let v0 = if moving {
        uniform(&mut rng, batch * d, -0.5, 0.5)
    } else {
        vec![0.0; batch * d]
    };

    let shifted: Vec<f64> = mp.default_times().iter().map(|t| 0.3 + t).collect();
    let mut irregular = Vec::new();
    let mut t = 0.0;
    for _ in 0..37 {
        t += rng.random_range(0.001..0.09);
        irregular.push(t);
    }
    let grids: [(&str, f64, Vec<f64>); 3] = [
        ("default", 0.0, mp.default_times().to_vec()),
        ("shifted", 0.3, shifted),
        ("irregular", 0.0, irregular),
    ];
    for (name, init_time, times) in &grids {
        let n = batch * times.len() * d;
        let (mut pos, mut vel) = (vec![0.0; n], vec![0.0; n]);
        mp.trajectories_into(&p, *init_time, &y0, &v0, times, &mut pos, &mut vel)
            .expect("valid batch");
        fp.values(&format!("{name} batch pos"), &pos);
        fp.values(&format!("{name} batch vel"), &vel);
        let per = times.len() * d;
        for b in 0..batch {
            let (mut ps, mut vs) = (vec![0.0; per], vec![0.0; per]);
            mp.trajectory_into(
                &p[b * np..(b + 1) * np],
                *init_time,
                &y0[b * d..(b + 1) * d],
                &v0[b * d..(b + 1) * d],
                times,
                &mut ps,
                &mut vs,
            )
            .expect("valid trajectory");
            assert_eq!(ps, pos[b * per..(b + 1) * per], "{name}: batch row {b} pos");
            assert_eq!(vs, vel[b * per..(b + 1) * per], "{name}: batch row {b} vel");
        }
    }
    let tr = mp
        .trajectory(&p[..np], 0.1, &y0[..d], &v0[..d])
        .expect("valid trajectory");
    fp.values("trajectory times", &tr.times);
    fp.values("trajectory pos", &tr.pos);
    fp.values("trajectory vel", &tr.vel);

    let nw = d * mp.weights_per_dof();
    let a = uniform(&mut rng, nw * nw, -0.5, 0.5);
    let mut cov = vec![0.0; nw * nw];
    for i in 0..nw {
        for j in 0..nw {
            cov[i * nw + j] = (0..nw).map(|k| a[i * nw + k] * a[j * nw + k]).sum::<f64>();
        }
        cov[i * nw + i] += 0.1;
    }
    let times = &grids[1].2;
    match mp.trajectory_distribution(&p[..np], &cov, 0.3, &y0[..d], &v0[..d], times) {
        Ok(dist) => {
            fp.values("dist pos mean", dist.pos_mean());
            fp.values("dist vel mean", dist.vel_mean());
            fp.values("dist pos cov", dist.pos_cov());
            fp.values("dist vel cov", dist.vel_cov());
            fp.values("dist pos std", &dist.pos_std());
            let observed = uniform(&mut rng, times.len() * d, -1.0, 1.0);
            let ll = dist
                .log_likelihood(&observed, 0.01)
                .expect("valid observation");
            fp.values("log likelihood", &[ll]);
        }
        Err(e) => fp.text(&format!("dist error {e}")),
    }
}

fn hash_all(cases: &[(Value, f64)]) -> String {
    let mut fp = Fingerprint::new();
    for (i, (value, scale)) in cases.iter().enumerate() {
        fp.text(&value.to_string());
        let mp = config(value.clone(), *scale);
        hash_primitive(&mut fp, &mp, 1000 + i as u64);
    }
    fp.hex()
}

#[test]
fn promp_outputs_are_unchanged() {
    let cases = [
        (json!({ "kind": "promp" }), 1.0),
        (
            json!({ "kind": "promp", "num_dof": 7, "num_basis": 5, "basis_bandwidth_factor": 2.0 }),
            0.7,
        ),
        (
            json!({ "kind": "promp", "num_dof": 3, "num_basis": 4, "num_basis_zero_start": 0,
                    "num_basis_zero_goal": 2, "duration": 1.0, "dt": 0.01, "delay": 0.1 }),
            1.5,
        ),
        (
            json!({ "kind": "promp", "num_dof": 2, "num_basis": 6, "learn_tau": true,
                    "learn_delay": true, "tau_bounds": [0.4, 1.6], "delay_bounds": [0.0, 0.5] }),
            10.0,
        ),
        (
            json!({ "kind": "promp", "num_dof": 5, "num_basis": 3, "learn_tau": true, "tau": 1.2 }),
            2.0,
        ),
    ];
    assert_eq!(hash_all(&cases), "36abb2cade55bdba");
}

#[test]
fn dmp_outputs_are_unchanged() {
    let cases = [
        (json!({ "kind": "dmp" }), 1.0),
        (
            json!({ "kind": "dmp", "num_dof": 7, "num_basis": 8, "goal_scale": 0.5,
                    "alpha": 20.0, "alpha_phase": 2.0 }),
            10.0,
        ),
        (
            json!({ "kind": "dmp", "num_dof": 3, "num_basis_zero_start": 1,
                    "num_basis_zero_goal": 1, "delay": 0.2, "duration": 1.5, "dt": 0.01 }),
            3.0,
        ),
        (
            json!({ "kind": "dmp", "num_dof": 5, "learn_tau": true, "learn_delay": true }),
            0.8,
        ),
    ];
    assert_eq!(hash_all(&cases), "f931192a53dbbc9a");
}

#[test]
fn prodmp_outputs_are_unchanged() {
    let cases = [
        (json!({ "kind": "prodmp" }), 1.0),
        (
            json!({ "kind": "prodmp", "num_dof": 7, "num_basis": 6, "goal_scale": 0.3,
                    "alpha": 25.0, "relative_goal": true, "auto_scale_basis": true }),
            10.0,
        ),
        (
            json!({ "kind": "prodmp", "num_dof": 3, "disable_goal": true, "relative_goal": true,
                    "num_basis_zero_start": 1, "basis_dt": 0.005, "delay": 0.1 }),
            2.0,
        ),
        (
            json!({ "kind": "prodmp", "num_dof": 4, "learn_tau": true, "learn_delay": true,
                    "tau_bounds": [0.5, 2.0], "auto_scale_basis": true }),
            0.5,
        ),
    ];
    assert_eq!(hash_all(&cases), "0863158809109f3a");
}

#[test]
fn ndp_dmp_outputs_are_unchanged() {
    let configs = [
        NdpDmpConfig::default(),
        NdpDmpConfig {
            num_basis: 10,
            segment_steps: 4,
            substeps: 3,
            alpha: 15.0,
            alpha_phase: 2.0,
            segment_duration: 0.5,
        },
        NdpDmpConfig {
            num_basis: 2,
            segment_steps: 1,
            substeps: 20,
            ..NdpDmpConfig::default()
        },
    ];
    let mut fp = Fingerprint::new();
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for (i, c) in configs.iter().enumerate() {
        let dmp = c.build().expect("valid configuration");
        let dof = 1 + 2 * i;
        let y0 = uniform(&mut rng, dof, -1.0, 1.0);
        let yd0 = uniform(&mut rng, dof, -1.0, 1.0);
        let goal = uniform(&mut rng, dof, -1.0, 1.0);
        let w = uniform(&mut rng, dof * c.num_basis, -50.0, 50.0);
        let (pos, vel) = dmp.integrate(&y0, &yd0, &goal, &w).expect("valid inputs");
        fp.values("pos", &pos);
        fp.values("vel", &vel);
        fp.values("centres", dmp.centres());
        fp.values("widths", dmp.widths());
        let phases: Vec<f64> = (0..dmp.total_substeps()).map(|j| dmp.phase(j)).collect();
        fp.values("phase", &phases);
        let mut basis = vec![0.0; c.num_basis];
        dmp.forcing_basis(0.37, &mut basis).expect("valid length");
        fp.values("basis", &basis);
    }
    assert_eq!(fp.hex(), "7e7120711b962506");
}
