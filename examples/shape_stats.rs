//! The shapes `perception::proposals::shape` measures, on the true masks of a rendered dataset: per
//! category, how many it measures, the spread of the top band's width over the middle band's,
//! the shares at or under `NECKED_AT_MOST` and at or over `NECKLESS_FROM`, the tallest measured
//! top, and how often an instance's own category is ruled out. The shape module's figures come
//! from `cargo run --release --example shape_stats -- out/train-data`.

use langgrasp::dataset::render::observation;
use langgrasp::dataset::render::{image_count, load_image, load_rgb};
use langgrasp::objects::{COLOUR_NAMES, Category};
use langgrasp::perception::proposals::category_slot;
use langgrasp::perception::proposals::shape::{
    NECKED_AT_MOST, NECKLESS_FROM, Shape, rules_out, shape_of,
};
use langgrasp::perception::stages::Proposal;
use langgrasp::stats::quantile;
use std::path::PathBuf;

fn main() {
    let Some(dir) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: shape_stats DATASET_DIR (a `langgrasp dataset` folder)");
        std::process::exit(2);
    };
    let mut shapes: [Vec<Shape>; 4] = Default::default();
    let mut seen = [0usize; 4];
    for i in 0..image_count(&dir) {
        let (image, rgb) = match (load_image(&dir, i), load_rgb(&dir, i)) {
            (Ok(image), Ok(rgb)) => (image, rgb),
            (Err(e), _) | (_, Err(e)) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        };
        let obs = observation(&image.meta, &image, &rgb);
        for (inst, mask, bbox) in image.evaluable() {
            let slot = category_slot(inst.category);
            seen[slot] += 1;
            let truth = Proposal {
                bbox,
                mask,
                category: inst.category,
                category_probs: [0.25; 4],
                score: 1.0,
                colour_probs: [0.0; COLOUR_NAMES.len()],
                feature: Vec::new(),
            };
            shapes[slot].extend(shape_of(&obs, &truth));
        }
    }
    println!(
        "category  seen  measured  top/middle q0 q1 q5 q50 q95  <= {NECKED_AT_MOST}  >= {NECKLESS_FROM}  tallest  own ruled out"
    );
    for c in Category::ALL {
        let s = &shapes[category_slot(c)];
        let mut ratios: Vec<f64> = s.iter().filter_map(|s| s.top_to_middle).collect();
        let qs: Vec<String> = [0.0, 0.01, 0.05, 0.5, 0.95]
            .iter()
            .map(|&q| match ratios.is_empty() {
                true => "-".into(),
                false => format!("{:.2}", quantile(&mut ratios, q)),
            })
            .collect();
        let share = |keep: &dyn Fn(f64) -> bool| {
            100.0 * ratios.iter().filter(|&&r| keep(r)).count() as f64 / ratios.len().max(1) as f64
        };
        println!(
            "{:<8} {:>5} {:>9}  {}  {:>5.1}%  {:>5.1}%  {:.4} m  {}",
            c.name(),
            seen[category_slot(c)],
            s.len(),
            qs.join(" "),
            share(&|r| r <= NECKED_AT_MOST),
            share(&|r| r >= NECKLESS_FROM),
            s.iter().map(|s| s.height).fold(0.0, f64::max),
            s.iter().filter(|s| rules_out(s, c)).count()
        );
    }
}
