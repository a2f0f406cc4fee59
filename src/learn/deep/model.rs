//! A trained deep learner you can keep: its network in a safetensors file (the `safetensors`
//! crate, Hugging Face's format), with the architecture, the environment, every option and the
//! seed in the file's metadata, so that the file alone reproduces the training run's greedy
//! evaluation ([`Model::evaluate`]) and acts as the trained network did ([`Policy`]).
//!
//! The tensors are named and laid out as [`crate::nn::tensors`] says (PyTorch's `[out, in]`
//! weights), so `safetensors.numpy.load_file(path)` and `safetensors.torch.load_file(path)` read
//! them. The metadata (safetensors' `__metadata__`, strings only):
//!
//! | key | value |
//! | --- | --- |
//! | `format` | `ftql-model` |
//! | `format_version` | `1` |
//! | `ftql_version` | the version that wrote it |
//! | `env`, `gym_id` | `cartpole`, `CartPole-v1` (for example) |
//! | `algo` | the learner, as `ftql run --algo` names it |
//! | `architecture` | e.g. `4-256-256-2` (input, hidden widths, actions), `dueling`, `atoms=51`, `noisy=heads` |
//! | `config` | every hyper-parameter, as JSON ([`DeepConfig`]'s serde form) |
//! | `seed` | the training seed (its fifth split is the evaluation stream, docs#deep-random-streams) |
//! | `eval` | the training run's final evaluation, as JSON (absent with `eval_episodes = 0`) |
//!
//! A file that is truncated, not safetensors, not written by ftql, or whose tensors do not fit
//! the network its config describes is refused with a [`ModelError`] naming what is wrong.
//!
//! ```
//! use ftql::learn::deep::{DeepConfig, dqn, model::Model};
//! use ftql::env::EnvKind;
//! let cfg = DeepConfig { total_steps: 1500, net: vec![8], eval_episodes: 3,
//!                        ..DeepConfig::zoo_for(EnvKind::CartPole) };
//! let out = dqn::run(&cfg, 7);
//! let model = Model::from_run(&cfg, &out);
//! let back = Model::from_bytes(&model.to_bytes()).unwrap();
//! assert_eq!(back, model);
//! // The file reproduces the training run's final evaluation exactly.
//! let e = back.evaluate(3, false, &Default::default(), 7).unwrap();
//! assert_eq!(Some(e), out.eval);
//! ```

use super::DeepConfig;
use super::eval;
use super::observe::{DeepEnv, ObsScaler};
use super::trainer::{Trainer, argmax, means, net_spec, softmax_rows};
use crate::env::EnvKind;
use crate::error::{ConfigError, Error};
use crate::learn::perturb::EnvChanges;
use crate::learn::robustness::EvalResult;
use crate::nn::noisy::NoisyNet;
use crate::nn::tensors::{self, Tensor};
use crate::nn::{NetSpec, Workspace, forward_with};
use crate::rng::Stream;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use std::collections::HashMap;
use std::path::Path;

/// The `format` a model file's metadata must have.
pub const FORMAT: &str = "ftql-model";
/// The newest `format_version` this build reads.
pub const FORMAT_VERSION: u32 = 1;

/// Why a model file was refused.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ModelError {
    /// The bytes are not a safetensors file (truncated, another format).
    #[error("not a safetensors file ({0})")]
    Format(String),
    /// A safetensors file, but not one ftql wrote, or its metadata is broken.
    #[error("not an ftql model: {0}")]
    NotAModel(String),
    /// The tensors do not fit the network the file's config describes.
    #[error("its tensors do not fit its network: {0}")]
    Architecture(String),
    /// The model was trained on another environment than the one asked for.
    #[error("the model was trained on {model}, not {wanted}")]
    Environment { model: String, wanted: String },
    /// What the model cannot be turned into.
    #[error("{0}")]
    Unsupported(String),
}

/// A trained network with everything needed to use it again.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub cfg: DeepConfig,
    pub seed: u64,
    /// The online network's parameters in the trainer's layout ([`Trainer`]).
    pub params: Vec<f32>,
    /// The training run's final greedy evaluation, if it had one.
    pub eval: Option<EvalResult>,
}

impl Model {
    /// The model of a finished run of `cfg`.
    pub fn from_run(cfg: &DeepConfig, out: &super::dqn::DeepRunOutput) -> Model {
        Model {
            cfg: cfg.clone(),
            seed: out.seed,
            params: out.params.clone(),
            eval: out.eval,
        }
    }

    pub fn spec(&self) -> NetSpec {
        net_spec(&self.cfg)
    }

    /// Each layer's sigma offset (noisy nets; empty otherwise) and the parameter count.
    fn layout(cfg: &DeepConfig) -> (Vec<Option<usize>>, usize) {
        let spec = net_spec(cfg);
        if cfg.noisy {
            let n = NoisyNet::new(spec, cfg.noisy_layers);
            (n.sigma, n.n_params)
        } else {
            (Vec::new(), spec.n_params)
        }
    }

    /// `4-256-256-2`, `dueling`, `atoms=51`, `noisy=heads` where they apply.
    pub fn architecture(&self) -> String {
        let mut s = tensors::describe(&self.spec());
        if self.cfg.noisy {
            s += &format!(" noisy={:?}", self.cfg.noisy_layers).to_lowercase();
        }
        s
    }

    /// The named tensors ([`crate::nn::tensors`]).
    pub fn tensors(&self) -> Vec<Tensor> {
        let (sigma, _) = Self::layout(&self.cfg);
        tensors::to_tensors(&self.spec(), &sigma, &self.params)
    }

    /// The file's metadata (the table above).
    pub fn metadata(&self) -> HashMap<String, String> {
        let mut m = HashMap::new();
        let mut put = |k: &str, v: String| m.insert(k.to_string(), v);
        put("format", FORMAT.into());
        put("format_version", FORMAT_VERSION.to_string());
        put("ftql_version", env!("CARGO_PKG_VERSION").into());
        put("env", self.cfg.env.name().into());
        put("gym_id", self.cfg.env.gym_id().into());
        put("algo", self.cfg.algo_name());
        put("architecture", self.architecture());
        put(
            "config",
            serde_json::to_string(&self.cfg).expect("a config serialises"),
        );
        put("seed", self.seed.to_string());
        if let Some(e) = &self.eval {
            put(
                "eval",
                serde_json::to_string(e).expect("an evaluation serialises"),
            );
        }
        m
    }

    /// The safetensors bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let named = self.tensors();
        let bytes: Vec<Vec<u8>> = named
            .iter()
            .map(|t| t.data.iter().flat_map(|x| x.to_le_bytes()).collect())
            .collect();
        let views = named.iter().zip(&bytes).map(|(t, b)| {
            let v = TensorView::new(Dtype::F32, t.shape.clone(), b).expect("shape fits data");
            (t.name.clone(), v)
        });
        let raw = safetensors::serialize(views, Some(self.metadata())).expect("tensors serialise");
        sorted_header(&raw)
    }

    /// Read a model from safetensors bytes, checking everything the table above promises.
    // One piece: the checks in the order of the format's table above, each with its error.
    pub fn from_bytes(bytes: &[u8]) -> Result<Model, ModelError> {
        let fmt = |e: safetensors::SafeTensorError| ModelError::Format(e.to_string());
        let st = SafeTensors::deserialize(bytes).map_err(fmt)?;
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(fmt)?;
        let not = |s: String| ModelError::NotAModel(s);
        let empty = HashMap::new();
        let meta = header.metadata().as_ref().unwrap_or(&empty);
        let get = |k: &str| {
            meta.get(k)
                .ok_or_else(|| not(format!("its metadata has no {k:?}")))
        };
        if meta.get("format").map(String::as_str) != Some(FORMAT) {
            return Err(not(format!(
                "its metadata says format={:?}, not {FORMAT:?}",
                meta.get("format").map(String::as_str).unwrap_or("(none)")
            )));
        }
        let version: u32 = get("format_version")?
            .parse()
            .map_err(|_| not("format_version is not a number".into()))?;
        if version > FORMAT_VERSION {
            return Err(not(format!(
                "format_version {version} is newer than this ftql reads ({FORMAT_VERSION}); \
                 it was written by ftql {}",
                meta.get("ftql_version")
                    .map(String::as_str)
                    .unwrap_or("(unknown)")
            )));
        }
        let cfg: DeepConfig = serde_json::from_str(get("config")?)
            .map_err(|e| not(format!("its config does not parse: {e}")))?;
        cfg.validate()
            .map_err(|e| not(format!("its config is invalid: {e}")))?;
        if get("env")? != cfg.env.name() {
            return Err(not(format!(
                "its metadata says env={} but its config {}",
                get("env")?,
                cfg.env.name()
            )));
        }
        let seed: u64 = get("seed")?
            .parse()
            .map_err(|_| not("seed is not a non-negative integer".into()))?;
        let eval = meta
            .get("eval")
            .map(|s| serde_json::from_str::<EvalResult>(s))
            .transpose()
            .map_err(|e| not(format!("its eval does not parse: {e}")))?;
        let mut named = Vec::new();
        for (name, view) in st.tensors() {
            if view.dtype() != Dtype::F32 {
                return Err(ModelError::Architecture(format!(
                    "tensor {name} is {:?}, not F32",
                    view.dtype()
                )));
            }
            let data: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            if let Some(x) = data.iter().find(|x| !x.is_finite()) {
                return Err(ModelError::Architecture(format!(
                    "tensor {name} holds {x}, not a finite number"
                )));
            }
            named.push(Tensor {
                name,
                shape: view.shape().to_vec(),
                data,
            });
        }
        let (sigma, n_all) = Self::layout(&cfg);
        let params = tensors::from_tensors(&net_spec(&cfg), &sigma, n_all, named).map_err(|e| {
            ModelError::Architecture(format!(
                "{e} (the config's network is {})",
                tensors::describe(&net_spec(&cfg))
            ))
        })?;
        Ok(Model {
            cfg,
            seed,
            params,
            eval,
        })
    }

    /// Write the model to `path` (atomically: no partial file on failure).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        crate::fsio::write_atomic(path, &self.to_bytes())
    }

    /// Read a model file.
    pub fn load(path: &Path) -> Result<Model, Error> {
        let bytes = std::fs::read(path).map_err(|source| Error::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
            .map_err(|e| Error::Input(format!("cannot load model {}: {e}", path.display())))
    }

    /// Refuse a model of another environment than `env`.
    pub fn check_env(&self, env: EnvKind) -> Result<(), ModelError> {
        if self.cfg.env == env {
            Ok(())
        } else {
            Err(ModelError::Environment {
                model: self.cfg.env.gym_id().into(),
                wanted: env.gym_id().into(),
            })
        }
    }

    /// `episodes` greedy episodes (with `robustness`, also under the task's suite), in the task
    /// with `changes` applied, from the evaluation stream of `seed`. With the training's
    /// `eval_episodes`, `robustness` and seed and no change, this is the training run's final
    /// evaluation, bit for bit (the same network, stream and FTZ/DAZ setting).
    pub fn evaluate(
        &self,
        episodes: u32,
        robustness: bool,
        changes: &EnvChanges,
        seed: u64,
    ) -> Result<EvalResult, ConfigError> {
        let cfg = DeepConfig {
            eval_episodes: episodes,
            robustness,
            ..self.cfg.clone()
        };
        let mut tr = Trainer::new(self.params.clone(), &cfg);
        let [.., mut stream] = Stream::split::<5>(seed);
        // SAFETY: as in `dqn::run_with_progress`, only this thread's FTZ/DAZ bits, for the call.
        unsafe {
            no_denormals::no_denormals(|| eval::greedy_changed(&cfg, &mut tr, &mut stream, changes))
        }
    }

    /// The greedy policy of the mean network.
    pub fn policy(&self) -> Policy {
        let spec = self.spec();
        let scaler = crate::with_env!(self.cfg.env, E => {
            ObsScaler::new(&E::from_deep(&self.cfg), self.cfg.obs_scale)
        });
        Policy {
            params: self.params[..spec.n_params].to_vec(),
            support: self.cfg.support().map(|s| s.z()),
            one_hot: super::observe::one_hot_states(self.cfg.env),
            ws: Workspace::new(&spec, POLICY_BATCH),
            spec,
            scaler,
        }
    }
}

/// Rows per forward pass of [`Policy`].
const POLICY_BATCH: usize = 256;

/// The trained network as a function of observations: its Q values (C51: the means of its
/// distributions) and its greedy actions, exactly as the learner acts (the same input scaling,
/// network, argmax with ties to the lowest action, and FTZ/DAZ).
#[derive(Clone, Debug)]
pub struct Policy {
    spec: NetSpec,
    params: Vec<f32>,
    support: Option<Vec<f32>>,
    scaler: ObsScaler,
    /// A toy-text task's state count: an observation is the state index, one value.
    one_hot: Option<usize>,
    ws: Workspace,
}

impl Policy {
    /// Values per observation: the environment's width, 1 (the state index) on a toy-text task.
    pub fn obs_dim(&self) -> usize {
        if self.one_hot.is_some() {
            1
        } else {
            self.spec.input
        }
    }

    pub fn actions(&self) -> usize {
        self.spec.actions
    }

    /// The input box of `obs_scale = unit` ([`ObsScaler::unit_box`]).
    pub fn unit_box(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        self.scaler.unit_box()
    }

    /// Q values of `obs` (rows of [`Policy::obs_dim`] values, as the environment observes them
    /// in f32): `rows x actions`, row-major.
    pub fn q_values(&mut self, obs: &[f32]) -> Vec<f32> {
        let dim = self.obs_dim();
        assert_eq!(obs.len() % dim, 0, "whole observations");
        // SAFETY: only this thread's FTZ/DAZ bits, for the call (the learner acts under them).
        unsafe { no_denormals::no_denormals(|| self.q_values_ftz(obs)) }
    }

    fn q_values_ftz(&mut self, obs: &[f32]) -> Vec<f32> {
        let dim = self.obs_dim();
        let width = self.spec.input;
        let na = self.spec.actions;
        let mut q = Vec::with_capacity(obs.len() / dim * na);
        let mut x = vec![0.0f32; POLICY_BATCH * width];
        let mut pmf = vec![0.0f32; self.spec.outputs];
        for rows in obs.chunks(POLICY_BATCH * dim) {
            let n = rows.len() / dim;
            match self.one_hot {
                Some(states) => super::observe::one_hot_rows(rows, states, &mut x),
                None => {
                    for (row, xr) in rows.chunks_exact(dim).zip(x.chunks_exact_mut(dim)) {
                        xr.copy_from_slice(&self.scaler.apply(row)[..dim]);
                    }
                }
            }
            let out = forward_with(&self.spec, &self.params, &x[..n * width], n, &mut self.ws);
            match &self.support {
                None => q.extend_from_slice(&out[..n * na]),
                Some(z) => {
                    let mut qa = vec![0.0f32; na];
                    for r in out.chunks_exact(self.spec.outputs).take(n) {
                        softmax_rows(r, z.len(), &mut pmf);
                        means(&pmf, z, &mut qa);
                        q.extend_from_slice(&qa);
                    }
                }
            }
        }
        q
    }

    /// The greedy action of each observation.
    pub fn predict(&mut self, obs: &[f32]) -> Vec<usize> {
        let na = self.spec.actions;
        self.q_values(obs).chunks_exact(na).map(argmax).collect()
    }
}

/// The same safetensors file with its header's keys sorted. safetensors writes the metadata in
/// `HashMap` order, which differs from one map to the next, so two saves of one model differed in
/// their bytes (seen comparing builds: tests/builds.rs); sorted, equal models are equal files.
fn sorted_header(raw: &[u8]) -> Vec<u8> {
    use std::collections::BTreeMap;
    let n = u64::from_le_bytes(raw[..8].try_into().expect("8 bytes")) as usize;
    let header: BTreeMap<String, BTreeMap<String, serde_json::Value>> =
        serde_json::from_slice(&raw[8..8 + n])
            .expect("safetensors writes a JSON object of objects");
    let mut text = serde_json::to_vec(&header).expect("JSON serialises");
    // Padded with spaces to a multiple of 8 bytes, as safetensors does, so the data stay aligned.
    text.resize(text.len().next_multiple_of(8), b' ');
    let mut out = Vec::with_capacity(8 + text.len() + raw.len() - 8 - n);
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(&raw[8 + n..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::deep::dqn;

    fn tiny(env: EnvKind) -> DeepConfig {
        DeepConfig {
            total_steps: 1200,
            learning_starts: 200,
            net: vec![8, 8],
            eval_episodes: 2,
            ..DeepConfig::zoo_for(env)
        }
    }

    #[test]
    fn policy_acts_as_the_trainer_on_every_row() {
        for (cfg, seed) in [
            (tiny(EnvKind::Acrobot), 1),
            (
                DeepConfig {
                    total_steps: 1000,
                    net: vec![8],
                    eval_episodes: 0,
                    ..DeepConfig::rainbow()
                },
                2,
            ),
        ] {
            let out = dqn::run(&cfg, seed);
            let m = Model::from_run(&cfg, &out);
            let mut tr = Trainer::new(m.params.clone(), &cfg);
            let mut pol = m.policy();
            let dim = pol.obs_dim();
            let mut s = Stream::new(9);
            let obs: Vec<f32> = (0..300 * dim)
                .map(|_| (s.next_f64() * 4.0 - 2.0) as f32)
                .collect();
            let actions = pol.predict(&obs);
            let scaler = ObsScaler::new(&crate::env::acrobot::Acrobot::default(), cfg.obs_scale);
            for (row, a) in obs.chunks_exact(dim).zip(&actions) {
                let x = if cfg.env == EnvKind::Acrobot {
                    scaler.apply(row)
                } else {
                    super::super::nstep::obs(row)
                };
                assert_eq!(tr.act(&x, None), *a);
            }
        }
    }

    #[test]
    fn one_model_is_one_file_byte_for_byte() {
        for &env in EnvKind::ALL.iter().filter(|k| !k.is_discrete()) {
            one_file(env);
        }
    }

    fn one_file(env: EnvKind) {
        let cfg = DeepConfig {
            total_steps: 400,
            learning_starts: 100,
            net: vec![4],
            eval_episodes: 1,
            ..DeepConfig::zoo_for(env)
        };
        let out = dqn::run(&cfg, 3);
        let m = Model::from_run(&cfg, &out);
        // Each save builds its metadata map anew (another HashMap order): the bytes must not move.
        let first = m.to_bytes();
        for _ in 0..8 {
            assert_eq!(m.to_bytes(), first);
        }
        let back = Model::from_bytes(&first).unwrap();
        assert_eq!(back.to_bytes(), first);
        let n = u64::from_le_bytes(first[..8].try_into().unwrap()) as usize;
        assert_eq!(n % 8, 0, "the data start 8-byte aligned");
    }

    #[test]
    fn bad_files_are_refused_by_name() {
        let cfg = tiny(EnvKind::CartPole);
        let m = Model::from_run(&cfg, &dqn::run(&cfg, 0));
        let bytes = m.to_bytes();
        let cut = Model::from_bytes(&bytes[..bytes.len() - 10]).unwrap_err();
        assert!(matches!(cut, ModelError::Format(_)), "{cut}");
        let junk = Model::from_bytes(b"PK\x03\x04 not safetensors at all").unwrap_err();
        assert!(matches!(junk, ModelError::Format(_)), "{junk}");
        let plain = safetensors::serialize(
            [(
                "w",
                TensorView::new(Dtype::F32, vec![1], &[0, 0, 0, 0]).unwrap(),
            )],
            None,
        )
        .unwrap();
        assert_eq!(
            Model::from_bytes(&plain).unwrap_err().to_string(),
            "not an ftql model: its metadata says format=\"(none)\", not \"ftql-model\""
        );
        // Another architecture: the tensors of an 8-8 network under a 16-8 config.
        let mut wide = m.clone();
        wide.cfg.net = vec![16, 8];
        let mut meta = m.metadata();
        meta.insert("config".into(), serde_json::to_string(&wide.cfg).unwrap());
        let named = m.tensors();
        let raw: Vec<Vec<u8>> = named
            .iter()
            .map(|t| bytemuck::cast_slice(&t.data).to_vec())
            .collect();
        let views = named.iter().zip(&raw).map(|(t, b)| {
            (
                t.name.clone(),
                TensorView::new(Dtype::F32, t.shape.clone(), b).unwrap(),
            )
        });
        let e = Model::from_bytes(&safetensors::serialize(views, Some(meta)).unwrap()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "its tensors do not fit its network: tensor trunk.0.weight has shape [8, 4], the \
             network needs [16, 4] (the config's network is 4-16-8-2)"
        );
        assert_eq!(
            m.check_env(EnvKind::Acrobot).unwrap_err().to_string(),
            "the model was trained on CartPole-v1, not Acrobot-v1"
        );
    }
}
