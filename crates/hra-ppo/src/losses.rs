//! PPO losses as pure tensor functions (algorithms.md §1.1, §1.4, §4.4; tested against TV6).
//!
//! Every function takes tensors and returns tensors; nothing reads back to the host, so the same
//! code runs on any backend and differentiates through autodiff.

use burn::prelude::*;
use burn::tensor::activation::log_softmax;

/// Clipped surrogate policy loss:
/// `L = −mean_b min(ρ_b·A_b, clip(ρ_b, 1−ε, 1+ε)·A_b)`, `ρ = exp(logπ_new − logπ_old)`.
///
/// # Shapes
/// `new_logp, old_logp, adv: [B] -> ([1] loss, [B] ratio)`
pub fn policy_loss(
    new_logp: Tensor<1>,
    old_logp: Tensor<1>,
    adv: Tensor<1>,
    clip: f32,
) -> (Tensor<1>, Tensor<1>) {
    let ratio = (new_logp - old_logp).exp(); // [B]
    let surr1 = ratio.clone() * adv.clone(); // [B]
    let surr2 = ratio.clone().clamp(1.0 - clip, 1.0 + clip) * adv; // [B]
    let loss = -surr1.min_pair(surr2).mean(); // [1]
    (loss, ratio)
}

/// Per-head value loss, averaged over the batch (§1.1, §4.4):
/// `L_h = 0.5 · mean_b max((v − R)², (v_old + clip(v − v_old, ±ε) − R)²)`, or `0.5 · mean (v − R)²`
/// without clipping. Each head regresses on its own λ-return `R_h`.
///
/// # Shapes
/// `new_v, old_v, returns: [B, H] -> [H]`
pub fn value_loss_per_head(
    new_v: Tensor<2>,
    old_v: Tensor<2>,
    returns: Tensor<2>,
    clip: Option<f32>,
) -> Tensor<1> {
    let [_, heads] = new_v.dims();
    let unclipped = (new_v.clone() - returns.clone()).square(); // [B, H]
    let per_elem = match clip {
        Some(eps) => {
            let clipped = old_v.clone() + (new_v - old_v).clamp(-eps, eps); // [B, H]
            unclipped.max_pair((clipped - returns).square()) // [B, H]
        }
        None => unclipped,
    };
    per_elem.mean_dim(0).reshape([heads]) * 0.5 // [H]
}

/// Mean categorical entropy `−mean_b Σ_a p_a log p_a` from logits.
///
/// # Shapes
/// `logits: [B, A] -> [1]`
pub fn entropy(logits: Tensor<2>) -> Tensor<1> {
    let logp = log_softmax(logits, 1); // [B, A]
    -(logp.clone().exp() * logp).sum_dim(1).mean() // [1]
}

/// Log-probabilities of the taken actions.
///
/// # Shapes
/// `logits: [B, A], actions: [B, 1] (Int) -> [B]`
pub fn log_prob(logits: Tensor<2>, actions: Tensor<2, Int>) -> Tensor<1> {
    log_softmax(logits, 1).gather(1, actions).squeeze_dim(1) // [B]
}

/// `total = policy + vf_coef · mean_h(L_h) − ent_coef · entropy` (§1.4 step 5; HRA: plain mean
/// over heads, §4.4).
///
/// # Shapes
/// `policy: [1], value_per_head: [H], entropy: [1] -> [1]`
pub fn total_loss(
    policy: Tensor<1>,
    value_per_head: Tensor<1>,
    entropy: Tensor<1>,
    vf_coef: f32,
    ent_coef: f32,
) -> Tensor<1> {
    policy + value_per_head.mean() * vf_coef - entropy * ent_coef
}

/// Host-side diagnostics from the ratio of one minibatch: `(approx_kl, clip_fraction)` with
/// CleanRL's estimator `approx_kl = mean((ρ − 1) − log ρ)` and `clipfrac = mean(|ρ − 1| > ε)`.
pub fn ratio_stats(ratio: &[f32], clip: f32) -> (f64, f64) {
    let n = ratio.len().max(1) as f64;
    let kl: f64 = ratio
        .iter()
        .map(|&r| (r as f64 - 1.0) - (r as f64).ln())
        .sum::<f64>()
        / n;
    let frac = ratio.iter().filter(|&&r| (r - 1.0).abs() > clip).count() as f64 / n;
    (kl, frac)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t1(v: &[f32], d: &Device) -> Tensor<1> {
        Tensor::from_data(TensorData::new(v.to_vec(), [v.len()]), d)
    }
    fn t2(v: &[[f32; 3]], d: &Device) -> Tensor<2> {
        let flat: Vec<f32> = v.iter().flatten().copied().collect();
        Tensor::from_data(TensorData::new(flat, [v.len(), 3]), d)
    }
    fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec_as::<f32>().expect("f32 data")
    }
    fn close(a: f32, b: f64) {
        assert!(
            ((a as f64) - b).abs() <= 1e-5 * (1.0 + b.abs()),
            "{a} vs {b}"
        );
    }

    fn tv6(d: &Device) {
        // algorithms.md §6 TV6 (3 value heads, clip 0.2).
        let old_logp = t1(&[-1.0, -0.5, -2.0, -1.2], d);
        let new_logp = t1(&[-0.8, -0.7, -1.5, -1.2], d);
        let adv = t1(&[1.0, -0.5, 2.0, -1.0], d);
        let old_v = t2(
            &[
                [1.0, 2.0, 5.0],
                [0.5, 1.0, 4.0],
                [2.0, 3.0, 6.0],
                [0.0, 0.5, 3.0],
            ],
            d,
        );
        let new_v = t2(
            &[
                [1.3, 2.1, 5.5],
                [0.4, 0.7, 4.1],
                [2.0, 3.3, 5.7],
                [0.1, 0.5, 2.6],
            ],
            d,
        );
        let ret = t2(
            &[
                [1.5, 2.5, 6.0],
                [0.0, 1.2, 4.0],
                [2.2, 2.9, 6.5],
                [0.3, 0.4, 2.0],
            ],
            d,
        );

        let (pg, ratio) = policy_loss(new_logp, old_logp, adv, 0.2);
        for (r, want) in host(ratio)
            .iter()
            .zip([1.2214027582, 0.8187307531, 1.6487212707, 1.0])
        {
            close(*r, want);
        }
        close(host(pg.clone())[0], -0.5476586559);

        let vl = value_loss_per_head(new_v, old_v, ret, Some(0.2));
        for (v, want) in host(vl.clone()).iter().zip([0.04125, 0.0725, 0.24125]) {
            close(*v, want);
        }
        close(host(vl.clone().mean())[0], 0.1183333333);

        let total = total_loss(pg, vl, t1(&[2.5], d), 0.5, 0.01);
        close(host(total)[0], -0.5134919892);
    }

    #[test]
    fn tv6_on_flex() {
        tv6(&Device::flex());
    }

    #[test]
    #[allow(deprecated)] // ndarray is deprecated upstream; supported here on purpose.
    fn tv6_on_ndarray() {
        tv6(&Device::ndarray());
    }

    #[test]
    fn unclipped_value_loss_is_half_mse() {
        let d = Device::flex();
        let v = t2(&[[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], &d);
        let r = t2(&[[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]], &d);
        let l = host(value_loss_per_head(v.clone(), v, r, None));
        // head 0: 0.5·mean(1, 9) = 2.5; head 1: 0; head 2: 0.5·mean(4, 0) = 1.
        assert_eq!(l, vec![2.5, 0.0, 1.0]);
    }

    #[test]
    fn entropy_and_log_prob_of_known_distributions() {
        let d = Device::flex();
        // Row 0 uniform over 4 (entropy ln 4); row 1 = logits [ln 1, ln 3, −∞-ish] ~ p = [0.25, 0.75, 0].
        let logits = Tensor::<2>::from_data(
            TensorData::new(
                vec![0.0f32, 0.0, 0.0, 0.0, 0.0, 3f32.ln(), -60.0, -60.0],
                [2, 4],
            ),
            &d,
        );
        let h1 = -(0.25f64 * 0.25f64.ln() + 0.75 * 0.75f64.ln());
        close(host(entropy(logits.clone()))[0], (4f64.ln() + h1) / 2.0);
        let a = Tensor::<2, Int>::from_data(TensorData::new(vec![2i64, 1], [2, 1]), &d);
        let lp = host(log_prob(logits, a));
        close(lp[0], 0.25f64.ln());
        close(lp[1], 0.75f64.ln());
    }

    #[test]
    fn ratio_stats_match_hand_values() {
        let (kl, frac) = ratio_stats(&[1.0, 1.5, 0.7, 1.1], 0.2);
        let want =
            ((0.5 - 1.5f64.ln()) + (-0.3 - 0.7f64.ln()) + (0.1f32 as f64 - (1.1f32 as f64).ln()))
                / 4.0;
        assert!((kl - want).abs() < 1e-6, "{kl} vs {want}");
        assert_eq!(frac, 0.5);
    }
}
