//! Identification recovery, Lee & Sankai 2005 eq (1)–(8), on data simulated with Table 1 values.

mod support;

use exo_design::csv::Table;
use exo_design::identify::{Trajectory, identify};
use support::{TABLE1, simulated_trial, trial_csv};

fn run(noisy: bool, seed: u64) -> exo_design::identify::Identified {
    let (t, a, tau) = simulated_trial(30.0, noisy, seed);
    let table = Table::parse(&trial_csv(&t, &a, &tau), "sim.csv").expect("valid csv");
    identify(&Trajectory::from_table(&table).expect("valid trajectory")).expect("identifiable")
}

fn rel_errors(x: &exo_design::identify::Identified) -> [f64; 4] {
    let got = [x.inertia, x.viscous, x.gravity, x.coulomb];
    std::array::from_fn(|i| (got[i] - TABLE1[i]).abs() / TABLE1[i])
}

#[test]
fn noise_free_data_recover_table_1_within_2_percent() {
    let x = run(false, 1);
    let e = rel_errors(&x);
    eprintln!("noise-free: {x:?} rel err {e:?}");
    for (k, err) in e.iter().enumerate() {
        assert!(*err < 0.02, "parameter {k}: {x:?}, relative error {err}");
    }
}

#[test]
fn quantised_and_noisy_data_recover_table_1_within_5_percent() {
    for seed in [7, 8, 9] {
        let x = run(true, seed);
        let e = rel_errors(&x);
        eprintln!("noisy seed {seed}: {x:?} rel err {e:?}");
        for (k, err) in e.iter().enumerate() {
            assert!(
                *err < 0.05,
                "seed {seed} parameter {k}: {x:?}, relative error {err}"
            );
        }
    }
}

/// The servo holds each torque over a tick, so a torque logged at t_k acts around t_k + 0.5 ms:
/// identified as if it acted at t_k, the inertia comes out about 1 % high (still inside the
/// issue's 2 %); the mean of the two torques around t_k (what the MCAP path uses) removes it.
#[test]
fn a_forward_integrated_servo_trial_recovers_table_1() {
    use support::integrated_trial;
    for (noisy, centred, tol) in [
        (false, false, 0.02),
        (true, false, 0.05),
        (false, true, 0.002),
        (true, true, 0.05),
    ] {
        let (t, a, held) = integrated_trial(30.0, noisy, 11);
        let tau: Vec<f64> = if centred {
            (0..held.len())
                .map(|k| 0.5 * (held[k.saturating_sub(1)] + held[k]))
                .collect()
        } else {
            held
        };
        let table = Table::parse(&trial_csv(&t, &a, &tau), "int.csv").expect("valid csv");
        let x = identify(&Trajectory::from_table(&table).expect("valid")).expect("identifiable");
        let e = rel_errors(&x);
        eprintln!("integrated, noisy {noisy}, centred {centred}: {x:?} rel err {e:?}");
        for (k, err) in e.iter().enumerate() {
            assert!(
                *err < tol,
                "noisy {noisy} centred {centred} parameter {k}: {x:?}, relative error {err}"
            );
        }
    }
}
