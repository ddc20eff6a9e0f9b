//! The proposal head, in the form burn-onnx exports (../shared/ML-EXPORT.md): a small U-Net over
//! the crop whose bottom feeds the class, colour and feature outputs through two Linear layers,
//! and whose top gives the mask logits; both flattened and joined into one output row
//! (`langgrasp::perception::proposals::head`'s layout).

use crate::proposal_net::ConvBlock;
use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::interpolate::{Interpolate2d, Interpolate2dConfig, InterpolateMode};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use langgrasp::perception::proposals::head::{HEAD_CHANNELS, HEAD_MASK, HEAD_SIZE};

/// Widths of the crop's four levels (48, 24, 12 and 6 pixels).
const WIDTHS: [usize; 4] = [16, 32, 64, 64];
/// Width of the class branch's hidden layer.
const HIDDEN: usize = 128;
/// The class branch reads the bottom level pooled to this side.
const POOLED: usize = HEAD_SIZE / 16;

/// The proposal head.
#[derive(Module, Debug)]
pub struct HeadNet {
    enc1: ConvBlock,
    enc2a: ConvBlock,
    enc2b: ConvBlock,
    enc3a: ConvBlock,
    enc3b: ConvBlock,
    enc4: ConvBlock,
    hidden: Linear,
    classes: Linear,
    dec3: ConvBlock,
    dec2: ConvBlock,
    dec1: ConvBlock,
    mask: Conv2d,
    pool: MaxPool2d,
    up: Interpolate2d,
}

impl HeadNet {
    /// A fresh head.
    pub fn new(device: &Device) -> HeadNet {
        let [a, b, c, d] = WIDTHS;
        HeadNet {
            enc1: ConvBlock::new(HEAD_CHANNELS, a, device),
            enc2a: ConvBlock::new(a, b, device),
            enc2b: ConvBlock::new(b, b, device),
            enc3a: ConvBlock::new(b, c, device),
            enc3b: ConvBlock::new(c, c, device),
            enc4: ConvBlock::new(c, d, device),
            hidden: LinearConfig::new(d * POOLED * POOLED, HIDDEN).init(device),
            classes: LinearConfig::new(HIDDEN, HEAD_MASK).init(device),
            dec3: ConvBlock::new(d + c, c, device),
            dec2: ConvBlock::new(c + b, b, device),
            dec1: ConvBlock::new(b + a, a, device),
            mask: Conv2dConfig::new([a, 1], [1, 1]).init(device),
            pool: MaxPool2dConfig::new([2, 2]).init(),
            up: Interpolate2dConfig::new()
                .with_scale_factor(Some([2.0, 2.0]))
                .with_mode(InterpolateMode::Nearest)
                .init(),
        }
    }

    /// Crops [B, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE] → [B, HEAD_OUTPUTS].
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let [n, _, _, _] = x.dims();
        let e1 = self.enc1.forward(x);
        let e2 = self
            .enc2b
            .forward(self.enc2a.forward(self.pool.forward(e1.clone())));
        let e3 = self
            .enc3b
            .forward(self.enc3a.forward(self.pool.forward(e2.clone())));
        let e4 = self.enc4.forward(self.pool.forward(e3.clone()));
        let pooled: Tensor<2> = self
            .pool
            .forward(e4.clone())
            .reshape([n, WIDTHS[3] * POOLED * POOLED]);
        let classes = self.classes.forward(relu(self.hidden.forward(pooled)));
        let d3 = self
            .dec3
            .forward(Tensor::cat(vec![self.up.forward(e4), e3], 1));
        let d2 = self
            .dec2
            .forward(Tensor::cat(vec![self.up.forward(d3), e2], 1));
        let d1 = self
            .dec1
            .forward(Tensor::cat(vec![self.up.forward(d2), e1], 1));
        let mask: Tensor<2> = self.mask.forward(d1).reshape([n, HEAD_SIZE * HEAD_SIZE]);
        Tensor::cat(vec![classes, mask], 1)
    }
}
