//! The network a trainer trains: [`ActorCritic`] = a [`Trunk`], a [`PolicyHead`] and
//! [`ValueHeads`], built from a [`ResolvedNet`] with every weight drawn from a seed
//! ([`ResolvedNet::init`]).

use burn::module::Param;
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::heads::linear_heads;
use crate::layers::{self, Init};
use crate::{
    ApdacTrunk, Arch, ImpalaTrunk, InputLayout, MinigridCnn, NetConfig, NetError, PolicyHead,
    ResolvedNet, Trunk, ValueHeads, minigrid_cnn, obs_to_tensor,
};

/// Trunk + policy head + n value heads. For APDAC the trunk yields two features (policy and value
/// branch) and each head reads its own; the heads are single Linears then.
#[derive(Module, Debug)]
pub struct ActorCritic {
    pub(crate) trunk: Trunk,
    pub(crate) policy: PolicyHead,
    pub(crate) values: ValueHeads,
    #[module(skip)]
    num_actions: usize,
    #[module(skip)]
    num_heads: usize,
    #[module(skip)]
    obs_hwc: [usize; 3],
    #[module(skip)]
    obs_scale: f32,
}

impl ResolvedNet {
    /// Builds the network on `device`, drawing every weight from `seed` (see
    /// [`init`](crate::init)): the same `(config, shapes, seed)` gives the same weights on every
    /// backend.
    pub fn init(&self, seed: u64, device: &Device) -> ActorCritic {
        let cfg = self.config();
        let [h, w, c] = self.obs_hwc();
        let (num_actions, num_heads) = (self.num_actions(), self.num_heads());
        let mut rng = StdRng::seed_from_u64(seed);
        let (trunk, policy, values) = match cfg.arch {
            Arch::Impala => {
                let trunk = ImpalaTrunk::new(
                    c,
                    [h, w],
                    &cfg.channels,
                    cfg.hidden,
                    cfg.relu_skip,
                    &mut rng,
                    device,
                );
                let (policy, values) =
                    linear_heads(cfg.hidden, num_actions, num_heads, &mut rng, device);
                (Trunk::Impala(trunk), policy, values)
            }
            Arch::Apdac => {
                let channels = <[usize; 3]>::try_from(cfg.channels.as_slice())
                    .expect("NetConfig::resolve checked 3 channel counts");
                // The author's order: trunk (shared, value branch, policy branch, fc_v, fc_p),
                // then the heads (apdac.rs module docs).
                let trunk = ApdacTrunk::new(
                    c,
                    [h, w],
                    channels,
                    cfg.hidden,
                    cfg.relu_skip,
                    &mut rng,
                    device,
                );
                let (policy, values) =
                    linear_heads(cfg.hidden, num_actions, num_heads, &mut rng, device);
                (Trunk::Apdac(trunk), policy, values)
            }
            Arch::MinigridCnn => {
                let emb = minigrid_cnn::embedding_size(h, w)
                    .expect("NetConfig::resolve checked the observation size");
                let trunk = MinigridCnn::new(c, &mut rng, device);
                let a_hidden = layers::linear(emb, 64, Init::RowNormalized, &mut rng, device);
                let a_out = layers::linear(64, num_actions, Init::RowNormalized, &mut rng, device);
                let c_hidden = layers::linear(emb, 64, Init::RowNormalized, &mut rng, device);
                let c_out = layers::linear(64, num_heads, Init::RowNormalized, &mut rng, device);
                (
                    Trunk::MinigridCnn(trunk),
                    PolicyHead {
                        hidden: Some(a_hidden),
                        out: a_out,
                    },
                    ValueHeads {
                        hidden: Some(c_hidden),
                        out: c_out,
                    },
                )
            }
        };
        ActorCritic {
            trunk,
            policy,
            values,
            num_actions,
            num_heads,
            obs_hwc: self.obs_hwc(),
            obs_scale: cfg.obs_scale,
        }
    }
}

impl ActorCritic {
    /// Builds the network for observations of shape `obs_hwc = [H, W, C]`, `num_actions` logits
    /// and `num_heads` value heads, drawing every weight from `seed` (see
    /// [`init`](crate::init)): shorthand for [`NetConfig::resolve`] then [`ResolvedNet::init`].
    ///
    /// ```
    /// use burn::prelude::*;
    /// use hra_nets::{ActorCritic, Arch, NetConfig};
    ///
    /// let device = Device::flex();
    /// let cfg = NetConfig { arch: Arch::MinigridCnn, obs_scale: 1.0, ..NetConfig::default() };
    /// // 7×7×3 MiniGrid views, 7 actions, 5 value heads (one per γ).
    /// let net = ActorCritic::new(&cfg, [7, 7, 3], 7, 5, 1, &device)?;
    /// let obs = vec![1u8; 2 * 7 * 7 * 3]; // a batch of 2, u8 HWC
    /// let (logits, values) = net.forward(net.obs_tensor(&obs, 2, &device));
    /// assert_eq!(logits.dims(), [2, 7]);
    /// assert_eq!(values.dims(), [2, 5]);
    /// # Ok::<(), hra_nets::NetError>(())
    /// ```
    pub fn new(
        cfg: &NetConfig,
        obs_hwc: [usize; 3],
        num_actions: usize,
        num_heads: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Self, NetError> {
        Ok(cfg
            .resolve(obs_hwc, num_actions, num_heads)?
            .init(seed, device))
    }

    /// The layout [`ActorCritic::forward`] expects its observation tensor in.
    pub fn input_layout(&self) -> InputLayout {
        self.trunk.input_layout()
    }

    /// `batch` u8 HWC observations (concatenated) as the f32 tensor [`ActorCritic::forward`]
    /// takes: this net's layout, times its `obs_scale` ([`obs_to_tensor`]).
    pub fn obs_tensor(&self, obs: &[u8], batch: usize, device: &Device) -> Tensor<4> {
        obs_to_tensor(
            obs,
            batch,
            self.obs_hwc,
            self.obs_scale,
            self.input_layout(),
            device,
        )
    }

    /// Number of actions (logits).
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }

    /// Number of value heads.
    pub fn num_heads(&self) -> usize {
        self.num_heads
    }

    /// Number of trainable scalars (every float parameter; Burn's [`Module::num_params`]), e.g.
    /// 626,256 for the author's IMPALA net and 1,199,088 for APDAC on 64×64×3 with 15 actions and
    /// one head.
    pub fn num_params(&self) -> usize {
        Module::num_params(self)
    }

    /// The same network with a constant critic: every head outputs `value` for every input (zero
    /// output weights, bias = `value`). The constant-value critic of the analytic tests (docs/ARCHITECTURE.md, "Tests").
    pub fn with_constant_values(mut self, value: f32) -> Self {
        let w = self.values.out.weight.val();
        let device = w.device();
        let [d_in, d_out] = w.dims();
        self.values.out.weight = Param::from_data(
            TensorData::new(vec![0f32; d_in * d_out], [d_in, d_out]),
            &device,
        );
        self.values.out.bias = Some(Param::from_data(
            TensorData::new(vec![value; d_out], [d_out]),
            &device,
        ));
        self
    }

    /// # Shapes
    /// `obs` in [`ActorCritic::input_layout`] (e.g. `[B, C, H, W]`) `-> (logits [B, A], values [B, H])`
    pub fn forward(&self, obs: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        // Shared trunks: one feature, cloned (a handle, not a copy); APDAC: one per branch.
        let (h_policy, h_value) = self.trunk.features(obs); // [B, F] each
        let logits = self.policy.forward(h_policy); // [B, A]
        let values = self.values.forward(h_value); // [B, H]
        (logits, values)
    }
}
