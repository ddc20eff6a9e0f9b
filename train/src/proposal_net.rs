//! The proposal network, written once in the form burn-onnx exports (../shared/ML-EXPORT.md): a
//! small U-Net over the RGB-D frame at reduced resolution (Conv2d, ReLU, MaxPool2d,
//! nearest Interpolate ×2 and Cat), ending in one 1×1 convolution whose channels are the heads
//! of `langgrasp::perception::proposals::net`: category logits (background first), the centre
//! heatmap's logit, the offset to the object's centre, colour logits and a feature vector.

use burn::module::Module;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::interpolate::{Interpolate2d, Interpolate2dConfig, InterpolateMode};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use langgrasp::perception::proposals::net::{INPUT_CHANNELS, OUTPUT_CHANNELS};

/// Conv 3×3 → ReLU. (No BatchNorm: burn-onnx 0.22 cannot capture a trained one's running
/// statistics — "Cannot move a tensor from a capture device" — and the net trains without.)
#[derive(Module, Debug)]
pub struct ConvBlock {
    conv: Conv2d,
}

impl ConvBlock {
    /// A fresh block from `from` to `to` channels.
    pub fn new(from: usize, to: usize, device: &Device) -> ConvBlock {
        ConvBlock {
            conv: Conv2dConfig::new([from, to], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(device),
        }
    }

    /// [B, from, H, W] → [B, to, H, W].
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        relu(self.conv.forward(x))
    }
}

/// Widths of the encoder's four levels. `forward` uses the first three only: the eighth-scale
/// level (`enc4a`, `enc4b`, `dec3`) is declared, initialised and never run, and stays so because
/// the weights are drawn in declaration order, so that removing it would change every later
/// layer's initial weights and with them the committed network. Its receptive field (about 33
/// input pixels) is too small for a lying bottle, which the proposal head's growing window
/// makes up for.
const WIDTHS: [usize; 4] = [16, 32, 48, 64];
/// Width of the decoder's last level (the heads read it).
const HEAD_WIDTH: usize = 24;

/// The proposal U-Net.
#[derive(Module, Debug)]
pub struct ProposalNet {
    enc1: ConvBlock,
    enc2a: ConvBlock,
    enc2b: ConvBlock,
    enc3a: ConvBlock,
    enc3b: ConvBlock,
    enc4a: ConvBlock,
    enc4b: ConvBlock,
    dec3: ConvBlock,
    dec2: ConvBlock,
    dec1: ConvBlock,
    heads: Conv2d,
    pool: MaxPool2d,
    up: Interpolate2d,
}

impl ProposalNet {
    /// A fresh network.
    pub fn new(device: &Device) -> ProposalNet {
        let [a, b, c, d] = WIDTHS;
        ProposalNet {
            enc1: ConvBlock::new(INPUT_CHANNELS, a, device),
            enc2a: ConvBlock::new(a, b, device),
            enc2b: ConvBlock::new(b, b, device),
            enc3a: ConvBlock::new(b, c, device),
            enc3b: ConvBlock::new(c, c, device),
            enc4a: ConvBlock::new(c, d, device),
            enc4b: ConvBlock::new(d, d, device),
            dec3: ConvBlock::new(d + c, c, device),
            dec2: ConvBlock::new(c + b, b, device),
            dec1: ConvBlock::new(b + a, HEAD_WIDTH, device),
            heads: Conv2dConfig::new([HEAD_WIDTH, OUTPUT_CHANNELS], [1, 1]).init(device),
            pool: MaxPool2dConfig::new([2, 2]).init(),
            up: Interpolate2dConfig::new()
                .with_scale_factor(Some([2.0, 2.0]))
                .with_mode(InterpolateMode::Nearest)
                .init(),
        }
    }

    /// The frame [B, 5, H, W] (H, W divisible by 4) → the heads [B, OUTPUT_CHANNELS, H, W].
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let e1 = self.enc1.forward(x);
        let e2 = self
            .enc2b
            .forward(self.enc2a.forward(self.pool.forward(e1.clone())));
        let e3 = self
            .enc3b
            .forward(self.enc3a.forward(self.pool.forward(e2.clone())));
        let d2 = self
            .dec2
            .forward(Tensor::cat(vec![self.up.forward(e3), e2], 1));
        let d1 = self
            .dec1
            .forward(Tensor::cat(vec![self.up.forward(d2), e1], 1));
        self.heads.forward(d1)
    }
}
