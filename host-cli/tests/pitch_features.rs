//! `soccerlab pitch features` on the whole GRF built-in demonstration set
//! (`../shared/data/grf-builtin`, 1,192 sequences): μ_E is the core's f32 summation
//! (`soccerlab_core::pitch::features::{Discounted, Expectations}`), the one the IRL loop uses
//! for the policies' μ(π).
//!
//! - The command writes exactly the core's numbers: μ_E per subset equals
//!   `features::expectations` over the sequences' states, bit for bit.
//! - Against an f64 summation of the same features (the host's summation before the core's:
//!   one running f64 total over all sequences and steps, f64 weights 0.99^t), every entry of
//!   every subset and slot agrees within a relative 1e-5. Measured: at most 2.1e-6
//!   (absolute 2.0e-5, `all`, assister, `p_off_r0.3`: 9.446243 vs 9.446224). The difference
//!   is f32 accumulation: the weights' running product of 0.99f32 (which is 0.99 + 9.5e-9,
//!   about 1e-6 relative after 100 steps) and f32 rounding of the sums over up to 81 steps
//!   and 1,192 sequences.

mod common;

use common::{s, succeeds};
use soccerlab_cli::pitch::prep::Demo;
use soccerlab_cli::pitch::{demos, features};
use soccerlab_core::pitch::ATTACKERS;
use soccerlab_core::pitch::features::{FEATURES, extract_all};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/grf-builtin")
}

/// The f64 summation of μ_E (see the module docs).
fn f64_mu(set: &demos::DemoSet, gamma: f64, keep: &dyn Fn(&Demo) -> bool) -> Vec<Vec<f64>> {
    let mut sum = [[0f64; FEATURES]; ATTACKERS];
    let mut m = 0usize;
    let mut phi = [[0f32; FEATURES]; ATTACKERS];
    for d in set.sequences.iter().filter(|d| keep(d)) {
        m += 1;
        let mut g = 1f64;
        for st in &d.steps {
            extract_all(&st.pos, &mut phi);
            for (row, f) in sum.iter_mut().zip(&phi) {
                for (s, v) in row.iter_mut().zip(f) {
                    *s += g * *v as f64;
                }
            }
            g *= gamma;
        }
    }
    sum.iter()
        .map(|r| r.iter().map(|v| v / m.max(1) as f64).collect())
        .collect()
}

#[test]
fn feature_expectations_are_the_core_f32_sums_within_1e_5_of_f64() {
    let dir = common::scratch("pitch", "features");
    succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&shared()),
        "--out",
        s(&dir),
        "--trajectories",
        "0",
    ]);
    let set = demos::load(&dir.join("demos.sldm")).unwrap();
    assert_eq!(set.sequences.len(), 1192);
    let out = dir.join("features");
    succeeds(&[
        "pitch",
        "features",
        "--demos",
        s(&dir.join("demos.sldm")),
        "--out",
        s(&out),
    ]);
    let es = features::all_subsets(&set, features::GAMMA);
    assert_eq!(
        std::fs::read_to_string(out.join("features.csv")).unwrap(),
        features::to_csv(&es)
    );

    type Keep<'a> = &'a dyn Fn(&Demo) -> bool;
    let subsets: [(&str, Keep); 6] = [
        ("all", &|_| true),
        ("goal", &|d| d.goal),
        ("non_goal", &|d| !d.goal),
        ("train", &|d| !d.test),
        ("test", &|d| d.test),
        ("train_goal", &|d| !d.test && d.goal),
    ];
    let mut worst = (0f64, String::new());
    for ((name, keep), e) in subsets.iter().zip(&es) {
        assert_eq!(&e.subset, name);
        // Bit for bit the core's function over the sequences' states.
        let states: Vec<Vec<_>> = set
            .sequences
            .iter()
            .filter(|d| keep(d))
            .map(|d| d.steps.iter().map(|st| st.pos).collect())
            .collect();
        let (mu, m) =
            soccerlab_core::pitch::features::expectations(states.iter().map(|v| &v[..]), 0.99);
        assert_eq!(m as usize, e.sequences);
        assert!(e.mu.iter().zip(&mu).all(|(a, b)| a[..] == b[..]), "{name}");
        // Within 1e-5 of the f64 summation.
        let reference = f64_mu(&set, 0.99, *keep);
        for (k, (row, want)) in e.mu.iter().zip(&reference).enumerate() {
            for (j, (got, want)) in row.iter().zip(want).enumerate() {
                let rel = (*got as f64 - want).abs() / want.abs().max(1e-3);
                if rel > worst.0 {
                    worst = (
                        rel,
                        format!("{name}, slot {k}, feature {j}: {got} vs {want}"),
                    );
                }
            }
        }
    }
    assert!(worst.0 <= 1e-5, "largest relative difference {worst:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
