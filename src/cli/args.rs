//! The flags of `ftql run`, shared by the commands that train (`study` takes its execution flags):
//! every learner option documented once, `--help` generated from these doc comments.

use clap::Args;
use ftql::engine::parallel::{Engine, Plan};
use ftql::env::{CosKind, EnvKind};
use ftql::grid::Grid;
use ftql::learn::deep::{NoisyLayers, ObsScale};
use ftql::learn::options::{Algo, Learner, Options, Preset, StartBound};
use ftql::learn::perturb::EnvChanges;
use ftql::learn::{QInit, Reference, Schedule, Target};
use ftql::simd::Width;
use std::path::PathBuf;

/// Hyper-parameters shared by `run` and later study commands. Defaults are the paper's for the
/// tabular learners and rl-baselines3-zoo's for the deep ones; a flag of the other family is refused.
#[derive(Debug, Args)]
pub struct LearnerArgs {
    /// Algorithm: ql (Algorithm 1), ftql (Algorithm 2), or a deep learner: dqn, double-dqn,
    /// dueling-dqn (Stable-Baselines3 semantics), rainbow (all six parts, tuned), ft-dqn and
    /// ft-rainbow (with Algorithm 2's check on the replay rewards).
    #[arg(long, value_enum, default_value_t = Algo::Ql)]
    pub algo: Algo,
    /// [ql, ftql] Learning rate alpha, 0 < alpha <= 1. Default 0.2.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Discount factor gamma, 0 <= gamma <= 1. Default 0.9 (ql, ftql), 0.98 (deep, zoo).
    #[arg(long)]
    pub gamma: Option<f64>,
    /// [ql, ftql] Initial exploration rate epsilon0, 0 <= epsilon <= 1. Default 0.8.
    #[arg(long)]
    pub epsilon: Option<f64>,
    /// Number of episodes M (1..=10000000). Default 3000 (ql, ftql); for deep learners an optional
    /// second budget beside --total-steps (whichever ends first).
    #[arg(long)]
    pub episodes: Option<u32>,
    /// [ql, ftql] Epsilon schedule: linear (epsilon -= epsilon0/M after each episode) or constant.
    #[arg(long, value_enum)]
    pub schedule: Option<Schedule>,
    /// [ql, ftql] Initial Q values: zero (paper, default) or uniform in [-1, 1) (tutorial).
    #[arg(long, value_enum)]
    pub q_init: Option<QInit>,
    /// Reward of the terminating step (Gymnasium: -1, default; the paper's text: 0.5).
    #[arg(long)]
    pub goal_reward: Option<f64>,
    /// [ql, ftql] Discretisation: tutorial (19 x 15 rounding grid, default) or NxM uniform bins, e.g. 40x30.
    #[arg(long)]
    pub grid: Option<Grid>,
    /// Window length w for A, B, C (1..=episodes). Default 10.
    #[arg(long)]
    pub window: Option<u32>,
    /// Cosine of the dynamics: poly (the engines' shared polynomial, within 1e-12 of Gymnasium;
    /// default of ql, ftql) or libm (Gymnasium-exact; default of the deep learners; scalar engine).
    #[arg(long)]
    pub cos: Option<CosKind>,
    /// [ftql, ft-*] Gain k of the finite-time condition, k > 0. Default 1.
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)")]
    pub k: Option<f64>,
    /// [ftql, ft-*] Exponent r, 0 < r < 1. Default 0.5.
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)")]
    pub r: Option<f64>,
    /// [ftql, ft-*] Optimal return R*. Default 200 (the paper's; real returns never reach it).
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)")]
    pub r_star: Option<f64>,
    /// [ftql, ft-*] Step size eta of the correction, any finite number. Default: alpha (ftql), 0.2 reward units (ft-dqn, ft-rainbow).
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)")]
    pub eta: Option<f64>,
    /// [ftql, ft-*] Entries corrected: last (the episode's last state-action pair, or its last reward) or episode (every visit or step, by 1/T).
    #[arg(
        long,
        value_enum,
        help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)"
    )]
    pub target: Option<Target>,
    /// [ftql, ft-*] Reference return after a correction: corrected (R_hat) or observed (R_t).
    #[arg(
        long,
        value_enum,
        help_heading = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)"
    )]
    pub reference: Option<Reference>,
    /// [deep] Named settings; zoo (rl-baselines3-zoo's tuned MountainCar-v0 DQN) is the default and
    /// the values shown below.
    #[arg(long, value_enum, help_heading = DEEP)]
    pub preset: Option<Preset>,
    /// [deep] Hidden layer widths, comma-separated (1 to 8 layers, each 1..=4096). Zoo: 256,256.
    #[arg(long, value_parser = net_arg, help_heading = DEEP)]
    pub net: Option<Hidden>,
    /// [deep] Adam learning rate, 0 < lr <= 1. Zoo: 0.004; rainbow: 0.001.
    #[arg(long, help_heading = DEEP)]
    pub lr: Option<f64>,
    /// [deep] Adam epsilon, 0 < eps <= 1. Default 1e-8 (PyTorch's; SB3's DQN passes none).
    #[arg(long, help_heading = DEEP)]
    pub adam_eps: Option<f64>,
    /// [deep] Transitions per gradient step (1..=65536, at most --buffer-size). Zoo: 128.
    #[arg(long, help_heading = DEEP)]
    pub batch_size: Option<usize>,
    /// [deep] Replay buffer capacity (1..=100000000). Zoo: 10000.
    #[arg(long, help_heading = DEEP)]
    pub buffer_size: Option<usize>,
    /// [deep] Environment steps of random actions before training (0..=total-steps). Zoo: 1000.
    #[arg(long, help_heading = DEEP)]
    pub learning_starts: Option<u64>,
    /// [deep] Train every N environment steps (1..=1000000). Zoo: 16; rainbow: 4.
    #[arg(long, help_heading = DEEP)]
    pub train_freq: Option<u64>,
    /// [deep] Gradient steps per training (0..=10000, or -1: as many as the environment steps
    /// since the last training, SB3's -1). Zoo: 8 (cartpole 128, acrobot -1); rainbow: 1.
    #[arg(long, help_heading = DEEP)]
    pub gradient_steps: Option<i64>,
    /// [deep] Hard target-network copy every N environment steps (1 or more). Zoo: 600.
    #[arg(long, help_heading = DEEP)]
    pub target_update_interval: Option<u64>,
    /// [deep] Share of --total-steps over which epsilon falls linearly (0 < f <= 1). Zoo: 0.2.
    #[arg(long, help_heading = DEEP)]
    pub exploration_fraction: Option<f64>,
    /// [deep] Epsilon at the start, 0..=1. Default 1; 0 with noisy nets (rainbow).
    #[arg(long, help_heading = DEEP)]
    pub initial_eps: Option<f64>,
    /// [deep] Epsilon after the decay, 0..=1. Zoo: 0.07; 0 with noisy nets (rainbow).
    #[arg(long, help_heading = DEEP)]
    pub final_eps: Option<f64>,
    /// [deep] Gradient clipping by global norm, > 0. Default 10.
    #[arg(long, help_heading = DEEP)]
    pub max_grad_norm: Option<f64>,
    /// [deep] Environment-step budget (1..=10000000000). Zoo: 120000.
    #[arg(long, help_heading = DEEP)]
    pub total_steps: Option<u64>,
    /// Greedy evaluation episodes of the final policy (0..=1000000), from start states of a
    /// separate stream. Default 100 (deep), 0 (ql, ftql; 100 with --robustness).
    #[arg(long)]
    pub eval_episodes: Option<u32>,
    /// Also evaluate the final policy, without retraining, under action noise 0.1, velocity noise
    /// 0.001, force 0.0008 and gravity 0.0028 (docs#perturbations; success rate under each).
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub robustness: Option<bool>,
    /// [deep] Network input: none (the f32 observation, default) or unit (the box mapped to [-1, 1]).
    #[arg(long, value_enum, help_heading = DEEP)]
    pub obs_scale: Option<ObsScale>,
    /// [deep] Double DQN's target: the online network picks the next action (--double,
    /// --double=false). On for double-dqn and rainbow.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW)]
    pub double: Option<bool>,
    /// [deep] Dueling head, Q = V + A - mean A (per atom with --c51). On for dueling-dqn and rainbow.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW)]
    pub dueling: Option<bool>,
    /// [deep] Prioritized replay (proportional, sum tree). On for rainbow.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW)]
    pub per: Option<bool>,
    /// [deep] Priority exponent alpha, 0..=1. Default 0.5.
    #[arg(long, help_heading = RAINBOW)]
    pub per_alpha: Option<f64>,
    /// [deep] Importance-sampling exponent at the start, 0..=1, annealed linearly to 1. Default 0.4.
    #[arg(long, help_heading = RAINBOW)]
    pub per_beta0: Option<f64>,
    /// [deep] Added to |delta| before the exponent, 0 < eps <= 1. Default 1e-6.
    #[arg(long, help_heading = RAINBOW)]
    pub per_eps: Option<f64>,
    /// [deep] n-step returns, 1..=1000 (1: the one-step target). Rainbow: 3.
    #[arg(long, value_name = "N", help_heading = RAINBOW)]
    pub n_step: Option<u32>,
    /// [deep] Distributional head C51 (a softmax over --atoms returns per action). On for rainbow.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW)]
    pub c51: Option<bool>,
    /// [deep] Atoms of the C51 support, 2..=1001. Default 51.
    #[arg(long, help_heading = RAINBOW)]
    pub atoms: Option<u32>,
    /// [deep] Lowest atom, below --v-max. Default -1/(1 - gamma) (-50 at gamma 0.98): every
    /// discounted return of Mountain Car lies in [-1/(1 - gamma), 0].
    #[arg(long, allow_negative_numbers = true, help_heading = RAINBOW)]
    pub v_min: Option<f64>,
    /// [deep] Highest atom. Default 0 (the goal reward, if positive).
    #[arg(long, allow_negative_numbers = true, help_heading = RAINBOW)]
    pub v_max: Option<f64>,
    /// [deep] Noisy nets (factorised Gaussian); epsilon is then 0 unless set. On for rainbow; rainbow
    /// --noisy=false explores with the zoo's epsilon instead.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW)]
    pub noisy: Option<bool>,
    /// [deep] Initial noise scale sigma0 of noisy layers (sigma = sigma0/sqrt(fan_in)), 0 < s <= 10.
    /// Default 0.5.
    #[arg(long, help_heading = RAINBOW)]
    pub noisy_sigma0: Option<f64>,
    /// [deep] Which layers are noisy: heads (the output, or value and advantage; default) or all.
    #[arg(long, value_enum, help_heading = RAINBOW)]
    pub noisy_layers: Option<NoisyLayers>,
    /// Push of an action, >= 0. Default 0.001.
    #[arg(long, help_heading = PERTURB)]
    pub force: Option<f64>,
    /// Gravity, >= 0. Default 0.0025.
    #[arg(long, help_heading = PERTURB)]
    pub gravity: Option<f64>,
    /// Lower end of the start range, -1.2..=0.6. Default -0.6. CartPole and Acrobot: one value for
    /// every state component or one per component, comma-separated (default -0.05, -0.1).
    #[arg(long, allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB)]
    pub start_low: Option<StartBound>,
    /// Upper end of the start range, start-low..=0.6. Default -0.4. CartPole and Acrobot: as
    /// --start-low (default 0.05, 0.1).
    #[arg(long, allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB)]
    pub start_high: Option<StartBound>,
    /// Time limit of an episode in steps, 1..=1000000. Default 200.
    #[arg(long, help_heading = PERTURB)]
    pub max_steps: Option<u32>,
    /// Probability p (0..=1) that the executed action is replaced by a uniform one; the learner
    /// updates the action it chose. Default 0.
    #[arg(long, help_heading = PERTURB)]
    pub action_noise: Option<f64>,
    /// Half-width s >= 0 of a uniform velocity disturbance s(2u-1) added before the clamp. Default 0.
    #[arg(long, help_heading = PERTURB)]
    pub velocity_noise: Option<f64>,
    /// Half-width >= 0 of uniform noise on the observed position (true state kept). Default 0.
    #[arg(long, help_heading = PERTURB)]
    pub obs_noise_position: Option<f64>,
    /// Half-width >= 0 of uniform noise on the observed velocity (true state kept). Default 0.
    #[arg(long, help_heading = PERTURB)]
    pub obs_noise_velocity: Option<f64>,
    /// Change the environment after episode E (1..episodes), with --shift.
    #[arg(long, value_name = "E", help_heading = PERTURB)]
    pub shift_at: Option<u32>,
    /// The changed values, name=value[,name=value...]. Mountain Car: force, gravity, start_low,
    /// start_high, max_steps, action_noise, velocity_noise, obs_noise_position,
    /// obs_noise_velocity; CartPole: gravity, masscart, masspole, length, force_mag, tau; Acrobot:
    /// link_length_1, link_length_2, link_mass_1, link_mass_2, link_com_pos_1, link_com_pos_2,
    /// link_moi, torque_noise_max; both also start_low, start_high, max_steps, action_noise.
    #[arg(long, value_name = "NAME=VALUE,..", allow_hyphen_values = true, help_heading = PERTURB)]
    pub shift: Option<EnvChanges>,
    /// Damage the policy after episode E (1..episodes): every Q entry += S(2u-1), with --perturb-q.
    #[arg(long, value_name = "E", help_heading = PERTURB)]
    pub perturb_at: Option<u32>,
    /// Size S > 0 of the damage of --perturb-at.
    #[arg(long, value_name = "S", help_heading = PERTURB)]
    pub perturb_q: Option<f64>,
    /// The start table of --q-init file: float64 .npy of shape (N, M, 3) for an NxM grid
    /// ((19, 15, 3) for the tutorial grid; in general the grid's counts then the actions), C
    /// order, as numpy.save writes it.
    #[arg(long, value_name = "FILE.npy", help_heading = PERTURB)]
    pub q_file: Option<PathBuf>,
    /// The environment: mountaincar (MountainCar-v0, the paper's, default), cartpole (CartPole-v1)
    /// or acrobot (Acrobot-v1). Every learner runs on every one.
    #[arg(long, value_enum, help_heading = ENVS)]
    pub env: Option<EnvKind>,
    /// [ql, ftql] Lower bounds of a uniform grid's box, one per observation dimension,
    /// comma-separated. Default: the environment's (CartPole -2.4,-3,-0.2095,-3.5; Acrobot the
    /// observation space's).
    #[arg(long, value_name = "LOW,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS)]
    pub grid_low: Option<FloatList>,
    /// [ql, ftql] Upper bounds of a uniform grid's box (see --grid-low).
    #[arg(long, value_name = "HIGH,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS)]
    pub grid_high: Option<FloatList>,
    /// [cartpole, acrobot] Half-widths >= 0 of uniform noise on each observed dimension,
    /// comma-separated (true state kept). Default 0.
    #[arg(long, value_name = "S,..", value_parser = list_arg, help_heading = ENVS)]
    pub obs_noise: Option<FloatList>,
    /// [cartpole] Mass of the cart, > 0. Default 1.0. (--gravity: default 9.8 on cartpole.)
    #[arg(long, help_heading = ENVS)]
    pub masscart: Option<f64>,
    /// [cartpole] Mass of the pole, > 0. Default 0.1.
    #[arg(long, help_heading = ENVS)]
    pub masspole: Option<f64>,
    /// [cartpole] Half the pole's length, > 0. Default 0.5.
    #[arg(long, help_heading = ENVS)]
    pub length: Option<f64>,
    /// [cartpole] Force of a push, >= 0. Default 10.0.
    #[arg(long, help_heading = ENVS)]
    pub force_mag: Option<f64>,
    /// [cartpole] Seconds per step, 0 < tau <= 1. Default 0.02.
    #[arg(long, help_heading = ENVS)]
    pub tau: Option<f64>,
    /// [acrobot] Length of link 1, > 0. Default 1.0.
    #[arg(long, help_heading = ENVS)]
    pub link_length_1: Option<f64>,
    /// [acrobot] Length of link 2, > 0 (Gymnasium draws with it; the dynamics do not use it).
    /// Default 1.0.
    #[arg(long, help_heading = ENVS)]
    pub link_length_2: Option<f64>,
    /// [acrobot] Mass of link 1, > 0. Default 1.0.
    #[arg(long, help_heading = ENVS)]
    pub link_mass_1: Option<f64>,
    /// [acrobot] Mass of link 2, > 0. Default 1.0.
    #[arg(long, help_heading = ENVS)]
    pub link_mass_2: Option<f64>,
    /// [acrobot] Centre of mass of link 1, > 0. Default 0.5.
    #[arg(long, help_heading = ENVS)]
    pub link_com_pos_1: Option<f64>,
    /// [acrobot] Centre of mass of link 2, > 0. Default 0.5.
    #[arg(long, help_heading = ENVS)]
    pub link_com_pos_2: Option<f64>,
    /// [acrobot] Moment of inertia of both links, > 0. Default 1.0.
    #[arg(long, help_heading = ENVS)]
    pub link_moi: Option<f64>,
    /// [acrobot] Half-width >= 0 of the uniform torque noise added after the action (one draw
    /// per step from the learner's stream). Default 0.
    #[arg(long, help_heading = ENVS)]
    pub torque_noise_max: Option<f64>,
}

const ENVS: &str = "Environments (--env; a parameter of another environment is refused)";

/// A comma-separated list of numbers (a newtype: clap would read a bare `Vec` as a repeated
/// flag).
#[derive(Clone, Debug)]
pub struct FloatList(pub Vec<f64>);

fn list_arg(s: &str) -> Result<FloatList, String> {
    s.split(',')
        .map(|t| {
            t.trim().parse::<f64>().map_err(|_| {
                format!("'{t}' is not a number (a list is comma-separated, e.g. 0.1,0.2)")
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(FloatList)
}

const DEEP: &str =
    "Deep learners (--algo dqn, double-dqn, dueling-dqn, rainbow, ft-dqn, ft-rainbow)";
const RAINBOW: &str = "Rainbow's parts, switches of any deep learner (docs#rainbow)";
const PERTURB: &str = "Perturbations, docs#perturbations (--algo ql, ftql; all off by default)";

/// `--net 256,256` (a newtype: clap would read a bare `Vec` as a repeated flag).
#[derive(Clone, Debug)]
pub struct Hidden(pub Vec<usize>);

fn net_arg(s: &str) -> Result<Hidden, String> {
    ftql::learn::deep::parse_net(s)
        .map(Hidden)
        .map_err(|e| e.to_string())
}

impl LearnerArgs {
    /// The flags as study-file options (so both go through one validation path).
    pub fn options(&self) -> Options {
        Options {
            algo: Some(self.algo),
            alpha: self.alpha,
            gamma: self.gamma,
            epsilon: self.epsilon,
            episodes: self.episodes,
            schedule: self.schedule,
            q_init: self.q_init,
            goal_reward: self.goal_reward,
            grid: self.grid,
            window: self.window,
            cos: self.cos,
            k: self.k,
            r: self.r,
            r_star: self.r_star,
            eta: self.eta,
            target: self.target,
            reference: self.reference,
            preset: self.preset,
            net: self.net.as_ref().map(|h| h.0.clone()),
            lr: self.lr,
            adam_eps: self.adam_eps,
            batch_size: self.batch_size,
            buffer_size: self.buffer_size,
            learning_starts: self.learning_starts,
            train_freq: self.train_freq,
            gradient_steps: self.gradient_steps,
            target_update_interval: self.target_update_interval,
            exploration_fraction: self.exploration_fraction,
            initial_eps: self.initial_eps,
            final_eps: self.final_eps,
            max_grad_norm: self.max_grad_norm,
            total_steps: self.total_steps,
            eval_episodes: self.eval_episodes,
            obs_scale: self.obs_scale,
            double: self.double,
            dueling: self.dueling,
            per: self.per,
            per_alpha: self.per_alpha,
            per_beta0: self.per_beta0,
            per_eps: self.per_eps,
            n_step: self.n_step,
            c51: self.c51,
            atoms: self.atoms,
            v_min: self.v_min,
            v_max: self.v_max,
            noisy: self.noisy,
            noisy_sigma0: self.noisy_sigma0,
            noisy_layers: self.noisy_layers,
            robustness: self.robustness,
            force: self.force,
            gravity: self.gravity,
            start_low: self.start_low.clone(),
            start_high: self.start_high.clone(),
            max_steps: self.max_steps,
            action_noise: self.action_noise,
            velocity_noise: self.velocity_noise,
            obs_noise_position: self.obs_noise_position,
            obs_noise_velocity: self.obs_noise_velocity,
            shift_at: self.shift_at,
            shift: self.shift,
            perturb_at: self.perturb_at,
            perturb_q: self.perturb_q,
            q_file: self.q_file.clone(),
            env: self.env,
            grid_low: self.grid_low.as_ref().map(|l| l.0.clone()),
            grid_high: self.grid_high.as_ref().map(|l| l.0.clone()),
            obs_noise: self.obs_noise.as_ref().map(|l| l.0.clone()),
            masscart: self.masscart,
            masspole: self.masspole,
            length: self.length,
            force_mag: self.force_mag,
            tau: self.tau,
            link_length_1: self.link_length_1,
            link_length_2: self.link_length_2,
            link_mass_1: self.link_mass_1,
            link_mass_2: self.link_mass_2,
            link_com_pos_1: self.link_com_pos_1,
            link_com_pos_2: self.link_com_pos_2,
            link_moi: self.link_moi,
            torque_noise_max: self.torque_noise_max,
        }
    }

    /// The validated learner these flags describe.
    pub fn learner(&self) -> anyhow::Result<Learner> {
        Ok(self.options().to_learner()?)
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Seed of the learner's Xoshiro256++ stream; with --seeds, the first of S, S+1, ...
    #[arg(long, alias = "base-seed", default_value_t = 0)]
    pub seed: u64,
    /// Train N independent learners (seeds S..S+N) and write one summary row per seed.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
    #[command(flatten)]
    pub exec: ExecArgs,
    /// Write CSV to FILE: one row per episode (one learner), or one row per seed (--seeds).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// [ql, ftql, one learner] Save the learned Q table as a numpy .npy file (float64, shape
    /// (N, M, 3), C order): `numpy.load` reads it, `--q-init file --q-file` starts from it.
    #[arg(long, value_name = "FILE.npy")]
    pub save_q: Option<PathBuf>,
    /// [deep, one learner] Save the trained network as a safetensors file, with its
    /// architecture, environment, options and seed in the metadata: `ftql eval --model` evaluates
    /// it, `ftql.load` (Python) acts with it, `safetensors.numpy.load_file` reads its tensors.
    #[arg(long, value_name = "FILE.safetensors")]
    pub save_model: Option<PathBuf>,
}

/// How learners are run; shared by the commands that train many of them.
#[derive(Debug, Args)]
pub struct ExecArgs {
    /// Engine: scalar (the reference) or batch (one learner per SIMD lane). Default: scalar for one
    /// learner, batch with --seeds. The batch engine needs --cos poly (the default).
    #[arg(long, value_enum)]
    pub engine: Option<Engine>,
    /// Worker threads (1..=1024). Default: every core.
    #[arg(long)]
    pub threads: Option<usize>,
    /// SIMD lane width of the batch engine.
    #[arg(long, value_enum, default_value_t = Width::default())]
    pub width: Width,
}

impl ExecArgs {
    pub fn plan(&self, default_engine: Engine) -> Plan {
        Plan {
            engine: self.engine.unwrap_or(default_engine),
            width: self.width,
            threads: self.threads,
            ..Plan::default()
        }
    }
}

/// Largest --seeds.
pub const MAX_SEEDS: u64 = 100_000_000;
