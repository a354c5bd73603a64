//! Global gradient-norm clipping over all parameters (algorithms.md §1.1, §1.5; burn.md G7).
//!
//! PyTorch `clip_grad_norm_` semantics: `total = sqrt(Σ_p ‖g_p‖²)`,
//! `coef = min(1, max_norm / (total + 1e-6))`, every gradient multiplied by `coef`. Burn's
//! `GradientClippingConfig::Norm` clips each tensor by its own norm instead, which is not PPO.

use burn::module::{ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::prelude::*;

struct SumSquares<'a> {
    grads: &'a GradientsParams,
    acc: Option<Tensor<1>>,
}

impl ModuleVisitor for SumSquares<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let s = g.square().sum(); // [1]
            self.acc = Some(match self.acc.take() {
                Some(a) => a + s,
                None => s,
            });
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    coef: Tensor<1>,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            let c = self.coef.clone().reshape([1; D]);
            self.grads.register::<D>(param.id, g * c);
        }
    }
}

/// Scales `grads` so that their global L2 norm is at most `max_norm`; returns the clipped
/// gradients and the norm **before** clipping (`[1]`, for logging). No host synchronisation.
///
/// A module without gradients returns them unchanged with norm 0.
pub fn clip_global_norm<M: Module>(
    module: &M,
    grads: GradientsParams,
    max_norm: f32,
) -> (GradientsParams, Option<Tensor<1>>) {
    let mut sum = SumSquares {
        grads: &grads,
        acc: None,
    };
    module.visit(&mut sum);
    let Some(sq) = sum.acc else {
        return (grads, None);
    };
    let norm = sq.sqrt(); // [1]
    let coef = (norm.clone().add_scalar(1e-6).recip() * max_norm).clamp_max(1.0); // [1]
    let mut grads = grads;
    module.visit(&mut Scale {
        grads: &mut grads,
        coef,
    });
    (grads, Some(norm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};

    #[derive(Module, Debug)]
    struct Two {
        a: Linear,
        b: Linear,
    }

    fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec_as::<f32>().expect("f32 data")
    }

    /// loss = Σ c_w ⊙ W + Σ c_b ⊙ bias over both layers: every gradient is the known constant.
    fn grads_of(m: &Two, ca: f32, cb: f32, d: &Device) -> GradientsParams {
        let la =
            (m.a.weight.val() * ca).sum() + (m.a.bias.as_ref().expect("bias").val() * ca).sum();
        let lb =
            (m.b.weight.val() * cb).sum() + (m.b.bias.as_ref().expect("bias").val() * cb).sum();
        let _ = d;
        GradientsParams::from_grads((la + lb).backward(), m)
    }

    fn model(d: &Device) -> Two {
        Two {
            a: LinearConfig::new(3, 2).init(d),
            b: LinearConfig::new(2, 1).init(d),
        }
    }

    #[test]
    fn clips_by_the_global_norm_not_per_tensor() {
        let d = Device::flex().autodiff();
        let m = model(&d);
        // a: 6 weights + 2 biases of grad 3; b: 2 weights + 1 bias of grad 4.
        // Global norm = sqrt(8·9 + 3·16) = sqrt(120).
        let (g, norm) = clip_global_norm(&m, grads_of(&m, 3.0, 4.0, &d), 1.0);
        let norm = host(norm.expect("grads present"))[0];
        assert!((norm - 120f32.sqrt()).abs() < 1e-4);
        let coef = 1.0 / (120f32.sqrt() + 1e-6);
        let ga = host(g.get::<2>(m.a.weight.id).expect("grad a"));
        let gb = host(g.get::<2>(m.b.weight.id).expect("grad b"));
        assert!(ga.iter().all(|x| (x - 3.0 * coef).abs() < 1e-6), "{ga:?}");
        assert!(gb.iter().all(|x| (x - 4.0 * coef).abs() < 1e-6), "{gb:?}");
        // Per-tensor clipping would have scaled a and b by different factors; the ratio must stay 3:4.
        assert!((ga[0] / gb[0] - 0.75).abs() < 1e-6);
        // And the clipped global norm is max_norm.
        let mut total = 0f32;
        for v in [
            ga,
            gb,
            host(g.get::<1>(m.a.bias.as_ref().expect("b").id).expect("ga")),
            host(g.get::<1>(m.b.bias.as_ref().expect("b").id).expect("gb")),
        ] {
            total += v.iter().map(|x| x * x).sum::<f32>();
        }
        assert!((total.sqrt() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn leaves_small_gradients_alone() {
        let d = Device::flex().autodiff();
        let m = model(&d);
        let (g, norm) = clip_global_norm(&m, grads_of(&m, 0.01, 0.02, &d), 0.5);
        assert!(host(norm.expect("grads"))[0] < 0.5);
        let ga = host(g.get::<2>(m.a.weight.id).expect("grad a"));
        assert!(ga.iter().all(|x| (x - 0.01).abs() < 1e-7));
    }
}
