//! Losses and gradient clipping, as PyTorch computes them.
//!
//! * [`huber`]: `smooth_l1_loss(x, y, beta = 1)` averaged over the batch, with its gradient
//!   ([`huber_weighted`] with per-sample weights);
//! * [`clip_grad_norm`]: `clip_grad_norm_` by the global L2 norm of every gradient.
//!
//! ```
//! use ftql::nn::loss::huber;
//! let (loss, grad) = huber(&[0.5, 3.0], &[0.0, 0.0]);
//! assert_eq!(loss, (0.125 + 2.5) / 2.0);
//! assert_eq!(grad, vec![0.25, 0.5]);
//! ```

/// Mean Huber loss of predictions `x` against targets `y`, and `d loss / d x`.
pub fn huber(x: &[f32], y: &[f32]) -> (f32, Vec<f32>) {
    huber_weighted(x, y, None)
}

/// [`huber`] with per-sample weights `w` (prioritized replay's importance weights):
/// `(w * smooth_l1_loss(x, y, reduction="none")).mean()` and its gradient. Without weights every
/// factor is 1, which changes no bit of [`huber`]'s result.
pub fn huber_weighted(x: &[f32], y: &[f32], w: Option<&[f32]>) -> (f32, Vec<f32>) {
    let n = x.len() as f32;
    let mut loss = 0.0f32;
    let grad = x
        .iter()
        .zip(y)
        .enumerate()
        .map(|(k, (&a, &b))| {
            let w = w.map_or(1.0, |w| w[k]);
            let d = a - b;
            if d.abs() < 1.0 {
                loss += w * (0.5 * d * d);
                w * d / n
            } else {
                loss += w * (d.abs() - 0.5);
                w * d.signum() / n
            }
        })
        .collect();
    (loss / n, grad)
}

/// Scales `grads` so that their global L2 norm is at most `max_norm` (PyTorch: the coefficient is
/// `max_norm / (norm + 1e-6)`, applied when below 1). Returns the norm before clipping. The sum of
/// squares is taken in f64 in a fixed order (16 running sums over `i mod 16`, then added in lane
/// order), so it is the same wherever the learner runs and vectorises.
pub fn clip_grad_norm(grads: &mut [f32], max_norm: f32) -> f32 {
    let mut lanes = [0.0f64; 16];
    let chunks = grads.chunks_exact(16);
    let tail = chunks.remainder();
    for c in chunks {
        for (s, &g) in lanes.iter_mut().zip(c) {
            *s += (g as f64) * (g as f64);
        }
    }
    for (s, &g) in lanes.iter_mut().zip(tail) {
        *s += (g as f64) * (g as f64);
    }
    let norm = lanes.iter().sum::<f64>().sqrt() as f32;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for g in grads.iter_mut() {
            *g *= coef;
        }
    }
    norm
}
