//! Noisy linear layers with factorised Gaussian noise (Fortunato et al. 2018, "Noisy Networks for
//! Exploration", §3 and §3.1): a layer's weight is `mu_w + sigma_w ⊙ (f(eps_out) f(eps_in)^T)` and
//! its bias `mu_b + sigma_b ⊙ f(eps_out)`, with `eps_in`, `eps_out` standard normal vectors of the
//! layer's input and output widths and `f(x) = sgn(x) sqrt|x|`.
//!
//! The network keeps its plain layout ([`NetSpec`]) for the means and appends one `sigma` block,
//! laid out as its layer (`[in][out]` weight, then bias), per noisy layer. A forward pass runs the
//! plain network on the *effective* parameters [`NoisyNet::effective`] builds for one noise draw;
//! the backward pass of the plain network gives the gradient with respect to those effective
//! parameters, and [`NoisyNet::grads`] turns it into the gradients of `mu` (the same values) and
//! of `sigma` (times the noise), which is what autograd computes. The mean network (`mu` alone) is
//! the first `spec.n_params` values, so evaluation runs it with no copy.
//!
//! Initialisation (Fortunato et al. §3.2, docs#dqn): `mu` uniform in `[-1/sqrt(p), 1/sqrt(p)]`
//! (the same draws as [`Net::init`], so a layer made noisy starts from the same means) and every
//! `sigma` `sigma0 / sqrt(p)`, `p` the layer's input width. Tested against PyTorch
//! (`scripts/torch_noisy_fixtures.py`).
//!
//! ```
//! use ftql::nn::noisy::{Noise, NoisyLayers, NoisyNet};
//! use ftql::nn::NetSpec;
//! use ftql::rng::Stream;
//! let net = NoisyNet::new(NetSpec::new(2, &[4], 3, false), NoisyLayers::Heads);
//! let params = net.init(&mut Stream::new(1), 0.5);
//! assert_eq!(params.len(), net.spec.n_params + 4 * 3 + 3); // the head's sigma block
//! let mut noise = Noise::new(&net);
//! noise.sample(&net, &mut Stream::new(2));
//! let mut eff = vec![0.0; net.spec.n_params];
//! net.effective(&params, &noise, &mut eff);
//! assert_eq!(eff[..2 * 4 + 4], params[..2 * 4 + 4]); // the trunk is not noisy
//! ```

use super::net::{Net, NetSpec};
use crate::rng::Stream;
use serde::{Deserialize, Serialize};

/// Which layers are noisy (docs#rainbow `noisy_layers`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum NoisyLayers {
    /// The head: the output layer, or the value and advantage layers of a dueling head.
    #[default]
    Heads,
    /// Every linear layer.
    All,
}

/// A network whose chosen layers are noisy.
#[derive(Clone, Debug, PartialEq)]
pub struct NoisyNet {
    pub spec: NetSpec,
    /// Per layer of `spec.layers`: the offset of its `sigma` block, if it is noisy.
    pub sigma: Vec<Option<usize>>,
    /// Means, then every `sigma` block.
    pub n_params: usize,
}

/// One draw of the factorised noise: `f(eps_in)` and `f(eps_out)` per noisy layer (empty for the
/// others).
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    pub f_in: Vec<Vec<f32>>,
    pub f_out: Vec<Vec<f32>>,
}

/// `f(x) = sgn(x) sqrt|x|` (PyTorch: `x.sign().mul_(x.abs().sqrt_())`).
#[inline]
pub fn scale_noise(x: f32) -> f32 {
    let s = if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    };
    s * x.abs().sqrt()
}

impl NoisyNet {
    pub fn new(spec: NetSpec, which: NoisyLayers) -> Self {
        let trunk = spec.hidden.len();
        let mut off = spec.n_params;
        let sigma = (0..spec.layers.len())
            .map(|i| {
                (which == NoisyLayers::All || i >= trunk).then(|| {
                    let l = &spec.layers[i];
                    let at = off;
                    off += l.inp * l.out + l.out;
                    at
                })
            })
            .collect();
        NoisyNet {
            spec,
            sigma,
            n_params: off,
        }
    }

    /// Means as [`Net::init`] draws them, then `sigma0 / sqrt(p)` in every sigma block.
    pub fn init(&self, stream: &mut Stream, sigma0: f64) -> Vec<f32> {
        let mut p = Net::init(&self.spec, stream).params;
        p.resize(self.n_params, 0.0);
        for (l, s) in self.spec.layers.iter().zip(&self.sigma) {
            if let Some(s) = *s {
                let v = (sigma0 / (l.inp as f64).sqrt()) as f32;
                p[s..s + l.inp * l.out + l.out].fill(v);
            }
        }
        p
    }

    /// `mu + sigma ⊙ eps` for every noisy layer, `mu` elsewhere, into `eff` (`spec.n_params`).
    /// The weight noise is `f_out[o] * f_in[i]` (PyTorch's `eps_out.outer(eps_in)`), then
    /// `mu + sigma * eps` in that order.
    pub fn effective(&self, params: &[f32], noise: &Noise, eff: &mut [f32]) {
        let n = self.spec.n_params;
        eff[..n].copy_from_slice(&params[..n]);
        self.effective_noisy(params, noise, eff);
    }

    /// [`NoisyNet::effective`] for the noisy layers only: `eff`'s other layers are left as they
    /// are (a caller whose means have not changed since the last full call skips their copy).
    pub fn effective_noisy(&self, params: &[f32], noise: &Noise, eff: &mut [f32]) {
        for (li, (l, s)) in self.spec.layers.iter().zip(&self.sigma).enumerate() {
            let Some(s) = *s else { continue };
            let (fi, fo) = (&noise.f_in[li], &noise.f_out[li]);
            let n_w = l.inp * l.out;
            let rows = eff[l.w..l.w + n_w].chunks_exact_mut(l.out);
            let mu = params[l.w..l.w + n_w].chunks_exact(l.out);
            let sigma = params[s..s + n_w].chunks_exact(l.out);
            for (((e, m), sg), &f_i) in rows.zip(mu).zip(sigma).zip(fi) {
                for (((e, &m), &sg), &f_o) in e.iter_mut().zip(m).zip(sg).zip(fo) {
                    *e = m + sg * (f_o * f_i);
                }
            }
            let sb = &params[s + n_w..s + n_w + l.out];
            let mb = &params[l.b..l.b + l.out];
            for (((e, &m), &sg), &f_o) in eff[l.b..l.b + l.out].iter_mut().zip(mb).zip(sb).zip(fo) {
                *e = m + sg * f_o;
            }
        }
    }

    /// The gradients of the means and sigmas (`grads`, [`NoisyNet::n_params`]) from the gradient
    /// `d_eff` of the effective parameters: `d mu = d_eff`, `d sigma = d_eff ⊙ eps`.
    pub fn grads(&self, d_eff: &[f32], noise: &Noise, grads: &mut [f32]) {
        let n = self.spec.n_params;
        grads[..n].copy_from_slice(&d_eff[..n]);
        for (li, (l, s)) in self.spec.layers.iter().zip(&self.sigma).enumerate() {
            let Some(s) = *s else { continue };
            let (fi, fo) = (&noise.f_in[li], &noise.f_out[li]);
            for i in 0..l.inp {
                for o in 0..l.out {
                    grads[s + i * l.out + o] = d_eff[l.w + i * l.out + o] * (fo[o] * fi[i]);
                }
            }
            let sb = s + l.inp * l.out;
            for o in 0..l.out {
                grads[sb + o] = d_eff[l.b + o] * fo[o];
            }
        }
    }
}

impl Noise {
    /// Zero noise (the mean network) of the right shape.
    pub fn new(net: &NoisyNet) -> Self {
        let shape = |f: fn(&super::LinearSpec) -> usize| {
            net.spec
                .layers
                .iter()
                .zip(&net.sigma)
                .map(|(l, s)| vec![0.0; if s.is_some() { f(l) } else { 0 }])
                .collect()
        };
        Noise {
            f_in: shape(|l| l.inp),
            f_out: shape(|l| l.out),
        }
    }

    /// A fresh draw: for each noisy layer in order, `eps_in` then `eps_out`, each a standard normal
    /// ([`Stream::normal`]) rounded to f32, then scaled by [`scale_noise`].
    pub fn sample(&mut self, net: &NoisyNet, stream: &mut Stream) {
        for li in 0..net.spec.layers.len() {
            if net.sigma[li].is_none() {
                continue;
            }
            for v in self.f_in[li].iter_mut().chain(self.f_out[li].iter_mut()) {
                *v = scale_noise(stream.normal() as f32);
            }
        }
    }

    /// The raw draws (PyTorch fixtures set `eps` directly): `f` applied here.
    pub fn from_raw(net: &NoisyNet, eps_in: &[Vec<f32>], eps_out: &[Vec<f32>]) -> Self {
        let mut n = Noise::new(net);
        for li in 0..net.spec.layers.len() {
            if net.sigma[li].is_some() {
                n.f_in[li] = eps_in[li].iter().map(|&x| scale_noise(x)).collect();
                n.f_out[li] = eps_out[li].iter().map(|&x| scale_noise(x)).collect();
            }
        }
        n
    }
}
