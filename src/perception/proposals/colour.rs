//! An object's colour name from the pixels the camera shows of it: each pixel is named by the
//! library colour that, dimmed or brightened by the light, comes closest to it in CIELAB (the
//! differences a person sees), and the name most of the object's pixels take is the object's.
//!
//! Why the pixels name an object's hue rather than the networks: both networks had learned
//! each training instance's look, and on an unseen blue bottle with yellow stripes they
//! answered "gray", "black" or "purple" (17 of 17 times on 150 renders of seed 3). A pattern's
//! second colour covers less of the body than the first (the library's stripes are the even
//! bands of an odd number, a two-tone's upper part is 45% of the height and, on a bottle,
//! narrower), so the plurality of pixels names the main colour. White, gray and black are
//! left to the network ([`with_seen_colour`]); the model-free depth baseline, which has none,
//! takes the vote for every colour.
//!
//! Why CIELAB and not RGB: nearest in RGB, a red turned 8° toward orange, which a person still
//! calls red, was named orange (3 of 12 renders right under the robustness suite's
//! `object-look` level 1; 12 of 12 in CIELAB, `tests/colour.rs`). CIELAB's distances follow
//! what people call the same colour. What neither tells apart is a dark yellow from a brown:
//! with the light's dimming unknown, a brown turned toward yellow is named yellow.

use std::sync::OnceLock;

use crate::objects::{COLOUR_NAMES, COLOURS, delta_e, to_lab};
use crate::perception::stages::Proposal;

/// How much the light can dim (first) or brighten (second) a colour: a pixel is compared with
/// each library colour at [`SHADE_STEPS`] factors evenly over this range. Chosen on 150
/// benchmark renders of seed 2 with distances in RGB (opaque bottles 93.5% right with a floor
/// of 0.35, 95.3% with any floor from 0.1 to 0.25; the ceiling made no difference from 1.3 to
/// 2.0), and kept for CIELAB.
pub const SHADE_RANGE: (f64, f64) = (0.2, 1.3);

/// Shade factors per library colour over [`SHADE_RANGE`] (0.05 apart).
const SHADE_STEPS: usize = 23;

/// The library colours that are no hue.
pub const ACHROMATIC: [&str; 3] = ["white", "gray", "black"];

/// Bits kept of each 8-bit channel in the lookup table of pixel names.
const TABLE_BITS: u32 = 5;

/// Every library colour at each of [`SHADE_STEPS`] shades, in CIELAB: (index in [`COLOURS`],
/// Lab).
fn shades() -> &'static [(usize, [f64; 3])] {
    static SHADES: OnceLock<Vec<(usize, [f64; 3])>> = OnceLock::new();
    SHADES.get_or_init(|| {
        let (lo, hi) = SHADE_RANGE;
        COLOURS
            .iter()
            .enumerate()
            .flat_map(|(i, (_, rgb))| {
                (0..SHADE_STEPS).map(move |s| {
                    let k = lo + (hi - lo) * s as f64 / (SHADE_STEPS - 1) as f64;
                    (i, to_lab(rgb.map(|c| (k * c).min(1.0))))
                })
            })
            .collect()
    })
}

/// The index in [`COLOURS`] of the colour that, at one of its shades over [`SHADE_RANGE`], is
/// nearest to `rgb` (0–1 sRGB) in CIELAB.
pub fn shaded_nearest(rgb: [f64; 3]) -> usize {
    let lab = to_lab(rgb);
    shades()
        .iter()
        .map(|(i, shade)| (*i, delta_e(&lab, shade)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i)
}

/// [`shaded_nearest`] of every RGB8 value, at [`TABLE_BITS`] per channel (a bin's centre).
fn table() -> &'static [u8] {
    static TABLE: OnceLock<Vec<u8>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let bins = 1usize << TABLE_BITS;
        let centre = |b: usize| ((b << (8 - TABLE_BITS)) as f64 + 3.5) / 255.0;
        (0..bins * bins * bins)
            .map(|i| {
                let rgb = [
                    centre(i / (bins * bins)),
                    centre(i / bins % bins),
                    centre(i % bins),
                ];
                shaded_nearest(rgb) as u8
            })
            .collect()
    })
}

/// The name of one RGB8 pixel, an index in [`COLOURS`].
fn pixel_name(table: &[u8], p: &[u8]) -> usize {
    let shift = 8 - TABLE_BITS;
    let [r, g, b] = [p[0], p[1], p[2]].map(|c| (c >> shift) as usize);
    table[(r << (2 * TABLE_BITS)) | (g << TABLE_BITS) | b] as usize
}

/// The index in [`COLOURS`] that most of `pixels` (indices into the row-major RGB8 `rgb`)
/// take; `None` when there are none.
pub fn colour_of_pixels(rgb: &[u8], pixels: impl IntoIterator<Item = usize>) -> Option<usize> {
    let table = table();
    let mut votes = [0usize; COLOURS.len()];
    let mut any = false;
    for i in pixels {
        votes[pixel_name(table, &rgb[3 * i..3 * i + 3])] += 1;
        any = true;
    }
    // The first of equal counts, so that the answer does not hang on iteration order.
    any.then(|| {
        (0..votes.len())
            .rev()
            .max_by_key(|&c| votes[c])
            .expect("eleven colours")
    })
}

/// `p` with its colour named by its pixels in the row-major RGB8 frame `rgb` `width` pixels
/// wide when they name a hue: the network's probability of glass is kept and the rest goes to
/// the pixels' name. Left to the network: what it calls clear glass (whose pixels show what
/// lies behind it), and white, gray and black, which differ in brightness alone, so that a
/// gray in full light and a white in shade give the same pixels.
pub fn with_seen_colour(mut p: Proposal, rgb: &[u8], width: usize) -> Proposal {
    let glass = COLOUR_NAMES.len() - 1;
    if p.colour() == COLOUR_NAMES[glass] {
        return p;
    }
    let pixels = p.bbox.indices(width).filter(|&i| p.mask[i]);
    if let Some(c) = colour_of_pixels(rgb, pixels).filter(|&c| !ACHROMATIC.contains(&COLOURS[c].0))
    {
        let clear = p.transparent();
        p.colour_probs = [0.0; COLOUR_NAMES.len()];
        p.colour_probs[c] = 1.0 - clear;
        p.colour_probs[glass] = clear;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn index(name: &str) -> usize {
        crate::objects::colour_index(name).expect("a library colour")
    }

    fn rgb8(rgb: [f64; 3], k: f64) -> [u8; 3] {
        rgb.map(|c| (c * k * 255.0).round().clamp(0.0, 255.0) as u8)
    }

    #[test]
    fn every_hue_keeps_its_name_in_shade_and_in_light() {
        let table = table();
        for (i, (name, rgb)) in COLOURS.iter().enumerate() {
            if ACHROMATIC.contains(name) {
                continue;
            }
            for k in [0.5, 0.8, 1.0, 1.05] {
                assert_eq!(pixel_name(table, &rgb8(*rgb, k)), i, "{name} at {k}");
            }
        }
    }

    fn proposal(rgb: &[u8], network: &str, glass: f32) -> Proposal {
        let n = rgb.len() / 3;
        let mut colour_probs = [0.0; COLOUR_NAMES.len()];
        colour_probs[crate::objects::colour_index(network).expect("a colour")] = 1.0 - glass;
        colour_probs[COLOUR_NAMES.len() - 1] = glass;
        Proposal {
            bbox: crate::geometry::PixelRect {
                x0: 0,
                y0: 0,
                x1: n as u32,
                y1: 1,
            },
            mask: vec![true; n],
            category: crate::objects::Category::Bottle,
            category_probs: [1.0, 0.0, 0.0, 0.0],
            score: 1.0,
            colour_probs,
            feature: Vec::new(),
        }
    }

    #[test]
    fn a_hue_the_pixels_show_replaces_the_networks_name_but_brightness_alone_does_not() {
        let blue: Vec<u8> = (0..20)
            .flat_map(|_| rgb8(COLOURS[index("blue")].1, 0.7))
            .collect();
        let p = with_seen_colour(proposal(&blue, "gray", 0.25), &blue, 20);
        assert_eq!(p.colour(), "blue");
        assert!((p.transparent() - 0.25).abs() < 1e-6);
        let gray: Vec<u8> = (0..20)
            .flat_map(|_| rgb8(COLOURS[index("gray")].1, 0.7))
            .collect();
        assert_eq!(
            with_seen_colour(proposal(&gray, "white", 0.0), &gray, 20).colour(),
            "white"
        );
        let glass = with_seen_colour(proposal(&blue, "transparent", 0.9), &blue, 20);
        assert_eq!(glass.colour(), "transparent");
    }

    #[test]
    fn the_main_colour_of_a_striped_body_outvotes_its_stripes() {
        let (blue, yellow) = (COLOURS[index("blue")].1, COLOURS[index("yellow")].1);
        let mut rgb = Vec::new();
        for i in 0..70 {
            let (c, k) = if i % 7 < 4 {
                (blue, 0.7)
            } else {
                (yellow, 0.9)
            };
            rgb.extend(rgb8(c, k));
        }
        assert_eq!(colour_of_pixels(&rgb, 0..70), Some(index("blue")));
        assert_eq!(
            colour_of_pixels(&rgb, (0..70).filter(|i| i % 7 >= 4)),
            Some(index("yellow"))
        );
        assert_eq!(colour_of_pixels(&rgb, []), None);
    }
}
