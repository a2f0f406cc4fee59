//! CartPole-v1, as Gymnasium 1.x computes it (`gymnasium/envs/classic_control/cartpole.py`; the
//! task of Barto, Sutton and Anderson 1983, with Florian's 2005 corrected equations).
//!
//! State `(x, x_dot, theta, theta_dot)` in f64; action 1 pushes right, 0 left; one Euler step of
//! `tau = 0.02`; terminated when `|x| > 2.4` or `|theta| > 12 * 2 * pi / 360`; reward 1.0 on every
//! step, the terminating one included; time limit 500 (docs#cartpole-and-acrobot). Every operation below is in
//! Gymnasium's order (Python evaluates `a * b * c` as `(a * b) * c`), and [`dynamics`] is written
//! once over [`Real`] for the scalar reference and the lanes. With the C library's sin and cos the
//! scalar step reproduces Gymnasium bit for bit (`tests/data/cartpole-v1-gymnasium.csv`).
//!
//! ```
//! use ftql::env::{Environment, cartpole::CartPole};
//! let env = CartPole::default();
//! let s = env.step(&[0.0, 0.0, 0.0, 0.0], 0, None); // push left from rest
//! assert_eq!(s[0], 0.0); // Euler: x moves with the old velocity
//! assert!(s[1] < 0.0 && s[3] > 0.0); // the cart goes left, the pole tips right
//! ```

use super::spec::{Environment, LaneEnv, Rewards, Space, Spec};
use super::{CosKind, poly_cos_lanes, poly_sin_lanes};
use crate::simd::{Lanes, Real};

crate::env_params! {
    /// CartPole-v1's parameters, named as Gymnasium names them (docs#parameters).
    pub struct CartPole {
        params {
            /// Gravity, m/s^2.
            gravity: f64 = 9.8, if |v| v >= 0.0, ">= 0 (finite)";
            /// Mass of the cart.
            masscart: f64 = 1.0, if |v| v > 0.0, "> 0 (finite)";
            /// Mass of the pole.
            masspole: f64 = 0.1, if |v| v > 0.0, "> 0 (finite)";
            /// Half the pole's length.
            length: f64 = 0.5, if |v| v > 0.0, "> 0 (finite)";
            /// Force of a push.
            force_mag: f64 = 10.0, if |v| v >= 0.0, ">= 0 (finite)";
            /// Seconds between state updates.
            tau: f64 = 0.02, if |v| v > 0.0 && v <= 1.0, "0 < tau <= 1";
            /// The cart's position beyond which the episode terminates.
            x_threshold: f64 = 2.4, if |v| v > 0.0, "> 0 (finite)";
            /// The pole's angle (radians) beyond which the episode terminates.
            theta_threshold_radians: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0,
                if |v| v > 0.0, "> 0 (finite)";
        }
        /// Time limit (Gymnasium's `TimeLimit`, 500).
        max_steps: u32 = 500;
        /// The reset box, per state component (Gymnasium: uniform(-0.05, 0.05) for each).
        start_low: [f64; 4] = [-0.05; 4];
        start_high: [f64; 4] = [0.05; 4];
        /// docs#perturbations's action noise (0: off).
        action_noise: f64 = 0.0;
        /// docs#perturbations's observation noise per observation dimension (0: off).
        obs_noise: [f64; 4] = [0.0; 4];
        /// Not serialised: a learner's `cos` option sets it.
        #[serde(skip)]
        trig: CosKind = CosKind::Libm;
    }
}

/// The derived constants Gymnasium computes in `__init__`.
#[derive(Clone, Copy, Debug)]
pub struct Derived<T> {
    pub gravity: T,
    pub masspole: T,
    pub total_mass: T,
    pub length: T,
    pub polemass_length: T,
    pub force_mag: T,
    pub tau: T,
    pub x_threshold: T,
    pub theta_threshold: T,
}

impl CartPole {
    pub fn derived<T: Real>(&self) -> Derived<T> {
        Derived {
            gravity: T::c(self.gravity),
            masspole: T::c(self.masspole),
            total_mass: T::c(self.masspole + self.masscart),
            length: T::c(self.length),
            polemass_length: T::c(self.masspole * self.length),
            force_mag: T::c(self.force_mag),
            tau: T::c(self.tau),
            x_threshold: T::c(self.x_threshold),
            theta_threshold: T::c(self.theta_threshold_radians),
        }
    }
}

/// One Euler step from `s` with the signed force `force`, given `sin theta` and `cos theta`
/// (Gymnasium's `step`, line for line).
#[inline(always)]
pub fn dynamics<T: Real>(p: &Derived<T>, s: [T; 4], force: T, sintheta: T, costheta: T) -> [T; 4] {
    let [x, x_dot, theta, theta_dot] = s;
    let temp = (force + p.polemass_length * (theta_dot * theta_dot) * sintheta) / p.total_mass;
    let thetaacc = (p.gravity * sintheta - costheta * temp)
        / (p.length * (T::c(4.0 / 3.0) - p.masspole * (costheta * costheta) / p.total_mass));
    let xacc = temp - p.polemass_length * thetaacc * costheta / p.total_mass;
    [
        x + p.tau * x_dot,
        x_dot + p.tau * xacc,
        theta + p.tau * theta_dot,
        theta_dot + p.tau * thetaacc,
    ]
}

impl Environment for CartPole {
    const SPEC: Spec = Spec {
        name: "cartpole",
        gym_id: "CartPole-v1",
        reward_threshold: Some(475.0),
        state_names: &["x", "x_dot", "theta", "theta_dot"],
        obs_names: &["x", "x_dot", "theta", "theta_dot"],
    };
    const N_ACTIONS: usize = 2;
    type State = [f64; 4];
    type Obs = [f64; 4];

    crate::env_common_settings!();

    fn reset(&self, mut unit: impl FnMut() -> f64) -> [f64; 4] {
        std::array::from_fn(|i| {
            self.start_low[i] + (self.start_high[i] - self.start_low[i]) * unit()
        })
    }

    #[inline]
    fn step(&self, s: &[f64; 4], action: usize, _dyn_u: Option<f64>) -> [f64; 4] {
        let p = self.derived::<f64>();
        let force = if action == 1 {
            self.force_mag
        } else {
            -self.force_mag
        };
        let (sin, cos) = (self.trig.sin(s[2]), self.trig.cos(s[2]));
        dynamics(&p, *s, force, sin, cos)
    }

    #[inline]
    fn terminated(&self, s: &[f64; 4]) -> bool {
        s[0] < -self.x_threshold
            || s[0] > self.x_threshold
            || s[2] < -self.theta_threshold_radians
            || s[2] > self.theta_threshold_radians
    }

    fn rewards(&self) -> Rewards {
        Rewards {
            step: 1.0,
            terminal: 1.0,
        }
    }

    #[inline]
    fn observe(&self, s: &[f64; 4]) -> [f64; 4] {
        *s
    }

    /// Gymnasium's: twice the termination thresholds, the velocities unbounded.
    fn observation_space(&self) -> Space<[f64; 4]> {
        let high = [
            self.x_threshold * 2.0,
            f64::INFINITY,
            self.theta_threshold_radians * 2.0,
            f64::INFINITY,
        ];
        Space::Box {
            low: high.map(|h| -h),
            high,
        }
    }
}

impl LaneEnv for CartPole {
    type LaneState<V: Lanes> = [V; 4];
    type LaneObs<V: Lanes> = [V; 4];
    /// Three, as the batch learner's row was before it was the environment's (its layout kept).
    type Row<V: Lanes> = [V; 3];
    type LaneParams<V: Lanes> = Derived<V>;

    fn lane_params<V: Lanes>(&self) -> Derived<V> {
        self.derived::<V>()
    }

    fn set_lane<V: Lanes>(&self, p: &mut Derived<V>, i: usize) {
        let d = self.derived::<f64>();
        for (v, x) in [
            (&mut p.gravity, d.gravity),
            (&mut p.masspole, d.masspole),
            (&mut p.total_mass, d.total_mass),
            (&mut p.length, d.length),
            (&mut p.polemass_length, d.polemass_length),
            (&mut p.force_mag, d.force_mag),
            (&mut p.tau, d.tau),
            (&mut p.x_threshold, d.x_threshold),
            (&mut p.theta_threshold, d.theta_threshold),
        ] {
            v.lanes_mut()[i] = x;
        }
    }

    #[inline(always)]
    fn step_lanes<V: Lanes>(
        p: &Derived<V>,
        s: &mut [V; 4],
        action: V,
        _dyn_u: Option<(V, V)>,
    ) -> V {
        let force = V::select(action.eq(V::splat(1.0)), p.force_mag, -p.force_mag);
        let theta = s[2];
        *s = dynamics(p, *s, force, poly_sin_lanes(theta), poly_cos_lanes(theta));
        let (x, theta) = (s[0], s[2]);
        x.lt(-p.x_threshold)
            | x.gt(p.x_threshold)
            | theta.lt(-p.theta_threshold)
            | theta.gt(p.theta_threshold)
    }

    fn reset_lanes<V: Lanes>(&self, mut draw: impl FnMut() -> V) -> [V; 4] {
        std::array::from_fn(|i| {
            V::splat(self.start_low[i]) + V::splat(self.start_high[i] - self.start_low[i]) * draw()
        })
    }

    #[inline(always)]
    fn observe_lanes<V: Lanes>(_p: &Derived<V>, s: &[V; 4]) -> [V; 4] {
        *s
    }
}
