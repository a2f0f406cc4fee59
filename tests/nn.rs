//! The network room against PyTorch (`tests/data/torch_nn.json`, written by
//! `scripts/torch_fixtures.py`) and against finite differences.

use ftql::nn::loss::{clip_grad_norm, huber};
use ftql::nn::{Adam, Net, NetSpec, Workspace};
use ftql::rng::Stream;
use serde_json::Value;

pub fn fixture() -> Value {
    serde_json::from_str(include_str!("data/torch_nn.json")).expect("fixture parses")
}

fn floats(v: &Value) -> Vec<f32> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap() as f32],
        _ => panic!("not a number array: {v}"),
    }
}

/// PyTorch layers (`weight` `[out][in]`, `bias`) into ftql's flat layout (`[in][out]`, bias).
pub fn params_from_torch(spec: &NetSpec, layers: &Value) -> Vec<f32> {
    let layers = layers.as_array().unwrap();
    assert_eq!(layers.len(), spec.layers.len());
    let mut p = vec![0.0f32; spec.n_params];
    for (l, t) in spec.layers.iter().zip(layers) {
        let w = floats(&t["weight"]);
        let b = floats(&t["bias"]);
        assert_eq!((w.len(), b.len()), (l.inp * l.out, l.out));
        for o in 0..l.out {
            for i in 0..l.inp {
                p[l.w + i * l.out + o] = w[o * l.inp + i];
            }
        }
        p[l.b..l.b + l.out].copy_from_slice(&b);
    }
    p
}

pub fn spec_of(case: &Value) -> NetSpec {
    let hidden: Vec<usize> = case["hidden"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_u64().unwrap() as usize)
        .collect();
    NetSpec::new(
        case["input"].as_u64().unwrap() as usize,
        &hidden,
        case["outputs"].as_u64().unwrap() as usize,
        case["dueling"].as_bool().unwrap(),
    )
}

/// Asserts `|a - b| <= tol * max(1, |b|)` element-wise, naming the first failures.
pub fn assert_close(what: &str, a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let bad: Vec<String> = a
        .iter()
        .zip(b)
        .enumerate()
        .filter(|(_, (x, y))| (*x - *y).abs() > tol * y.abs().max(1.0))
        .take(5)
        .map(|(i, (x, y))| format!("[{i}] ours {x} torch {y}"))
        .collect();
    assert!(bad.is_empty(), "{what}: {}", bad.join(", "));
}

/// Forward, Huber loss and its gradient, backward, clipping and three Adam steps, for the plain
/// and the dueling network, each equal to PyTorch's to f32 rounding.
#[test]
fn forward_backward_clip_adam_match_pytorch() {
    let fx = fixture();
    for case in fx["nets"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let spec = spec_of(case);
        let mut net = Net::from_params(&spec, params_from_torch(&spec, &case["weights"]));
        let x = floats(&case["x"]);
        let batch = x.len() / 2;
        let actions: Vec<usize> = case["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_u64().unwrap() as usize)
            .collect();
        let targets = floats(&case["targets"]);
        let mut ws = Workspace::new(&spec, batch);
        let mut adam = Adam::new(
            spec.n_params,
            case["lr"].as_f64().unwrap() as f32,
            case["eps"].as_f64().unwrap() as f32,
        );
        let mut grads = vec![0.0f32; spec.n_params];
        for (t, step) in case["steps"].as_array().unwrap().iter().enumerate() {
            let q = net.forward(&x, batch, &mut ws).to_vec();
            assert_close(&format!("{name} step {t} q"), &q, &floats(&step["q"]), 1e-6);
            let chosen: Vec<f32> = (0..batch).map(|b| q[b * 3 + actions[b]]).collect();
            let (loss, dl) = huber(&chosen, &targets);
            assert_close(
                &format!("{name} step {t} loss"),
                &[loss],
                &[step["loss"].as_f64().unwrap() as f32],
                1e-6,
            );
            let mut d_out = vec![0.0f32; batch * 3];
            for b in 0..batch {
                d_out[b * 3 + actions[b]] = dl[b];
            }
            net.backward(&x, batch, &mut ws, &d_out, &mut grads);
            let want = params_from_torch(&spec, &step["grads"]);
            assert_close(&format!("{name} step {t} grads"), &grads, &want, 1e-5);
            let norm = clip_grad_norm(&mut grads, case["max_norm"].as_f64().unwrap() as f32);
            assert_close(
                &format!("{name} step {t} norm"),
                &[norm],
                &[step["grad_norm"].as_f64().unwrap() as f32],
                1e-5,
            );
            let want = params_from_torch(&spec, &step["clipped"]);
            assert_close(&format!("{name} step {t} clipped"), &grads, &want, 1e-5);
            adam.step(&mut net.params, &grads);
            let want = params_from_torch(&spec, &step["after"]);
            assert_close(
                &format!("{name} step {t} after Adam"),
                &net.params,
                &want,
                1e-5,
            );
        }
    }
}

/// Every parameter's gradient, plain and dueling, against central differences of the loss
/// `sum_{b,j} c_{bj} q_{bj}` (random `c`), computed in f32 with step 1e-3.
#[test]
fn every_gradient_matches_finite_differences() {
    for dueling in [false, true] {
        let spec = NetSpec::new(2, &[7, 6], 3, dueling);
        let mut s = Stream::new(if dueling { 5 } else { 4 });
        let mut net = Net::init(&spec, &mut s);
        let batch = 5;
        let x: Vec<f32> = (0..batch * 2)
            .map(|_| s.uniform(-1.0, 1.0) as f32)
            .collect();
        let c: Vec<f32> = (0..batch * 3)
            .map(|_| s.uniform(-1.0, 1.0) as f32)
            .collect();
        let mut ws = Workspace::new(&spec, batch);
        let loss = |net: &Net, ws: &mut Workspace| -> f64 {
            let q = net.forward(&x, batch, ws);
            q.iter().zip(&c).map(|(&q, &c)| q as f64 * c as f64).sum()
        };
        net.forward(&x, batch, &mut ws);
        let mut grads = vec![0.0f32; spec.n_params];
        net.backward(&x, batch, &mut ws, &c, &mut grads);
        let h = 1e-3f32;
        let mut bad = Vec::new();
        for (i, &g) in grads.iter().enumerate() {
            let p0 = net.params[i];
            net.params[i] = p0 + h;
            let up = loss(&net, &mut ws);
            net.params[i] = p0 - h;
            let down = loss(&net, &mut ws);
            net.params[i] = p0;
            let fd = ((up - down) / (2.0 * h as f64)) as f32;
            if (fd - g).abs() > 2e-3 * g.abs().max(1.0) {
                bad.push(format!("param {i}: backward {g} finite difference {fd}"));
            }
        }
        assert!(bad.is_empty(), "dueling={dueling}: {}", bad.join("; "));
        // Not vacuous: most gradients are non-zero.
        assert!(grads.iter().filter(|g| g.abs() > 1e-4).count() > spec.n_params / 2);
    }
}

/// PyTorch's `nn.Linear` default: every weight and bias within `1/sqrt(fan_in)`, filling the range.
#[test]
fn initialisation_follows_pytorch_bounds() {
    let spec = NetSpec::new(2, &[256, 256], 3, false);
    let net = Net::init(&spec, &mut Stream::new(9));
    for l in &spec.layers {
        let bound = 1.0 / (l.inp as f32).sqrt();
        let w = &net.params[l.w..l.b + l.out];
        let max = w.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(max <= bound && max > 0.95 * bound, "layer {l:?}: max {max}");
    }
    // Same seed, same weights; another seed, other weights.
    assert_eq!(net, Net::init(&spec, &mut Stream::new(9)));
    assert_ne!(net, Net::init(&spec, &mut Stream::new(10)));
}
