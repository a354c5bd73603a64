//! The network a trainer trains: [`ActorCritic`] = a trunk ([`TrunkModule`]: this crate's
//! [`Trunk`] by default, hra-apdac's for APDAC), a [`PolicyHead`] and [`ValueHeads`], built from
//! a [`ResolvedNet`] with every weight drawn from a seed ([`ActorCritic::init`]).

use burn::module::Param;
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::{
    InputLayout, NetConfig, NetError, PolicyHead, ResolvedNet, Trunk, TrunkModule, ValueHeads,
    obs_to_tensor,
};

/// Trunk + policy head + n value heads. A trunk with two branches (APDAC) yields two features
/// (policy and value branch) and each head reads its own; the heads are single Linears then.
///
/// Generic over the trunk type so the trainer's code is one for every network, statically
/// dispatched. The record keys are the module path: `trunk.<Variant>.…`, `policy.…`, `values.…`.
#[derive(Module, Debug)]
pub struct ActorCritic<T: TrunkModule = Trunk> {
    /// The body: the actor's and the critic's features.
    pub trunk: T,
    /// The actor's head.
    pub policy: PolicyHead,
    /// The critic's heads, one value per discount.
    pub values: ValueHeads,
    #[module(skip)]
    num_actions: usize,
    #[module(skip)]
    num_heads: usize,
    #[module(skip)]
    obs_hwc: [usize; 3],
    #[module(skip)]
    obs_scale: f32,
}

impl ActorCritic {
    /// Builds the network for observations of shape `obs_hwc = [H, W, C]`, `num_actions` logits
    /// and `num_heads` value heads, drawing every weight from `seed` (see
    /// [`init`](crate::init)): shorthand for [`NetConfig::resolve`] then [`ActorCritic::init`] on
    /// this crate's [`Trunk`] (hra-apdac's `ApdacNet::init` builds the APDAC network).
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
        Self::init(&cfg.resolve(obs_hwc, num_actions, num_heads)?, seed, device)
    }
}

impl<T: TrunkModule> ActorCritic<T> {
    /// Builds the network `net` describes on `device`, drawing every weight from `seed` (see
    /// [`init`](crate::init)): the trunk, then the heads ([`TrunkModule::init`]). The same
    /// `(config, shapes, seed)` gives the same weights on every backend.
    ///
    /// # Errors
    /// A [`NetError`] naming `net.arch` when `T` does not build that architecture.
    pub fn init(net: &ResolvedNet, seed: u64, device: &Device) -> Result<Self, NetError> {
        let mut rng = StdRng::seed_from_u64(seed);
        let (trunk, policy, values) = T::init(net, &mut rng, device)?;
        Ok(Self {
            trunk,
            policy,
            values,
            num_actions: net.num_actions(),
            num_heads: net.num_heads(),
            obs_hwc: net.obs_hwc(),
            obs_scale: net.config().obs_scale,
        })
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
        // Shared trunks: one feature, cloned (a handle, not a copy); two-branch trunks: one each.
        let (h_policy, h_value) = self.trunk.features(obs); // [B, F] each
        let logits = self.policy.forward(h_policy); // [B, A]
        let values = self.values.forward(h_value); // [B, H]
        (logits, values)
    }
}
