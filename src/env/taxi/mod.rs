//! Taxi-v4, as Gymnasium 1.4 defines it (`gymnasium/envs/toy_text/taxi.py`; Dietterich 2000;
//! docs#toy-text).
//!
//! A 5 x 5 grid with walls and four stands R, G, Y, B. The state is
//! `((taxi_row * 5 + taxi_col) * 5 + passenger) * 4 + destination` (passenger 4: in the taxi).
//! Actions 0 south, 1 north, 2 east, 3 west, 4 pick up, 5 drop off. Every step pays -1, an
//! illegal pick-up or drop-off -10, the delivery +20 and terminates. The start is uniform over
//! the 300 states with the passenger at a stand other than the destination. With `is_rainy = 1`
//! a possible move goes as intended with probability `rainy_probability` (0.8) and to either
//! side with `(1 - rainy_probability) / 2` (pick-up and drop-off stay certain). Time limit 200.
//! With `fickle_passenger = 1`, after a reset the passenger is fickle with probability
//! `fickle_probability` (0.3): on the first move of the taxi with the passenger aboard, the
//! destination changes to one of the three others, uniformly. The learners' state then carries
//! that hidden part as a block of the index (`s + 500 * f`: `f = 0` not fickle, or no longer;
//! `f = 1 + j` fickle, to the `j`-th other stand), so the model stays a Markov chain of 2000 states
//! that the step, the lanes and the reset read; the observation is `s mod 500`. Gymnasium draws the
//! fickleness at the reset and the new destination at the change (`np_random.choice`), and so
//! does `ftql replay` ([`DiscreteTask::gym_reset`], [`DiscreteTask::gym_step`]).
//!
//! ```
//! use ftql::env::{Environment, taxi::{Taxi, encode}};
//! let env = Taxi::default();
//! let s = [encode(0, 0, 0, 1) as f64, 0.0, 1.0, 0.0]; // at R with the passenger, to G
//! let s = env.step(&s, 4, Some(0.5)); // pick up
//! assert_eq!(s[0] as usize, encode(0, 0, 4, 1));
//! let s = env.step(&s, 5, Some(0.5)); // drop off at R: not the destination
//! assert_eq!((s[0] as usize, s[1]), (encode(0, 0, 0, 1), -1.0));
//! ```

use super::discrete::STATE_NAMES;
use super::discrete::{DiscreteTask, Outcome, Outcomes, categorical_cdf};
use super::spec::{Environment, Spec};
use crate::error::ConfigError;
use std::sync::OnceLock;

/// Gymnasium's `MAP`.
pub const MAP: [&str; 7] = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
];
/// The stands R, G, Y, B as (row, col).
pub const LOCS: [(usize, usize); 4] = [(0, 0), (0, 4), (4, 0), (4, 3)];
const MAX: usize = 4;
pub const STATES: usize = 500;

/// Gymnasium's `encode`.
pub fn encode(row: usize, col: usize, pass: usize, dest: usize) -> usize {
    ((row * 5 + col) * 5 + pass) * 4 + dest
}

/// Gymnasium's `decode`: (taxi_row, taxi_col, passenger, destination).
pub fn decode(s: usize) -> (usize, usize, usize, usize) {
    (s / 100, (s / 20) % 5, (s / 4) % 5, s % 4)
}

fn open(row: usize, i: usize) -> bool {
    MAP[1 + row].as_bytes()[i] == b':'
}

/// `_pickup`: (passenger, reward).
fn pickup(taxi: (usize, usize), pass: usize, reward: f64) -> (usize, f64) {
    if pass < 4 && taxi == LOCS[pass] {
        (4, reward)
    } else {
        (pass, -10.0)
    }
}

/// `_dropoff`: (passenger, reward, terminated).
fn dropoff(taxi: (usize, usize), pass: usize, dest: usize, reward: f64) -> (usize, f64, bool) {
    if taxi == LOCS[dest] && pass == 4 {
        (dest, 20.0, true)
    } else if let (Some(i), 4) = (LOCS.iter().position(|&l| l == taxi), pass) {
        (i, reward, false)
    } else {
        (pass, -10.0, false)
    }
}

/// `_build_dry_transitions`.
fn dry(s: usize, a: usize) -> Outcomes {
    let (row, col, pass, dest) = decode(s);
    let (mut r, mut c, mut p) = (row, col, pass);
    let (mut reward, mut terminated) = (-1.0, false);
    if a == 0 {
        r = (row + 1).min(MAX);
    } else if a == 1 {
        r = row.saturating_sub(1);
    }
    if a == 2 && open(row, 2 * col + 2) {
        c = (col + 1).min(MAX);
    } else if a == 3 && open(row, 2 * col) {
        c = col.saturating_sub(1);
    } else if a == 4 {
        (p, reward) = pickup((row, col), p, reward);
    } else if a == 5 {
        (p, reward, terminated) = dropoff((row, col), p, dest, reward);
    }
    Outcomes::certain(encode(r, c, p, dest), reward, terminated)
}

/// `_calc_new_position`.
fn lateral(row: usize, col: usize, (dr, dc): (isize, isize)) -> (usize, usize) {
    let r = (row as isize + dr).clamp(0, MAX as isize) as usize;
    let c = (col as isize + dc).clamp(0, MAX as isize) as usize;
    if (dc == 1 && !open(r, 2 * c)) || (dc == -1 && !open(r, 2 * c + 2)) {
        (row, col)
    } else {
        (r, c)
    }
}

/// `_build_rainy_transitions`: (forward, left, right) per heading.
const HEADINGS: [[(isize, isize); 3]; 4] = [
    [(1, 0), (0, 1), (0, -1)],
    [(-1, 0), (0, -1), (0, 1)],
    [(0, 1), (-1, 0), (1, 0)],
    [(0, -1), (1, 0), (-1, 0)],
];

fn rainy(s: usize, a: usize, p_forward: f64) -> Outcomes {
    let (row, col, pass, dest) = decode(s);
    let (mut left, mut right) = ((row, col), (row, col));
    let (mut r, mut c, mut p) = (row, col, pass);
    let (mut reward, mut terminated) = (-1.0, false);
    let possible = (a == 0 && row < MAX)
        || (a == 1 && row > 0)
        || (a == 2 && open(row, 2 * col + 2))
        || (a == 3 && open(row, 2 * col));
    if possible {
        let (dr, dc) = HEADINGS[a][0];
        r = (row as isize + dr).clamp(0, MAX as isize) as usize;
        c = (col as isize + dc).clamp(0, MAX as isize) as usize;
        left = lateral(row, col, HEADINGS[a][1]);
        right = lateral(row, col, HEADINGS[a][2]);
    } else if a == 4 {
        (p, reward) = pickup((row, col), p, reward);
    } else if a == 5 {
        (p, reward, terminated) = dropoff((row, col), p, dest, reward);
    }
    let intended = encode(r, c, p, dest);
    if a <= 3 {
        let side = (1.0 - p_forward) / 2.0;
        let o = |prob, (r, c): (usize, usize)| Outcome {
            prob,
            next: encode(r, c, p, dest),
            reward: -1.0,
            terminated,
        };
        Outcomes::new(&[
            Outcome {
                prob: p_forward,
                next: intended,
                reward: -1.0,
                terminated,
            },
            o(side, left),
            o(side, right),
        ])
    } else {
        Outcomes::certain(intended, reward, terminated)
    }
}

/// `initial_state_distrib`: 1 for each state with the passenger at a stand other than the
/// destination, divided by their count (300), computed once.
fn start_probs() -> &'static [f64] {
    static P: OnceLock<Vec<f64>> = OnceLock::new();
    P.get_or_init(|| {
        let mut d = vec![0.0; STATES];
        for (s, x) in d.iter_mut().enumerate() {
            let (_, _, pass, dest) = decode(s);
            if pass < 4 && pass != dest {
                *x += 1.0;
            }
        }
        let total: f64 = d.iter().sum();
        d.iter_mut().for_each(|x| *x /= total);
        d
    })
}

/// numpy's `cumsum` of the start distribution, computed once.
fn start_cdf() -> &'static [f64] {
    static CDF: OnceLock<Vec<f64>> = OnceLock::new();
    CDF.get_or_init(|| {
        let mut sum = 0.0;
        start_probs()
            .iter()
            .map(|p| {
                sum += p;
                sum
            })
            .collect()
    })
}

crate::env_params! {
    /// Taxi-v4's parameters, named as Gymnasium names them (docs#toy-text).
    pub struct Taxi {
        params {
            /// Moves slip sideways with probability 1 - rainy_probability.
            is_rainy: bool = false;
            /// Probability of the intended move when it rains.
            rainy_probability: f64 = 0.8, if |v| (0.0..=1.0).contains(&v), "0 <= p <= 1";
            /// The passenger may change destination once, on the taxi's first move with them.
            fickle_passenger: bool = false;
            /// Probability that a fickle passenger changes destination.
            fickle_probability: f64 = 0.3, if |v| (0.0..=1.0).contains(&v), "0 <= p <= 1";
        }
        /// Time limit (Gymnasium's `max_episode_steps`, 200).
        max_steps: u32 = 200;
        /// docs#perturbations's action noise (0: off).
        action_noise: f64 = 0.0;
        /// Always 0: the observation is a state index.
        obs_noise: [f64; 1] = [0.0];
    }
}

impl Taxi {
    fn check_task(&self) -> Result<(), ConfigError> {
        Ok(())
    }

    fn fickle(&self) -> bool {
        self.fickle_passenger
    }

    /// Gymnasium's `env.P[s][a]` (500 states, no fickleness).
    fn base(&self, s: usize, a: usize) -> Outcomes {
        if self.is_rainy {
            rainy(s, a, self.rainy_probability)
        } else {
            dry(s, a)
        }
    }

    /// Whether a fickle passenger changes destination on the step from `s` to `next`: the
    /// passenger was aboard at `s` and the taxi has moved.
    fn changes(s: usize, next: usize) -> bool {
        let (row, col, pass, _) = decode(s);
        let (r, c, _, _) = decode(next);
        pass == 4 && (r, c) != (row, col)
    }

    /// `next` with the destination changed to the `j`-th stand other than `s`'s destination.
    fn redirected(s: usize, next: usize, j: usize) -> usize {
        let (_, _, _, dest) = decode(s);
        let (r, c, p, _) = decode(next);
        let other = (0..4).filter(|&d| d != dest).nth(j).expect("three others");
        encode(r, c, p, other)
    }

    /// The fickle task's start distribution over its 2000 states, in index order: each start
    /// `s` as not fickle with `1 - fickle_probability` of its probability, and as fickle to each
    /// of the three other stands with a third of the rest.
    fn fickle_starts(&self) -> impl Iterator<Item = f64> + '_ {
        let p = self.fickle_probability;
        (0..4).flat_map(move |f| {
            start_probs()
                .iter()
                .map(move |&q| if f == 0 { q * (1.0 - p) } else { q * p / 3.0 })
        })
    }

    /// Gymnasium's `action_mask(state)`: the actions that change the state.
    pub fn action_mask(s: usize) -> [bool; 6] {
        let (row, col, pass, dest) = decode(s);
        let at_stand = LOCS.contains(&(row, col));
        [
            row < MAX,
            row > 0,
            col < MAX && open(row, 2 * col + 2),
            col > 0 && open(row, 2 * col),
            pass < 4 && (row, col) == LOCS[pass],
            pass == 4 && ((row, col) == LOCS[dest] || at_stand),
        ]
    }
}

impl DiscreteTask for Taxi {
    fn states(&self) -> usize {
        if self.fickle() { 4 * STATES } else { STATES }
    }
    fn observations(&self) -> usize {
        STATES
    }
    fn outcomes(&self, si: usize, a: usize) -> Outcomes {
        let (s, f) = (si % STATES, si / STATES);
        let mut o = self.base(s, a);
        if f > 0 {
            for x in o.list_mut() {
                x.next = if Self::changes(s, x.next) {
                    Self::redirected(s, x.next, f - 1)
                } else {
                    x.next + f * STATES
                };
            }
        }
        o
    }
    /// Fickle: each start as not fickle with `1 - fickle_probability` of its probability, and as
    /// fickle to each of the three other stands with a third of the rest.
    fn start_distribution(&self) -> Vec<f64> {
        if self.fickle() {
            self.fickle_starts().collect()
        } else {
            start_probs().to_vec()
        }
    }
    /// Fickle: the running sum of that distribution, added as it goes (no table: the
    /// fickle probability is a parameter), with `categorical_sample`'s rule.
    fn start(&self, u: f64) -> usize {
        if !self.fickle() {
            return categorical_cdf(start_cdf(), u);
        }
        let mut sum = 0.0;
        self.fickle_starts()
            .position(|q| {
                sum += q;
                sum > u
            })
            .unwrap_or(0)
    }
    /// Gymnasium's reset: the start, then (fickle only) `random() < fickle_probability`; a fickle
    /// passenger is marked with block 1, whose stand is drawn at the change ([`Taxi::gym_step`]).
    fn gym_reset(&self, rng: &mut crate::numpy_random::Pcg64) -> usize {
        let s = categorical_cdf(start_cdf(), rng.random());
        if self.fickle() && rng.random() < self.fickle_probability {
            s + STATES
        } else {
            s
        }
    }
    /// Gymnasium's step: the outcome by one `random()`; at a fickle passenger's change the new
    /// destination by `np_random.choice` of the three others (numpy's `integers(0, 3)`).
    fn gym_step(&self, si: usize, a: usize, rng: &mut crate::numpy_random::Pcg64) -> Outcome {
        let (s, f) = (si % STATES, si / STATES);
        let mut o = self.base(s, a).sample(rng.random());
        if f > 0 {
            o.next = if Self::changes(s, o.next) {
                Self::redirected(s, o.next, rng.integers(3) as usize)
            } else {
                o.next + f * STATES
            };
        }
        o
    }
}

impl Environment for Taxi {
    const SPEC: Spec = Spec {
        name: "taxi",
        gym_id: "Taxi-v4",
        reward_threshold: Some(8.0),
        state_names: &STATE_NAMES,
        obs_names: &["state"],
    };
    const N_ACTIONS: usize = 6;

    crate::discrete_env_methods!();
}

crate::discrete_lane_env!(Taxi, 6);
