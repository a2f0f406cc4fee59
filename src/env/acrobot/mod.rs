//! Acrobot-v1, as Gymnasium 1.x computes it (`gymnasium/envs/classic_control/acrobot.py`; Sutton
//! 1996 and Sutton & Barto's book, with the "book" dynamics).
//!
//! State `(theta1, theta2, dtheta1, dtheta2)` in f64; torques (-1, 0, +1) for actions (0, 1, 2);
//! one RK4 step of `dt = 0.2` over `_dsdt` with the torque appended as a fifth component (its
//! derivative 0); then `wrap` of both angles to [-pi, pi] and `bound` of the velocities to
//! +-4 pi and +-9 pi; terminated when `-cos(theta1) - cos(theta2 + theta1) > 1.0`; reward -1.0,
//! 0.0 on the terminating step; time limit 500 (docs#cartpole-and-acrobot). The observation is
//! `(cos theta1, sin theta1, cos theta2, sin theta2, dtheta1, dtheta2)`.
//!
//! The reset draws uniform(-0.1, 0.1) per component and **casts it to float32**, as Gymnasium does,
//! so the first step starts from float32 values. Gymnasium's *reset observation* then takes numpy's
//! float32 `cos`/`sin` of those float32 angles, a SIMD routine of numpy's own that is not correctly
//! rounded; ftql takes the f64 cos/sin and rounds to f32, which differs from numpy in the last
//! float32 bit for about 0.1% of angles (measured with numpy 2.4.6: 56 of 100,000). Only that one
//! observation is affected: every state, and every observation after a step (float64 trig),
//! equals Gymnasium's bit for bit (tested).
//!
//! [`derivs`] and [`rk4`] are written once over [`Real`]; `wrap` and `bound` keep Python's
//! semantics (`while` loops, `min(max(x, m), M)`), as masks on the lanes. Python's `x**2` is the C
//! library's `pow`, not `x * x` (they differ in the last bit for ~0.09% of inputs), so the
//! Gymnasium-exact scalar path squares with `pow` ([`Math`]).
//!
//! ```
//! use ftql::env::{Environment, acrobot::Acrobot};
//! let env = Acrobot::default();
//! let s = env.step(&[0.0; 4], 2, None); // torque +1 from rest
//! assert!(s[3] > 0.0 && !env.terminated(&s));
//! assert_eq!((env.rewards().step, env.rewards().terminal), (-1.0, 0.0));
//! ```

use super::spec::{Environment, LaneEnv, Rewards, Space, Spec};
use super::{CosKind, poly_cos_lanes, poly_sin_lanes};
use crate::simd::{Lanes, Real};
use std::f64::consts::PI;

crate::env_params! {
    /// Acrobot-v1's parameters, named as Gymnasium names them (docs#parameters).
    pub struct Acrobot {
        params {
            /// Length of link 1.
            link_length_1: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Length of link 2 (Gymnasium draws with it; the dynamics do not use it).
            link_length_2: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Mass of link 1.
            link_mass_1: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Mass of link 2.
            link_mass_2: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Position of the centre of mass of link 1.
            link_com_pos_1: f64 = 0.5, if |v| v > 0.0, "> 0 (finite)";
            /// Position of the centre of mass of link 2.
            link_com_pos_2: f64 = 0.5, if |v| v > 0.0, "> 0 (finite)";
            /// Moment of inertia of both links.
            link_moi: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Bound of the first joint's angular velocity.
            max_vel_1: f64 = 4.0 * PI, if |v| v > 0.0, "> 0 (finite)";
            /// Bound of the second joint's angular velocity.
            max_vel_2: f64 = 9.0 * PI, if |v| v > 0.0, "> 0 (finite)";
            /// Half-width of the uniform torque noise added after the action, one draw per step
            /// from the learner's stream (0: off, draws nothing).
            torque_noise_max: f64 = 0.0, if |v| v >= 0.0, ">= 0 (finite)";
            /// Seconds per step (one RK4 step).
            dt: f64 = 0.2, if |v| v > 0.0 && v <= 1.0, "0 < dt <= 1";
        }
        /// Time limit (Gymnasium's `TimeLimit`, 500).
        max_steps: u32 = 500;
        /// The reset box, per state component (Gymnasium: uniform(-0.1, 0.1) for each).
        start_low: [f64; 4] = [-0.1; 4];
        start_high: [f64; 4] = [0.1; 4];
        /// docs#perturbations's action noise (0: off).
        action_noise: f64 = 0.0;
        /// docs#perturbations's observation noise per observation dimension (0: off).
        obs_noise: [f64; 6] = [0.0; 6];
        /// Not serialised: a learner's `cos` option sets it.
        #[serde(skip)]
        trig: CosKind = CosKind::Libm;
    }
}

/// Gymnasium's `AVAIL_TORQUE`.
pub const TORQUES: [f64; 3] = [-1.0, 0.0, 1.0];
const G: f64 = 9.8;

/// The constants of `_dsdt`, in the lanes' type.
#[derive(Clone, Copy, Debug)]
pub struct LaneParams<T> {
    pub m1: T,
    pub m2: T,
    pub l1: T,
    pub lc1: T,
    pub lc2: T,
    pub i1: T,
    pub i2: T,
    pub max_vel_1: T,
    pub max_vel_2: T,
    pub dt: T,
    pub torque_noise_max: T,
}

impl Acrobot {
    pub fn consts<T: Real>(&self) -> LaneParams<T> {
        LaneParams {
            m1: T::c(self.link_mass_1),
            m2: T::c(self.link_mass_2),
            l1: T::c(self.link_length_1),
            lc1: T::c(self.link_com_pos_1),
            lc2: T::c(self.link_com_pos_2),
            i1: T::c(self.link_moi),
            i2: T::c(self.link_moi),
            max_vel_1: T::c(self.max_vel_1),
            max_vel_2: T::c(self.max_vel_2),
            dt: T::c(self.dt),
            torque_noise_max: T::c(self.torque_noise_max),
        }
    }
}

/// The functions of the dynamics that are not plain arithmetic: `sin`, `cos` and Python's `x**2`
/// ([`CosKind::square`]), the C library's for the scalar reference under `Libm`, the shared
/// polynomial and `x * x` otherwise.
pub trait Math<T>: Copy {
    fn sin(self, x: T) -> T;
    fn cos(self, x: T) -> T;
    fn sq(self, x: T) -> T;
}

impl Math<f64> for CosKind {
    #[inline(always)]
    fn sin(self, x: f64) -> f64 {
        CosKind::sin(self, x)
    }
    #[inline(always)]
    fn cos(self, x: f64) -> f64 {
        CosKind::cos(self, x)
    }
    #[inline(always)]
    fn sq(self, x: f64) -> f64 {
        self.square(x)
    }
}

/// The lanes' math: the shared polynomial and `x * x`.
#[derive(Clone, Copy)]
pub struct LaneMath;

impl<V: Lanes> Math<V> for LaneMath {
    #[inline(always)]
    fn sin(self, x: V) -> V {
        poly_sin_lanes(x)
    }
    #[inline(always)]
    fn cos(self, x: V) -> V {
        poly_cos_lanes(x)
    }
    #[inline(always)]
    fn sq(self, x: V) -> V {
        x * x
    }
}

/// Gymnasium's `_dsdt` with `book` dynamics: the derivative of `(theta1, theta2, dtheta1,
/// dtheta2)` under torque `a` (the fifth component's derivative, 0, is left implicit). Every
/// `**2` of the Python source is `m.sq`.
#[inline(always)]
pub fn derivs<T: Real>(p: &LaneParams<T>, s: [T; 4], a: T, m: impl Math<T>) -> [T; 4] {
    let LaneParams {
        m1,
        m2,
        l1,
        lc1,
        lc2,
        i1,
        i2,
        ..
    } = *p;
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let g = T::c(G);
    let two = T::c(2.0);
    let cos2 = m.cos(theta2);
    let sin2 = m.sin(theta2);
    let d1 = m1 * m.sq(lc1) + m2 * (m.sq(l1) + m.sq(lc2) + two * l1 * lc2 * cos2) + i1 + i2;
    let d2 = m2 * (m.sq(lc2) + l1 * lc2 * cos2) + i2;
    let phi2 = m2 * lc2 * g * m.cos(theta1 + theta2 - T::c(PI / 2.0));
    let phi1 = -m2 * l1 * lc2 * m.sq(dtheta2) * sin2
        - two * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin2
        + (m1 * lc1 + m2 * l1) * g * m.cos(theta1 - T::c(PI / 2.0))
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * m.sq(dtheta1) * sin2 - phi2)
        / (m2 * m.sq(lc2) + i2 - m.sq(d2) / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// Gymnasium's `rk4` over `t = [0, dt]`: one classical Runge–Kutta step, `y0 + dt / 6 * (k1 + 2 k2
/// + 2 k3 + k4)` with numpy's element-wise order.
#[inline(always)]
pub fn rk4<T: Real>(p: &LaneParams<T>, y0: [T; 4], a: T, m: impl Math<T>) -> [T; 4] {
    let dt = p.dt;
    let dt2 = dt / T::c(2.0);
    let two = T::c(2.0);
    let at = |k: &[T; 4], h: T| std::array::from_fn(|i| y0[i] + h * k[i]);
    let k1 = derivs(p, y0, a, m);
    let k2 = derivs(p, at(&k1, dt2), a, m);
    let k3 = derivs(p, at(&k2, dt2), a, m);
    let k4 = derivs(p, at(&k3, dt), a, m);
    let sixth = dt / T::c(6.0);
    std::array::from_fn(|i| y0[i] + sixth * (k1[i] + two * k2[i] + two * k3[i] + k4[i]))
}

/// Gymnasium's `wrap(x, -pi, pi)`: `while x > M: x -= M - m`, then `while x < m: x += M - m`.
#[inline]
fn wrap(mut x: f64) -> f64 {
    let diff = PI - -PI;
    while x > PI {
        x -= diff;
    }
    while x < -PI {
        x += diff;
    }
    x
}

/// [`wrap`] on lanes: the loops run while any lane still needs them, each lane moving only while
/// its own condition holds, so every lane takes exactly the scalar loop's steps.
#[inline(always)]
fn wrap_lanes<V: Lanes>(mut x: V) -> V {
    let (m, big) = (V::splat(-PI), V::splat(PI));
    let diff = V::splat(PI - -PI);
    loop {
        let over = x.gt(big);
        if !over.any() {
            break;
        }
        x = V::select(over, x - diff, x);
    }
    loop {
        let under = x.lt(m);
        if !under.any() {
            break;
        }
        x = V::select(under, x + diff, x);
    }
    x
}

/// Python's `min(max(x, m), M)`: `max` keeps `x` unless `m > x`, `min` keeps it unless `M < x`.
#[inline]
fn bound(x: f64, m: f64, big: f64) -> f64 {
    let y = if m > x { m } else { x };
    if big < y { big } else { y }
}

#[inline(always)]
fn bound_lanes<V: Lanes>(x: V, m: V, big: V) -> V {
    let y = V::select(m.gt(x), m, x);
    V::select(big.lt(y), big, y)
}

impl Environment for Acrobot {
    const SPEC: Spec = Spec {
        name: "acrobot",
        gym_id: "Acrobot-v1",
        reward_threshold: Some(-100.0),
        state_names: &["theta1", "theta2", "dtheta1", "dtheta2"],
        obs_names: &[
            "cos_theta1",
            "sin_theta1",
            "cos_theta2",
            "sin_theta2",
            "dtheta1",
            "dtheta2",
        ],
    };
    const N_ACTIONS: usize = 3;
    type State = [f64; 4];
    type Obs = [f64; 6];

    crate::env_common_settings!();

    /// uniform(low, high) per component, then Gymnasium's `.astype(np.float32)`.
    fn reset(&self, mut unit: impl FnMut() -> f64) -> [f64; 4] {
        std::array::from_fn(|i| {
            (self.start_low[i] + (self.start_high[i] - self.start_low[i]) * unit()) as f32 as f64
        })
    }

    fn step(&self, s: &[f64; 4], action: usize, dyn_u: Option<f64>) -> [f64; 4] {
        let mut torque = TORQUES[action];
        if let Some(u) = dyn_u {
            // numpy's uniform(-t, t): low + (high - low) * u.
            let t = self.torque_noise_max;
            torque += -t + (t - -t) * u;
        }
        let p = self.consts::<f64>();
        let ns = rk4(&p, *s, torque, self.trig);
        [
            wrap(ns[0]),
            wrap(ns[1]),
            bound(ns[2], -self.max_vel_1, self.max_vel_1),
            bound(ns[3], -self.max_vel_2, self.max_vel_2),
        ]
    }

    fn terminated(&self, s: &[f64; 4]) -> bool {
        -self.trig.cos(s[0]) - self.trig.cos(s[1] + s[0]) > 1.0
    }

    fn rewards(&self) -> Rewards {
        Rewards {
            step: -1.0,
            terminal: 0.0,
        }
    }

    fn observe(&self, s: &[f64; 4]) -> [f64; 6] {
        let t = self.trig;
        [
            t.cos(s[0]),
            t.sin(s[0]),
            t.cos(s[1]),
            t.sin(s[1]),
            s[2],
            s[3],
        ]
    }

    fn dynamics_noisy(&self) -> bool {
        self.torque_noise_max > 0.0
    }

    /// Gymnasium's float32 box: the cosines and sines in [-1, 1], the velocities bounded by
    /// `max_vel_1` and `max_vel_2`.
    fn observation_space(&self) -> Space<[f64; 6]> {
        let v1 = self.max_vel_1 as f32 as f64;
        let v2 = self.max_vel_2 as f32 as f64;
        let high = [1.0, 1.0, 1.0, 1.0, v1, v2];
        Space::Box {
            low: high.map(|h| -h),
            high,
        }
    }
}

impl LaneEnv for Acrobot {
    type LaneState<V: Lanes> = [V; 4];
    type LaneObs<V: Lanes> = [V; 6];
    /// Three, as the batch learner's row was before it was the environment's (its layout kept).
    type Row<V: Lanes> = [V; 3];
    type LaneParams<V: Lanes> = LaneParams<V>;

    fn lane_params<V: Lanes>(&self) -> LaneParams<V> {
        self.consts::<V>()
    }

    fn set_lane<V: Lanes>(&self, p: &mut LaneParams<V>, i: usize) {
        let d = self.consts::<f64>();
        for (v, x) in [
            (&mut p.m1, d.m1),
            (&mut p.m2, d.m2),
            (&mut p.l1, d.l1),
            (&mut p.lc1, d.lc1),
            (&mut p.lc2, d.lc2),
            (&mut p.i1, d.i1),
            (&mut p.i2, d.i2),
            (&mut p.max_vel_1, d.max_vel_1),
            (&mut p.max_vel_2, d.max_vel_2),
            (&mut p.dt, d.dt),
            (&mut p.torque_noise_max, d.torque_noise_max),
        ] {
            v.lanes_mut()[i] = x;
        }
    }

    #[inline(always)]
    fn step_lanes<V: Lanes>(
        p: &LaneParams<V>,
        s: &mut [V; 4],
        action: V,
        dyn_u: Option<(V, V)>,
    ) -> V {
        let mut torque = action - V::splat(1.0);
        if let Some((u, on)) = dyn_u {
            let t = p.torque_noise_max;
            torque = V::select(on, torque + (-t + (t - -t) * u), torque);
        }
        let ns = rk4(p, *s, torque, LaneMath);
        *s = [
            wrap_lanes(ns[0]),
            wrap_lanes(ns[1]),
            bound_lanes(ns[2], -p.max_vel_1, p.max_vel_1),
            bound_lanes(ns[3], -p.max_vel_2, p.max_vel_2),
        ];
        (-poly_cos_lanes(s[0]) - poly_cos_lanes(s[1] + s[0])).gt(V::splat(1.0))
    }

    fn reset_lanes<V: Lanes>(&self, mut draw: impl FnMut() -> V) -> [V; 4] {
        std::array::from_fn(|i| {
            (V::splat(self.start_low[i])
                + V::splat(self.start_high[i] - self.start_low[i]) * draw())
            .round_f32()
        })
    }

    #[inline(always)]
    fn observe_lanes<V: Lanes>(_p: &LaneParams<V>, s: &[V; 4]) -> [V; 6] {
        [
            poly_cos_lanes(s[0]),
            poly_sin_lanes(s[0]),
            poly_cos_lanes(s[1]),
            poly_sin_lanes(s[1]),
            s[2],
            s[3],
        ]
    }
}
