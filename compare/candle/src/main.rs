//! The DQN training step of `ftql bench --deep` in candle: the zoo's network (2 -> 256 -> 256 -> 3,
//! ReLU), batch 128, target forward, online forward, gather, Huber loss (beta 1), backward, global
//! norm clipping at 10, Adam (candle's AdamW with weight decay 0: lr 4e-3, eps 1e-8). Prints
//! steps/s per repetition and the median as JSON. Run with RAYON_NUM_THREADS=1 for one thread.

use candle_core::{D, DType, Device, Module, Result, Tensor};
use candle_nn::{AdamW, Linear, Optimizer, ParamsAdamW, VarBuilder, VarMap, linear};
use std::time::Instant;

struct Mlp(Linear, Linear, Linear);

impl Mlp {
    fn new(vb: VarBuilder) -> Result<Self> {
        Ok(Mlp(
            linear(2, 256, vb.pp("l1"))?,
            linear(256, 256, vb.pp("l2"))?,
            linear(256, 3, vb.pp("l3"))?,
        ))
    }
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let h = self.0.forward(x)?.relu()?;
        let h = self.1.forward(&h)?.relu()?;
        self.2.forward(&h)
    }
}

fn main() -> Result<()> {
    let dev = Device::Cpu;
    let (vm_online, vm_target) = (VarMap::new(), VarMap::new());
    let online = Mlp::new(VarBuilder::from_varmap(&vm_online, DType::F32, &dev))?;
    let target = Mlp::new(VarBuilder::from_varmap(&vm_target, DType::F32, &dev))?;
    let mut opt = AdamW::new(
        vm_online.all_vars(),
        ParamsAdamW {
            lr: 4e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
        },
    )?;
    let n = 10_000usize;
    let obs = Tensor::rand(-1.0f32, 1.0, (n, 2), &dev)?;
    let next_obs = Tensor::rand(-1.0f32, 1.0, (n, 2), &dev)?;
    let actions = (Tensor::rand(0.0f32, 3.0, (n, 1), &dev)?.floor()?).to_dtype(DType::U32)?;
    let rewards = Tensor::full(-1.0f32, (n, 1), &dev)?;
    let not_done = Tensor::full(1.0f32, (n, 1), &dev)?;
    let mut seed = 1u64;
    let mut step = || -> Result<()> {
        let idx: Vec<u32> = (0..128)
            .map(|_| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 33) % n as u64) as u32
            })
            .collect();
        let idx = Tensor::new(idx.as_slice(), &dev)?;
        let nq = target
            .forward(&next_obs.index_select(&idx, 0)?)?
            .max_keepdim(D::Minus1)?
            .detach();
        let y = (rewards.index_select(&idx, 0)? + (not_done.index_select(&idx, 0)? * 0.98)?.mul(&nq)?)?;
        let q = online
            .forward(&obs.index_select(&idx, 0)?)?
            .gather(&actions.index_select(&idx, 0)?, 1)?;
        let d = (q - y)?;
        let a = d.abs()?;
        let small = a.lt(1.0)?;
        let huber = small.where_cond(&((d.sqr()? * 0.5)?), &((a - 0.5)?))?.mean_all()?;
        let mut grads = huber.backward()?;
        let vars = vm_online.all_vars();
        let mut sq = 0.0f32;
        for v in &vars {
            if let Some(g) = grads.get(v) {
                sq += g.sqr()?.sum_all()?.to_scalar::<f32>()?;
            }
        }
        let coef = 10.0 / (sq.sqrt() + 1e-6);
        if coef < 1.0 {
            for v in &vars {
                if let Some(g) = grads.remove(v) {
                    grads.insert(v, (g * coef as f64)?);
                }
            }
        }
        opt.step(&grads)
    };
    for _ in 0..50 {
        step()?;
    }
    let (steps, reps) = (300, 5);
    let mut rates = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        for _ in 0..steps {
            step()?;
        }
        rates.push(steps as f64 / t.elapsed().as_secs_f64());
    }
    let mut s = rates.clone();
    s.sort_by(|a, b| a.total_cmp(b));
    println!(
        "{{\"candle\": \"0.11.1\", \"rayon_threads\": \"{}\", \"steps_per_sec\": {:?}, \"median\": {}}}",
        std::env::var("RAYON_NUM_THREADS").unwrap_or_default(),
        rates,
        s[s.len() / 2]
    );
    Ok(())
}
