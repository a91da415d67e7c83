#!/usr/bin/env python3
"""Derive the default compensation gains and filter coefficients of exo-control.

Run:  python3 docs/control/derive_defaults.py   (needs numpy, scipy)

It writes
  docs/control/models/lq_knee.toml              (LQ tracker design model, already discrete)
  docs/control/models/kalman_knee.toml          (Kalman observer, angle measured)
  docs/control/models/kalman_knee_velocity.toml (Kalman observer, angle and velocity measured)
  crates/control/src/compensation/defaults.rs   (the numbers, as Rust constants)

`exo design lq|kalman MODEL.toml` and `exo design filter --order N --cutoff HZ --rate HZ`
reproduce every number; docs/control/admittance.md explains the models. Nothing here is tuned
to match a seed figure: the weights are written down below with their reasons.
"""
import pathlib
import subprocess
import numpy as np
import scipy.linalg as sl
import scipy.signal as ss

ROOT = pathlib.Path(__file__).resolve().parents[2]
DT = 1e-3  # 1 kHz control rate
RATE = 1.0 / DT

# Aguirre-Ollinger et al. 2010 §7.3: exoskeleton drive and arm, and the human leg segment (knee).
I_M, I_S, I_ARM = 0.0059, 0.0091, 0.185
I_H, B_H, K_H = 0.26, 2.0, 11.0
# Plant for LQ and Kalman design: exoskeleton (motor + output drive + arm) rigidly coupled to
# the nominal leg, torque input u (actuator torque), state [theta, theta_dot].
J = I_M + I_S + I_ARM + I_H
AC = np.array([[0.0, 1.0], [-K_H / J, -B_H / J]])
BC = np.array([[0.0], [1.0 / J]])
AD, BD, _, _, _ = ss.cont2discrete((AC, BC, np.eye(2), np.zeros((2, 1))), DT, "zoh")

# LQ tracker with error integral: x = [theta - theta_ref, theta_dot - theta_dot_ref, z],
# z_{k+1} = z_k + dt (theta_k - theta_ref,k) (the runtime's rectangular integral).
A_LQ = np.block([[AD, np.zeros((2, 1))], [np.array([[DT, 0.0, 1.0]])]])
B_LQ = np.vstack([BD, [[0.0]]])
# Bryson-style weights: 50 mrad angle error, 0.5 rad/s velocity error, a 1e5 integral weight
# (3.2 mrad s), 1 N m actuator torque. What bounds them is the paper's compliant cable drive
# (Aguirre-Ollinger et al. 2010 §7.3: omega_ne = 1131 rad/s, undamped, motor-side encoder): above the cable
# resonance (~141 Hz with arm and leg attached) the motor is a free I_m = 0.0059 kg m^2 inertia,
# and a 1 kHz velocity loop on it is stable only for k[1] dt / I_m well below 1, i.e.
# k[1] < ~9 N m s/rad (the detailed model of docs/control/stability.md finds none stable above
# k[1] = 10). These weights give k = [64, 6.2, 314]: tracker poles at -4.9 +- 7.8j and -8 rad/s
# (~1.5 Hz), the drive-resonance mode at |z| = 0.85 in the detailed model (margin), and the
# torque-sensor loop (share * k[1] * dt / I_bar per tick) far from its limit for either sensor
# placement. The former design (5 mrad, 0.5 rad/s, 1e7, 5 N m: k = [1433, 35.5, 15201], tuned
# on the rigid plant alone) was unstable on that drive at every I_c (docs/control/admittance.md).
Q_LQ = np.diag([1.0 / 0.05**2, 1.0 / 0.5**2, 1.0e5])
R_LQ = np.array([[1.0 / 1.0**2]])
P_LQ = sl.solve_discrete_are(A_LQ, B_LQ, Q_LQ, R_LQ)
K_LQ = np.linalg.solve(R_LQ + B_LQ.T @ P_LQ @ B_LQ, B_LQ.T @ P_LQ @ A_LQ)

# Kalman observer on the same plant. Process noise: an unknown torque of 100 N m standard
# deviation entering like u; measurement noise: a 16-bit-per-turn encoder (quantisation
# variance q^2/12) and, where a velocity sensor exists, 0.01 rad/s. The large process noise is
# the point: the rigid design model is wrong at the drive resonance (the motor moves against the
# cable, not with the 0.46 kg m^2 load), so the observer must follow the encoder nearly
# dead-beat (L = [0.97, 1364], error poles |z| = 0.17) instead of trusting that model; with
# 1 N m (L = [0.32, 63], error poles ~200 rad/s) the observer's phase lag at 140-190 Hz turns
# the velocity feedback into negative damping of the undamped cable mode (spectral radius 1.2-2
# for every tracker weight tried). Cost: one encoder count flip moves the torque by
# k[0] L[0] q + k[1] L[1] q = 0.82 N m (16-bit per output turn; the paper's motor encoder,
# reflected through the reduction, is much finer).
SIGMA_TAU = 100.0
Q_KF = BD @ BD.T * SIGMA_TAU**2
R_ANGLE = (2.0 * np.pi / 65536.0) ** 2 / 12.0
R_VEL = 0.01**2


def kalman(c, r):
    """Steady-state a-priori covariance P and measurement-update gain L = P C' (C P C' + R)^-1."""
    p = sl.solve_discrete_are(AD.T, c.T, Q_KF, r)
    l = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
    return p, l


C1 = np.array([[1.0, 0.0]])
R1 = np.array([[R_ANGLE]])
_, L1 = kalman(C1, R1)
C2 = np.eye(2)
R2 = np.diag([R_ANGLE, R_VEL])
_, L2 = kalman(C2, R2)

# Admittance model, Aguirre-Ollinger et al. 2010 eq (15): virtual inertia 0.035 kg m^2 (the paper's experiments),
# no virtual damping or stiffness (the drive's damping and weight are masked, Aguirre-Ollinger et al. 2010 §7.2).
I_BAR, B_BAR, K_BAR = 0.035, 0.0, 0.0
F = np.array([[0, 1, 0], [-K_BAR / I_BAR, -B_BAR / I_BAR, 0], [1, 0, 0]], dtype=float)
G = np.array([[0], [1 / I_BAR], [0]])
PHI, GAMMA, _, _, _ = ss.cont2discrete((F, G, np.eye(3), np.zeros((3, 1))), DT, "zoh")

# Inertia compensator low-pass: 4th-order Butterworth at 4 Hz (Aguirre-Ollinger et al. 2010 §7.1, Fig. 10).
SOS_INERTIA = ss.butter(4, 4.0, fs=RATE, output="sos")
# Smoothed differences (Lee & Sankai 2005 §2.2): backward difference, then a 2nd-order Butterworth
# low-pass at 25 Hz, for velocity and again for acceleration.
SOS_SMOOTH = ss.butter(2, 25.0, fs=RATE, output="sos")


def mat(m):
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in m) + "]"


def f(x):
    """Shortest decimal that rounds to the same f32 (clippy: no excessive precision)."""
    t = np.format_float_positional(np.float32(x), unique=True, trim="0")
    if "e" in t or abs(float(x)) < 1e-4 and float(x) != 0.0:
        t = np.format_float_scientific(np.float32(x), unique=True, trim="0")
    return t if ("." in t or "e" in t) else t + ".0"


def rust_arr(v):
    return "[" + ", ".join(f(x) for x in v) + "]"


def rust_mat(m):
    return "[" + ", ".join(rust_arr(row) for row in m) + "]"


models = ROOT / "docs" / "control" / "models"
models.mkdir(parents=True, exist_ok=True)
(models / "lq_knee.toml").write_text(
    "# LQ tracker design model (knee), already discrete at dt = 0.001 s.\n"
    "# x = [theta - theta_ref, theta_dot - theta_dot_ref, integral of angle error]; u = -k x.\n"
    "# Written by docs/control/derive_defaults.py; see docs/control/admittance.md.\n"
    f"a = {mat(A_LQ)}\nb = {mat(B_LQ)}\nq = {mat(Q_LQ)}\nr = {mat(R_LQ)}\n"
)
(models / "kalman_knee.toml").write_text(
    "# Kalman observer design model (knee), angle measured; discrete at dt = 0.001 s.\n"
    "# x = [theta, theta_dot]; l = p c' (c p c' + r)^-1 is the measurement-update gain.\n"
    "# Written by docs/control/derive_defaults.py; see docs/control/admittance.md.\n"
    f"a = {mat(AD)}\nc = {mat(C1)}\nq = {mat(Q_KF)}\nr = {mat(R1)}\n"
)
(models / "kalman_knee_velocity.toml").write_text(
    "# Kalman observer design model (knee), angle and velocity measured; dt = 0.001 s.\n"
    "# Written by docs/control/derive_defaults.py; see docs/control/admittance.md.\n"
    f"a = {mat(AD)}\nc = {mat(C2)}\nq = {mat(Q_KF)}\nr = {mat(R2)}\n"
)

rs = f"""//! Default gains and filter coefficients: GENERATED by `docs/control/derive_defaults.py`
//! (do not edit by hand; rerun the script). `exo design lq|kalman|filter` reproduce them from
//! the model files in `docs/control/models/`; docs/control/admittance.md explains the models.

/// Smoothed-difference low-pass (2nd-order Butterworth, 25 Hz at 1 kHz), `[b0, b1, b2, a0, a1, a2]`.
pub const SMOOTHING_SOS: [f32; 6] = {rust_arr(SOS_SMOOTH[0])};

/// Inertia compensator low-pass (4th-order Butterworth, 4 Hz at 1 kHz), two sections.
pub const INERTIA_SOS: [[f32; 6]; 2] = {rust_mat(SOS_INERTIA)};

/// Admittance model virtual inertia, damping, stiffness (Aguirre-Ollinger et al. 2010 §8: 0.035 kg m², masking only).
pub const ADMITTANCE_MODEL: [f32; 3] = {rust_arr([I_BAR, B_BAR, K_BAR])};

/// Zero-order-hold discretisation of Aguirre-Ollinger et al. 2010 eq (15) at 1 kHz: state transition Φ.
pub const ADMITTANCE_PHI: [[f32; 3]; 3] = {rust_mat(PHI)};

/// Zero-order-hold discretisation of Aguirre-Ollinger et al. 2010 eq (15) at 1 kHz: input matrix Γ.
pub const ADMITTANCE_GAMMA: [f32; 3] = {rust_arr(GAMMA[:, 0])};

/// LQ tracker gain on `[θ − θ_ref, θ̇ − θ̇_ref, ∫(θ − θ_ref)]` (`docs/control/models/lq_knee.toml`).
pub const LQ_GAIN: [f32; 3] = {rust_arr(K_LQ[0])};

/// Observer plant (coupled knee, ZOH at 1 kHz): state transition.
pub const PLANT_A: [[f32; 2]; 2] = {rust_mat(AD)};

/// Observer plant: input (actuator torque) matrix.
pub const PLANT_B: [f32; 2] = {rust_arr(BD[:, 0])};

/// Kalman measurement-update gain, angle measured (`kalman_knee.toml`).
pub const KALMAN_GAIN_ANGLE: [f32; 2] = {rust_arr(L1[:, 0])};

/// Kalman measurement-update gain, angle and velocity measured (`kalman_knee_velocity.toml`).
pub const KALMAN_GAIN_ANGLE_VELOCITY: [[f32; 2]; 2] = {rust_mat(L2)};
"""
DEFAULTS_RS = ROOT / "crates" / "control" / "src" / "compensation" / "defaults.rs"
DEFAULTS_RS.write_text(rs)
try:  # keep the generated file rustfmt-clean, as CI checks
    subprocess.run(["rustfmt", "--edition", "2024", str(DEFAULTS_RS)], check=True)
except (OSError, subprocess.CalledProcessError) as err:
    print("warning: rustfmt failed on", DEFAULTS_RS, err)

cl = np.linalg.eigvals(A_LQ - B_LQ @ K_LQ)
ob1 = np.linalg.eigvals((np.eye(2) - L1 @ C1) @ AD)
ob2 = np.linalg.eigvals((np.eye(2) - L2 @ C2) @ AD)
print("LQ gain k =", K_LQ[0], " closed-loop |z| =", np.abs(cl))
print("Kalman L (angle) =", L1[:, 0], " |z| =", np.abs(ob1))
print("Kalman L (angle+velocity) =", L2.tolist(), " |z| =", np.abs(ob2))
print("inertia sos =", SOS_INERTIA.tolist())
print("smoothing sos =", SOS_SMOOTH.tolist())
