//! The INGRESS-style 2D baseline, as an engineer with a 2D box and a depth camera would build it
//! (INGRESS's robot demo segmented the point cloud inside the box): the box's valid depth
//! back-projected, the table removed, the largest cluster kept, and a model-free top-down
//! antipodal search on it — candidate centres on the cluster's upper surface, several yaws,
//! kept when the closing line meets points on both sides within a gripper's range, scored by how
//! well the points fill the closing region, and checked like every grasp (fingers, pads and the
//! arm's whole motion clear of the depth cloud). No category, no 3D pose.

use super::clearance::{approach_clear, obstacle_cloud};
use super::six_dof::{Candidate, first_feasible};
use super::{Feature, GraspPlan, GraspPlanner, MIN_GRIP_HEIGHT_M, PlanError, PlanInput};
use crate::geometry::Vector3;
use crate::perception::pose::crops::object_cluster;
use crate::robot::grip::top_down;
use crate::robot::{Arm, DampedLeastSquares, opening_range};
use std::collections::HashMap;

/// A cluster needs this many points to be grasped.
pub const MIN_CLUSTER_POINTS: usize = 30;
/// Candidate centres lie on a grid of this pitch over the cluster, metres.
pub const CENTRE_PITCH_M: f64 = 0.01;
/// Yaws tried at each centre (over half a turn: a parallel gripper is symmetric).
pub const YAWS: usize = 8;
/// The grip site goes this far below the highest point of the centre's cell (the pads' centre
/// a little under the surface it closes on; never lower than [`MIN_GRIP_HEIGHT_M`] above the
/// table), metres.
pub const BELOW_TOP_M: f64 = 0.008;
/// Leans of the approach across the closing line tried for each centre and yaw, radians
/// (straight down first).
pub const TILTS: [f64; 5] = [0.0, 0.25, -0.25, 0.45, -0.45];
/// Half the pads' width across the closing line (the 1.7 cm fingers), metres.
pub const PAD_HALF_WIDTH_M: f64 = 0.0085;
/// Half the height of the band the pads close on, metres.
pub const PAD_HALF_HEIGHT_M: f64 = 0.0125;
/// The closing region is judged in bins of this length along the closing line, metres.
pub const FILL_BIN_M: f64 = 0.004;
/// Candidates, best first, given to the motion checks.
pub const CANDIDATES_CHECKED: usize = 60;

/// The fair INGRESS-style planner.
#[derive(Clone, Debug, Default)]
pub struct IngressPlanner {
    solver: DampedLeastSquares,
}

impl GraspPlanner for IngressPlanner {
    fn plan(&self, input: &PlanInput) -> Result<GraspPlan, PlanError> {
        let obs = input.observation;
        let cluster = object_cluster(obs, input.grounding.bbox, None);
        if cluster.len() < MIN_CLUSTER_POINTS {
            return Err(PlanError::MissingInput {
                planner: "INGRESS-style",
                what: "a cluster of depth points above the table in the box",
            });
        }
        let table_z = obs.table_z();
        let mut ranked = BestFirst::new(closing_sites(&cluster, table_z), &cluster, table_z)
            .take(CANDIDATES_CHECKED)
            .peekable();
        if ranked.peek().is_none() {
            return Err(PlanError::NoFit(
                "no closing line on the cluster fits either gripper".into(),
            ));
        }
        first_feasible(
            &self.solver,
            ranked,
            &obstacle_cloud(obs, None, input.others),
        )
    }
}

/// One candidate centre per cell of a [`CENTRE_PITCH_M`] grid over the cluster seen from above:
/// the cell's centre at the height of its highest point, in the grid's order.
fn surface_centres(cluster: &[Vector3]) -> Vec<Vector3> {
    let mut top: HashMap<(i64, i64), f64> = HashMap::new();
    for p in cluster {
        let cell = (
            (p.x / CENTRE_PITCH_M).floor() as i64,
            (p.y / CENTRE_PITCH_M).floor() as i64,
        );
        let z = top.entry(cell).or_insert(f64::MIN);
        *z = z.max(p.z);
    }
    let mut cells: Vec<((i64, i64), f64)> = top.into_iter().collect();
    cells.sort_by_key(|c| c.0);
    cells
        .into_iter()
        .map(|((i, j), z)| {
            Vector3::new(
                (i as f64 + 0.5) * CENTRE_PITCH_M,
                (j as f64 + 0.5) * CENTRE_PITCH_M,
                z,
            )
        })
        .collect()
}

/// Where the grip site goes for a candidate centre, over the table top at `table_z`.
fn grip_point(centre: &Vector3, table_z: f64) -> Vector3 {
    let z = (centre.z - BELOW_TOP_M).max(table_z + MIN_GRIP_HEIGHT_M);
    Vector3::new(centre.x, centre.y, z)
}

/// The cluster's points that a closing region at `grip` can hold, whatever its yaw: within the
/// pads' height band and a wide gripper's half opening (by the pads' half width) around it.
fn pad_neighbourhood(cluster: &[Vector3], grip: &Vector3) -> Vec<Vector3> {
    let reach = [Arm::Left, Arm::Right]
        .map(|arm| opening_range(arm).max / 2.0)
        .into_iter()
        .fold(0.0, f64::max);
    let radius2 = reach * reach + PAD_HALF_WIDTH_M * PAD_HALF_WIDTH_M + 1e-9;
    cluster
        .iter()
        .filter(|p| {
            let d = *p - grip;
            d.z.abs() <= PAD_HALF_HEIGHT_M && d.x * d.x + d.y * d.y <= radius2
        })
        .copied()
        .collect()
}

/// Every candidate centre × yaw of the cluster on the table top at `table_z`, in grid and yaw
/// order, with its closing options.
fn closing_sites(cluster: &[Vector3], table_z: f64) -> Vec<Vec<ClosingOption>> {
    let mut sites = Vec::new();
    for centre in surface_centres(cluster) {
        let grip = grip_point(&centre, table_z);
        let near = pad_neighbourhood(cluster, &grip);
        for k in 0..YAWS {
            let yaw = std::f64::consts::PI * k as f64 / YAWS as f64;
            sites.push(closing_options(&near, &grip, yaw));
        }
    }
    sites
}

/// A top-down closing of one gripper at a centre and yaw, scored by how well the cluster fills
/// the closing region; a candidate once its approach is found clear.
#[derive(Clone, Debug)]
struct ClosingOption {
    score: f64,
    arm: Arm,
    grip: Vector3,
    yaw: f64,
}

/// The grippers (the narrow left one first) whose closing line through the grip site `grip`
/// along `yaw` meets points on both sides of it within their span, each with its score. `near`
/// is the site's [`pad_neighbourhood`].
fn closing_options(near: &[Vector3], grip: &Vector3, yaw: f64) -> Vec<ClosingOption> {
    let closing = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let across = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let grip = *grip;
    let along: Vec<f64> = near
        .iter()
        .filter(|p| {
            let d = *p - grip;
            d.dot(&across).abs() <= PAD_HALF_WIDTH_M && d.z.abs() <= PAD_HALF_HEIGHT_M
        })
        .map(|p| (p - grip).dot(&closing))
        .collect();
    [Arm::Left, Arm::Right]
        .into_iter()
        .filter_map(|arm| {
            let range = opening_range(arm);
            let reach = range.max / 2.0;
            let between: Vec<f64> = along.iter().copied().filter(|s| s.abs() < reach).collect();
            let (lo, hi) = between
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &s| (lo.min(s), hi.max(s)));
            if between.is_empty() || lo >= 0.0 || hi <= 0.0 || !range.fits(hi - lo) {
                return None;
            }
            let bins = ((hi - lo) / FILL_BIN_M).ceil().max(1.0) as usize;
            let mut filled = vec![false; bins];
            for s in &between {
                filled[(((s - lo) / FILL_BIN_M) as usize).min(bins - 1)] = true;
            }
            let fill = filled.iter().filter(|&&f| f).count() as f64 / bins as f64;
            // Centred contacts close without pushing the object aside.
            let centring = 1.0 - ((hi + lo) / 2.0).abs() / reach;
            Some(ClosingOption {
                score: fill * centring,
                arm,
                grip,
                yaw,
            })
        })
        .collect()
}

/// The option's grasp if the fingers and pads can come down beside the object, not on it:
/// straight down, or leaning across the closing line (a wall that curves under its rim needs
/// it; which way is the collision check's to find, not a model's).
fn clear_approach(option: &ClosingOption, cluster: &[Vector3], table_z: f64) -> Option<Candidate> {
    let opening = opening_range(option.arm).max;
    TILTS.iter().find_map(|&tilt| {
        let grasp = top_down(option.grip, option.yaw)
            * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt);
        approach_clear(&grasp, opening, table_z, cluster)
            .is_ok()
            .then_some(Candidate {
                feature: Feature::Centre,
                arm: option.arm,
                grasp,
                opening,
            })
    })
}

/// A site's candidate: its first option whose approach is clear, with that option's score.
fn resolve(
    options: &[ClosingOption],
    cluster: &[Vector3],
    table_z: f64,
) -> Option<(f64, Candidate)> {
    options
        .iter()
        .find_map(|o| clear_approach(o, cluster, table_z).map(|c| (o.score, c)))
}

/// A site in the ranking: its index (grid and yaw order, which breaks ties) and either a bound
/// on its score (the best of its options, approaches unchecked) or its candidate.
struct Ranked {
    score: f64,
    index: usize,
    state: RankedState,
}

enum RankedState {
    Unchecked(Vec<ClosingOption>),
    Checked(Candidate),
}

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    /// Higher score first; equal scores in site order.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.score
            .total_cmp(&other.score)
            .then(other.index.cmp(&self.index))
    }
}

/// The sites' candidates, best score first (ties in site order), checking an approach only
/// when its site reaches the front: the same order as resolving every site and sorting, at the
/// cost of the few candidates the motion checks look at. (A site's score once checked is one
/// of its options' scores, so never above its bound.)
struct BestFirst<'a> {
    heap: std::collections::BinaryHeap<Ranked>,
    cluster: &'a [Vector3],
    table_z: f64,
}

impl<'a> BestFirst<'a> {
    fn new(sites: Vec<Vec<ClosingOption>>, cluster: &'a [Vector3], table_z: f64) -> BestFirst<'a> {
        let heap = sites
            .into_iter()
            .enumerate()
            .filter(|(_, options)| !options.is_empty())
            .map(|(index, options)| Ranked {
                score: options
                    .iter()
                    .map(|o| o.score)
                    .max_by(f64::total_cmp)
                    .expect("not empty"),
                index,
                state: RankedState::Unchecked(options),
            })
            .collect();
        BestFirst {
            heap,
            cluster,
            table_z,
        }
    }
}

impl Iterator for BestFirst<'_> {
    type Item = Candidate;

    fn next(&mut self) -> Option<Candidate> {
        while let Some(top) = self.heap.pop() {
            match top.state {
                RankedState::Checked(candidate) => return Some(candidate),
                RankedState::Unchecked(options) => {
                    if let Some((score, candidate)) = resolve(&options, self.cluster, self.table_z)
                    {
                        self.heap.push(Ranked {
                            score,
                            index: top.index,
                            state: RankedState::Checked(candidate),
                        });
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TABLE;

    fn antipodal(
        cluster: &[Vector3],
        near: &[Vector3],
        centre: &Vector3,
        yaw: f64,
    ) -> Option<(f64, Candidate)> {
        let grip = grip_point(centre, TABLE.top_z);
        resolve(&closing_options(near, &grip, yaw), cluster, TABLE.top_z)
    }

    /// A cup-like cloud: a ring wall 3 mm thick of radius 3.5 cm and 8 cm high, with a
    /// handle-like bar on one side, so that sites differ in score and some approaches are blocked.
    fn cup() -> Vec<Vector3> {
        let mut points = Vec::new();
        for h in 0..40 {
            let z = TABLE.top_z + 0.002 * h as f64;
            for a in 0..90 {
                let t = std::f64::consts::TAU * a as f64 / 90.0;
                for r in [0.034, 0.037] {
                    points.push(Vector3::new(0.7 + r * t.cos(), 0.1 + r * t.sin(), z));
                }
            }
            if (10..30).contains(&h) {
                for x in 0..10 {
                    points.push(Vector3::new(0.74 + 0.002 * x as f64, 0.1, z));
                }
            }
        }
        points
    }

    #[test]
    fn best_first_gives_the_order_of_checking_every_site_and_sorting() {
        let cluster = cup();
        let sites = closing_sites(&cluster, TABLE.top_z);
        let mut every: Vec<(f64, Candidate)> = sites
            .iter()
            .filter_map(|o| resolve(o, &cluster, TABLE.top_z))
            .collect();
        assert!(every.len() > 20, "{} candidates", every.len());
        let unchecked = sites.iter().filter(|o| !o.is_empty()).count();
        assert!(every.len() < unchecked, "some approaches are blocked");
        every.sort_by(|a, b| b.0.total_cmp(&a.0));
        let expected: Vec<Candidate> = every.into_iter().map(|(_, c)| c).collect();
        let lazy: Vec<Candidate> = BestFirst::new(sites, &cluster, TABLE.top_z).collect();
        assert_eq!(lazy, expected);
    }

    #[test]
    fn a_thin_wall_is_pinched_by_the_narrow_gripper_and_a_wide_gap_by_neither() {
        // A wall 4 mm thick and 10 cm long along x at y = 0, its top 5.5 cm above the table.
        let wall: Vec<Vector3> = (0..1000)
            .map(|i| {
                Vector3::new(
                    0.55 + 0.001 * (i % 100) as f64,
                    -0.002 + 0.001 * ((i / 100) % 5) as f64,
                    TABLE.top_z + 0.05 + 0.005 * (i / 500) as f64,
                )
            })
            .collect();
        let top = wall.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        let centre = Vector3::new(0.60, 0.0, top);
        let near = pad_neighbourhood(&wall, &grip_point(&centre, TABLE.top_z));
        assert!(
            near.len() < wall.len(),
            "the far end of the wall is out of the pads' reach"
        );
        // Closing across the wall (along y): yaw 0.
        let (score, c) = antipodal(&wall, &near, &centre, 0.0).expect("a pinch across the wall");
        assert_eq!(c.arm, Arm::Left);
        assert!(score > 0.5, "{score}");
        // Closing along the wall: its points run past both fingers, wider than any gripper.
        assert!(antipodal(&wall, &near, &centre, std::f64::consts::FRAC_PI_2).is_none());
        // The neighbourhood changes nothing: the whole cloud gives the same answers.
        for k in 0..YAWS {
            let yaw = std::f64::consts::PI * k as f64 / YAWS as f64;
            assert_eq!(
                antipodal(&wall, &near, &centre, yaw).map(|(s, c)| (s, c.grasp)),
                antipodal(&wall, &wall, &centre, yaw).map(|(s, c)| (s, c.grasp))
            );
        }
    }
}
