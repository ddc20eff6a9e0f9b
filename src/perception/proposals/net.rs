//! The learned proposal network's contract with the rest of the harness, in one place for the
//! training crate and the runtime: the input it reads (the RGB-D frame averaged over
//! [`DOWNSAMPLE`]² pixel blocks) and the meaning of its output channels; and the stage that
//! runs it through ort and groups its output into objects ([`LearnedProposals`]).

use crate::geometry::{Intrinsics, PixelRect};
use crate::objects::{COLOUR_NAMES, Category};
use crate::perception::onnx::{Contract, Dtype, ModelError, TensorSpec, load_session, run_one_f32};
use crate::perception::proposals::ProposalSource;
use crate::perception::stages::Proposal;
use crate::perception::stages::{Observation, StageError};
use crate::timing::StepTimes;
use std::time::Instant;

/// The frame is read at 1/`DOWNSAMPLE` of its resolution.
pub const DOWNSAMPLE: usize = 4;
/// Input channels: R, G, B (0–1), depth (normalised, 0 where none), share of the block with
/// depth.
pub const INPUT_CHANNELS: usize = 5;
/// Depth is fed as (z − `DEPTH_MEAN_M`) / `DEPTH_SPREAD_M`.
pub const DEPTH_MEAN_M: f32 = 0.9;
/// See [`DEPTH_MEAN_M`].
pub const DEPTH_SPREAD_M: f32 = 0.3;
/// Category logits: background, then `Category::ALL`.
pub const CATEGORY_CHANNELS: usize = 5;
/// Feature channels averaged over a proposal's pixels (its visual feature for grounding).
pub const FEATURE_CHANNELS: usize = 16;
/// First channel of each head, in output order: categories, centre logit, offset (dx, dy in
/// input pixels, from the pixel to its object's centre), colour logits, features.
pub const CENTRE_CHANNEL: usize = CATEGORY_CHANNELS;
/// See [`CENTRE_CHANNEL`].
pub const OFFSET_CHANNEL: usize = CENTRE_CHANNEL + 1;
/// See [`CENTRE_CHANNEL`].
pub const COLOUR_CHANNEL: usize = OFFSET_CHANNEL + 2;
/// See [`CENTRE_CHANNEL`].
pub const FEATURE_CHANNEL: usize = COLOUR_CHANNEL + COLOUR_NAMES.len();
/// Every output channel.
pub const OUTPUT_CHANNELS: usize = FEATURE_CHANNEL + FEATURE_CHANNELS;
/// The centre heatmap's target is a Gaussian of this σ around each object's centre, input
/// pixels.
pub const CENTRE_SIGMA_PX: f32 = 2.0;
/// File name under models/.
pub const PROPOSALS_FILE: &str = "proposals.onnx";

/// The network's input size for a frame of `k`'s size: (width, height).
pub fn input_size(k: &Intrinsics) -> (usize, usize) {
    (
        k.width as usize / DOWNSAMPLE,
        k.height as usize / DOWNSAMPLE,
    )
}

/// The network's input for a frame, channel-major [`INPUT_CHANNELS`] × h × w: each input pixel
/// the mean over its block of RGB, of the valid depths, and the share of valid depths.
pub fn network_input(k: &Intrinsics, rgb: &[u8], depth_m: &[f32]) -> Vec<f32> {
    let (w, h) = input_size(k);
    let full_w = k.width as usize;
    let plane = w * h;
    let mut out = vec![0.0f32; INPUT_CHANNELS * plane];
    let block = (DOWNSAMPLE * DOWNSAMPLE) as f32;
    // A block row's sums, one per input pixel, gathered a full-resolution row at a time (each
    // pixel's depths in the same order as block by block; the colours as integers, exact).
    let mut colour = vec![[0u32; 3]; w];
    let mut z = vec![0.0f32; w];
    let mut valid = vec![0.0f32; w];
    for y in 0..h {
        colour.fill([0; 3]);
        z.fill(0.0);
        valid.fill(0.0);
        for dy in 0..DOWNSAMPLE {
            let row = (y * DOWNSAMPLE + dy) * full_w;
            let colours = rgb[3 * row..3 * (row + full_w)].chunks_exact(3 * DOWNSAMPLE);
            let depths = depth_m[row..row + full_w].chunks_exact(DOWNSAMPLE);
            for (x, (pixels, ds)) in colours.zip(depths).enumerate() {
                for pixel in pixels.chunks_exact(3) {
                    for (v, &byte) in colour[x].iter_mut().zip(pixel) {
                        *v += u32::from(byte);
                    }
                }
                for &d in ds {
                    if d > 0.0 && d.is_finite() {
                        z[x] += d;
                        valid[x] += 1.0;
                    }
                }
            }
        }
        for x in 0..w {
            let o = y * w + x;
            for (ch, &v) in colour[x].iter().enumerate() {
                out[ch * plane + o] = v as f32 / (255.0 * block);
            }
            if valid[x] > 0.0 {
                out[3 * plane + o] = (z[x] / valid[x] - DEPTH_MEAN_M) / DEPTH_SPREAD_M;
            }
            out[4 * plane + o] = valid[x] / block;
        }
    }
    out
}

/// A centre is a local maximum of the heatmap over this window (input pixels, odd; about the
/// largest bowl's width, so that one object does not give two peaks) …
pub const PEAK_WINDOW: usize = 13;
/// … at least this high (after the sigmoid). Window and height were chosen on 30 benchmark
/// images of seed 2 (`out/tune-data`), not on the evaluation set.
pub const PEAK_MIN: f32 = 0.2;
/// At most this many objects per frame.
pub const MAX_PROPOSALS: usize = 24;
/// Proposals with fewer full-resolution pixels than this are dropped.
pub const MIN_MASK_PIXELS: usize = 60;

/// The proposal network's ONNX contract for a 640 × 480 frame.
pub const PROPOSALS_CONTRACT: Contract = Contract {
    network: "the proposal network",
    inputs: &[TensorSpec {
        role: "frame",
        dtype: Dtype::F32,
        shape: &[Some(1), Some(INPUT_CHANNELS as i64), Some(120), Some(160)],
    }],
    outputs: &[TensorSpec {
        role: "heads",
        dtype: Dtype::F32,
        shape: &[Some(1), Some(OUTPUT_CHANNELS as i64), Some(120), Some(160)],
    }],
    fix: "run `make train` to produce models/proposals.onnx, or pass the file of a network with this contract",
};

/// The learned proposal stage: the network through ort, then the grouping into objects.
pub struct LearnedProposals {
    session: ort::session::Session,
    input: String,
    path: std::path::PathBuf,
    times: StepTimes,
}

impl LearnedProposals {
    /// Loads the network at `path`.
    pub fn load(path: &std::path::Path) -> Result<LearnedProposals, ModelError> {
        let session = load_session(path, &PROPOSALS_CONTRACT)?;
        let input = session.inputs()[0].name().to_string();
        Ok(LearnedProposals {
            session,
            input,
            path: path.to_path_buf(),
            times: StepTimes::default(),
        })
    }

    /// The network's raw output for a frame: [`OUTPUT_CHANNELS`] planes of h × w.
    pub fn heads(&mut self, obs: &Observation) -> Result<Vec<f32>, StageError> {
        let path = self.path.clone();
        let fail = |why: String| StageError {
            stage: "proposal network",
            why: format!("{}: {why}", path.display()),
        };
        let (w, h) = input_size(&obs.intrinsics);
        if (w, h) != (160, 120) {
            return Err(fail(format!(
                "the network reads 640 × 480 frames, this one is {} × {}",
                obs.intrinsics.width, obs.intrinsics.height
            )));
        }
        let started = Instant::now();
        let x = network_input(&obs.intrinsics, obs.rgb, obs.depth_m);
        self.times.add("network: input", started);
        let started = Instant::now();
        let heads = run_one_f32(&mut self.session, &self.input, [1, INPUT_CHANNELS, h, w], x);
        self.times.add("network: ONNX Runtime", started);
        heads.map_err(fail)
    }
}

impl ProposalSource for LearnedProposals {
    fn propose(&mut self, obs: &Observation) -> Result<Vec<Proposal>, StageError> {
        let heads = self.heads(obs)?;
        let started = Instant::now();
        let proposals = group(&heads, &obs.intrinsics);
        self.times.add("network: grouping", started);
        Ok(proposals)
    }

    fn step_times(&self) -> StepTimes {
        self.times.clone()
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// `logits` turned into probabilities, in place.
pub(crate) fn softmax(logits: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for v in logits.iter_mut() {
        *v = (*v - max).exp();
        sum += *v;
    }
    for v in logits.iter_mut() {
        *v /= sum;
    }
}

/// The heatmap's local maxima (highest first, at most [`MAX_PROPOSALS`]): (x, y, height).
fn peaks(heat: &[f32], w: usize, h: usize) -> Vec<(usize, usize, f32)> {
    let r = PEAK_WINDOW / 2;
    let mut found = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let v = heat[y * w + x];
            if v < PEAK_MIN {
                continue;
            }
            let is_max = (y.saturating_sub(r)..(y + r + 1).min(h)).all(|yy| {
                (x.saturating_sub(r)..(x + r + 1).min(w)).all(|xx| {
                    let u = heat[yy * w + xx];
                    // Ties go to the first pixel in raster order.
                    u < v || (u == v && (yy, xx) >= (y, x))
                })
            });
            if is_max {
                found.push((x, y, v));
            }
        }
    }
    found.sort_by(|a, b| b.2.total_cmp(&a.2));
    found.truncate(MAX_PROPOSALS);
    found
}

/// Per pixel (x0, y0) of the plane `p` (w × h): whether any of the four values that
/// [`bilinear`] mixes with (x0, y0) as the top-left corner is `hit`. For a threshold test (at
/// least, or above, a value), where none of the four passes neither does their mix, a weighted
/// mean: a full-resolution pass skips those pixels.
pub(crate) fn near_any(p: &[f32], w: usize, h: usize, hit: impl Fn(f32) -> bool) -> Vec<bool> {
    let mut near = vec![false; w * h];
    for y0 in 0..h {
        let y1 = (y0 + 1).min(h - 1);
        for x0 in 0..w {
            let x1 = (x0 + 1).min(w - 1);
            near[y0 * w + x0] = [y0 * w + x0, y0 * w + x1, y1 * w + x0, y1 * w + x1]
                .iter()
                .any(|&i| hit(p[i]));
        }
    }
    near
}

/// The input pixel whose value [`bilinear`] mixes first (the top-left of its four) along an
/// axis of `n` pixels, at coordinate `x`.
pub(crate) fn lower_corner(x: f32, n: usize) -> usize {
    // Clamped to at least 0, the truncation is the floor (and needs no call to libm's floorf).
    clamped(x, n) as usize
}

/// `x` clamped to an axis of `n` input pixels.
fn clamped(x: f32, n: usize) -> f32 {
    x.clamp(0.0, (n - 1) as f32)
}

/// Per input column x0 (of `w`), the full-resolution columns (of `fw`) whose [`bilinear`] mix
/// has x0 as its left corner: a run of them, in order.
fn full_columns(fw: usize, w: usize) -> Vec<std::ops::Range<usize>> {
    let scale = DOWNSAMPLE as f32;
    let mut runs = vec![0..0; w];
    for u in 0..fw {
        let x0 = lower_corner((u as f32 + 0.5) / scale - 0.5, w);
        let run = &mut runs[x0];
        *run = if run.end == 0 {
            u..u + 1
        } else {
            run.start..u + 1
        };
    }
    runs
}

/// Bilinear sample of plane `p` (w × h) at input-pixel coordinates (x, y), clamped at the edges.
pub(crate) fn bilinear(p: &[f32], w: usize, h: usize, x: f32, y: f32) -> f32 {
    let (x0, y0) = (lower_corner(x, w), lower_corner(y, h));
    let (x, y) = (clamped(x, w), clamped(y, h));
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let top = p[y0 * w + x0] * (1.0 - fx) + p[y0 * w + x1] * fx;
    let bottom = p[y1 * w + x0] * (1.0 - fx) + p[y1 * w + x1] * fx;
    top * (1.0 - fy) + bottom * fy
}

/// Groups the network's heads into objects (Panoptic-DeepLab's rule): centres at the heatmap's
/// peaks; every object pixel — at full resolution, from the bilinearly sampled foreground
/// probability and offset — joins the centre nearest to where its offset points; category,
/// colour and feature are the means over the object's input pixels.
pub fn group(heads: &[f32], k: &Intrinsics) -> Vec<Proposal> {
    let (w, h) = input_size(k);
    let plane = w * h;
    let channel = |c: usize| &heads[c * plane..(c + 1) * plane];
    let heat: Vec<f32> = channel(CENTRE_CHANNEL)
        .iter()
        .map(|&x| sigmoid(x))
        .collect();
    let centres = peaks(&heat, w, h);
    if centres.is_empty() {
        return Vec::new();
    }
    let mut categories = vec![0.0f32; CATEGORY_CHANNELS * plane];
    for i in 0..plane {
        let mut l = [0.0f32; CATEGORY_CHANNELS];
        l.iter_mut()
            .enumerate()
            .for_each(|(c, v)| *v = channel(c)[i]);
        softmax(&mut l);
        for c in 0..CATEGORY_CHANNELS {
            categories[c * plane + i] = l[c];
        }
    }
    let foreground: Vec<f32> = (0..plane).map(|i| 1.0 - categories[i]).collect();
    let (dx, dy) = (channel(OFFSET_CHANNEL), channel(OFFSET_CHANNEL + 1));
    let nearest = |x: f32, y: f32| -> usize {
        // The first of the nearest, as `min_by` would pick, each distance found once.
        let d = |c: &(usize, usize, f32)| (c.0 as f32 - x).powi(2) + (c.1 as f32 - y).powi(2);
        let mut best = (0, d(&centres[0]));
        for (j, c) in centres.iter().enumerate().skip(1) {
            let dj = d(c);
            if dj.total_cmp(&best.1).is_lt() {
                best = (j, dj);
            }
        }
        best.0
    };
    // Input pixels first: they carry the category, colour and feature means.
    let n = centres.len();
    let mut sums = vec![vec![0.0f32; OUTPUT_CHANNELS]; n];
    let mut counts = vec![0usize; n];
    let mut sure = vec![0.0f32; n];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if foreground[i] < 0.5 {
                continue;
            }
            let j = nearest(x as f32 + dx[i], y as f32 + dy[i]);
            counts[j] += 1;
            for c in 1..CATEGORY_CHANNELS {
                sums[j][c] += categories[c * plane + i];
            }
            let mut colour = [0.0f32; COLOUR_NAMES.len()];
            colour
                .iter_mut()
                .enumerate()
                .for_each(|(c, v)| *v = channel(COLOUR_CHANNEL + c)[i]);
            softmax(&mut colour);
            for (c, v) in colour.iter().enumerate() {
                sums[j][COLOUR_CHANNEL + c] += v;
            }
            for (c, sum) in sums[j].iter_mut().enumerate().skip(FEATURE_CHANNEL) {
                *sum += channel(c)[i];
            }
            sure[j] += foreground[i];
        }
    }
    let (fw, fh) = (k.width as usize, k.height as usize);
    // Each mask allocated zeroed, not cloned from one: the pages nothing is drawn on are never
    // touched.
    let mut masks: Vec<Vec<bool>> = (0..n).map(|_| vec![false; fw * fh]).collect();
    // Each mask's pixel count and tight box, kept while it is drawn.
    let mut pixels = vec![0usize; n];
    let mut boxes = vec![(usize::MAX, usize::MAX, 0usize, 0usize); n];
    let scale = DOWNSAMPLE as f32;
    // Most of a frame is table: where all four input pixels that a full-resolution pixel mixes
    // are background, so is the bilinear mix of them. Whether any of them is, per input pixel
    // (as the top-left of the four), is found once.
    let near_object = near_any(&foreground, w, h, |p| p >= 0.5);
    let columns = full_columns(fw, w);
    for v in 0..fh {
        let y = (v as f32 + 0.5) / scale - 0.5;
        let row = lower_corner(y, h) * w;
        for (x0, us) in columns.iter().enumerate() {
            if !near_object[row + x0] {
                continue;
            }
            for u in us.clone() {
                let x = (u as f32 + 0.5) / scale - 0.5;
                if bilinear(&foreground, w, h, x, y) < 0.5 {
                    continue;
                }
                let j = nearest(x + bilinear(dx, w, h, x, y), y + bilinear(dy, w, h, x, y));
                masks[j][v * fw + u] = true;
                pixels[j] += 1;
                let b = &mut boxes[j];
                *b = (b.0.min(u), b.1.min(v), b.2.max(u + 1), b.3.max(v + 1));
            }
        }
    }
    let mut out = Vec::new();
    for (j, mask) in masks.into_iter().enumerate() {
        if pixels[j] < MIN_MASK_PIXELS || counts[j] == 0 {
            continue;
        }
        let (x0, y0, x1, y1) = boxes[j];
        let bbox = PixelRect {
            x0: x0 as u32,
            y0: y0 as u32,
            x1: x1 as u32,
            y1: y1 as u32,
        };
        let m = counts[j] as f32;
        let mut category_probs = [0.0f32; 4];
        for (c, p) in category_probs.iter_mut().enumerate() {
            *p = sums[j][1 + c] / m;
        }
        let total: f32 = category_probs.iter().sum::<f32>().max(1e-6);
        category_probs.iter_mut().for_each(|p| *p /= total);
        let category = Category::ALL[category_probs
            .iter()
            .enumerate()
            .fold(
                (0, f32::NEG_INFINITY),
                |b, (i, &p)| if p > b.1 { (i, p) } else { b },
            )
            .0];
        let mut colour_probs = [0.0f32; COLOUR_NAMES.len()];
        for (c, p) in colour_probs.iter_mut().enumerate() {
            *p = sums[j][COLOUR_CHANNEL + c] / m;
        }
        out.push(Proposal {
            bbox,
            mask,
            category,
            category_probs,
            score: centres[j].2 * (sure[j] / m),
            colour_probs,
            feature: sums[j][FEATURE_CHANNEL..].iter().map(|s| s / m).collect(),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Heads for two square objects (input pixels [20, 40)² a mug, [100, 124) × [60, 84) a
    /// bottle), each with its centre peak and offsets pointing at it.
    fn two_objects() -> Vec<f32> {
        let (w, h) = (160, 120);
        let plane = w * h;
        let mut heads = vec![0.0f32; OUTPUT_CHANNELS * plane];
        for i in 0..plane {
            heads[i] = 10.0; // background
            heads[CENTRE_CHANNEL * plane + i] = -10.0;
        }
        let objects = [((20, 40), (20, 40), 3, 2), ((100, 124), (60, 84), 1, 7)];
        for ((x0, x1), (y0, y1), category, colour) in objects {
            let (cx, cy) = ((x0 + x1) as f32 / 2.0, (y0 + y1) as f32 / 2.0);
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = y * w + x;
                    heads[i] = 0.0;
                    heads[category * plane + i] = 10.0;
                    heads[(COLOUR_CHANNEL + colour) * plane + i] = 10.0;
                    heads[OFFSET_CHANNEL * plane + i] = cx - x as f32;
                    heads[(OFFSET_CHANNEL + 1) * plane + i] = cy - y as f32;
                }
            }
            let i = (cy as usize) * w + cx as usize;
            heads[CENTRE_CHANNEL * plane + i] = 10.0;
        }
        heads
    }

    #[test]
    fn two_blobs_with_their_centres_become_two_full_resolution_proposals() {
        let k = Intrinsics::D415_640X480;
        let mut found = group(&two_objects(), &k);
        found.sort_by_key(|p| p.bbox.x0);
        assert_eq!(found.len(), 2);
        assert_eq!(found[0].category, Category::Mug);
        assert_eq!(found[0].colour(), COLOUR_NAMES[2]);
        assert_eq!(found[1].category, Category::Bottle);
        assert_eq!(found[1].colour(), COLOUR_NAMES[7]);
        // The mug's 20 × 20 input pixels are 80 × 80 full-resolution pixels, give or take the
        // half pixel the bilinear edge moves.
        let area = found[0].area() as f64;
        assert!((area - 6400.0).abs() < 6400.0 * 0.06, "{area}");
        let b = found[0].bbox;
        assert!((78..=82).contains(&(b.x1 - b.x0)), "{b:?}");
        assert!(found[0].score > 0.9);
    }

    /// Full-resolution sample points across `plane` (w × h), the frame's edges included (where
    /// the mix is clamped): every one that [`near_any`] with `kept` skips mixes to a value not
    /// `kept`, and some are skipped.
    fn assert_skips_only_unkept(plane: &[f32], w: usize, h: usize, kept: fn(f32) -> bool) {
        let near = near_any(plane, w, h, kept);
        let mut skipped = 0;
        for v in 0..4 * h {
            for u in 0..4 * w {
                let (x, y) = ((u as f32 + 0.5) / 4.0 - 0.5, (v as f32 + 0.5) / 4.0 - 0.5);
                if !near[lower_corner(y, h) * w + lower_corner(x, w)] {
                    skipped += 1;
                    assert!(!kept(bilinear(plane, w, h, x, y)), "({u}, {v})");
                }
            }
        }
        assert!(skipped > 0, "the test skips some pixels");
    }

    #[test]
    fn a_pixel_the_corner_test_skips_mixes_to_below_its_threshold() {
        // Specks of every height, tested as the grouping tests probabilities against one half
        // and as the head's paste tests logits against zero.
        let (w, h) = (16, 12);
        let p: Vec<f32> = (0..w * h)
            .map(|i| ((i * 37 % 23) as f32 / 22.0).powi(3))
            .collect();
        assert_skips_only_unkept(&p, w, h, |v| v >= 0.5);
        let logits: Vec<f32> = p.iter().map(|v| v - 0.3).collect();
        assert_skips_only_unkept(&logits, w, h, |l| l > 0.0);
    }

    #[test]
    fn the_full_columns_of_each_input_column_cover_the_frame_once_in_order() {
        let runs = full_columns(640, 160);
        let all: Vec<usize> = runs.iter().flat_map(|r| r.clone()).collect();
        assert_eq!(all, (0..640).collect::<Vec<_>>());
        for (x0, run) in runs.iter().enumerate() {
            for u in run.clone() {
                let x = (u as f32 + 0.5) / DOWNSAMPLE as f32 - 0.5;
                assert_eq!(lower_corner(x, 160), x0);
            }
        }
    }

    #[test]
    fn a_frame_without_peaks_has_no_proposals() {
        let k = Intrinsics::D415_640X480;
        let mut heads = two_objects();
        let plane = 160 * 120;
        heads[CENTRE_CHANNEL * plane..(CENTRE_CHANNEL + 1) * plane].fill(-10.0);
        assert!(group(&heads, &k).is_empty());
    }
}
