//! The proposals' second stage (Mask R-CNN's box and mask heads, done on a crop): each
//! candidate of the first stages — the proposal network's objects and the depth surfaces — is
//! cut from the full-resolution frame as a square window, [`HEAD_SIZE`]² pixels, and a small
//! network decides object or background, the category and the colour, and redraws the mask at
//! the crop's resolution. Where the mask's pixels show a hue, they name the colour instead of the
//! network ([`crate::perception::proposals::colour`]). The crop's preparation and the meaning of the output live here,
//! for the training crate and the runtime alike.

use crate::geometry::{Intrinsics, PixelRect};
use crate::metrics::{mask_iou_in_boxes, mask_overlap_in_boxes};
use crate::objects::{COLOUR_NAMES, Category};
use crate::perception::onnx::{Contract, Dtype, ModelError, TensorSpec, load_session, run_one_f32};
use crate::perception::proposals::colour::with_seen_colour;
use crate::perception::proposals::net::{
    CATEGORY_CHANNELS, LearnedProposals, bilinear, lower_corner, near_any,
};
use crate::perception::proposals::shape::{lies_flat_on_table, with_shape_category};
use crate::perception::proposals::{DepthProposals, ProposalSource};
use crate::perception::stages::Proposal;
use crate::perception::stages::{Observation, StageError};
use crate::timing::StepTimes;
use std::time::Instant;

/// The crop's side, pixels.
pub const HEAD_SIZE: usize = 48;
/// Input channels: R, G, B (0–1); depth relative to the proposal's median depth
/// (÷ [`RELATIVE_DEPTH_M`], 0 where none); depth valid (0/1); the first-stage mask (0/1); the
/// window's width in metres at the median depth (÷ [`WINDOW_SCALE_M`], the same in every pixel:
/// the crop is rescaled, so the object's real size must be given).
pub const HEAD_CHANNELS: usize = 7;
/// See [`HEAD_CHANNELS`].
pub const RELATIVE_DEPTH_M: f32 = 0.1;
/// See [`HEAD_CHANNELS`].
pub const WINDOW_SCALE_M: f32 = 0.3;
/// Feature outputs (the proposal's visual feature for grounding).
pub const HEAD_FEATURES: usize = 16;
/// Output layout, in order: class logits (background, then `Category::ALL`), colour logits
/// ([`COLOUR_NAMES`]), features, then the mask's logits row-major over the crop.
pub const HEAD_COLOUR: usize = CATEGORY_CHANNELS;
/// See [`HEAD_COLOUR`].
pub const HEAD_FEATURE: usize = HEAD_COLOUR + COLOUR_NAMES.len();
/// See [`HEAD_COLOUR`].
pub const HEAD_MASK: usize = HEAD_FEATURE + HEAD_FEATURES;
/// Every output.
pub const HEAD_OUTPUTS: usize = HEAD_MASK + HEAD_SIZE * HEAD_SIZE;
/// The window is the proposal's box's longer side times this, plus [`WINDOW_MARGIN_PX`]: the
/// first-stage mask can be short of the object by a few of its coarse pixels.
pub const WINDOW_GROWTH: f32 = 1.25;
/// See [`WINDOW_GROWTH`].
pub const WINDOW_MARGIN_PX: f32 = 8.0;
/// File name under models/.
pub const HEAD_FILE: &str = "proposal_head.onnx";
/// A refined proposal whose background probability is above this is dropped …
pub const BACKGROUND_MAX: f32 = 0.5;
/// … and of two whose masks overlap more than this (IoU), the lower-scored one.
pub const DUPLICATE_IOU: f64 = 0.5;
/// … or that lies with more than this share of its mask inside the better one.
pub const CONTAINED_SHARE: f64 = 0.7;
/// Candidates of different sources whose masks overlap more than this are one object, and the
/// head runs on one of them only.
pub const SAME_CANDIDATE_IOU: f64 = 0.5;
/// When the head's category is less sure than this (its top category's share of the object
/// probability), it reads the crop's mirror image too and the class logits of the two are
/// averaged (test-time flip; the head was trained on flipped crops). Chosen on 150 benchmark
/// images of seed 2: mask AP50 97.4 → 98.4, the same as mirroring every crop, at a fraction of
/// its time.
pub const MIRROR_BELOW: f32 = 0.9;
/// A depth surface whose mask overlaps a refined proposal's at least this much (IoU) is the
/// same object, and completes its mask ([`completed_by_outline`]). Chosen on 150 benchmark
/// images of seed 2 over 0.85 and 0.8 (and over taking the surface's mask instead of the union,
/// which lost mugs' handles): mean mask IoU 0.955 → 0.962, Table II from learned masks 93.4 /
/// 84.0 → 93.8 / 84.2.
pub const OUTLINE_SAME_IOU: f64 = 0.9;

/// The head's ONNX contract.
pub const HEAD_CONTRACT: Contract = Contract {
    network: "the proposal head",
    inputs: &[TensorSpec {
        role: "crop",
        dtype: Dtype::F32,
        shape: &[
            Some(1),
            Some(HEAD_CHANNELS as i64),
            Some(HEAD_SIZE as i64),
            Some(HEAD_SIZE as i64),
        ],
    }],
    outputs: &[TensorSpec {
        role: "outputs",
        dtype: Dtype::F32,
        shape: &[Some(1), Some(HEAD_OUTPUTS as i64)],
    }],
    fix: "run `make train` to produce models/proposal_head.onnx, or pass the file of a network with this contract",
};

/// A square crop window in full-resolution pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Left edge.
    pub x0: f32,
    /// Top edge.
    pub y0: f32,
    /// Side.
    pub side: f32,
}

impl Window {
    /// The window the runtime cuts around a box.
    pub fn around(b: &PixelRect) -> Window {
        let (w, h) = ((b.x1 - b.x0) as f32, (b.y1 - b.y0) as f32);
        let side = w.max(h) * WINDOW_GROWTH + WINDOW_MARGIN_PX;
        let (cx, cy) = ((b.x0 + b.x1) as f32 / 2.0, (b.y0 + b.y1) as f32 / 2.0);
        Window {
            x0: cx - side / 2.0,
            y0: cy - side / 2.0,
            side,
        }
    }

    /// The full-resolution pixel under crop pixel (i, j), if it is in the frame.
    fn source(&self, k: &Intrinsics, i: usize, j: usize) -> Option<usize> {
        let step = self.side / HEAD_SIZE as f32;
        let u = (self.x0 + (i as f32 + 0.5) * step).floor();
        let v = (self.y0 + (j as f32 + 0.5) * step).floor();
        let inside = u >= 0.0 && v >= 0.0 && u < k.width as f32 && v < k.height as f32;
        inside.then(|| v as usize * k.width as usize + u as usize)
    }

    /// The crop pixels (i, j) row-major, each with its frame pixel if it is in the frame.
    pub fn sources(&self, k: &Intrinsics) -> Vec<Option<usize>> {
        (0..HEAD_SIZE)
            .flat_map(|j| (0..HEAD_SIZE).map(move |i| (i, j)))
            .map(|(i, j)| self.source(k, i, j))
            .collect()
    }
}

/// The median of the valid depths among `pixels`, if any.
fn median_depth(depth_m: &[f32], pixels: impl Iterator<Item = usize>) -> Option<f32> {
    let mut z: Vec<f32> = pixels
        .map(|i| depth_m[i])
        .filter(|d| *d > 0.0 && d.is_finite())
        .collect();
    if z.is_empty() {
        return None;
    }
    Some(crate::stats::median(&mut z))
}

/// The head's input for a first-stage `mask` in `window`, channel-major [`HEAD_CHANNELS`] ×
/// [`HEAD_SIZE`]².
pub fn head_input(obs: &Observation, mask: &[bool], window: &Window) -> Vec<f32> {
    let k = &obs.intrinsics;
    let sources = window.sources(k);
    let in_window = || sources.iter().flatten().copied();
    // Glass returns little depth: fall back to the window's, then to the table's distance.
    let z_ref = median_depth(obs.depth_m, in_window().filter(|&i| mask[i]))
        .or_else(|| median_depth(obs.depth_m, in_window()))
        .unwrap_or(0.9);
    let width_m = window.side * z_ref / k.fx as f32;
    let plane = HEAD_SIZE * HEAD_SIZE;
    let mut out = vec![0.0f32; HEAD_CHANNELS * plane];
    for (o, s) in sources.iter().enumerate() {
        out[6 * plane + o] = width_m / WINDOW_SCALE_M;
        let Some(i) = *s else { continue };
        for c in 0..3 {
            out[c * plane + o] = obs.rgb[3 * i + c] as f32 / 255.0;
        }
        let d = obs.depth_m[i];
        if d > 0.0 && d.is_finite() {
            out[3 * plane + o] = ((d - z_ref) / RELATIVE_DEPTH_M).clamp(-3.0, 3.0);
            out[4 * plane + o] = 1.0;
        }
        out[5 * plane + o] = f32::from(u8::from(mask[i]));
    }
    out
}

/// The frame mask the head's mask logits (over `window`) mean, a pixel in where the bilinearly
/// sampled logit is positive, and its tight box (None: empty).
pub fn paste_mask(
    k: &Intrinsics,
    logits: &[f32],
    window: &Window,
) -> (Vec<bool>, Option<PixelRect>) {
    let (fw, fh) = (k.width as usize, k.height as usize);
    let mut mask = vec![false; fw * fh];
    let mut bbox: Option<PixelRect> = None;
    let scale = HEAD_SIZE as f32 / window.side;
    let u0 = window.x0.floor().max(0.0) as usize;
    let v0 = window.y0.floor().max(0.0) as usize;
    let u1 = ((window.x0 + window.side).ceil().max(0.0) as usize).min(fw);
    let v1 = ((window.y0 + window.side).ceil().max(0.0) as usize).min(fh);
    let n = HEAD_SIZE as f32;
    let within = |x: f32| (-0.5..=n - 0.5).contains(&x);
    // Each column's crop coordinate and left corner, found once; cells with no positive
    // corner skipped ([`near_any`]).
    let columns: Vec<(usize, f32, usize)> = (u0..u1)
        .map(|u| (u, (u as f32 + 0.5 - window.x0) * scale - 0.5))
        .filter(|&(_, x)| within(x))
        .map(|(u, x)| (u, x, lower_corner(x, HEAD_SIZE)))
        .collect();
    let positive = near_any(logits, HEAD_SIZE, HEAD_SIZE, |l| l > 0.0);
    for v in v0..v1 {
        let y = (v as f32 + 0.5 - window.y0) * scale - 0.5;
        if !within(y) {
            continue;
        }
        let row = lower_corner(y, HEAD_SIZE) * HEAD_SIZE;
        for &(u, x, x0) in &columns {
            if positive[row + x0] && bilinear(logits, HEAD_SIZE, HEAD_SIZE, x, y) > 0.0 {
                mask[v * fw + u] = true;
                let b = bbox.get_or_insert(PixelRect {
                    x0: u as u32,
                    y0: v as u32,
                    x1: u as u32 + 1,
                    y1: v as u32 + 1,
                });
                b.x0 = b.x0.min(u as u32);
                b.x1 = b.x1.max(u as u32 + 1);
                b.y1 = v as u32 + 1;
            }
        }
    }
    (mask, bbox)
}

fn softmax(logits: &[f32]) -> Vec<f32> {
    let mut p = logits.to_vec();
    crate::perception::proposals::net::softmax(&mut p);
    p
}

/// The proposal the head's `out` means for the crop `window` (None: background, or an empty
/// mask).
pub fn refined(k: &Intrinsics, out: &[f32], window: &Window) -> Option<Proposal> {
    let classes = softmax(&out[..CATEGORY_CHANNELS]);
    if classes[0] > BACKGROUND_MAX {
        return None;
    }
    let (mask, bbox) = paste_mask(k, &out[HEAD_MASK..], window);
    let bbox = bbox?;
    let object = 1.0 - classes[0];
    let mut category_probs = [0.0f32; 4];
    for (c, p) in category_probs.iter_mut().enumerate() {
        *p = classes[1 + c] / object.max(1e-6);
    }
    let best = (0..4)
        .max_by(|&a, &b| category_probs[a].total_cmp(&category_probs[b]))
        .expect("four categories");
    let colours = softmax(&out[HEAD_COLOUR..HEAD_FEATURE]);
    let mut colour_probs = [0.0f32; COLOUR_NAMES.len()];
    colour_probs.copy_from_slice(&colours);
    Some(Proposal {
        bbox,
        mask,
        category: Category::ALL[best],
        category_probs,
        score: object,
        colour_probs,
        feature: out[HEAD_FEATURE..HEAD_MASK].to_vec(),
    })
}

/// The proposals of a frame `width` pixels wide, in their order, less those that repeat a better
/// one (better: a higher score, then the larger): masks overlapping by more than
/// [`DUPLICATE_IOU`], or lying mostly ([`CONTAINED_SHARE`]) inside it (a fragment of it).
pub fn without_duplicates(mut proposals: Vec<Proposal>, width: usize) -> Vec<Proposal> {
    let areas: Vec<usize> = proposals.iter().map(Proposal::area).collect();
    let mut order: Vec<usize> = (0..proposals.len()).collect();
    order.sort_by(|&a, &b| {
        (proposals[b].score.total_cmp(&proposals[a].score)).then(areas[b].cmp(&areas[a]))
    });
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        let p = &proposals[i];
        let repeats = |q: &Proposal| {
            let (inter, in_q, in_p) =
                mask_overlap_in_boxes((&q.mask, &q.bbox), (&p.mask, &p.bbox), width);
            let union = (in_q + in_p - inter).max(1);
            inter as f64 / union as f64 > DUPLICATE_IOU
                || inter as f64 > CONTAINED_SHARE * in_p.max(1) as f64
        };
        if kept.iter().all(|&q| !repeats(&proposals[q])) {
            kept.push(i);
        }
    }
    kept.sort_unstable();
    let mut keep = vec![false; proposals.len()];
    kept.into_iter().for_each(|i| keep[i] = true);
    let mut flags = keep.into_iter();
    proposals.retain(|_| flags.next().expect("one flag per proposal"));
    proposals
}

/// The head network through ort.
pub struct ProposalHead {
    session: ort::session::Session,
    input: String,
    path: std::path::PathBuf,
}

impl ProposalHead {
    /// Loads the head at `path`.
    pub fn load(path: &std::path::Path) -> Result<ProposalHead, ModelError> {
        let session = load_session(path, &HEAD_CONTRACT)?;
        let input = session.inputs()[0].name().to_string();
        Ok(ProposalHead {
            session,
            input,
            path: path.to_path_buf(),
        })
    }

    /// The head's raw output for one crop input ([`head_input`]).
    pub fn run(&mut self, input: Vec<f32>) -> Result<Vec<f32>, StageError> {
        let path = self.path.clone();
        let fail = |why: String| StageError {
            stage: "proposal head",
            why: format!("{}: {why}", path.display()),
        };
        let shape = [1, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE];
        run_one_f32(&mut self.session, &self.input, shape, input).map_err(fail)
    }
}

/// The first stages of [`TwoStageProposals`]: the proposal network, and the model-free depth
/// surfaces, which draw opaque objects' outlines sharply but miss glass.
pub struct FirstStages {
    /// The proposal network.
    pub network: LearnedProposals,
    /// The depth surfaces.
    pub surfaces: DepthProposals,
}

/// What [`FirstStages`] found in one frame: the network's candidates, then the depth surfaces.
pub struct Candidates {
    /// Every candidate, the network's first.
    pub all: Vec<Proposal>,
    /// Where the depth surfaces start in `all`.
    pub first_surface: usize,
}

impl Candidates {
    /// The depth surfaces among the candidates.
    pub fn surfaces(&self) -> &[Proposal] {
        &self.all[self.first_surface..]
    }
}

impl FirstStages {
    /// Loads the proposal network from `first`.
    pub fn load(first: &std::path::Path) -> Result<FirstStages, ModelError> {
        Ok(FirstStages {
            network: LearnedProposals::load(first)?,
            surfaces: DepthProposals::default(),
        })
    }

    /// Every candidate both stages find in `obs`.
    pub fn candidates(&mut self, obs: &Observation) -> Result<Candidates, StageError> {
        let mut all = self.network.propose(obs)?;
        let first_surface = all.len();
        all.extend(self.surfaces.propose(obs)?);
        Ok(Candidates { all, first_surface })
    }

    /// Time per step of both stages.
    pub fn step_times(&self) -> StepTimes {
        self.network
            .step_times()
            .merged(&self.surfaces.step_times())
    }
}

/// The two-stage learned proposals: the candidates of the [`FirstStages`], each refined by the
/// head; background and duplicates dropped, and each opaque object's mask completed by its depth
/// surface ([`completed_by_outline`]).
pub struct TwoStageProposals {
    /// The first stages.
    pub first: FirstStages,
    /// The head.
    pub head: ProposalHead,
    /// Time per step of its own (the first stages keep theirs).
    pub times: StepTimes,
}

impl TwoStageProposals {
    /// Loads the proposal network from `first` and the head from `head`.
    pub fn load(
        first: &std::path::Path,
        head: &std::path::Path,
    ) -> Result<TwoStageProposals, ModelError> {
        Ok(TwoStageProposals {
            first: FirstStages::load(first)?,
            head: ProposalHead::load(head)?,
            times: StepTimes::default(),
        })
    }

    /// Loads both stages from their files in `models`.
    pub fn in_dir(models: &std::path::Path) -> Result<TwoStageProposals, ModelError> {
        TwoStageProposals::load(
            &models.join(crate::perception::proposals::net::PROPOSALS_FILE),
            &models.join(HEAD_FILE),
        )
    }
}

impl TwoStageProposals {
    /// `candidate` refined by the head; None if the head calls it background. Its score is the
    /// head's objectness times its [`agreement`] with the candidate.
    pub fn refine(
        &mut self,
        obs: &Observation,
        candidate: &Proposal,
    ) -> Result<Option<Proposal>, StageError> {
        let started = Instant::now();
        let window = Window::around(&candidate.bbox);
        let input = head_input(obs, &candidate.mask, &window);
        self.times.add("head: input", started);
        let started = Instant::now();
        let mut raw = self.head.run(input.clone())?;
        self.times.add("head: ONNX Runtime", started);
        if top_category_share(&raw) < MIRROR_BELOW {
            let started = Instant::now();
            let mirror = self.head.run(mirrored(input))?;
            self.times.add("head: ONNX Runtime, mirrored", started);
            for (a, b) in raw[..CATEGORY_CHANNELS].iter_mut().zip(&mirror) {
                *a = 0.5 * (*a + b);
            }
        }
        let started = Instant::now();
        let mut refined = refined(&obs.intrinsics, &raw, &window);
        if let Some(p) = refined.as_mut() {
            p.score *= agreement(candidate, p, obs.intrinsics.width as usize);
        }
        self.times.add("head: mask pasted, scored", started);
        Ok(refined)
    }
}

/// The head's most likely category's share of its object probability, from its output `out`.
fn top_category_share(out: &[f32]) -> f32 {
    softmax(&out[1..CATEGORY_CHANNELS])
        .into_iter()
        .fold(0.0, f32::max)
}

/// Mirrors crop planes left to right in place: every [`HEAD_SIZE`]-long row of `planes` (a head
/// input's channels, or a mask), reversed. Training's flips and the mirrored read are this one.
pub fn mirror_rows(planes: &mut [f32]) {
    planes
        .chunks_exact_mut(HEAD_SIZE)
        .for_each(|row| row.reverse());
}

/// A head input ([`head_input`]) mirrored left to right.
fn mirrored(mut input: Vec<f32>) -> Vec<f32> {
    mirror_rows(&mut input);
    input
}

/// Mask IoU of a candidate and the proposal the head made of it. The head's objectness
/// saturates near 1 for every object-like crop, but a candidate that spans two objects comes
/// back as one of them, and a fragment comes back as the whole: weighting the score by this
/// ranks the clean candidates first, so that the duplicate rule keeps them.
pub fn agreement(candidate: &Proposal, refined: &Proposal, width: usize) -> f32 {
    let a = (&candidate.mask[..], &candidate.bbox);
    mask_iou_in_boxes(a, (&refined.mask, &refined.bbox), width) as f32
}

/// The candidates less those that repeat an earlier one of the later sources (mask IoU above
/// [`SAME_CANDIDATE_IOU`]): the depth surfaces come last and outline opaque objects sharpest, so
/// they are kept first.
fn distinct(candidates: &[Proposal], width: usize) -> Vec<&Proposal> {
    let mut kept: Vec<&Proposal> = Vec::new();
    for p in candidates.iter().rev() {
        let iou = |q: &Proposal| mask_iou_in_boxes((&q.mask, &q.bbox), (&p.mask, &p.bbox), width);
        if kept.iter().all(|q| iou(q) <= SAME_CANDIDATE_IOU) {
            kept.push(p);
        }
    }
    kept
}

/// `p` with the pixels of the depth surface that overlaps it most added, where that surface is
/// the same object (mask IoU at least [`OUTLINE_SAME_IOU`]) and `p` is not glass: the head draws
/// its mask at [`HEAD_SIZE`]² and the paste back to full resolution rounds off an opaque
/// object's rim and a mug's handle, which its depth surface draws pixel for pixel.
pub fn completed_by_outline(mut p: Proposal, outlines: &[Proposal], width: usize) -> Proposal {
    if p.transparent() > 0.5 {
        return p;
    }
    let best = outlines
        .iter()
        .map(|o| {
            (
                mask_iou_in_boxes((&o.mask, &o.bbox), (&p.mask, &p.bbox), width),
                o,
            )
        })
        .max_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((iou, outline)) = best
        && iou >= OUTLINE_SAME_IOU
    {
        for i in outline.bbox.indices(width) {
            p.mask[i] |= outline.mask[i];
        }
        p.bbox = p.bbox.hull(&outline.bbox);
    }
    p
}

impl ProposalSource for TwoStageProposals {
    fn propose(&mut self, obs: &Observation) -> Result<Vec<Proposal>, StageError> {
        let width = obs.intrinsics.width as usize;
        let candidates = self.first.candidates(obs)?;
        let outlines = candidates.surfaces();
        let started = Instant::now();
        let distinct = distinct(&candidates.all, width);
        self.times.add("candidates: repeats dropped", started);
        let mut out = Vec::new();
        for p in distinct {
            out.extend(self.refine(obs, p)?);
        }
        let started = Instant::now();
        let kept = without_duplicates(out, width);
        self.times.add("duplicates dropped", started);
        let started = Instant::now();
        let kept: Vec<Proposal> = kept
            .into_iter()
            .map(|p| completed_by_outline(p, outlines, width))
            .collect();
        self.times.add("masks completed by depth outlines", started);
        let started = Instant::now();
        let named: Vec<Proposal> = kept
            .into_iter()
            .map(|p| with_seen_colour(p, obs.rgb, width))
            .collect();
        self.times.add("colours from the pixels", started);
        let started = Instant::now();
        let checked = named
            .into_iter()
            .filter(|p| !lies_flat_on_table(p, obs))
            .map(|p| with_shape_category(p, obs))
            .collect();
        self.times.add(
            "table patches dropped, categories checked by shape",
            started,
        );
        Ok(checked)
    }

    fn step_times(&self) -> StepTimes {
        self.first.step_times().merged(&self.times)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mirrored_crop_swaps_its_columns_in_every_channel_and_twice_is_itself() {
        let n = HEAD_SIZE * HEAD_SIZE;
        let input: Vec<f32> = (0..HEAD_CHANNELS * n).map(|i| i as f32).collect();
        let m = mirrored(input.clone());
        for c in [0, HEAD_CHANNELS - 1] {
            let row = c * n + 3 * HEAD_SIZE;
            assert_eq!(m[row], input[row + HEAD_SIZE - 1]);
            assert_eq!(m[row + HEAD_SIZE - 1], input[row]);
        }
        assert_eq!(mirrored(m), input);
    }

    #[test]
    fn the_category_share_ignores_the_background_logit() {
        let mut out = vec![0.0f32; HEAD_OUTPUTS];
        out[0] = 9.0;
        out[1] = 3.0_f32.ln();
        assert!((top_category_share(&out) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn a_window_around_a_box_is_square_centred_and_grown() {
        let w = Window::around(&PixelRect {
            x0: 100,
            y0: 200,
            x1: 140,
            y1: 280,
        });
        assert_eq!(w.side, 80.0 * WINDOW_GROWTH + WINDOW_MARGIN_PX);
        assert!((w.x0 + w.side / 2.0 - 120.0).abs() < 1e-4);
        assert!((w.y0 + w.side / 2.0 - 240.0).abs() < 1e-4);
    }

    #[test]
    fn a_mask_cut_into_a_crop_and_pasted_back_is_nearly_the_same() {
        let k = Intrinsics::D415_640X480;
        let (fw, fh) = (k.width as usize, k.height as usize);
        let mut mask = vec![false; fw * fh];
        for v in 150..250 {
            for u in 300..360 {
                mask[v * fw + u] = true;
            }
        }
        let window = Window::around(&PixelRect::of_mask(&mask, &k).unwrap());
        let logits: Vec<f32> = window
            .sources(&k)
            .iter()
            .map(|s| {
                if s.is_some_and(|i| mask[i]) {
                    5.0
                } else {
                    -5.0
                }
            })
            .collect();
        let (back, bbox) = paste_mask(&k, &logits, &window);
        assert_eq!(bbox, PixelRect::of_mask(&back, &k));
        let iou = crate::metrics::mask_iou(&mask, &back);
        assert!(iou > 0.93, "{iou}");
    }

    #[test]
    fn background_is_dropped_and_an_object_keeps_its_class_and_colour() {
        let k = Intrinsics::D415_640X480;
        let window = Window {
            x0: 100.0,
            y0: 100.0,
            side: 96.0,
        };
        let mut out = vec![0.0f32; HEAD_OUTPUTS];
        out[0] = 4.0;
        assert!(refined(&k, &out, &window).is_none());
        out[0] = -4.0;
        out[1 + 2] = 4.0; // Category::ALL[2]
        out[HEAD_COLOUR + 5] = 6.0;
        for j in 10..30 {
            for i in 12..36 {
                out[HEAD_MASK + j * HEAD_SIZE + i] = 3.0;
            }
        }
        for v in out[HEAD_MASK..].iter_mut().filter(|v| **v == 0.0) {
            *v = -3.0;
        }
        let p = refined(&k, &out, &window).unwrap();
        assert_eq!(p.category, Category::ALL[2]);
        assert_eq!(p.colour(), COLOUR_NAMES[5]);
        assert!(p.score > 0.9);
        // 24 × 20 crop pixels of 2 × 2 frame pixels.
        assert!(
            (p.area() as f64 - 1920.0).abs() < 1920.0 * 0.1,
            "{}",
            p.area()
        );
    }

    #[test]
    fn of_two_overlapping_proposals_the_better_one_stays() {
        let k = Intrinsics::D415_640X480;
        let window = Window {
            x0: 100.0,
            y0: 100.0,
            side: 96.0,
        };
        let mut out = vec![-3.0f32; HEAD_OUTPUTS];
        out[1] = 3.0;
        for v in out[HEAD_MASK..].iter_mut() {
            *v = 2.0;
        }
        let mut strong = refined(&k, &out, &window).unwrap();
        let mut weak = strong.clone();
        strong.score = 0.9;
        weak.score = 0.6;
        let kept = without_duplicates(vec![weak, strong], k.width as usize);
        assert_eq!(kept.len(), 1);
        assert_eq!(kept[0].score, 0.9);
    }

    /// A proposal covering the pixel rectangle [x0, x1) × [y0, y1) of the D415 frame.
    fn rectangle(x0: u32, y0: u32, x1: u32, y1: u32) -> Proposal {
        let k = Intrinsics::D415_640X480;
        let w = k.width as usize;
        let mask = (0..w * k.height as usize)
            .map(|i| {
                let (u, v) = ((i % w) as u32, (i / w) as u32);
                (x0..x1).contains(&u) && (y0..y1).contains(&v)
            })
            .collect();
        Proposal {
            bbox: PixelRect { x0, y0, x1, y1 },
            mask,
            category: Category::Bottle,
            category_probs: [1.0, 0.0, 0.0, 0.0],
            score: 1.0,
            colour_probs: [0.0; COLOUR_NAMES.len()],
            feature: Vec::new(),
        }
    }

    #[test]
    fn a_candidate_spanning_two_objects_agrees_less_than_a_clean_one() {
        let w = Intrinsics::D415_640X480.width as usize;
        let can = rectangle(200, 200, 240, 280);
        let clean_candidate = rectangle(201, 200, 240, 281);
        let spanning_candidate = rectangle(120, 200, 240, 300);
        let clean = agreement(&clean_candidate, &can, w);
        let spanning = agreement(&spanning_candidate, &can, w);
        assert!(clean > 0.95, "{clean}");
        assert!(spanning < 0.3, "{spanning}");
    }

    #[test]
    fn a_fragment_inside_an_equally_sure_proposal_is_dropped_and_a_neighbour_is_not() {
        let w = Intrinsics::D415_640X480.width as usize;
        let proposal = rectangle;
        let whole = proposal(100, 100, 140, 300);
        let neck = proposal(105, 100, 135, 150);
        let neighbour = proposal(150, 100, 190, 300);
        let kept = without_duplicates(vec![neck, whole.clone(), neighbour.clone()], w);
        assert_eq!(kept, vec![whole, neighbour]);
    }

    #[test]
    fn a_mask_gains_its_own_surface_s_rim_and_not_a_neighbour_or_a_glass_one() {
        let w = Intrinsics::D415_640X480.width as usize;
        let drawn = rectangle(101, 101, 139, 199);
        let surface = rectangle(100, 100, 140, 200);
        let neighbour = rectangle(120, 100, 160, 200);
        let outlines = [neighbour.clone(), surface.clone()];
        let completed = completed_by_outline(drawn.clone(), &outlines, w);
        assert_eq!(completed.mask, surface.mask);
        assert_eq!(completed.bbox, surface.bbox);
        let alone = completed_by_outline(drawn.clone(), &[neighbour], w);
        assert_eq!(alone, drawn);
        let mut glass = drawn.clone();
        *glass.colour_probs.last_mut().unwrap() = 1.0;
        assert_eq!(completed_by_outline(glass.clone(), &outlines, w), glass);
    }
}
