//! Identification recovery, seed 000 eq (1)–(8), on data simulated with Table 1 values.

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
