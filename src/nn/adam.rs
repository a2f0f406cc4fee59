//! Adam (Kingma & Ba 2015) with PyTorch's update rule (`torch.optim.Adam`, single-tensor path, no
//! weight decay, no amsgrad):
//!
//! ```text
//! t += 1
//! m = m + (1 - beta1) (g - m)            (PyTorch's lerp)
//! v = beta2 v + (1 - beta2) g^2
//! step = lr / (1 - beta1^t)
//! p = p - step * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
//! ```
//!
//! The bias corrections are computed in f64, as Python computes them, then used as f32.
//!
//! ```
//! use ftql::nn::Adam;
//! let mut p = vec![1.0f32];
//! let mut adam = Adam::new(1, 0.1, 1e-8);
//! adam.step(&mut p, &[0.5]);
//! // The first step moves every parameter by lr against the gradient's sign.
//! assert!((p[0] - 0.9).abs() < 1e-6);
//! ```

/// Adam's state for one flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub lr: f32,
    pub beta1: f32,
    pub beta2: f32,
    pub eps: f32,
    pub t: u64,
    m: Vec<f32>,
    v: Vec<f32>,
}

impl Adam {
    /// Betas (0.9, 0.999), PyTorch's defaults.
    pub fn new(n: usize, lr: f32, eps: f32) -> Self {
        Adam {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps,
            t: 0,
            m: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert!(params.len() == self.m.len() && grads.len() == self.m.len());
        self.t += 1;
        let t = self.t as f64;
        let bc1 = 1.0 - (self.beta1 as f64).powf(t);
        let bc2 = 1.0 - (self.beta2 as f64).powf(t);
        let step = (self.lr as f64 / bc1) as f32;
        let bc2_sqrt = bc2.sqrt() as f32;
        let (w1, b2, w2) = (1.0 - self.beta1, self.beta2, 1.0 - self.beta2);
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(self.m.iter_mut())
            .zip(self.v.iter_mut())
        {
            *m += w1 * (g - *m);
            *v = *v * b2 + w2 * (g * g);
            let denom = v.sqrt() / bc2_sqrt + self.eps;
            *p -= step * (*m / denom);
        }
    }
}
