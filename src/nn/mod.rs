//! The network room: what the deep learners are made of, with no reinforcement learning in it.
//!
//! * [`gemm`] — the one hand-written kernel, `C = A · B` in f32 with a fixed summation order;
//! * [`net`] — an MLP with ReLU and an optional dueling head, forward and backward, PyTorch's
//!   default initialisation, every parameter in one flat vector;
//! * [`noisy`] — factorised Gaussian noisy layers over the same layout (Fortunato et al. 2018);
//! * [`adam`] — Adam with PyTorch's update rule;
//! * [`loss`] — Huber (`smooth_l1_loss`) and global-norm gradient clipping;
//! * [`tensors`] — the flat parameters as named tensors in PyTorch's orientation (model files).
//!
//! Everything is f32, as in PyTorch. Tests compare forward, backward and Adam with numbers PyTorch
//! computed for the same weights and inputs (`scripts/torch_fixtures.py`, `tests/data/torch_nn.json`)
//! and every gradient with finite differences.

pub mod adam;
pub mod gemm;
pub mod loss;
pub mod net;
pub mod noisy;
pub mod peak;
pub mod tensors;

pub use adam::Adam;
pub use net::{LinearSpec, Net, NetSpec, Workspace, forward_with};
