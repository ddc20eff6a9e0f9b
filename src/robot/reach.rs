//! Which arm reaches each point of the table top, with a top-down and with a side grasp — the
//! map that decides where scenes may put objects and which gripper can take them.

use super::grip::{backed_off, side, top_down};
use super::ik::{DampedLeastSquares, IkSolver};
use super::kinematics::ArmChain;
use super::{Arm, home};
use crate::geometry::{Pose, Vector3};
use crate::imaging::Canvas;
use crate::sim::Table;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// The grid cell sizes `robot reach` accepts, metres (finest, coarsest).
pub const CELL_RANGE_M: (f64, f64) = (0.005, 0.2);

/// Whether `cell` metres is a grid cell [`ReachMap::compute`] takes, or the message saying why
/// not.
pub fn check_cell(cell: f64) -> Result<(), String> {
    let (fine, coarse) = CELL_RANGE_M;
    if (fine..=coarse).contains(&cell) {
        Ok(())
    } else {
        Err(format!(
            "--cell {cell} m: give a cell size between {fine} and {coarse} m"
        ))
    }
}

/// Height above the table top of the grip site in a top-down grasp (a low rim or a cap).
pub const TOP_DOWN_HEIGHT_M: f64 = 0.05;
/// Height above the table top of the grip site in a side grasp (the body of a bottle or mug).
pub const SIDE_HEIGHT_M: f64 = 0.06;
/// How far a pre-grasp stands back along the approach.
pub const PRE_GRASP_M: f64 = 0.10;
/// Finger yaws tried for a top-down grasp (the objects are upright, so any yaw may do).
const TOP_DOWN_YAWS: [f64; 4] = [0.0, FRAC_PI_4, FRAC_PI_2, 3.0 * FRAC_PI_4];
/// Approach headings tried for a side grasp, relative to the line from the shoulder.
const SIDE_HEADINGS: [f64; 3] = [0.0, -0.5, 0.5];

/// Which arms reach a point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reach {
    /// The left arm (narrow gripper).
    pub left: bool,
    /// The right arm (wide gripper).
    pub right: bool,
}

impl Reach {
    /// Whether `arm` reaches.
    pub fn by(&self, arm: Arm) -> bool {
        match arm {
            Arm::Left => self.left,
            Arm::Right => self.right,
        }
    }

    /// Whether either arm reaches.
    pub fn any(&self) -> bool {
        self.left || self.right
    }
}

/// How a point is grasped in the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspStyle {
    /// From above, straight down.
    TopDown,
    /// From the side, horizontally.
    Side,
}

/// Whether `arm` can take a grasp of `style` at table point (x, y) on `table`: the grasp and
/// its pre-grasp both solve, from home, in one of the tried orientations.
pub fn reaches(table: &Table, arm: Arm, style: GraspStyle, x: f64, y: f64) -> bool {
    let chain = ArmChain::baxter(arm);
    candidate_grips(&chain, table, style, x, y)
        .iter()
        .any(|g| reachable_with_pre_grasp(&chain, g))
}

fn candidate_grips(
    chain: &ArmChain,
    table: &Table,
    style: GraspStyle,
    x: f64,
    y: f64,
) -> Vec<Pose> {
    match style {
        GraspStyle::TopDown => {
            let p = Vector3::new(x, y, table.top_z + TOP_DOWN_HEIGHT_M);
            TOP_DOWN_YAWS.iter().map(|&yaw| top_down(p, yaw)).collect()
        }
        GraspStyle::Side => {
            let p = Vector3::new(x, y, table.top_z + SIDE_HEIGHT_M);
            let s = chain.shoulder();
            let radial = (y - s.y).atan2(x - s.x);
            SIDE_HEADINGS.iter().map(|&h| side(p, radial + h)).collect()
        }
    }
}

fn reachable_with_pre_grasp(chain: &ArmChain, grip: &Pose) -> bool {
    let solver = DampedLeastSquares::default();
    let seed = home(chain.arm());
    match solver.solve(chain, &backed_off(grip, PRE_GRASP_M), &seed) {
        Ok(pre) => solver.solve(chain, grip, &pre).is_ok(),
        Err(_) => false,
    }
}

/// Reach over a grid of the table top.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachMap {
    /// The table mapped.
    pub table: Table,
    /// Cell size, metres.
    pub cell: f64,
    /// Cells along x (away from the robot).
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Top-down reach per cell, row-major with x the row.
    pub top_down: Vec<Reach>,
    /// Side reach per cell.
    pub side: Vec<Reach>,
}

impl ReachMap {
    /// Maps `table` at cell size `cell` (in parallel; the result does not depend on threads).
    pub fn compute(table: &Table, cell: f64) -> ReachMap {
        let nx = (2.0 * table.half_xy[0] / cell).round() as usize;
        let ny = (2.0 * table.half_xy[1] / cell).round() as usize;
        let cells: Vec<(usize, usize)> =
            (0..nx).flat_map(|i| (0..ny).map(move |j| (i, j))).collect();
        let map_style = |style: GraspStyle| -> Vec<Reach> {
            cells
                .par_iter()
                .map(|&(i, j)| {
                    let (x, y) = cell_centre(table, cell, i, j);
                    Reach {
                        left: reaches(table, Arm::Left, style, x, y),
                        right: reaches(table, Arm::Right, style, x, y),
                    }
                })
                .collect()
        };
        ReachMap {
            table: *table,
            cell,
            nx,
            ny,
            top_down: map_style(GraspStyle::TopDown),
            side: map_style(GraspStyle::Side),
        }
    }

    /// The centre (x, y) of cell (i, j).
    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        cell_centre(&self.table, self.cell, i, j)
    }

    /// Fraction of cells with x below `x_max` that some arm reaches in both styles.
    pub fn covered_fraction(&self, x_max: f64) -> f64 {
        let mut n = 0;
        let mut hit = 0;
        for i in 0..self.nx {
            for j in 0..self.ny {
                if self.centre(i, j).0 < x_max {
                    n += 1;
                    let k = i * self.ny + j;
                    hit += usize::from(self.top_down[k].any() && self.side[k].any());
                }
            }
        }
        hit as f64 / n.max(1) as f64
    }

    /// The map drawn as two panels (top-down, side), seen from above with the robot at the
    /// bottom: blue left arm only, orange right arm only, green both, grey neither.
    pub fn image(&self, pixels_per_cell: u32) -> Canvas {
        let margin = 12;
        let title_h = 22;
        let legend_h = 22;
        let panel_w = self.ny as u32 * pixels_per_cell;
        let panel_h = self.nx as u32 * pixels_per_cell;
        let mut canvas = Canvas::new(
            2 * panel_w + 3 * margin,
            panel_h + title_h + legend_h + 2 * margin,
            [250, 250, 250],
        );
        for (p, (title, cells)) in [
            ("top-down grasp", &self.top_down),
            ("side grasp", &self.side),
        ]
        .into_iter()
        .enumerate()
        {
            let x0 = margin + p as u32 * (panel_w + margin);
            let y0 = margin + title_h;
            canvas.text(x0, margin, 2, title, [20, 20, 20]);
            for i in 0..self.nx {
                for j in 0..self.ny {
                    // Far end of the table at the top; the robot's left (+y) on the left.
                    let px = x0 + (self.ny - 1 - j) as u32 * pixels_per_cell;
                    let py = y0 + (self.nx - 1 - i) as u32 * pixels_per_cell;
                    let colour = reach_colour(cells[i * self.ny + j]);
                    canvas.fill_rect(px, py, pixels_per_cell - 1, pixels_per_cell - 1, colour);
                }
            }
        }
        let y = margin + title_h + panel_h + 6;
        let mut x = margin;
        for (label, reach) in [
            (
                "left arm",
                Reach {
                    left: true,
                    right: false,
                },
            ),
            (
                "right arm",
                Reach {
                    left: false,
                    right: true,
                },
            ),
            (
                "both",
                Reach {
                    left: true,
                    right: true,
                },
            ),
            ("neither", Reach::default()),
        ] {
            canvas.fill_rect(x, y, 14, 14, reach_colour(reach));
            canvas.text(x + 18, y + 2, 2, label, [20, 20, 20]);
            x += 18 + Canvas::text_width(label, 2) + 16;
        }
        canvas
    }
}

fn cell_centre(table: &Table, cell: f64, i: usize, j: usize) -> (f64, f64) {
    (
        table.centre_xy[0] - table.half_xy[0] + (i as f64 + 0.5) * cell,
        table.centre_xy[1] - table.half_xy[1] + (j as f64 + 0.5) * cell,
    )
}

fn reach_colour(r: Reach) -> [u8; 3] {
    match (r.left, r.right) {
        (true, true) => [70, 170, 90],
        (true, false) => [70, 120, 210],
        (false, true) => [235, 150, 60],
        (false, false) => [205, 205, 205],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_range_holds_its_ends_and_refuses_beyond_them() {
        assert!(check_cell(0.005).is_ok() && check_cell(0.2).is_ok());
        for cell in [0.0049, 0.2001, 0.0, -0.01, f64::NAN] {
            let e = check_cell(cell).unwrap_err();
            assert!(e.contains("between 0.005 and 0.2 m"), "{e}");
        }
    }
}
