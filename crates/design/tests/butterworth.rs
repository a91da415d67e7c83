//! Butterworth sections: poles are the bilinear images of the s-plane circle, −3 dB at the
//! cutoff, unity DC gain, scipy's layout, clear errors.

use exo_design::butterworth::{lowpass, sos_filter, sos_response};
use nalgebra::Complex;
use std::f64::consts::PI;

#[test]
fn poles_are_bilinear_images_of_the_prewarped_circle() {
    for order in 1..=8 {
        let (fc, fs) = (4.0, 1000.0);
        let f = lowpass(order, fc, fs).expect("valid");
        let wc = 2.0 * fs * (PI * fc / fs).tan();
        for z in &f.poles {
            // Inverse bilinear: s = 2 fs (z − 1)/(z + 1); |s| = Ω_c, Re s < 0.
            let s = (z - 1.0) / (z + 1.0) * (2.0 * fs);
            assert!(
                (s.norm() - wc).abs() < 1e-9 * wc,
                "order {order}: |s| = {}",
                s.norm()
            );
            assert!(s.re < 0.0 && z.norm() < 1.0);
        }
        // The sections' denominators have exactly those poles.
        for sec in &f.sos {
            let roots = if sec[5] == 0.0 {
                vec![Complex::new(-sec[4], 0.0)]
            } else {
                let disc = Complex::new(sec[4] * sec[4] - 4.0 * sec[5], 0.0).sqrt();
                vec![(-sec[4] + disc) / 2.0, (-sec[4] - disc) / 2.0]
            };
            for r in roots {
                assert!(
                    f.poles.iter().any(|p| (p - r).norm() < 1e-9),
                    "section root {r} is not a designed pole"
                );
            }
        }
    }
}

#[test]
fn gain_is_unity_at_dc_and_minus_3_db_at_cutoff() {
    for (order, fc, fs) in [
        (1, 10.0, 1000.0),
        (2, 25.0, 1000.0),
        (4, 4.0, 1000.0),
        (5, 100.0, 400.0),
    ] {
        let f = lowpass(order, fc, fs).expect("valid");
        assert!((sos_response(&f.sos, 0.0, fs).norm() - 1.0).abs() < 1e-12);
        let db = 20.0 * sos_response(&f.sos, fc, fs).norm().log10();
        assert!(
            (db + 10.0 * 2.0_f64.log10()).abs() < 1e-9,
            "order {order}: {db} dB"
        );
        // Monotone roll-off: an octave above the cutoff is at least 6N − 3 dB down (bilinear
        // only helps, it squeezes the stopband towards Nyquist).
        if 2.0 * fc < fs / 2.0 {
            let db2 = 20.0 * sos_response(&f.sos, 2.0 * fc, fs).norm().log10();
            assert!(db2 < -(6.0 * order as f64 - 3.0), "order {order}: {db2} dB");
        }
        assert!(f.sos.iter().all(|s| s[3] == 1.0));
        // A step settles to 1 (DC gain of the actual recursion, not just the formula).
        let y = sos_filter(&f.sos, &vec![1.0; 20_000]);
        assert!((y[y.len() - 1] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn layout_matches_scipy_for_the_inertia_compensator_filter() {
    // scipy.signal.butter(4, 4.0, fs=1000.0, output="sos"), printed by scipy 1.16.
    let want = [
        [
            2.413_622_313_516_151_4e-8,
            4.827_244_627_032_303e-8,
            2.413_622_313_516_151_4e-8,
            1.0,
            -1.954_001_961_679_803_2,
            0.954_619_251_386_459_3,
        ],
        [
            1.0,
            2.0,
            1.0,
            1.0,
            -1.980_323_859_118_934,
            0.980_949_464_188_966_1,
        ],
    ];
    let f = lowpass(4, 4.0, 1000.0).expect("valid");
    for (got, want) in f.sos.iter().zip(want) {
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-9 * w.abs().max(1e-12) + 1e-18,
                "{got:?} vs {want:?}"
            );
        }
    }
    // Odd order: the first section is first order with b2 = a2 = 0.
    let f = lowpass(3, 10.0, 1000.0).expect("valid");
    assert_eq!((f.sos[0][2], f.sos[0][5]), (0.0, 0.0));
    assert_eq!(f.sos.len(), 2);
}

#[test]
fn bad_specifications_are_errors() {
    for (order, fc, fs, needle) in [
        (0, 4.0, 1000.0, "order"),
        (4, 500.0, 1000.0, "Nyquist"),
        (4, 600.0, 1000.0, "Nyquist"),
        (4, 0.0, 1000.0, "cutoff"),
        (4, -1.0, 1000.0, "cutoff"),
        (4, f64::NAN, 1000.0, "cutoff"),
        (4, 4.0, 0.0, "rate"),
    ] {
        let e = lowpass(order, fc, fs).expect_err("bad").to_string();
        assert!(e.contains(needle), "{order} {fc} {fs}: {e}");
    }
}
