//! A network's flat parameter vector as named tensors in PyTorch's orientation, and back: what a
//! model file holds ([`crate::learn::deep::model`]), so that `safetensors.numpy.load_file` and
//! `safetensors.torch.load_file` give arrays a PyTorch `nn.Linear` takes as they are.
//!
//! Names, for a network of `n` hidden layers:
//!
//! | layer | weight, shape `[out, in]` | bias, shape `[out]` |
//! | --- | --- | --- |
//! | hidden layer `i` (`0..n`, each followed by ReLU) | `trunk.{i}.weight` | `trunk.{i}.bias` |
//! | plain head | `head.weight` | `head.bias` |
//! | dueling head: value (`atoms` outputs) | `value.weight` | `value.bias` |
//! | dueling head: advantage (`actions x atoms`, action-major) | `advantage.weight` | `advantage.bias` |
//!
//! A noisy layer (Fortunato et al. 2018) adds `{layer}.weight_sigma` and `{layer}.bias_sigma` of
//! the same shapes; the plain names hold its means (`mu`). Every value is copied, never computed:
//! a round trip gives back the same bits.
//!
//! ```
//! use ftql::nn::{Net, NetSpec, tensors};
//! use ftql::rng::Stream;
//! let spec = NetSpec::new(4, &[8], 2, false);
//! let net = Net::init(&spec, &mut Stream::new(1));
//! let named = tensors::to_tensors(&spec, &[], &net.params);
//! assert_eq!(named[0].name, "trunk.0.weight");
//! assert_eq!(named[0].shape, vec![8, 4]); // PyTorch's [out, in]
//! let back = tensors::from_tensors(&spec, &[], spec.n_params, named).unwrap();
//! assert_eq!(back, net.params);
//! ```

use super::net::{LinearSpec, NetSpec};
use std::collections::BTreeMap;

/// One named tensor: row-major `data` of `shape`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    pub name: String,
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

/// The name of each of `spec.layers`, in order (the table above).
pub fn layer_names(spec: &NetSpec) -> Vec<String> {
    let mut names: Vec<String> = (0..spec.hidden.len())
        .map(|i| format!("trunk.{i}"))
        .collect();
    if spec.dueling {
        names.push("value".into());
        names.push("advantage".into());
    } else {
        names.push("head".into());
    }
    names
}

/// `[in][out]` at `off` as `[out][in]`.
fn transpose_out(p: &[f32], l: &LinearSpec, off: usize) -> Vec<f32> {
    let mut w = vec![0.0; l.inp * l.out];
    for i in 0..l.inp {
        for o in 0..l.out {
            w[o * l.inp + i] = p[off + i * l.out + o];
        }
    }
    w
}

/// The tensors of `params`: the network of `spec` (its first `spec.n_params` values), then, for
/// each layer `k` with `sigma[k] = Some(offset)`, the sigma block at `offset` laid out as its
/// layer. `sigma` is empty (or all `None`) for a network without noisy layers.
pub fn to_tensors(spec: &NetSpec, sigma: &[Option<usize>], params: &[f32]) -> Vec<Tensor> {
    let mut out = Vec::new();
    for (k, (l, name)) in spec.layers.iter().zip(layer_names(spec)).enumerate() {
        let mut push = |suffix: &str, shape: Vec<usize>, data: Vec<f32>| {
            out.push(Tensor {
                name: format!("{name}.{suffix}"),
                shape,
                data,
            })
        };
        push("weight", vec![l.out, l.inp], transpose_out(params, l, l.w));
        push("bias", vec![l.out], params[l.b..l.b + l.out].to_vec());
        if let Some(Some(s)) = sigma.get(k) {
            push(
                "weight_sigma",
                vec![l.out, l.inp],
                transpose_out(params, l, *s),
            );
            let b = s + l.inp * l.out;
            push("bias_sigma", vec![l.out], params[b..b + l.out].to_vec());
        }
    }
    out
}

/// The flat vector of `n_all` values that [`to_tensors`] came from. Every expected name must be
/// there with its shape, and no other; the error names the first that is not.
pub fn from_tensors(
    spec: &NetSpec,
    sigma: &[Option<usize>],
    n_all: usize,
    tensors: Vec<Tensor>,
) -> Result<Vec<f32>, String> {
    let mut by_name: BTreeMap<String, Tensor> = BTreeMap::new();
    for t in tensors {
        let n: usize = t.shape.iter().product();
        if n != t.data.len() {
            return Err(format!(
                "tensor {} has shape {:?} but {} values",
                t.name,
                t.shape,
                t.data.len()
            ));
        }
        by_name.insert(t.name.clone(), t);
    }
    let mut params = vec![0.0f32; n_all];
    let mut take = |name: String, shape: Vec<usize>| -> Result<Vec<f32>, String> {
        let t = by_name
            .remove(&name)
            .ok_or_else(|| format!("tensor {name} (shape {shape:?}) is missing"))?;
        if t.shape != shape {
            return Err(format!(
                "tensor {name} has shape {:?}, the network needs {shape:?}",
                t.shape
            ));
        }
        Ok(t.data)
    };
    for (k, (l, name)) in spec.layers.iter().zip(layer_names(spec)).enumerate() {
        let mut weight_into = |data: Vec<f32>, off: usize| {
            for o in 0..l.out {
                for i in 0..l.inp {
                    params[off + i * l.out + o] = data[o * l.inp + i];
                }
            }
        };
        weight_into(take(format!("{name}.weight"), vec![l.out, l.inp])?, l.w);
        if let Some(Some(s)) = sigma.get(k) {
            weight_into(
                take(format!("{name}.weight_sigma"), vec![l.out, l.inp])?,
                *s,
            );
            let b = take(format!("{name}.bias_sigma"), vec![l.out])?;
            params[s + l.inp * l.out..s + l.inp * l.out + l.out].copy_from_slice(&b);
        }
        let b = take(format!("{name}.bias"), vec![l.out])?;
        params[l.b..l.b + l.out].copy_from_slice(&b);
    }
    if let Some(extra) = by_name.keys().next() {
        return Err(format!(
            "tensor {extra} is not part of this network ({})",
            describe(spec)
        ));
    }
    Ok(params)
}

/// `4-256-256-2`, with `dueling` and `atoms=51` where they apply.
pub fn describe(spec: &NetSpec) -> String {
    let mut widths = vec![spec.input.to_string()];
    widths.extend(spec.hidden.iter().map(|h| h.to_string()));
    widths.push(spec.actions.to_string());
    let mut s = widths.join("-");
    if spec.dueling {
        s += " dueling";
    }
    if spec.atoms > 1 {
        s += &format!(" atoms={}", spec.atoms);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::Net;
    use crate::nn::noisy::{NoisyLayers, NoisyNet};
    use crate::rng::Stream;

    #[test]
    fn weights_are_pytorch_oriented() {
        let spec = NetSpec::new(2, &[3], 2, false);
        let p: Vec<f32> = (0..spec.n_params).map(|i| i as f32).collect();
        let t = to_tensors(&spec, &[], &p);
        // ftql's [in][out]: w[i][o] = p[i * 3 + o]; PyTorch's weight[o][i].
        assert_eq!(t[0].data, vec![0.0, 3.0, 1.0, 4.0, 2.0, 5.0]);
        assert_eq!(t[1].data, vec![6.0, 7.0, 8.0]);
        assert_eq!(t[2].name, "head.weight");
        assert_eq!(t[2].shape, vec![2, 3]);
    }

    #[test]
    fn noisy_dueling_round_trip_and_errors() {
        let net = NoisyNet::new(
            NetSpec::distributional(6, &[5, 4], 3, 7, true),
            NoisyLayers::All,
        );
        let p = net.init(&mut Stream::new(3), 0.5);
        let t = to_tensors(&net.spec, &net.sigma, &p);
        assert_eq!(t.len(), 4 * 4);
        assert!(t.iter().any(|t| t.name == "advantage.bias_sigma"));
        let back = from_tensors(&net.spec, &net.sigma, net.n_params, t.clone()).unwrap();
        assert_eq!(back, p);

        let plain = NetSpec::new(6, &[5, 4], 3, false);
        let e = from_tensors(&plain, &[], plain.n_params, t.clone()).unwrap_err();
        assert!(e.contains("head.weight"), "{e}");
        let mut short = t.clone();
        short.retain(|t| t.name != "trunk.1.bias");
        let e = from_tensors(&net.spec, &net.sigma, net.n_params, short).unwrap_err();
        assert_eq!(e, "tensor trunk.1.bias (shape [4]) is missing");
        let spec = NetSpec::new(6, &[5], 3, false);
        let small = to_tensors(&spec, &[], &Net::init(&spec, &mut Stream::new(1)).params);
        let wide = NetSpec::new(6, &[8], 3, false);
        let e = from_tensors(&wide, &[], wide.n_params, small).unwrap_err();
        assert_eq!(
            e,
            "tensor trunk.0.weight has shape [5, 6], the network needs [8, 6]"
        );
    }
}
