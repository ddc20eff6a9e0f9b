//! The proposal stage scored on rendered images: per category box AP50, mask AP50 and AP75,
//! recall of the well-visible instances, mask IoU of the matched ones, false positives per
//! image, and the category and colour accuracy of the matched ones (`langgrasp
//! eval-proposals`).

use super::evaluate::EvaluateError;
use super::render::{ImageMeta, LoadedImage, image_count, load_image, load_rgb, observation};
use crate::geometry::PixelRect;
use crate::metrics::detection::MATCH_IOU;
use crate::metrics::detection::{Matched, average_precision, box_iou, match_detections};
use crate::metrics::mask_iou;
use crate::objects::{Category, Library};
use crate::perception::proposals::ProposalStage;
use crate::perception::stages::Observation;
use crate::perception::stages::{LabelledInstance, Proposal};
use std::collections::BTreeMap;
use std::path::Path;

/// An instance must be found (counts toward recall and AP) when at least this much of it is
/// seen (`InstanceMeta::seen_fraction`: neither covered, by objects or the robot, nor cut off
/// by the frame's border); less visible instances are "ignore" regions (COCO's crowd rule).
pub const MUST_FIND_VISIBLE: f64 = 0.6;

/// The figures of one category, or of all (`"all"`: AP is the mean over categories).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ProposalScores {
    /// Box AP at IoU 0.5, percent (`null` with nothing to find).
    pub box_ap50: Option<f64>,
    /// Mask AP at IoU 0.5, percent.
    pub mask_ap50: Option<f64>,
    /// Mask AP at IoU 0.75, percent.
    pub mask_ap75: Option<f64>,
    /// Share of the instances to find that a proposal matches at mask IoU 0.5, percent.
    pub recall50: Option<f64>,
    /// Mean mask IoU of the matched instances, 0–1.
    pub mean_mask_iou: Option<f64>,
    /// Proposals (of this predicted category) matching no instance, per image.
    pub fp_per_image: f64,
    /// Matched instances given their true category, percent.
    pub category_acc: Option<f64>,
    /// Matched instances given their library colour name, percent.
    pub colour_acc: Option<f64>,
    /// Instances to find.
    pub instances: usize,
}

/// One instance to find, as a line of `--dump`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TruthResult {
    /// Image index.
    pub image: usize,
    /// Library id.
    pub object: String,
    /// Category.
    pub category: Category,
    /// Colour name.
    pub colour: String,
    /// How much of it the camera sees (`InstanceMeta::seen_fraction`).
    pub seen_fraction: f64,
    /// Mask IoU of the matching proposal (class-agnostic, ≥ 0.5), `null` if none.
    pub mask_iou: Option<f64>,
    /// The matching proposal's category.
    pub predicted_category: Option<Category>,
    /// The matching proposal's colour.
    pub predicted_colour: Option<String>,
}

/// A whole evaluation.
#[derive(Clone, Debug)]
pub struct ProposalEvaluation {
    /// `"all"` and one entry per category.
    pub report: BTreeMap<String, ProposalScores>,
    /// Every instance to find.
    pub results: Vec<TruthResult>,
    /// Wall time of each frame's proposals, the table's measurement included, seconds.
    pub frame_s: Vec<f64>,
    /// Wall time of each frame's table measurement ([`crate::perception::table`]), which every
    /// stage's observation carries, seconds.
    pub table_s: Vec<f64>,
    /// Frames the stage failed on (image index, why); they score as frames with no proposals.
    pub failed: Vec<(usize, String)>,
}

/// Scores `stage` on the first `images` images (all when `None`) of `dir`, calling
/// `on_image` after each; with `overlays`, draws each frame's proposals and misses there
/// ([`overlay`], `overlay_NNNNNN.png`).
pub fn evaluate_proposals(
    stage: &mut ProposalStage,
    dir: &Path,
    library_dir: &Path,
    images: Option<usize>,
    overlays: Option<&Path>,
    on_image: &dyn Fn(),
) -> Result<ProposalEvaluation, EvaluateError> {
    let available = image_count(dir);
    if available == 0 {
        return Err(EvaluateError::NoImages(dir.to_path_buf()));
    }
    let library = Library::load(library_dir).map_err(|e| EvaluateError::Library(e.to_string()))?;
    let n = images.unwrap_or(usize::MAX).min(available);
    let mut frames = Vec::new();
    let mut frame_s = Vec::new();
    let mut table_s = Vec::new();
    let mut failed = Vec::new();
    for index in 0..n {
        let image = load_image(dir, index)?;
        let rgb = load_rgb(dir, index)?;
        let labels = labels_of(&image.meta, &library, library_dir)?;
        let started = std::time::Instant::now();
        let obs = observation(&image.meta, &image, &rgb);
        table_s.push(started.elapsed().as_secs_f64());
        let proposals = stage
            .propose(&obs, &image.instances, &labels)
            .unwrap_or_else(|e| {
                failed.push((index, e.to_string()));
                Vec::new()
            });
        frame_s.push(started.elapsed().as_secs_f64());
        let truths = truths_of(&image, labels);
        let frame = Frame {
            index,
            truths,
            proposals,
        };
        if let Some(folder) = overlays {
            write_overlay(folder, &frame, &obs)?;
        }
        frames.push(frame);
        on_image();
    }
    Ok(ProposalEvaluation {
        report: report(&frames),
        results: frames.iter().flat_map(truth_results).collect(),
        frame_s,
        table_s,
        failed,
    })
}

/// Palette of the proposals' tints, in turn.
const TINTS: [[u8; 3]; 6] = [
    [0, 200, 255],
    [255, 200, 0],
    [120, 255, 80],
    [255, 90, 220],
    [160, 120, 255],
    [255, 150, 80],
];
/// Missed instances are outlined in this colour.
const MISSED: [u8; 3] = [255, 30, 30];

/// A frame with its proposals drawn for a person: each mask tinted, its box outlined and
/// labelled (category, colour, score; "FP" where it matches nothing), and every instance to find
/// that no proposal matched outlined in red with "MISSED".
fn overlay(frame: &Frame, obs: &Observation) -> crate::imaging::Canvas {
    let k = &obs.intrinsics;
    let mut c = crate::imaging::Canvas {
        width: k.width,
        height: k.height,
        rgb: obs.rgb.iter().map(|&v| v / 2 + 20).collect(),
    };
    let (matches, _) = agnostic_matches(frame);
    let matched: Vec<usize> = matches.iter().flatten().map(|(d, _)| *d).collect();
    for (i, p) in frame.proposals.iter().enumerate() {
        let tint = TINTS[i % TINTS.len()];
        for (px, _) in p.mask.iter().enumerate().filter(|(_, m)| **m) {
            let o = &mut c.rgb[3 * px..3 * px + 3];
            for ch in 0..3 {
                o[ch] = ((o[ch] as u16 + tint[ch] as u16) / 2) as u8;
            }
        }
        let b = p.bbox;
        c.outline(
            (b.x0 as f64, b.y0 as f64),
            (b.x1 as f64, b.y1 as f64),
            1,
            tint,
        );
        let fp = if matched.contains(&i) { "" } else { " FP" };
        let label = format!("{} {} {:.2}{fp}", p.category.name(), p.colour(), p.score);
        c.text(b.x0, b.y0.saturating_sub(9), 1, &label, tint);
    }
    for (t, m) in frame.truths.iter().zip(&matches) {
        if m.is_none() && !t.ignored() {
            let b = t.bbox;
            c.outline(
                (b.x0 as f64, b.y0 as f64),
                (b.x1 as f64, b.y1 as f64),
                2,
                MISSED,
            );
            let label = format!("MISSED {}", t.label.category.name());
            c.text(b.x0, (b.y1 + 2).min(k.height - 8), 1, &label, MISSED);
        }
    }
    c
}

fn write_overlay(folder: &Path, frame: &Frame, obs: &Observation) -> Result<(), EvaluateError> {
    let path = folder.join(format!("overlay_{:06}.png", frame.index));
    let fail = |why: String| EvaluateError::Write {
        path: path.clone(),
        why,
    };
    std::fs::create_dir_all(folder).map_err(|e| fail(e.to_string()))?;
    let c = overlay(frame, obs);
    crate::imaging::write_rgb_png(&path, c.width, c.height, &c.rgb).map_err(|e| fail(e.to_string()))
}

/// The labels of an image's instances: category, and the colour name from the library.
pub fn labels_of(
    meta: &ImageMeta,
    library: &Library,
    library_dir: &Path,
) -> Result<Vec<LabelledInstance>, EvaluateError> {
    meta.instances
        .iter()
        .map(|inst| {
            let record = library
                .get(&inst.object, library_dir)
                .map_err(|e| EvaluateError::Library(e.to_string()))?;
            Ok(LabelledInstance {
                index: inst.index,
                category: inst.category,
                colour: record.colour.name.clone(),
            })
        })
        .collect()
}

/// One instance of a frame with its truth.
struct Truth {
    object: String,
    label: LabelledInstance,
    seen_fraction: f64,
    mask: Vec<bool>,
    bbox: PixelRect,
}

impl Truth {
    fn ignored(&self) -> bool {
        self.seen_fraction < MUST_FIND_VISIBLE
    }
}

/// One evaluated frame: its instances and the stage's proposals.
struct Frame {
    index: usize,
    truths: Vec<Truth>,
    proposals: Vec<Proposal>,
}

fn truths_of(image: &LoadedImage, labels: Vec<LabelledInstance>) -> Vec<Truth> {
    image
        .meta
        .instances
        .iter()
        .zip(labels)
        .filter_map(|(inst, label)| {
            let [x0, y0, x1, y1] = inst.bbox?;
            let mask = image.instances.iter().map(|&v| v == inst.index).collect();
            Some(Truth {
                object: inst.object.clone(),
                label,
                seen_fraction: inst.seen_fraction,
                mask,
                bbox: PixelRect { x0, y0, x1, y1 },
            })
        })
        .collect()
}

/// Proposal indices of `frame`, highest score first (ties in order).
fn by_score(proposals: &[Proposal], keep: impl Fn(&Proposal) -> bool) -> Vec<usize> {
    let mut order: Vec<usize> = (0..proposals.len())
        .filter(|&i| keep(&proposals[i]))
        .collect();
    order.sort_by(|&a, &b| proposals[b].score.total_cmp(&proposals[a].score));
    order
}

/// Class-agnostic matches at mask IoU [`MATCH_IOU`]: per truth its proposal and IoU.
fn agnostic_matches(frame: &Frame) -> (Vec<Option<(usize, f64)>>, usize) {
    let ignored: Vec<bool> = frame.truths.iter().map(Truth::ignored).collect();
    let order = by_score(&frame.proposals, |_| true);
    let iou = |d: usize, t: usize| mask_iou(&frame.proposals[d].mask, &frame.truths[t].mask);
    let matches = match_detections(&order, frame.truths.len(), &ignored, MATCH_IOU, iou);
    let mut per_truth = vec![None; frame.truths.len()];
    let mut false_positives = 0;
    for (d, m) in matches {
        match m {
            Matched::Truth(t) => per_truth[t] = Some((d, iou(d, t))),
            Matched::Ignored => {}
            Matched::False => false_positives += 1,
        }
    }
    (per_truth, false_positives)
}

fn truth_results(frame: &Frame) -> Vec<TruthResult> {
    let (matches, _) = agnostic_matches(frame);
    frame
        .truths
        .iter()
        .zip(matches)
        .filter(|(t, _)| !t.ignored())
        .map(|(t, m)| TruthResult {
            image: frame.index,
            object: t.object.clone(),
            category: t.label.category,
            colour: t.label.colour.clone(),
            seen_fraction: t.seen_fraction,
            mask_iou: m.map(|(_, iou)| iou),
            predicted_category: m.map(|(d, _)| frame.proposals[d].category),
            predicted_colour: m.map(|(d, _)| frame.proposals[d].colour().to_string()),
        })
        .collect()
}

/// AP of the proposals called `category` against its instances, with `iou` and `threshold`.
fn category_ap(
    frames: &[Frame],
    category: Category,
    threshold: f64,
    iou: impl Fn(&Proposal, &Truth) -> f64,
) -> Option<f64> {
    let mut detections = Vec::new();
    let mut to_find = 0;
    for f in frames {
        let truths: Vec<&Truth> = f
            .truths
            .iter()
            .filter(|t| t.label.category == category)
            .collect();
        let ignored: Vec<bool> = truths.iter().map(|t| t.ignored()).collect();
        to_find += ignored.iter().filter(|i| !**i).count();
        let order = by_score(&f.proposals, |p| p.category == category);
        let matches = match_detections(&order, truths.len(), &ignored, threshold, |d, t| {
            iou(&f.proposals[d], truths[t])
        });
        for (d, m) in matches {
            match m {
                Matched::Truth(_) => detections.push((f.proposals[d].score, true)),
                Matched::False => detections.push((f.proposals[d].score, false)),
                Matched::Ignored => {}
            }
        }
    }
    average_precision(&detections, to_find)
}

fn percent(hits: usize, of: usize) -> Option<f64> {
    (of > 0).then(|| 100.0 * hits as f64 / of as f64)
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn scores_for(frames: &[Frame], category: Option<Category>) -> ProposalScores {
    let in_scope = |c: Category| category.is_none_or(|k| k == c);
    let (mut found, mut to_find, mut ious) = (0, 0, Vec::new());
    let (mut right_category, mut right_colour, mut false_positives) = (0, 0, 0);
    for f in frames {
        let (matches, _) = agnostic_matches(f);
        for (t, m) in f.truths.iter().zip(&matches) {
            if t.ignored() || !in_scope(t.label.category) {
                continue;
            }
            to_find += 1;
            if let Some((d, iou)) = m {
                found += 1;
                ious.push(*iou);
                let p = &f.proposals[*d];
                right_category += usize::from(p.category == t.label.category);
                right_colour += usize::from(p.colour() == t.label.colour);
            }
        }
        let matched: Vec<usize> = matches.iter().flatten().map(|(d, _)| *d).collect();
        false_positives += f
            .proposals
            .iter()
            .enumerate()
            .filter(|(i, p)| in_scope(p.category) && !matched.contains(i))
            .filter(|(_, p)| {
                // A proposal on an ignored instance is not false.
                !f.truths
                    .iter()
                    .any(|t| t.ignored() && mask_iou(&p.mask, &t.mask) >= MATCH_IOU)
            })
            .count();
    }
    let ap = |threshold: f64, masks: bool| -> Option<f64> {
        let per: Vec<f64> = Category::ALL
            .into_iter()
            .filter(|&c| in_scope(c))
            .filter_map(|c| {
                category_ap(frames, c, threshold, |p, t| {
                    if masks {
                        mask_iou(&p.mask, &t.mask)
                    } else {
                        box_iou(&p.bbox, &t.bbox)
                    }
                })
            })
            .collect();
        mean(&per)
    };
    ProposalScores {
        box_ap50: ap(0.5, false),
        mask_ap50: ap(0.5, true),
        mask_ap75: ap(0.75, true),
        recall50: percent(found, to_find),
        mean_mask_iou: mean(&ious),
        fp_per_image: false_positives as f64 / frames.len().max(1) as f64,
        category_acc: percent(right_category, found),
        colour_acc: percent(right_colour, found),
        instances: to_find,
    }
}

fn report(frames: &[Frame]) -> BTreeMap<String, ProposalScores> {
    let mut out = BTreeMap::new();
    out.insert("all".to_string(), scores_for(frames, None));
    for c in Category::ALL {
        out.insert(c.name().to_string(), scores_for(frames, Some(c)));
    }
    out
}

/// The report as a Markdown table, one row per category and one for all.
pub fn table(report: &BTreeMap<String, ProposalScores>) -> String {
    let f = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.1}"));
    let mut out = String::from(
        "| category | instances | box AP50 | mask AP50 | mask AP75 | recall50 | mean mask IoU | FP/image | category acc | colour acc |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let rows = Category::ALL.iter().map(|c| c.name()).chain(["all"]);
    for name in rows {
        let Some(s) = report.get(name) else { continue };
        out += &format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {:.2} | {} | {} |\n",
            s.instances,
            f(s.box_ap50),
            f(s.mask_ap50),
            f(s.mask_ap75),
            f(s.recall50),
            s.mean_mask_iou
                .map_or("—".to_string(), |x| format!("{x:.3}")),
            s.fp_per_image,
            f(s.category_acc),
            f(s.colour_acc),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CameraPose, Intrinsics, Point3};

    fn square(k: &Intrinsics, r: PixelRect) -> Vec<bool> {
        (0..(k.width * k.height) as usize)
            .map(|i| r.contains(i as u32 % k.width, i as u32 / k.width))
            .collect()
    }

    #[test]
    fn an_overlay_tints_a_found_object_and_outlines_a_missed_one_in_red() {
        let k = Intrinsics::D415_640X480;
        let found = PixelRect {
            x0: 100,
            y0: 100,
            x1: 160,
            y1: 180,
        };
        let missed = PixelRect {
            x0: 400,
            y0: 200,
            x1: 460,
            y1: 260,
        };
        let truth = |r: PixelRect, index| Truth {
            object: "mug_bench_01".into(),
            label: LabelledInstance {
                index,
                category: Category::Mug,
                colour: "red".into(),
            },
            seen_fraction: 1.0,
            mask: square(&k, r),
            bbox: r,
        };
        let proposal = Proposal {
            bbox: found,
            mask: square(&k, found),
            category: Category::Mug,
            category_probs: [0.0, 0.0, 1.0, 0.0],
            score: 0.9,
            colour_probs: [0.0; crate::objects::COLOUR_NAMES.len()],
            feature: Vec::new(),
        };
        let frame = Frame {
            index: 0,
            truths: vec![truth(found, 1), truth(missed, 2)],
            proposals: vec![proposal],
        };
        let rgb = vec![100u8; (3 * k.width * k.height) as usize];
        let obs = Observation {
            rgb: &rgb,
            depth_m: &[],
            intrinsics: k,
            camera: CameraPose::looking_at(Point3::origin(), Point3::new(0.0, 0.0, 1.0)),
            instruction: "",
            table: None,
        };
        let c = overlay(&frame, &obs);
        let at = |u: u32, v: u32| {
            let i = 3 * (v * k.width + u) as usize;
            [c.rgb[i], c.rgb[i + 1], c.rgb[i + 2]]
        };
        // Inside the found mask: the dimmed grey mixed with the first tint.
        assert_eq!(at(130, 150), [35, 135, 162]);
        // Outside everything: dimmed only.
        assert_eq!(at(300, 400), [70, 70, 70]);
        // The missed instance's outline.
        assert_eq!(at(430, 200), MISSED);
    }
}
