//! A multilayer perceptron over caller storage: fully connected layers with ReLU between
//! them and a linear output, as PyTorch's `nn.Sequential(nn.Linear, nn.ReLU, …, nn.Linear)`
//! (the networks of reference/pen-football.md §13 and the pitch Q-networks).
//!
//! Parameters, activations and gradients live in caller slices; a [`Shape`] says how to read
//! them. Initialisation is PyTorch's default for `nn.Linear` (PyTorch documentation,
//! `torch.nn.Linear`: weights and biases drawn from U(−1/√fan_in, 1/√fan_in); it is
//! `kaiming_uniform_(a = √5)` on the weight, which reduces to that bound), drawn from the one
//! [`Rng`] in the order given at [`init`].
//!
//! # Parameter layout
//!
//! This is the content of a checkpoint. For each layer `l` in order (input side first),
//! with `n_in` inputs and `n_out` outputs:
//!
//! 1. the weights, `n_in × n_out` values stored **input-major**: the weight from input `i`
//!    to output `o` is at `w[i * n_out + o]` (the transpose of PyTorch's `weight[o][i]`);
//! 2. the biases, `n_out` values.
//!
//! [`Shape::layer`] gives each layer's offsets; [`Shape::param_count`] the total.
//!
//! # Arithmetic
//!
//! Every output of a layer is `b[o] + Σ_i x[i] · w[i][o]`: the accumulator starts at the
//! bias and adds the products in input order, one rounding per operation, never fused. The
//! batched code blocks several rows and outputs in registers (4 rows × 8 outputs, 16 when
//! the build has AVX; the products along the input index stay in order), so a row's
//! outputs have the same bits whatever the batch size and the blocking, and on every
//! target (tested; Rust never contracts `a * b + c` into a fused multiply-add, so
//! `-C target-cpu=native` changes speed, not bits). Backward sums
//! are in index order too: weight and bias gradients add the rows in batch order to the
//! gradient already in `grads`; the gradient of an activation sums over the next layer's
//! outputs in order, starting from 0.

use crate::math;
use crate::rng::Rng;
use core::fmt;

/// Most hidden layers a [`Shape`] can have.
pub const MAX_HIDDEN: usize = 4;
/// Widest hidden or output layer (the batch-1 path keeps two layers of this width on the
/// stack: 4 KiB).
pub const MAX_WIDTH: usize = 512;

/// Which slice of a call was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The parameters.
    Params,
    /// The inputs.
    Inputs,
    /// The outputs.
    Outputs,
    /// The forward workspace (activations).
    Workspace,
    /// The gradients of the loss with respect to the outputs.
    DOutputs,
    /// The parameter gradients.
    Grads,
    /// The backward scratch.
    Scratch,
    /// The gradients of the loss with respect to the inputs ([`backward_with_inputs`]).
    DInputs,
}

/// Why a shape or a call was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// Zero inputs.
    NoInputs,
    /// More than [`MAX_HIDDEN`] hidden layers.
    TooDeep {
        /// The depth asked for.
        depth: u8,
    },
    /// A layer width of 0 or above [`MAX_WIDTH`], or a non-zero unused `hidden` entry.
    BadWidth {
        /// Index of the layer (hidden layers `0..depth`, then the output layer; unused
        /// `hidden` entries after it).
        layer: u8,
        /// Its width.
        width: u16,
    },
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed (at least this many for the workspace and the scratch).
        needed: u64,
        /// Values given.
        got: u64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NoInputs => write!(f, "an MLP needs at least one input"),
            Error::TooDeep { depth } => {
                write!(f, "{depth} hidden layers, at most {MAX_HIDDEN} supported")
            }
            Error::BadWidth { layer, width } => write!(
                f,
                "layer {layer} has width {width}; widths are 1..={MAX_WIDTH} (unused hidden entries 0)"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
        }
    }
}

/// One layer's sizes and where its parameters start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layer {
    /// Inputs (fan-in).
    pub inputs: usize,
    /// Outputs.
    pub outputs: usize,
    /// Offset of the `inputs × outputs` weights, input-major.
    pub weights: usize,
    /// Offset of the `outputs` biases.
    pub bias: usize,
}

/// The sizes of an MLP: `inputs → hidden[0] → … → hidden[depth − 1] → outputs`.
///
/// ```
/// use soccerlab_core::policy::mlp::Shape;
/// // Pen Football's actor-critic: 12 → 128 → 128 → 3 heads × 2 logits + 1 value.
/// let s = Shape::new(12, &[128, 128], 7).unwrap();
/// assert_eq!(s.param_count(), (12 * 128 + 128) + (128 * 128 + 128) + (128 * 7 + 7));
/// assert_eq!(s.layer(1).unwrap().weights, 12 * 128 + 128);
/// assert_eq!(s.workspace_len(256), 256 * 256);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Input width (1..=65,535).
    pub inputs: u16,
    /// Hidden widths; entries at `depth` and after must be 0.
    pub hidden: [u16; MAX_HIDDEN],
    /// Number of hidden layers (0..=[`MAX_HIDDEN`]; 0 is a linear model).
    pub depth: u8,
    /// Output width.
    pub outputs: u16,
}

impl Shape {
    /// A validated shape with the hidden widths `hidden`.
    pub fn new(inputs: u16, hidden: &[u16], outputs: u16) -> Result<Shape, Error> {
        if hidden.len() > MAX_HIDDEN {
            return Err(Error::TooDeep {
                depth: hidden.len().min(255) as u8,
            });
        }
        let mut h = [0u16; MAX_HIDDEN];
        h[..hidden.len()].copy_from_slice(hidden);
        let s = Shape {
            inputs,
            hidden: h,
            depth: hidden.len() as u8,
            outputs,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks the widths and the depth.
    pub fn validate(&self) -> Result<(), Error> {
        if self.inputs == 0 {
            return Err(Error::NoInputs);
        }
        let depth = self.depth as usize;
        if depth > MAX_HIDDEN {
            return Err(Error::TooDeep { depth: self.depth });
        }
        let ok = |w: u16| w >= 1 && w as usize <= MAX_WIDTH;
        for (k, &w) in self.hidden.iter().enumerate() {
            if (k < depth && !ok(w)) || (k >= depth && w != 0) {
                // Unused entries are reported after the output layer.
                let layer = if k < depth { k } else { k + 1 };
                return Err(Error::BadWidth {
                    layer: layer as u8,
                    width: w,
                });
            }
        }
        if !ok(self.outputs) {
            return Err(Error::BadWidth {
                layer: self.depth,
                width: self.outputs,
            });
        }
        Ok(())
    }

    /// Number of layers with parameters (`depth + 1`).
    pub fn layers(&self) -> usize {
        self.depth as usize + 1
    }

    /// Width of activation `k`: 0 is the input, `1..=depth` the hidden layers, `depth + 1`
    /// the output; 0 past the end.
    pub fn width(&self, k: usize) -> usize {
        let depth = self.depth as usize;
        if k == 0 {
            self.inputs as usize
        } else if k <= depth {
            self.hidden[k - 1] as usize
        } else if k == depth + 1 {
            self.outputs as usize
        } else {
            0
        }
    }

    /// Layer `l` (`0..layers()`), with its parameter offsets.
    pub fn layer(&self, l: usize) -> Option<Layer> {
        if l >= self.layers() {
            return None;
        }
        let mut offset = 0;
        for j in 0..l {
            offset += (self.width(j) + 1) * self.width(j + 1);
        }
        let (inputs, outputs) = (self.width(l), self.width(l + 1));
        Some(Layer {
            inputs,
            outputs,
            weights: offset,
            bias: offset + inputs * outputs,
        })
    }

    /// Total number of parameters.
    pub fn param_count(&self) -> usize {
        (0..self.layers())
            .map(|l| (self.width(l) + 1) * self.width(l + 1))
            .sum()
    }

    /// Multiply-adds per row of one forward pass (`Σ inputs × outputs`).
    pub fn macs(&self) -> u64 {
        (0..self.layers())
            .map(|l| (self.width(l) * self.width(l + 1)) as u64)
            .sum()
    }

    /// Sum of the hidden widths.
    fn hidden_total(&self) -> usize {
        (1..=self.depth as usize).map(|k| self.width(k)).sum()
    }

    /// The widest hidden layer (0 without hidden layers).
    fn hidden_max(&self) -> usize {
        (1..=self.depth as usize)
            .map(|k| self.width(k))
            .max()
            .unwrap_or(0)
    }

    /// Values of the forward workspace for `batch` rows: every hidden activation, kept for
    /// [`backward`] (`batch × Σ hidden`). Hidden layer `k` is at `batch × Σ_{j<k} hidden[j]`,
    /// `batch × hidden[k]` values row-major, after its ReLU.
    pub fn workspace_len(&self, batch: usize) -> usize {
        batch.saturating_mul(self.hidden_total())
    }

    /// Values of the backward scratch for `batch` rows: the transposed weights of the widest
    /// hidden-to-next layer, the transposed input of the widest layer, and two activation
    /// gradients of the widest hidden layer.
    pub fn scratch_len(&self, batch: usize) -> usize {
        let wt = (1..self.layers())
            .map(|l| self.width(l) * self.width(l + 1))
            .max()
            .unwrap_or(0);
        let widest_in = (0..self.layers()).map(|l| self.width(l)).max().unwrap_or(0);
        wt.saturating_add(batch.saturating_mul(widest_in))
            .saturating_add(batch.saturating_mul(2 * self.hidden_max()))
    }
}

fn exact(buffer: Buffer, needed: u64, got: usize) -> Result<(), Error> {
    if needed == got as u64 {
        Ok(())
    } else {
        Err(Error::Length {
            buffer,
            needed,
            got: got as u64,
        })
    }
}

fn at_least(buffer: Buffer, needed: u64, got: usize) -> Result<(), Error> {
    if got as u64 >= needed {
        Ok(())
    } else {
        Err(Error::Length {
            buffer,
            needed,
            got: got as u64,
        })
    }
}

/// Fills `params` with PyTorch's default `nn.Linear` initialisation.
///
/// Layer by layer, with `bound = 1 / √fan_in` (`1.0 / math::sqrt(fan_in as f32)`): every
/// weight in storage order (input-major, `w[0][0], w[0][1], …`), then every bias, each
/// `(2u − 1) · bound` with `u =` [`Rng::unit_f32`] (24 random bits; `2u − 1` is exact), so
/// values lie in `[−bound, bound)`. One draw per parameter, nothing else drawn.
///
/// ```
/// use soccerlab_core::{policy::mlp, rng::{Purpose, Rng}};
/// let s = mlp::Shape::new(4, &[8], 2).unwrap();
/// let mut p = vec![0.0f32; s.param_count()];
/// mlp::init(&s, &mut p, &mut Rng::stream(1, 0, Purpose::INIT)).unwrap();
/// assert!(p[..32].iter().all(|w| w.abs() <= 0.5)); // fan-in 4
/// ```
pub fn init(shape: &Shape, params: &mut [f32], rng: &mut Rng) -> Result<(), Error> {
    shape.validate()?;
    exact(Buffer::Params, shape.param_count() as u64, params.len())?;
    let mut offset = 0;
    for l in 0..shape.layers() {
        let (n_in, n_out) = (shape.width(l), shape.width(l + 1));
        let bound = 1.0 / math::sqrt(n_in as f32);
        let n = (n_in + 1) * n_out;
        for p in &mut params[offset..offset + n] {
            *p = (rng.unit_f32() * 2.0 - 1.0) * bound;
        }
        offset += n;
    }
    Ok(())
}

/// Runs `batch` rows through the network: `inputs` is `batch × shape.inputs` row-major,
/// `outputs` gets `batch × shape.outputs`, and `workspace` (at least
/// [`Shape::workspace_len`]) keeps the hidden activations for [`backward`].
///
/// ```
/// use soccerlab_core::policy::mlp;
/// // 2 → 1 linear: y = 1·x0 + 2·x1 + 0.5.
/// let s = mlp::Shape::new(2, &[], 1).unwrap();
/// let p = [1.0, 2.0, 0.5];
/// let mut y = [0.0; 2];
/// mlp::forward(&s, &p, &[1.0, 1.0, 3.0, -1.0], 2, &mut [], &mut y).unwrap();
/// assert_eq!(y, [3.5, 1.5]);
/// ```
pub fn forward(
    shape: &Shape,
    params: &[f32],
    inputs: &[f32],
    batch: usize,
    workspace: &mut [f32],
    outputs: &mut [f32],
) -> Result<(), Error> {
    shape.validate()?;
    let rows = |w: usize| (batch as u64).saturating_mul(w as u64);
    exact(Buffer::Params, shape.param_count() as u64, params.len())?;
    exact(Buffer::Inputs, rows(shape.inputs as usize), inputs.len())?;
    exact(Buffer::Outputs, rows(shape.outputs as usize), outputs.len())?;
    at_least(
        Buffer::Workspace,
        rows(shape.hidden_total()),
        workspace.len(),
    )?;
    let last = shape.layers() - 1;
    let mut x: &[f32] = inputs;
    let mut ws: &mut [f32] = workspace;
    for l in 0..=last {
        let Some(layer) = shape.layer(l) else { break };
        let w = &params[layer.weights..layer.bias];
        let b = &params[layer.bias..layer.bias + layer.outputs];
        let n = batch * layer.outputs;
        if l == last {
            gemm(
                batch,
                layer.outputs,
                layer.inputs,
                x,
                w,
                outputs,
                Init::Bias(b),
                false,
            );
        } else {
            let (act, rest) = core::mem::take(&mut ws).split_at_mut(n);
            gemm(
                batch,
                layer.outputs,
                layer.inputs,
                x,
                w,
                act,
                Init::Bias(b),
                true,
            );
            x = act;
            ws = rest;
        }
    }
    Ok(())
}

/// [`forward`] of one row with the activations on the stack (for acting one observation at
/// a time). The same bits as row `r` of a batched [`forward`] of the same input.
///
/// ```
/// use soccerlab_core::policy::mlp;
/// let s = mlp::Shape::new(2, &[], 1).unwrap();
/// let mut y = [0.0];
/// mlp::forward_one(&s, &[1.0, 2.0, 0.5], &[3.0, -1.0], &mut y).unwrap();
/// assert_eq!(y, [1.5]);
/// ```
pub fn forward_one(
    shape: &Shape,
    params: &[f32],
    input: &[f32],
    output: &mut [f32],
) -> Result<(), Error> {
    shape.validate()?;
    exact(Buffer::Params, shape.param_count() as u64, params.len())?;
    exact(Buffer::Inputs, shape.inputs as u64, input.len())?;
    exact(Buffer::Outputs, shape.outputs as u64, output.len())?;
    let mut bufs = [[0.0f32; MAX_WIDTH]; 2];
    let last = shape.layers() - 1;
    for l in 0..=last {
        let Some(layer) = shape.layer(l) else { break };
        let w = &params[layer.weights..layer.bias];
        let b = &params[layer.bias..layer.bias + layer.outputs];
        let [even, odd] = &mut bufs;
        // Activation k lives in buffer k % 2 (activation 0 is the input itself): layer l
        // reads activation l and writes activation l + 1.
        let (src, dst): (&[f32], &mut [f32]) = if l % 2 == 0 {
            (if l == 0 { input } else { &even[..] }, &mut odd[..])
        } else {
            (&odd[..], &mut even[..])
        };
        let x = &src[..layer.inputs];
        if l == last {
            gemm(
                1,
                layer.outputs,
                layer.inputs,
                x,
                w,
                output,
                Init::Bias(b),
                false,
            );
        } else {
            let y = &mut dst[..layer.outputs];
            gemm(1, layer.outputs, layer.inputs, x, w, y, Init::Bias(b), true);
        }
    }
    Ok(())
}

/// Back-propagates `d_outputs` (∂loss/∂outputs, `batch × shape.outputs`) through the network
/// of the last [`forward`] of these `inputs`, and **adds** ∂loss/∂params to `grads` (same
/// layout as the parameters; zero it first for a fresh gradient). `workspace` is the one
/// [`forward`] filled (read only); `scratch` holds at least [`Shape::scratch_len`] values.
///
/// At a ReLU, the gradient passes where the activation is > 0 (PyTorch's
/// `threshold_backward`). The gradient with respect to the inputs is not computed (see
/// [`backward_with_inputs`]).
// Eight slices and sizes, all needed; bundling them would only move the checks.
#[allow(clippy::too_many_arguments)]
pub fn backward(
    shape: &Shape,
    params: &[f32],
    inputs: &[f32],
    batch: usize,
    workspace: &[f32],
    d_outputs: &[f32],
    grads: &mut [f32],
    scratch: &mut [f32],
) -> Result<(), Error> {
    backward_into(
        shape, params, inputs, batch, workspace, d_outputs, grads, scratch, None,
    )
}

/// [`backward`], and also the gradient of the loss with respect to the inputs, written to
/// `d_inputs` (`batch × shape.inputs`, overwritten): for a network whose inputs are
/// themselves computed (a feature extractor below it). The parameter gradients have the
/// same bits as [`backward`]'s; `d_inputs[r][i] = Σ_o δ[r][o] · w[i][o]` over the first
/// layer's outputs `o` in order, from 0, as every activation gradient (no ReLU mask: the
/// inputs are not an activation of this network).
///
/// ```
/// use soccerlab_core::policy::mlp;
/// // 2 → 1 linear, y = 1·x0 + 2·x1 + 0.5: ∂y/∂x = (1, 2).
/// let s = mlp::Shape::new(2, &[], 1).unwrap();
/// let (mut g, mut dx) = ([0.0; 3], [0.0; 2]);
/// let mut scratch = [0.0; 8];
/// mlp::backward_with_inputs(&s, &[1.0, 2.0, 0.5], &[3.0, -1.0], 1, &[], &[1.0], &mut g,
///     &mut scratch, &mut dx).unwrap();
/// assert_eq!(dx, [1.0, 2.0]);
/// assert_eq!(g, [3.0, -1.0, 1.0]);
/// ```
#[allow(clippy::too_many_arguments)]
pub fn backward_with_inputs(
    shape: &Shape,
    params: &[f32],
    inputs: &[f32],
    batch: usize,
    workspace: &[f32],
    d_outputs: &[f32],
    grads: &mut [f32],
    scratch: &mut [f32],
    d_inputs: &mut [f32],
) -> Result<(), Error> {
    shape.validate()?;
    exact(
        Buffer::DInputs,
        (batch as u64).saturating_mul(shape.inputs as u64),
        d_inputs.len(),
    )?;
    backward_into(
        shape,
        params,
        inputs,
        batch,
        workspace,
        d_outputs,
        grads,
        scratch,
        Some(d_inputs),
    )
}

/// The body of [`backward`] and [`backward_with_inputs`].
#[allow(clippy::too_many_arguments)]
fn backward_into(
    shape: &Shape,
    params: &[f32],
    inputs: &[f32],
    batch: usize,
    workspace: &[f32],
    d_outputs: &[f32],
    grads: &mut [f32],
    scratch: &mut [f32],
    mut d_inputs: Option<&mut [f32]>,
) -> Result<(), Error> {
    shape.validate()?;
    let rows = |w: usize| (batch as u64).saturating_mul(w as u64);
    let count = shape.param_count();
    exact(Buffer::Params, count as u64, params.len())?;
    exact(Buffer::Grads, count as u64, grads.len())?;
    exact(Buffer::Inputs, rows(shape.inputs as usize), inputs.len())?;
    exact(
        Buffer::DOutputs,
        rows(shape.outputs as usize),
        d_outputs.len(),
    )?;
    at_least(
        Buffer::Workspace,
        rows(shape.hidden_total()),
        workspace.len(),
    )?;
    at_least(
        Buffer::Scratch,
        shape.scratch_len(batch) as u64,
        scratch.len(),
    )?;

    // Scratch: transposed weights | transposed layer input | two activation gradients.
    let wt_len = (1..shape.layers())
        .map(|l| shape.width(l) * shape.width(l + 1))
        .max()
        .unwrap_or(0);
    let widest_in = (0..shape.layers())
        .map(|l| shape.width(l))
        .max()
        .unwrap_or(0);
    let (wt, rest) = scratch.split_at_mut(wt_len);
    let (xt, rest) = rest.split_at_mut(batch * widest_in);
    let half = batch * shape.hidden_max();
    let (d_a, rest) = rest.split_at_mut(half);
    let d_b = &mut rest[..half];

    // Offsets of the hidden activations in the workspace.
    let mut act_at = [0usize; MAX_HIDDEN + 1];
    for k in 1..=shape.depth as usize {
        act_at[k] = act_at[k - 1] + batch * shape.width(k);
    }
    let activation = |k: usize| -> &[f32] {
        // Activation k ≥ 1 (hidden layer k − 1).
        &workspace[act_at[k - 1]..act_at[k]]
    };

    // `cur` says where the gradient of layer l's output is: 0 = d_outputs, 1 = d_a, 2 = d_b.
    let mut cur = 0u8;
    for l in (0..shape.layers()).rev() {
        let Some(layer) = shape.layer(l) else { break };
        let (n_in, n_out) = (layer.inputs, layer.outputs);
        let x: &[f32] = if l == 0 { inputs } else { activation(l) };
        let (delta, next): (&[f32], &mut [f32]) = match cur {
            0 => (d_outputs, &mut d_a[..]),
            1 => (&d_a[..batch * n_out], &mut d_b[..]),
            _ => (&d_b[..batch * n_out], &mut d_a[..]),
        };
        let (gw, gb) = grads[layer.weights..layer.bias + n_out].split_at_mut(n_in * n_out);
        // Bias gradient: rows added in batch order.
        for row in delta.chunks_exact(n_out) {
            for (g, &d) in gb.iter_mut().zip(row) {
                *g += d;
            }
        }
        // Weight gradient: gw (n_in × n_out) += xᵀ (n_in × batch) · delta (batch × n_out).
        let xt = &mut xt[..n_in * batch];
        transpose(batch, n_in, x, xt);
        gemm(n_in, n_out, batch, xt, delta, gw, Init::Keep, false);
        if l == 0 {
            if let Some(d_in) = d_inputs.as_deref_mut() {
                // The input gradient: delta · wᵀ as for a hidden activation below, through
                // the transposed weights when they fit the scratch (the same sums either
                // way), without a ReLU mask.
                let w = &params[layer.weights..layer.bias];
                let d_in = &mut d_in[..batch * n_in];
                if batch == 1 || n_in * n_out > wt.len() {
                    gemm_nt(batch, n_in, n_out, delta, w, d_in);
                } else {
                    let wt = &mut wt[..n_in * n_out];
                    transpose(n_in, n_out, w, wt);
                    gemm(batch, n_in, n_out, delta, wt, d_in, Init::Zero, false);
                }
            }
            break;
        }
        // Gradient of the input activation: delta (batch × n_out) · wᵀ (n_out × n_in),
        // then the ReLU mask of that activation.
        let w = &params[layer.weights..layer.bias];
        let d_prev = &mut next[..batch * n_in];
        if batch == 1 {
            // One row does not pay for the transpose (measured: 2 rows already do): dot
            // products on the weight rows. The same sums in the same order either way.
            gemm_nt(batch, n_in, n_out, delta, w, d_prev);
        } else {
            let wt = &mut wt[..n_in * n_out];
            transpose(n_in, n_out, w, wt);
            gemm(batch, n_in, n_out, delta, wt, d_prev, Init::Zero, false);
        }
        for (d, &a) in d_prev.iter_mut().zip(x) {
            // A select, not a branch, so that it vectorises; NaN activations pass nothing.
            *d = if a > 0.0 { *d } else { 0.0 };
        }
        cur = if cur == 1 { 2 } else { 1 };
    }
    Ok(())
}

/// `dst (cols × rows) = srcᵀ` for `src` of `rows × cols`, row-major: 4 × 4 blocks moved
/// through fixed-size arrays (the compiler turns them into register shuffles), then the
/// edges one value at a time. A transpose is a copy: it changes no bits.
fn transpose(rows: usize, cols: usize, src: &[f32], dst: &mut [f32]) {
    let (src, dst) = (&src[..rows * cols], &mut dst[..rows * cols]);
    let (r4, c4) = (rows / 4 * 4, cols / 4 * 4);
    for r0 in (0..r4).step_by(4) {
        for c0 in (0..c4).step_by(4) {
            let mut block = [[0.0f32; 4]; 4];
            for (r, b) in block.iter_mut().enumerate() {
                if let Some(v) = src[(r0 + r) * cols + c0..].first_chunk::<4>() {
                    *b = *v;
                }
            }
            for c in 0..4 {
                if let Some(out) = dst[(c0 + c) * rows + r0..].first_chunk_mut::<4>() {
                    *out = [block[0][c], block[1][c], block[2][c], block[3][c]];
                }
            }
        }
    }
    for r in 0..rows {
        let from = if r < r4 { c4 } else { 0 };
        for c in from..cols {
            dst[c * rows + r] = src[r * cols + c];
        }
    }
}

/// `c (m × n) = a (m × k) · btᵀ` for `bt` of `n × k`, row-major: the same sums as
/// [`gemm`] with [`Init::Zero`] on the transposed `bt` (each from 0, `kk` ascending, the
/// same bits), computed as four dot products side by side, for the few-row case where
/// transposing `bt` would cost more than the products.
fn gemm_nt(m: usize, n: usize, k: usize, a: &[f32], bt: &[f32], c: &mut [f32]) {
    let (a, bt, c) = (&a[..m * k], &bt[..n * k], &mut c[..m * n]);
    for (r, cr) in c.chunks_exact_mut(n).enumerate() {
        let ar = &a[r * k..][..k];
        let mut j = 0;
        while j + 4 <= n {
            let rows: [&[f32]; 4] = core::array::from_fn(|q| &bt[(j + q) * k..][..k]);
            let mut acc = [0.0f32; 4];
            for kk in 0..k {
                let s = ar[kk];
                for (acc_q, row) in acc.iter_mut().zip(&rows) {
                    *acc_q += s * row[kk];
                }
            }
            cr[j..j + 4].copy_from_slice(&acc);
            j += 4;
        }
        for (jj, out) in cr.iter_mut().enumerate().skip(j) {
            let row = &bt[jj * k..(jj + 1) * k];
            let mut acc = 0.0f32;
            for (&s, &b) in ar.iter().zip(row) {
                acc += s * b;
            }
            *out = acc;
        }
    }
}

/// Where the accumulators of [`gemm`] start.
#[derive(Clone, Copy)]
enum Init<'a> {
    /// At the bias of the column (one value per column).
    Bias(&'a [f32]),
    /// At 0.
    Zero,
    /// At the current value of the output (accumulating).
    Keep,
}

impl<'a> Init<'a> {
    fn from(self, col: usize) -> Init<'a> {
        match self {
            Init::Bias(b) => Init::Bias(&b[col..]),
            other => other,
        }
    }
}

/// Rows per register tile of [`gemm`].
const TILE_ROWS: usize = 4;

/// Columns per register tile of [`gemm`]: two vectors per row, 4 lanes wide with SSE (the
/// default x86_64 target, aarch64's NEON, wasm's simd128), 8 with AVX. The tiling changes
/// speed only, never bits.
const TILE_COLS: usize = if cfg!(target_feature = "avx") { 16 } else { 8 };

/// `c (m × n) = init + a (m × k) · b (k × n)`, row-major, optionally through a ReLU. Every
/// `c[i][j]` starts at its init and adds `a[i][kk] · b[kk][j]` for `kk = 0, 1, …, k − 1`
/// in that order, whatever tile it falls in: the tiles only choose which sums run side by
/// side, so the bits do not depend on `m` or on the tiling.
///
/// Tiles: strips of [`TILE_COLS`] columns (then 4, then 1), and in each strip blocks of
/// [`TILE_ROWS`] rows (then 1): 8 accumulator vectors plus the two `b` vectors and the
/// broadcasts fit the 16 vector registers of x86_64 (6 rows spilled). A single row (batch-1
/// inference) takes strips of 32 columns.
#[allow(clippy::too_many_arguments)]
fn gemm(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
    init: Init<'_>,
    relu: bool,
) {
    let (a, b, c) = (&a[..m * k], &b[..k * n], &mut c[..m * n]);
    if k == 1 && matches!(init, Init::Keep) && !relu {
        // A rank-1 update (the weight gradient of one row): one multiply-add per output,
        // as in the tiles, without their set-up.
        for (&s, cr) in a.iter().zip(c.chunks_exact_mut(n)) {
            for (out, &bj) in cr.iter_mut().zip(b) {
                *out += s * bj;
            }
        }
        return;
    }
    let mut j = 0;
    if m == 1 {
        while j + 32 <= n {
            strip::<32>(m, n, k, a, b, c, j, init, relu);
            j += 32;
        }
    }
    while j + TILE_COLS <= n {
        strip::<TILE_COLS>(m, n, k, a, b, c, j, init, relu);
        j += TILE_COLS;
    }
    while j + 4 <= n {
        strip::<4>(m, n, k, a, b, c, j, init, relu);
        j += 4;
    }
    while j < n {
        strip::<1>(m, n, k, a, b, c, j, init, relu);
        j += 1;
    }
}

/// Columns `j..j + C` of every row of [`gemm`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn strip<const C: usize>(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
    j: usize,
    init: Init<'_>,
    relu: bool,
) {
    let init = init.from(j);
    let mut i = 0;
    if C <= TILE_COLS {
        while i + TILE_ROWS <= m {
            tile::<TILE_ROWS, C>(n, k, &a[i * k..], b, j, &mut c[i * n..], init, relu);
            i += TILE_ROWS;
        }
    }
    while i < m {
        tile::<1, C>(n, k, &a[i * k..], b, j, &mut c[i * n..], init, relu);
        i += 1;
    }
}

/// One `R × C` register tile of [`gemm`]: `a` and `c` start at the tile's first row, `b` at
/// its first row; the tile's columns are `j..j + C` (row strides `k`, `n`, `n`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tile<const R: usize, const C: usize>(
    n: usize,
    k: usize,
    a: &[f32],
    b: &[f32],
    j: usize,
    c: &mut [f32],
    init: Init<'_>,
    relu: bool,
) {
    let mut acc = [[0.0f32; C]; R];
    match init {
        Init::Bias(bias) => {
            if let Some(bv) = bias.first_chunk::<C>() {
                acc = [*bv; R];
            }
        }
        Init::Zero => {}
        Init::Keep => {
            for (r, acc_r) in acc.iter_mut().enumerate() {
                if let Some(cv) = c[r * n + j..].first_chunk::<C>() {
                    *acc_r = *cv;
                }
            }
        }
    }
    let rows: [&[f32]; R] = core::array::from_fn(|r| &a[r * k..(r + 1) * k]);
    if j + C <= n {
        // An explicit offset, not `chunks_exact(n)`: that divides by `n` once per tile,
        // which costs more than the whole tile when `k` is 1 (a batch-1 weight gradient).
        let mut at = j;
        for kk in 0..k {
            let Some(bv) = b.get(at..).and_then(|s| s.first_chunk::<C>()) else {
                break;
            };
            at += n;
            for (acc_r, row) in acc.iter_mut().zip(&rows) {
                let s = row[kk];
                for (acc_rj, &bj) in acc_r.iter_mut().zip(bv) {
                    *acc_rj += s * bj;
                }
            }
        }
    }
    for (r, acc_r) in acc.iter().enumerate() {
        if let Some(cv) = c[r * n + j..].first_chunk_mut::<C>() {
            for (out, &v) in cv.iter_mut().zip(acc_r) {
                // `v < 0` is false for NaN, so a NaN propagates as in PyTorch's relu.
                *out = if relu && v < 0.0 { 0.0 } else { v };
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::rng::Purpose;

    extern crate std;
    use std::vec;
    use std::vec::Vec;

    fn random(n: usize, seed: u64) -> Vec<f32> {
        let mut r = Rng::from_seed(seed);
        (0..n).map(|_| r.unit_f32() * 2.0 - 1.0).collect()
    }

    /// An f64 reference forward pass; returns every activation (input first). Shared with
    /// the learners' gradient checks.
    pub(crate) fn forward_f64(shape: &Shape, p: &[f64], x: &[f64]) -> Vec<Vec<f64>> {
        let mut acts = vec![x.to_vec()];
        for l in 0..shape.layers() {
            let layer = shape.layer(l).unwrap();
            let prev = acts.last().unwrap();
            let rows = prev.len() / layer.inputs;
            let mut y = vec![0.0; rows * layer.outputs];
            for r in 0..rows {
                for o in 0..layer.outputs {
                    let mut s = p[layer.bias + o];
                    for i in 0..layer.inputs {
                        s += prev[r * layer.inputs + i] * p[layer.weights + i * layer.outputs + o];
                    }
                    y[r * layer.outputs + o] = if l + 1 < shape.layers() && s < 0.0 {
                        0.0
                    } else {
                        s
                    };
                }
            }
            acts.push(y);
        }
        acts
    }

    #[test]
    fn shapes_are_validated() {
        assert_eq!(Shape::new(0, &[4], 2), Err(Error::NoInputs));
        assert_eq!(
            Shape::new(3, &[4, 4, 4, 4, 4], 2),
            Err(Error::TooDeep { depth: 5 })
        );
        assert_eq!(
            Shape::new(3, &[4, 0], 2),
            Err(Error::BadWidth { layer: 1, width: 0 })
        );
        assert_eq!(
            Shape::new(3, &[4], 513),
            Err(Error::BadWidth {
                layer: 1,
                width: 513
            })
        );
        let mut s = Shape::new(3, &[4], 2).unwrap();
        s.hidden[2] = 7;
        assert!(matches!(
            s.validate(),
            Err(Error::BadWidth { width: 7, .. })
        ));
        assert!(Shape::new(65_535, &[512; 4], 512).is_ok());
    }

    #[test]
    fn layout_offsets_follow_the_documented_order() {
        let s = Shape::new(3, &[5, 4], 2).unwrap();
        let l0 = s.layer(0).unwrap();
        let l1 = s.layer(1).unwrap();
        let l2 = s.layer(2).unwrap();
        assert_eq!((l0.weights, l0.bias), (0, 15));
        assert_eq!((l1.weights, l1.bias), (20, 40));
        assert_eq!((l2.weights, l2.bias), (44, 52));
        assert_eq!(s.param_count(), 54);
        assert_eq!(s.layer(3), None);
        assert_eq!(s.macs(), 15 + 20 + 8);
    }

    #[test]
    fn known_weights_give_known_outputs() {
        // 2 → 2 (ReLU) → 1. Input-major weights: w[i * out + o].
        // h0 = relu(1·x0 + 3·x1 + 0.5), h1 = relu(−2·x0 + 1·x1 − 1)
        // y  = 2·h0 − 1·h1 + 0.25
        let s = Shape::new(2, &[2], 1).unwrap();
        let p = [1.0, -2.0, 3.0, 1.0, 0.5, -1.0, 2.0, -1.0, 0.25];
        let x = [1.0, 2.0, -1.0, 0.5];
        let mut ws = [0.0; 4];
        let mut y = [0.0; 2];
        forward(&s, &p, &x, 2, &mut ws, &mut y).unwrap();
        // Row 0: h = (7.5, relu(−1)) = (7.5, 0) → y = 15.25.
        // Row 1: h = (1, relu(1.5)) = (1, 1.5) → y = 0.75.
        assert_eq!(ws, [7.5, 0.0, 1.0, 1.5]);
        assert_eq!(y, [15.25, 0.75]);
    }

    #[test]
    fn a_nan_input_reaches_the_outputs() {
        // ReLU keeps NaN (as PyTorch's does), so a bad observation cannot hide.
        let s = Shape::new(2, &[3], 2).unwrap();
        let mut p = vec![0.0; s.param_count()];
        init(&s, &mut p, &mut Rng::from_seed(2)).unwrap();
        let mut y = [0.0; 2];
        forward_one(&s, &p, &[f32::NAN, 0.5], &mut y).unwrap();
        assert!(y.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn init_is_pytorch_uniform_in_the_documented_order() {
        let s = Shape::new(16, &[9], 3).unwrap();
        let mut p = vec![0.0; s.param_count()];
        let mut rng = Rng::stream(5, 0, Purpose::INIT);
        init(&s, &mut p, &mut rng).unwrap();
        let mut again = Rng::stream(5, 0, Purpose::INIT);
        let b0 = 1.0 / math::sqrt(16.0);
        let b1 = 1.0 / math::sqrt(9.0);
        for (k, &v) in p.iter().enumerate() {
            let bound = if k < 16 * 9 + 9 { b0 } else { b1 };
            assert_eq!(v, (again.unit_f32() * 2.0 - 1.0) * bound);
            assert!(v >= -bound && v < bound);
        }
        // One draw per parameter, nothing else.
        assert_eq!(rng, again);
    }

    #[test]
    fn batch_one_and_batched_rows_have_the_same_bits() {
        for (inputs, hidden, outputs) in [
            (12u16, &[128u16, 128][..], 7u16),
            (61, &[256, 256], 12),
            (5, &[13, 3, 9], 11),
            (3, &[], 17),
        ] {
            let s = Shape::new(inputs, hidden, outputs).unwrap();
            let mut p = vec![0.0; s.param_count()];
            init(&s, &mut p, &mut Rng::from_seed(1)).unwrap();
            for batch in [1usize, 3, 4, 7, 9] {
                let x = random(batch * inputs as usize, 2);
                let mut ws = vec![0.0; s.workspace_len(batch)];
                let mut y = vec![0.0; batch * outputs as usize];
                forward(&s, &p, &x, batch, &mut ws, &mut y).unwrap();
                for r in 0..batch {
                    let n = inputs as usize;
                    let mut y1 = vec![0.0; outputs as usize];
                    forward_one(&s, &p, &x[r * n..(r + 1) * n], &mut y1).unwrap();
                    let row = &y[r * outputs as usize..(r + 1) * outputs as usize];
                    assert!(
                        row.iter().zip(&y1).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{s:?} batch {batch} row {r}"
                    );
                }
            }
        }
    }

    #[test]
    fn forward_matches_an_f64_reference() {
        let s = Shape::new(7, &[10, 6], 5).unwrap();
        let mut p = vec![0.0; s.param_count()];
        init(&s, &mut p, &mut Rng::from_seed(4)).unwrap();
        let batch = 6;
        let x = random(batch * 7, 8);
        let mut ws = vec![0.0; s.workspace_len(batch)];
        let mut y = vec![0.0; batch * 5];
        forward(&s, &p, &x, batch, &mut ws, &mut y).unwrap();
        let p64: Vec<f64> = p.iter().map(|&v| v as f64).collect();
        let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        let reference = forward_f64(&s, &p64, &x64);
        for (a, b) in y.iter().zip(reference.last().unwrap()) {
            assert!((*a as f64 - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let s = Shape::new(3, &[6, 5], 4).unwrap();
        let mut p = vec![0.0; s.param_count()];
        init(&s, &mut p, &mut Rng::from_seed(12)).unwrap();
        let batch = 5;
        let x = random(batch * 3, 13);
        // loss = Σ c ⊙ outputs, so ∂loss/∂outputs = c.
        let c = random(batch * 4, 14);
        let mut ws = vec![0.0; s.workspace_len(batch)];
        let mut y = vec![0.0; batch * 4];
        forward(&s, &p, &x, batch, &mut ws, &mut y).unwrap();
        // No pre-activation near the ReLU kink, where finite differences are meaningless.
        let p64: Vec<f64> = p.iter().map(|&v| v as f64).collect();
        let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        let loss = |p: &[f64]| -> f64 {
            let acts = forward_f64(&s, p, &x64);
            acts.last()
                .unwrap()
                .iter()
                .zip(&c)
                .map(|(o, &c)| o * c as f64)
                .sum()
        };
        let mut g = vec![0.0; s.param_count()];
        let mut scratch = vec![0.0; s.scratch_len(batch)];
        backward(&s, &p, &x, batch, &ws, &c, &mut g, &mut scratch).unwrap();
        let h = 1e-6;
        let mut worst = 0.0f64;
        for k in 0..p.len() {
            let mut up = p64.clone();
            let mut down = p64.clone();
            up[k] += h;
            down[k] -= h;
            let fd = (loss(&up) - loss(&down)) / (2.0 * h);
            let err = (g[k] as f64 - fd).abs() / (1e-3 + fd.abs());
            worst = worst.max(err);
        }
        assert!(worst < 1e-4, "worst relative error {worst}");
        // Accumulates: a second backward into the same gradient about doubles it.
        let mut g2 = g.clone();
        backward(&s, &p, &x, batch, &ws, &c, &mut g2, &mut scratch).unwrap();
        for (a, b) in g.iter().zip(&g2) {
            assert!((*a * 2.0 - *b).abs() <= 1e-6 * (1.0 + a.abs()));
        }
    }

    #[test]
    fn input_gradients_match_finite_differences_and_keep_the_parameter_bits() {
        // Shapes whose first layer fits the transposed-weight scratch (16 × 12 < 12 × 20)
        // and one whose does not (40 × 9 > 9 × 3), so both input-gradient paths run; and a
        // linear model (no hidden layer, no scratch for weights).
        for (inputs, hidden, outputs) in
            [(16u16, &[12u16, 20][..], 3u16), (40, &[9], 3), (5, &[], 4)]
        {
            let s = Shape::new(inputs, hidden, outputs).unwrap();
            let mut p = vec![0.0; s.param_count()];
            init(&s, &mut p, &mut Rng::from_seed(21)).unwrap();
            let (n_in, n_out) = (inputs as usize, outputs as usize);
            let batch = 6;
            let x = random(batch * n_in, 22);
            let c = random(batch * n_out, 23);
            let mut ws = vec![0.0; s.workspace_len(batch)];
            let mut y = vec![0.0; batch * n_out];
            forward(&s, &p, &x, batch, &mut ws, &mut y).unwrap();
            let mut scratch = vec![0.0; s.scratch_len(batch)];
            let mut g = vec![0.0; s.param_count()];
            backward(&s, &p, &x, batch, &ws, &c, &mut g, &mut scratch).unwrap();
            let mut g2 = vec![0.0; s.param_count()];
            let mut dx = vec![f32::NAN; batch * n_in];
            backward_with_inputs(&s, &p, &x, batch, &ws, &c, &mut g2, &mut scratch, &mut dx)
                .unwrap();
            assert!(g.iter().zip(&g2).all(|(a, b)| a.to_bits() == b.to_bits()));
            // Row by row (the dot-product path) gives the same bits.
            for r in 0..batch {
                let xr = &x[r * n_in..(r + 1) * n_in];
                let mut ws1 = vec![0.0; s.workspace_len(1)];
                let mut y1 = vec![0.0; n_out];
                forward(&s, &p, xr, 1, &mut ws1, &mut y1).unwrap();
                let mut g1 = vec![0.0; s.param_count()];
                let mut dx1 = vec![0.0; n_in];
                let mut sc = vec![0.0; s.scratch_len(1)];
                let cr = &c[r * n_out..(r + 1) * n_out];
                backward_with_inputs(&s, &p, xr, 1, &ws1, cr, &mut g1, &mut sc, &mut dx1).unwrap();
                let row = &dx[r * n_in..(r + 1) * n_in];
                assert!(
                    row.iter()
                        .zip(&dx1)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
                );
            }
            // ∂(Σ c ⊙ outputs)/∂x by central differences in f64.
            let p64: Vec<f64> = p.iter().map(|&v| v as f64).collect();
            let loss = |x: &[f64]| -> f64 {
                let acts = forward_f64(&s, &p64, x);
                acts.last()
                    .unwrap()
                    .iter()
                    .zip(&c)
                    .map(|(o, &c)| o * c as f64)
                    .sum()
            };
            let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
            for k in 0..x64.len() {
                let (mut up, mut down) = (x64.clone(), x64.clone());
                up[k] += 1e-6;
                down[k] -= 1e-6;
                let fd = (loss(&up) - loss(&down)) / 2e-6;
                assert!(
                    (dx[k] as f64 - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{s:?} input {k}: {} vs {fd}",
                    dx[k]
                );
            }
            assert!(matches!(
                backward_with_inputs(
                    &s,
                    &p,
                    &x,
                    batch,
                    &ws,
                    &c,
                    &mut g2,
                    &mut scratch,
                    &mut dx[1..]
                ),
                Err(Error::Length {
                    buffer: Buffer::DInputs,
                    ..
                })
            ));
        }
    }

    #[test]
    fn backward_accumulates_rows_in_order_whatever_the_batch_split() {
        // Row by row into the same gradient = the whole batch at once (same sums, same order).
        let s = Shape::new(9, &[16, 12], 6).unwrap();
        let mut p = vec![0.0; s.param_count()];
        init(&s, &mut p, &mut Rng::from_seed(3)).unwrap();
        let batch = 6;
        let x = random(batch * 9, 4);
        let d = random(batch * 6, 5);
        let mut ws = vec![0.0; s.workspace_len(batch)];
        let mut y = vec![0.0; batch * 6];
        forward(&s, &p, &x, batch, &mut ws, &mut y).unwrap();
        let mut g = vec![0.0; s.param_count()];
        let mut scratch = vec![0.0; s.scratch_len(batch)];
        backward(&s, &p, &x, batch, &ws, &d, &mut g, &mut scratch).unwrap();
        let mut g1 = vec![0.0; s.param_count()];
        for r in 0..batch {
            let xr = &x[r * 9..(r + 1) * 9];
            let mut ws1 = vec![0.0; s.workspace_len(1)];
            let mut y1 = vec![0.0; 6];
            forward(&s, &p, xr, 1, &mut ws1, &mut y1).unwrap();
            let mut sc = vec![0.0; s.scratch_len(1)];
            backward(
                &s,
                &p,
                xr,
                1,
                &ws1,
                &d[r * 6..(r + 1) * 6],
                &mut g1,
                &mut sc,
            )
            .unwrap();
        }
        assert!(g.iter().zip(&g1).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn every_gemm_path_sums_in_the_same_order() {
        // The reference: each output from its init, products added in k order.
        fn reference(m: usize, n: usize, k: usize, a: &[f32], b: &[f32], c0: &[f32]) -> Vec<f32> {
            let mut c = c0.to_vec();
            for i in 0..m {
                for j in 0..n {
                    let mut acc = c0[i * n + j];
                    for kk in 0..k {
                        acc += a[i * k + kk] * b[kk * n + j];
                    }
                    c[i * n + j] = acc;
                }
            }
            c
        }
        let same = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        for (m, n, k) in [
            (1, 37, 19),
            (5, 13, 1),
            (9, 41, 7),
            (4, 8, 64),
            (7, 3, 2),
            (1, 64, 1),
        ] {
            let a = random(m * k, 1);
            let b = random(k * n, 2);
            let c0 = random(m * n, 3);
            let mut c = c0.clone();
            gemm(m, n, k, &a, &b, &mut c, Init::Keep, false);
            assert!(
                same(&c, &reference(m, n, k, &a, &b, &c0)),
                "keep {m} {n} {k}"
            );
            let zeros = vec![0.0; m * n];
            gemm(m, n, k, &a, &b, &mut c, Init::Zero, false);
            assert!(
                same(&c, &reference(m, n, k, &a, &b, &zeros)),
                "zero {m} {n} {k}"
            );
            let mut bt = vec![0.0; k * n];
            transpose(k, n, &b, &mut bt);
            for kk in 0..k {
                for j in 0..n {
                    assert_eq!(bt[j * k + kk], b[kk * n + j]);
                }
            }
            let mut c_nt = vec![1.0; m * n];
            gemm_nt(m, n, k, &a, &bt, &mut c_nt);
            assert!(same(&c, &c_nt), "nt {m} {n} {k}");
            let bias = random(n, 4);
            let with_bias: Vec<f32> = (0..m * n).map(|x| bias[x % n]).collect();
            gemm(m, n, k, &a, &b, &mut c, Init::Bias(&bias), true);
            let expect: Vec<f32> = reference(m, n, k, &a, &b, &with_bias)
                .into_iter()
                .map(|v| if v < 0.0 { 0.0 } else { v })
                .collect();
            assert!(same(&c, &expect), "bias {m} {n} {k}");
        }
    }

    #[test]
    fn wrong_lengths_are_refused() {
        let s = Shape::new(3, &[4], 2).unwrap();
        let p = vec![0.0; s.param_count()];
        let mut y = [0.0; 2];
        assert_eq!(
            forward(&s, &p[1..], &[0.0; 3], 1, &mut [0.0; 4], &mut y),
            Err(Error::Length {
                buffer: Buffer::Params,
                needed: 26,
                got: 25
            })
        );
        assert!(matches!(
            forward(&s, &p, &[0.0; 3], 1, &mut [0.0; 3], &mut y),
            Err(Error::Length {
                buffer: Buffer::Workspace,
                ..
            })
        ));
        assert!(matches!(
            forward_one(&s, &p, &[0.0; 2], &mut y),
            Err(Error::Length {
                buffer: Buffer::Inputs,
                ..
            })
        ));
        let mut g = vec![0.0; s.param_count()];
        assert!(matches!(
            backward(
                &s,
                &p,
                &[0.0; 3],
                1,
                &[0.0; 4],
                &[0.0; 2],
                &mut g,
                &mut [0.0; 2]
            ),
            Err(Error::Length {
                buffer: Buffer::Scratch,
                ..
            })
        ));
        let e = Error::Length {
            buffer: Buffer::Grads,
            needed: 2,
            got: 1,
        };
        assert_eq!(std::format!("{e}"), "Grads slice holds 1 values, 2 needed");
    }
}
