//! A plain-Rust multilayer perceptron: ReLU between layers, the last layer linear.

/// One dense layer, `y = W x + b`, with `W` stored row-major `[outputs, inputs]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// Input size.
    pub inputs: usize,
    /// Output size.
    pub outputs: usize,
    /// Weights, `outputs × inputs`, row-major.
    pub weight: Vec<f32>,
    /// Biases.
    pub bias: Vec<f32>,
}

/// A stack of [`Linear`] layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// The layers, input first.
    pub layers: Vec<Linear>,
}

/// Dot product with eight independent accumulators (so the compiler can vectorise it).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, ra) = a.split_at(a.len() - a.len() % 8);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(8).zip(cb.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f32>() + tail
}

impl Mlp {
    /// Input size.
    pub fn inputs(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    /// Output size.
    pub fn outputs(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    /// Forward pass of `batch` rows: `input` is `batch × inputs`, `output` `batch × outputs`.
    /// `scratch` holds intermediate activations between calls (no allocation once warm).
    ///
    /// # Panics
    /// When the buffers do not have the sizes above.
    pub fn forward(
        &self,
        input: &[f32],
        batch: usize,
        output: &mut [f32],
        scratch: &mut [Vec<f32>; 2],
    ) {
        assert_eq!(
            input.len(),
            batch * self.inputs(),
            "input of the wrong size"
        );
        assert_eq!(
            output.len(),
            batch * self.outputs(),
            "output of the wrong size"
        );
        let n = self.layers.len();
        for (li, layer) in self.layers.iter().enumerate() {
            let last = li + 1 == n;
            let (src, dst): (&[f32], &mut Vec<f32>) = match li {
                0 => (input, &mut scratch[0]),
                _ => {
                    let [a, b] = scratch;
                    if li % 2 == 1 {
                        (a.as_slice(), b)
                    } else {
                        (b.as_slice(), a)
                    }
                }
            };
            let out: &mut [f32] = if last {
                &mut *output
            } else {
                dst.resize(batch * layer.outputs, 0.0);
                dst.as_mut_slice()
            };
            for r in 0..batch {
                let x = &src[r * layer.inputs..(r + 1) * layer.inputs];
                let y = &mut out[r * layer.outputs..(r + 1) * layer.outputs];
                for (o, yo) in y.iter_mut().enumerate() {
                    let w = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
                    let v = dot(w, x) + layer.bias[o];
                    *yo = if last { v } else { v.max(0.0) };
                }
            }
            if last {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_by_hand() {
        // 2 → 2 (ReLU) → 1: hidden = relu([1·x0 − 1·x1 + 0, 2·x0 + 0·x1 − 1]),
        // out = 3·h0 + 1·h1 + 0.5. For x = (2, 3): h = (relu(−1), relu(3)) = (0, 3); out = 3.5.
        // For x = (1, −1): h = (2, 1); out = 6 + 1 + 0.5 = 7.5.
        let mlp = Mlp {
            layers: vec![
                Linear {
                    inputs: 2,
                    outputs: 2,
                    weight: vec![1.0, -1.0, 2.0, 0.0],
                    bias: vec![0.0, -1.0],
                },
                Linear {
                    inputs: 2,
                    outputs: 1,
                    weight: vec![3.0, 1.0],
                    bias: vec![0.5],
                },
            ],
        };
        let mut out = [0.0; 2];
        let mut scratch = [Vec::new(), Vec::new()];
        mlp.forward(&[2.0, 3.0, 1.0, -1.0], 2, &mut out, &mut scratch);
        assert_eq!(out, [3.5, 7.5]);
    }

    #[test]
    fn dot_matches_naive_for_odd_lengths() {
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.25 - 3.0).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.125).collect();
        let naive: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-3);
    }
}
