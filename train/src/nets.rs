//! The two stage-2 networks, written once in the form burn-onnx exports (../shared/ML-EXPORT.md):
//! PointNet encoders with the global max by `max_dim_with_indices`, and the per-point head's
//! first layer split into local, global and category parts added by broadcasting instead of
//! tiling and concatenating.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use langgrasp::perception::pose::net::{CATEGORY_CODES, POSE_OUTPUTS};

/// Per-point features of the encoder's middle layer.
const LOCAL: usize = 128;
/// Global feature width.
const GLOBAL: usize = 256;

/// A shared per-point MLP (3 → 64 → 128 → 256) and its global max.
#[derive(Module, Debug)]
pub struct PointEncoder {
    l1: Linear,
    l2: Linear,
    l3: Linear,
}

impl PointEncoder {
    /// A fresh encoder.
    pub fn new(device: &Device) -> PointEncoder {
        PointEncoder {
            l1: LinearConfig::new(3, 64).init(device),
            l2: LinearConfig::new(64, LOCAL).init(device),
            l3: LinearConfig::new(LOCAL, GLOBAL).init(device),
        }
    }

    /// Points [B, N, 3] → (local features [B, N, 128], global feature [B, 1, 256]).
    pub fn forward(&self, points: Tensor<3>) -> (Tensor<3>, Tensor<3>) {
        let h1 = relu(self.l1.forward(points));
        let local = relu(self.l2.forward(h1));
        let h3 = relu(self.l3.forward(local.clone()));
        let (global, _) = h3.max_dim_with_indices(1);
        (local, global)
    }
}

/// The point segmenter: object-or-background logits per point, given the category.
#[derive(Module, Debug)]
pub struct Segmenter {
    encoder: PointEncoder,
    local: Linear,
    global: Linear,
    category: Linear,
    hidden: Linear,
    out: Linear,
}

impl Segmenter {
    /// A fresh segmenter.
    pub fn new(device: &Device) -> Segmenter {
        Segmenter {
            encoder: PointEncoder::new(device),
            local: LinearConfig::new(LOCAL, 128).init(device),
            global: LinearConfig::new(GLOBAL, 128).with_bias(false).init(device),
            category: LinearConfig::new(CATEGORY_CODES, 128)
                .with_bias(false)
                .init(device),
            hidden: LinearConfig::new(128, 64).init(device),
            out: LinearConfig::new(64, 1).init(device),
        }
    }

    /// Points [B, N, 3] and category one-hot [B, 1, 4] → logits [B, N, 1].
    pub fn forward(&self, points: Tensor<3>, category: Tensor<3>) -> Tensor<3> {
        let (local, global) = self.encoder.forward(points);
        let h = relu(
            self.local.forward(local)
                + self.global.forward(global)
                + self.category.forward(category),
        );
        self.out.forward(relu(self.hidden.forward(h)))
    }
}

/// The pose/size estimator: canonical y and x axes, translation offset and size (scaled) from
/// the object's points and category.
#[derive(Module, Debug)]
pub struct PoseNet {
    encoder: PointEncoder,
    global: Linear,
    category: Linear,
    hidden: Linear,
    out: Linear,
}

impl PoseNet {
    /// A fresh estimator.
    pub fn new(device: &Device) -> PoseNet {
        PoseNet {
            encoder: PointEncoder::new(device),
            global: LinearConfig::new(GLOBAL, 256).init(device),
            category: LinearConfig::new(CATEGORY_CODES, 256)
                .with_bias(false)
                .init(device),
            hidden: LinearConfig::new(256, 128).init(device),
            out: LinearConfig::new(128, POSE_OUTPUTS).init(device),
        }
    }

    /// Points [B, N, 3] and category one-hot [B, 1, 4] → [B, 1, 12].
    pub fn forward(&self, points: Tensor<3>, category: Tensor<3>) -> Tensor<3> {
        let (_, global) = self.encoder.forward(points);
        let h = relu(self.global.forward(global) + self.category.forward(category));
        self.out.forward(relu(self.hidden.forward(h)))
    }
}
