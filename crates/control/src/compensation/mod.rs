//! Joint-level compensation: velocity/acceleration estimation (Lee & Sankai 2005 §2.2), virtual impedance
//! compensation (Lee & Sankai 2005 eq (10)), admittance control with an LQ tracker and a Kalman observer
//! (Aguirre-Ollinger et al. 2010 §7.1, Fig. 10) and emulated inertia compensation (Aguirre-Ollinger et al. 2010 eq (11)).
//!
//! Everything is per joint, in the joint order of [`exo_frames::Joint`]. The controller calls
//! [`Compensation::step`] once per tick and adds the torque terms of [`CompensationOutput`]
//! (`impedance + admittance + inertia`) to the phase-sequence assist before the safety envelope.
//! The maths is in docs/control/compensation.md and docs/control/admittance.md.
//!
//! Per joint and tick:
//! 1. smoothed-difference velocity and acceleration (always);
//! 2. Kalman observer `[θ̂, θ̂̇]`, predicted with the torque this module commanded last tick;
//! 3. inertia compensator `τ_ic = −I_c · H_lo(θ̈)` (only where it is on in the config; elsewhere
//!    its low-pass rests at zero and `acceleration_filtered` is 0);
//! 4. impedance torque, eq (10);
//! 5. admittance: model driven by `τ_net = τ_interaction + τ_ic`, LQ torque toward its state.
//!    With admittance on, `τ_ic` acts through the model (Fig. 10) and `inertia` is reported 0
//!    (`acceleration_filtered` still shows its input); with admittance off `τ_ic` is added to the
//!    command (Fig. 8).
//!
//! Invalid input (`valid[j]` false, or a non-finite value this module needs): the joint's
//! estimators hold, the admittance model is released, its torque terms are zero. A non-finite
//! internal state (only reachable through absurd but finite inputs) resets that joint. Nothing
//! here can panic or put a NaN in the output.

pub mod admittance;
pub mod biquad;
mod config;
pub mod defaults;
pub mod estimator;
pub mod impedance;
pub mod inertia;
pub mod observer;
pub mod sine;
pub mod tanh;

pub use config::{
    AdmittanceConfig, CompensationConfig, EstimateSource, EstimatorConfig, Hip,
    HipCompensationConfig, HipImpedanceConfig, ImpedanceConfig, InertiaConfig,
    JointCompensationConfig, JointKind, Knee, KneeCompensationConfig, KneeImpedanceConfig,
    ObserverConfig,
};

use admittance::AdmittanceTracker;
use estimator::DifferenceEstimator;
use exo_frames::{JOINTS, Joint};
use impedance::ImpedanceCoefficients;
use inertia::InertiaCompensator;
use observer::KalmanObserver;

/// What the compensation reads each tick, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensationInput {
    /// Joint angle, rad.
    pub angle: [f32; JOINTS],
    /// Measured joint velocity, rad/s (used where bit `j` of `velocity_measured` is set).
    pub velocity: [f32; JOINTS],
    /// Bit `j` set: `velocity[j]` is measured.
    pub velocity_measured: u8,
    /// Interaction torque (wearer on exoskeleton), N m.
    pub interaction_torque: [f32; JOINTS],
    /// False: the joint's readings are invalid this tick (estimators hold, torque terms zero).
    pub valid: [bool; JOINTS],
    /// False: estimates are computed but the torque terms are zero.
    pub enabled: [bool; JOINTS],
}

/// What the compensation produced this tick, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensationOutput {
    /// Velocity the rest of the controller uses (measured where available, else the
    /// smoothed-difference estimate), rad/s.
    pub velocity: [f32; JOINTS],
    /// Smoothed-difference acceleration estimate, rad/s².
    pub acceleration: [f32; JOINTS],
    /// Acceleration after the inertia compensator's low-pass, rad/s² (0 where inertia
    /// compensation is off in the config).
    pub acceleration_filtered: [f32; JOINTS],
    /// Virtual impedance compensation torque, N m.
    pub impedance: [f32; JOINTS],
    /// Admittance LQ tracker torque, N m.
    pub admittance: [f32; JOINTS],
    /// Emulated inertia compensation torque added to the command directly, N m (0 when it acts
    /// through the admittance model).
    pub inertia: [f32; JOINTS],
    /// Kalman observer angle, rad (the measured angle where no stage reads the observer: it is
    /// not run there).
    pub observer_angle: [f32; JOINTS],
    /// Kalman observer velocity, rad/s (the velocity estimate where no stage reads the
    /// observer).
    pub observer_velocity: [f32; JOINTS],
    /// Admittance-model reference angle, rad (the observer angle while admittance is off).
    pub reference_angle: [f32; JOINTS],
    /// Admittance-model reference velocity, rad/s.
    pub reference_velocity: [f32; JOINTS],
    /// LQ tracker error integral, rad s.
    pub lq_integral: [f32; JOINTS],
}

/// The state of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct JointState {
    difference: DifferenceEstimator,
    observer: KalmanObserver,
    inertia: InertiaCompensator,
    tracker: AdmittanceTracker,
    /// Torque this module commanded last tick (the observer's input).
    last_torque: f32,
}

impl JointState {
    /// True if every state is finite. Checked every tick for every joint, so the common case
    /// is one sum and one comparison (a finite sum of the states means each is finite); only a
    /// non-finite sum, which an overflow of finite states could also give, checks them one by
    /// one. Same answer as the one-by-one check, for every state.
    fn is_finite(&self) -> bool {
        let sum = self.difference.state_sum()
            + self.observer.state_sum()
            + self.inertia.state_sum()
            + self.tracker.state_sum()
            + self.last_torque;
        sum.is_finite() || self.is_each_finite()
    }

    #[cold]
    fn is_each_finite(&self) -> bool {
        self.difference.is_finite()
            && self.observer.is_finite()
            && self.inertia.is_finite()
            && self.tracker.is_finite()
            && self.last_torque.is_finite()
    }
}

/// The compensation state of all four joints: no heap, a few hundred bytes.
#[derive(Clone, Debug)]
pub struct Compensation {
    joints: [JointState; JOINTS],
}

impl Compensation {
    /// A fresh state for this configuration.
    pub fn new(config: &CompensationConfig) -> Self {
        let _ = config; // all state starts at rest; the config is read every step
        Self {
            joints: [JointState::default(); JOINTS],
        }
    }

    /// Forgets all history (filters, observer, admittance model).
    pub fn reset(&mut self) {
        self.joints = [JointState::default(); JOINTS];
    }

    /// One tick for all joints; every field of `out` is overwritten (each joint's values are
    /// written once, in place, instead of clearing the whole output first).
    pub fn step(
        &mut self,
        config: &CompensationConfig,
        input: &CompensationInput,
        out: &mut CompensationOutput,
    ) {
        self.step_with(config, &joint_constants(config), input, out);
    }

    /// [`Self::step`] with the per-joint constants computed beforehand (`constants` must be
    /// `joint_constants(config)`: the controller keeps them in its
    /// [`crate::derived::Derived`]).
    pub fn step_with<O: CompensationSink>(
        &mut self,
        config: &CompensationConfig,
        constants: &[JointConstants; JOINTS],
        input: &CompensationInput,
        out: &mut O,
    ) {
        for joint in Joint::ALL {
            let j = joint as usize;
            let state = &mut self.joints[j];
            let c = match joint {
                Joint::LeftHip => config.left_hip.parts(),
                Joint::LeftKnee => config.left_knee.parts(),
                Joint::RightHip => config.right_hip.parts(),
                Joint::RightKnee => config.right_knee.parts(),
            };
            step_joint(
                &config.estimator,
                &c,
                &constants[j],
                state,
                input,
                joint,
                out,
            );
            if !state.is_finite() {
                // Unreachable with finite inputs of sane size; never let it spread.
                *state = JointState::default();
                out.set(j, &JointOutput::default());
            }
        }
    }
}

/// What the tick reads of a joint's configuration besides its [`JointConstants`]: none
/// of it depends on the joint's kind, so one body of [`step_joint`] serves every joint.
struct JointRefs<'a> {
    observer: &'a ObserverConfig,
    inertia: &'a InertiaConfig,
    admittance: &'a AdmittanceConfig,
}

impl<K: JointKind> JointCompensationConfig<K> {
    fn parts(&self) -> JointRefs<'_> {
        JointRefs {
            observer: &self.observer,
            inertia: &self.inertia,
            admittance: &self.admittance,
        }
    }
}

/// What a joint's tick needs of its configuration computed once per configuration (in
/// [`crate::derived::Derived::new`]) instead of every tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointConstants {
    /// Eq (10)'s coefficients (Lee & Sankai 2005).
    pub impedance: ImpedanceCoefficients,
    /// Whether a stage reads the Kalman observer: the admittance model always, impedance and
    /// inertia compensation with the observer as their estimate. Elsewhere it is not run.
    pub observed: bool,
}

impl JointConstants {
    fn new<K: JointKind>(c: &JointCompensationConfig<K>) -> Self {
        let reads =
            |enabled: bool, source: EstimateSource| enabled && source == EstimateSource::Observer;
        Self {
            impedance: ImpedanceCoefficients::new(&c.impedance),
            observed: c.admittance.enabled
                || reads(c.inertia.enabled, c.inertia.source)
                || reads(c.impedance.enabled, c.impedance.source),
        }
    }
}

/// The constants of every joint, in joint order.
pub fn joint_constants(config: &CompensationConfig) -> [JointConstants; JOINTS] {
    [
        JointConstants::new(&config.left_hip),
        JointConstants::new(&config.left_knee),
        JointConstants::new(&config.right_hip),
        JointConstants::new(&config.right_knee),
    ]
}

/// One joint's values of a [`CompensationOutput`], as a tick computes them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointOutput {
    /// See [`CompensationOutput::velocity`].
    pub velocity: f32,
    /// See [`CompensationOutput::acceleration`].
    pub acceleration: f32,
    /// See [`CompensationOutput::acceleration_filtered`].
    pub acceleration_filtered: f32,
    /// See [`CompensationOutput::impedance`].
    pub impedance: f32,
    /// See [`CompensationOutput::admittance`].
    pub admittance: f32,
    /// See [`CompensationOutput::inertia`].
    pub inertia: f32,
    /// See [`CompensationOutput::observer_angle`].
    pub observer_angle: f32,
    /// See [`CompensationOutput::observer_velocity`].
    pub observer_velocity: f32,
    /// See [`CompensationOutput::reference_angle`].
    pub reference_angle: f32,
    /// See [`CompensationOutput::reference_velocity`].
    pub reference_velocity: f32,
    /// See [`CompensationOutput::lq_integral`].
    pub lq_integral: f32,
}

/// Where [`Compensation::step_with`] puts each joint's values: a [`CompensationOutput`], or
/// (the controller) the diagnostics frame itself, so that they are stored once, where they are
/// read, instead of being copied there every tick.
pub trait CompensationSink {
    /// Stores joint `j`'s values of this tick.
    fn set(&mut self, j: usize, o: &JointOutput) {
        self.put(j, Value::Velocity, o.velocity);
        self.put(j, Value::Acceleration, o.acceleration);
        self.put(j, Value::AccelerationFiltered, o.acceleration_filtered);
        self.put(j, Value::Impedance, o.impedance);
        self.put(j, Value::Admittance, o.admittance);
        self.put(j, Value::Inertia, o.inertia);
        self.put(j, Value::ObserverAngle, o.observer_angle);
        self.put(j, Value::ObserverVelocity, o.observer_velocity);
        self.put(j, Value::ReferenceAngle, o.reference_angle);
        self.put(j, Value::ReferenceVelocity, o.reference_velocity);
        self.put(j, Value::LqIntegral, o.lq_integral);
    }

    /// Stores one of joint `j`'s values of this tick.
    fn put(&mut self, j: usize, value: Value, v: f32);
}

/// One of a joint's values of a tick, as [`JointOutput`] names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Value {
    /// [`JointOutput::velocity`].
    Velocity,
    /// [`JointOutput::acceleration`].
    Acceleration,
    /// [`JointOutput::acceleration_filtered`].
    AccelerationFiltered,
    /// [`JointOutput::impedance`].
    Impedance,
    /// [`JointOutput::admittance`].
    Admittance,
    /// [`JointOutput::inertia`].
    Inertia,
    /// [`JointOutput::observer_angle`].
    ObserverAngle,
    /// [`JointOutput::observer_velocity`].
    ObserverVelocity,
    /// [`JointOutput::reference_angle`].
    ReferenceAngle,
    /// [`JointOutput::reference_velocity`].
    ReferenceVelocity,
    /// [`JointOutput::lq_integral`].
    LqIntegral,
}

impl CompensationSink for CompensationOutput {
    #[inline(always)]
    fn put(&mut self, j: usize, value: Value, v: f32) {
        let field = match value {
            Value::Velocity => &mut self.velocity,
            Value::Acceleration => &mut self.acceleration,
            Value::AccelerationFiltered => &mut self.acceleration_filtered,
            Value::Impedance => &mut self.impedance,
            Value::Admittance => &mut self.admittance,
            Value::Inertia => &mut self.inertia,
            Value::ObserverAngle => &mut self.observer_angle,
            Value::ObserverVelocity => &mut self.observer_velocity,
            Value::ReferenceAngle => &mut self.reference_angle,
            Value::ReferenceVelocity => &mut self.reference_velocity,
            Value::LqIntegral => &mut self.lq_integral,
        };
        field[j] = v;
    }
}

fn finite_or_zero(v: f32) -> f32 {
    if v.is_finite() { v } else { 0.0 }
}

// The joint's configuration, its constants, its state and the input; puts the joint's values
// into `out`. One body for every joint, inlined into its one caller's loop: no call and no
// argument passing per joint.
#[inline(always)]
fn step_joint(
    e: &EstimatorConfig,
    c: &JointRefs,
    constants: &JointConstants,
    s: &mut JointState,
    input: &CompensationInput,
    joint: Joint,
    out: &mut impl CompensationSink,
) {
    let j = joint as usize;
    let angle = input.angle[j];
    let measured = input.velocity_measured & (1 << j) != 0;
    let measured_velocity = measured.then_some(input.velocity[j]);
    let torque_in = input.interaction_torque[j];
    let valid = input.valid[j]
        && angle.is_finite()
        && measured_velocity.is_none_or(f32::is_finite)
        && torque_in.is_finite();

    if !valid {
        s.difference.skip();
        s.observer.skip();
        s.tracker.release(s.observer.state());
        s.last_torque = 0.0;
        let x = s.observer.state();
        out.set(
            j,
            &JointOutput {
                velocity: s.difference.velocity(),
                acceleration: s.difference.acceleration(),
                acceleration_filtered: s.inertia.filtered(),
                observer_angle: x[0],
                observer_velocity: x[1],
                reference_angle: x[0],
                reference_velocity: x[1],
                impedance: 0.0,
                admittance: 0.0,
                inertia: 0.0,
                lq_integral: 0.0,
            },
        );
        return;
    }

    // 1. smoothed differences (Lee & Sankai 2005 §2.2)
    let (velocity, acceleration) = s.difference.step(
        &e.velocity_sos,
        &e.acceleration_sos,
        angle,
        measured_velocity,
    );
    // 2. Kalman observer (Aguirre-Ollinger et al. 2010 Fig. 10), where a stage reads it
    //    (`JointConstants::observed`). Elsewhere it is not run (two of the four joints of a
    //    profile with hip impedance and knee admittance) and rests unprimed, so a configuration
    //    that starts reading it primes it from the measured angle and velocity, as after a gap;
    //    the frame then reports the angle and the velocity estimate in its place.
    let k = &constants.impedance;
    let (x, observer_acceleration) = if constants.observed {
        let x = s.observer.step(
            c.observer,
            s.last_torque,
            angle,
            measured_velocity,
            velocity,
        );
        (x, s.observer.acceleration())
    } else {
        s.observer.skip();
        ([angle, velocity], acceleration)
    };

    // Each value goes to the sink as soon as it is known: fewer values held across the stages.
    out.put(j, Value::Velocity, velocity);
    out.put(j, Value::Acceleration, acceleration);
    out.put(j, Value::ObserverAngle, x[0]);
    out.put(j, Value::ObserverVelocity, x[1]);

    let enabled = input.enabled[j];
    // 3. inertia compensator (Aguirre-Ollinger et al. 2010 eq (11)). While it is on in the
    //    config it is filtered every tick, also while the joint is not enabled, so enabling the
    //    joint is bumpless. Off in the config, its low-pass is not run at all and rests at zero
    //    (`acceleration_filtered` reports 0): switching it on (a new config) starts from rest, so
    //    τ_ic rises with the filter from 0 instead of stepping.
    let tau_ic = if c.inertia.enabled {
        let (_, a_ic) = pick(
            c.inertia.source,
            velocity,
            acceleration,
            x[1],
            observer_acceleration,
        );
        let (filtered, tau_ic) = s.inertia.step(c.inertia, a_ic);
        out.put(j, Value::AccelerationFiltered, filtered);
        tau_ic
    } else {
        s.inertia.reset();
        out.put(j, Value::AccelerationFiltered, 0.0);
        0.0
    };

    // 4. virtual impedance (Lee & Sankai 2005 eq (10)); with a hip coupling the gravity term needs the
    //    same leg's hip angle, and without a valid one the term is not computed this tick
    let hip = if k.gravity_hip_coupling == 0.0 {
        Some(0.0)
    } else {
        let h = joint.leg().hip() as usize;
        let angle = input.angle[h];
        (input.valid[h] && angle.is_finite()).then_some(angle)
    };
    let impedance = match (k.enabled, hip) {
        (true, Some(hip)) if enabled => {
            let (v, a) = pick(
                k.source,
                velocity,
                acceleration,
                x[1],
                observer_acceleration,
            );
            finite_or_zero(impedance::torque_with(k, angle, hip, v, a))
        }
        _ => 0.0,
    };

    // 5. admittance + LQ tracker (Aguirre-Ollinger et al. 2010 eq (15)–(17), Fig. 10)
    let (admittance, inertia) = if c.admittance.enabled && enabled {
        let t = s.tracker.step(c.admittance, x, torque_in + tau_ic);
        out.put(j, Value::ReferenceAngle, t.reference_angle);
        out.put(j, Value::ReferenceVelocity, t.reference_velocity);
        out.put(j, Value::LqIntegral, t.integral);
        (finite_or_zero(t.torque), 0.0)
    } else {
        s.tracker.release(x);
        out.put(j, Value::ReferenceAngle, x[0]);
        out.put(j, Value::ReferenceVelocity, x[1]);
        out.put(j, Value::LqIntegral, 0.0);
        let direct = if enabled { finite_or_zero(tau_ic) } else { 0.0 };
        (0.0, direct)
    };

    out.put(j, Value::Impedance, impedance);
    out.put(j, Value::Admittance, admittance);
    out.put(j, Value::Inertia, inertia);
    s.last_torque = impedance + admittance + inertia;
}

/// `(velocity, acceleration)` from the selected estimate.
fn pick(src: EstimateSource, v_diff: f32, a_diff: f32, v_obs: f32, a_obs: f32) -> (f32, f32) {
    match src {
        EstimateSource::Difference => (v_diff, a_diff),
        EstimateSource::Observer => (v_obs, a_obs),
    }
}
