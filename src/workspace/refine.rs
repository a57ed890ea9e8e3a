//! Boundary refinement: from the config's grid, subdivide only the cells whose corners
//! disagree (feasible or not), level by level, down to `step / 2^levels`. Every point
//! lies on the finest lattice, so a coarse point's coordinates are exactly those of
//! the unrefined grid; output is in the finest lattice's order (x fastest, then y, z).
//!
//! The search keeps only one feasibility flag per point; the records are produced
//! afterwards by evaluating the sorted points again through the streaming writer, so
//! memory stays near 16 bytes per evaluated point whatever the records hold.

use super::{Analysis, Grid, PointEvaluator, PointStatus};
use rayon::prelude::*;
use std::collections::HashMap;

/// Most refinement levels accepted: a 2^20 subdivision is below any useful resolution.
pub const MAX_REFINE_LEVELS: u32 = 20;

/// The finest lattice of a refinement: the grid's step divided by `2^levels` on every
/// axis with more than one point.
pub fn fine_grid(grid: &Grid, levels: u32) -> Grid {
    let f = 1u64 << levels;
    let mut g = grid.clone();
    for a in 0..3 {
        if grid.counts[a] > 1 {
            // NB: division by a power of two is exact, so lo + (k 2^L)(step/2^L) is
            // bit-for-bit lo + k step.
            g.step[a] = grid.step[a] / f as f64;
            g.counts[a] = (grid.counts[a] - 1) * f + 1;
        }
    }
    g
}

/// What a refinement evaluated.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RefineStats {
    /// Points evaluated per level (level 0: the config's grid).
    pub points_per_level: Vec<u64>,
    /// Boundary cells found per level.
    pub boundary_cells_per_level: Vec<u64>,
    /// Points of the full grid at the finest step, for comparison.
    pub full_fine_points: u64,
    /// The feasible volume (m^dimensions): every leaf cell of the refinement (a cell not
    /// subdivided further) contributes its own volume times the fraction of its 8
    /// corners that are feasible. The leaf cells tile the grid's box, so a cell is
    /// counted once, at its own size.
    pub feasible_volume: f64,
    /// Axes with more than one grid point: 3 for a volume (m^3), 2 for a slice (m^2).
    pub dimensions: usize,
    /// The leaf cells whose corners are all feasible: the volume inside the boundary,
    /// as far as the corners tell.
    pub inside_volume: f64,
    /// The leaf cells with at least one feasible corner: the volume that may hold
    /// feasible points.
    pub outside_volume: f64,
}

/// Refines `grid` by `levels`: returns the finest lattice, the linear indices (in it)
/// of every point evaluated, sorted, and statistics. Runs in the current rayon pool.
pub fn refine(analysis: &Analysis<'_>, grid: &Grid, levels: u32) -> (Grid, Vec<u64>, RefineStats) {
    let fine = fine_grid(grid, levels);
    let [nx, ny, _] = fine.counts;
    let index = |p: [u64; 3]| p[0] + nx * (p[1] + ny * p[2]);
    let f = 1u64 << levels;
    let size0: [u64; 3] = std::array::from_fn(|a| if grid.counts[a] > 1 { f } else { 0 });
    let mut known: HashMap<u64, bool> = HashMap::new();
    let mut stats = RefineStats {
        full_fine_points: fine.len(),
        dimensions: grid.counts.iter().filter(|&&n| n > 1).count(),
        ..RefineStats::default()
    };
    // A cell's volume from its size in finest-lattice steps (flat axes left out).
    let cell_volume = |s: [u64; 3]| -> f64 {
        (0..3)
            .filter(|&a| grid.counts[a] > 1)
            .map(|a| s[a] as f64 * fine.step[a])
            .product()
    };

    let evaluate = |points: &[[u64; 3]]| -> Vec<bool> {
        points
            .par_iter()
            .map_init(
                || analysis.evaluator(),
                |ev: &mut PointEvaluator<'_>, p| {
                    let rec = ev.evaluate([
                        fine.coordinate(0, p[0]),
                        fine.coordinate(1, p[1]),
                        fine.coordinate(2, p[2]),
                    ]);
                    rec.status == PointStatus::Feasible
                },
            )
            .collect()
    };

    // Level 0: the config's grid.
    let coarse: Vec<[u64; 3]> = (0..grid.len())
        .map(|i| {
            let (x, r) = (i % grid.counts[0], i / grid.counts[0]);
            let (y, z) = (r % grid.counts[1], r / grid.counts[1]);
            [x * f, y * f, z * f]
        })
        .collect();
    for (p, rec) in coarse.iter().zip(evaluate(&coarse)) {
        known.insert(index(*p), rec);
    }
    stats.points_per_level.push(coarse.len() as u64);

    // Cells by their lowest corner and size per axis.
    let feasible = |known: &HashMap<u64, bool>, p: [u64; 3]| known.get(&index(p)).copied();
    let corners = |c: [u64; 3], s: [u64; 3]| {
        (0..8).map(move |m| {
            [
                c[0] + (m & 1) * s[0],
                c[1] + ((m >> 1) & 1) * s[1],
                c[2] + ((m >> 2) & 1) * s[2],
            ]
        })
    };
    let is_boundary = |known: &HashMap<u64, bool>, c: [u64; 3], s: [u64; 3]| {
        let mut seen = corners(c, s).map(|p| feasible(known, p));
        let first = seen.next().flatten();
        seen.any(|v| v != first)
    };
    // A leaf cell's feasible volume: its volume times its share of feasible corners.
    // NB: a flat axis repeats each corner twice, which leaves the share unchanged.
    // Each leaf's (estimate, inside, outside) volume.
    let leaf_volume = |known: &HashMap<u64, bool>, c: [u64; 3], s: [u64; 3]| {
        let feasible_corners = corners(c, s)
            .filter(|&p| feasible(known, p) == Some(true))
            .count();
        let v = cell_volume(s);
        [
            v * feasible_corners as f64 / 8.0,
            if feasible_corners == 8 { v } else { 0.0 },
            if feasible_corners > 0 { v } else { 0.0 },
        ]
    };
    let mut volumes = [0.0f64; 3];
    let add = |volumes: &mut [f64; 3], v: [f64; 3]| {
        for (a, b) in volumes.iter_mut().zip(v) {
            *a += b;
        }
    };
    let cell_counts: [u64; 3] = std::array::from_fn(|a| grid.counts[a].saturating_sub(1).max(1));
    let mut cells: Vec<[u64; 3]> = Vec::new();
    for z in 0..cell_counts[2] {
        for y in 0..cell_counts[1] {
            for x in 0..cell_counts[0] {
                let c = [x * size0[0], y * size0[1], z * size0[2]];
                if is_boundary(&known, c, size0) {
                    cells.push(c);
                } else if grid.len() > 1 {
                    add(&mut volumes, leaf_volume(&known, c, size0));
                }
            }
        }
    }
    stats.boundary_cells_per_level.push(cells.len() as u64);

    let mut size = size0;
    for _ in 1..=levels {
        if cells.is_empty() {
            break;
        }
        let half: [u64; 3] = std::array::from_fn(|a| size[a] / 2);
        let mut new_points: Vec<[u64; 3]> = Vec::new();
        for c in &cells {
            for dz in 0..=2u64 {
                for dy in 0..=2u64 {
                    for dx in 0..=2u64 {
                        let p = [
                            c[0] + dx * half[0],
                            c[1] + dy * half[1],
                            c[2] + dz * half[2],
                        ];
                        if !known.contains_key(&index(p)) {
                            new_points.push(p);
                        }
                    }
                }
            }
        }
        new_points.sort_by_key(|&p| index(p));
        new_points.dedup();
        for (p, rec) in new_points.iter().zip(evaluate(&new_points)) {
            known.insert(index(*p), rec);
        }
        stats.points_per_level.push(new_points.len() as u64);
        let mut children = Vec::with_capacity(cells.len() * 8);
        for c in &cells {
            for m in 0..8u64 {
                let child = [
                    c[0] + (m & 1) * half[0],
                    c[1] + ((m >> 1) & 1) * half[1],
                    c[2] + ((m >> 2) & 1) * half[2],
                ];
                if is_boundary(&known, child, half) {
                    children.push(child);
                } else {
                    add(&mut volumes, leaf_volume(&known, child, half));
                }
            }
        }
        children.sort_by_key(|&c| index(c));
        children.dedup();
        cells = children;
        stats.boundary_cells_per_level.push(cells.len() as u64);
        size = half;
    }

    // The boundary cells of the last level are leaves too.
    for &c in &cells {
        add(&mut volumes, leaf_volume(&known, c, size));
    }
    [
        stats.feasible_volume,
        stats.inside_volume,
        stats.outside_volume,
    ] = volumes;
    let mut keys: Vec<u64> = known.into_keys().collect();
    keys.sort_unstable();
    (fine, keys, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{acceleration_case, Config};
    use crate::workspace::PointRecord;
    use nalgebra::Vector3;

    #[test]
    fn fine_grid_keeps_coarse_coordinates_bit_for_bit() {
        let (g, _) = Grid::new([[-0.3, 0.3], [-0.3, 0.3], [0.1, 0.7]], [0.1; 3]).unwrap();
        let f = fine_grid(&g, 3);
        assert_eq!(f.counts, [49, 49, 49]);
        for k in 0..7 {
            assert_eq!(
                f.coordinate(0, 8 * k).to_bits(),
                g.coordinate(0, k).to_bits()
            );
        }
        let slice = Grid::new([[-0.3, 0.3], [-0.3, 0.3], [0.4, 0.4]], [0.1; 3])
            .unwrap()
            .0;
        assert_eq!(fine_grid(&slice, 2).counts, [25, 25, 1]);
    }

    /// The paper robot, rigid, at 1500 N over z 0.1..0.5 m: with 100 m/s^2 along X its
    /// map has a feasibility boundary to refine.
    fn boundary_config() -> Config {
        let sets = [
            "cable.model=rigid".to_string(),
            "grid.z=[0.1,0.5]".to_string(),
            "grid.step=0.1".to_string(),
            "cable.tension_max=1500".to_string(),
        ];
        Config::load("configs/paper.toml".as_ref(), &sets).unwrap()
    }

    /// Every point the refinement evaluates has exactly the record the full fine grid
    /// gives it, the output is in the fine grid's order, and fewer points are evaluated.
    #[test]
    fn refinement_agrees_with_the_full_fine_grid() {
        let config = boundary_config();
        let analysis = Analysis::new(&config)
            .with_load_cases(vec![acceleration_case([100.0, 0.0, 0.0].into())]);
        let grid = config.grid.clone().unwrap();
        let (fine, keys, stats) = refine(&analysis, &grid, 2);
        let mut ev = analysis.evaluator();
        let records: Vec<PointRecord> = keys.iter().map(|&k| ev.evaluate(fine.point(k))).collect();
        assert!(
            stats.boundary_cells_per_level[0] > 0,
            "the test needs a boundary: {stats:?}"
        );
        assert_eq!(fine.step, [0.025; 3]);
        let full: Vec<PointRecord> = (0..fine.len())
            .map(|i| ev.evaluate(fine.point(i)))
            .collect();
        let by_pos: HashMap<[u64; 3], &PointRecord> = full
            .iter()
            .map(|r| (r.position.map(f64::to_bits), r))
            .collect();
        for r in &records {
            let f = by_pos[&r.position.map(f64::to_bits)];
            assert_eq!(
                r, f,
                "refined record equals the full grid's at {:?}",
                r.position
            );
        }
        // Order: the finest lattice's (x fastest).
        let order: Vec<usize> = records
            .iter()
            .map(|r| full.iter().position(|f| f.position == r.position).unwrap())
            .collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]));
        assert!(
            (records.len() as u64) < fine.len(),
            "refinement must evaluate fewer points"
        );
    }

    /// The refined volume equals the corner-share volume of the full fine grid when the
    /// coarse grid misses no hole (every leaf cell's corners agree with its interior),
    /// and the whole box when every point is feasible.
    #[test]
    fn refined_volume_equals_the_full_fine_grid_volume() {
        let config = boundary_config();
        let analysis = Analysis::new(&config)
            .with_load_cases(vec![acceleration_case([100.0, 0.0, 0.0].into())]);
        let grid = config.grid.clone().unwrap();
        let (fine, _, stats) = refine(&analysis, &grid, 2);
        assert_eq!(stats.dimensions, 3);
        let mut ev = analysis.evaluator();
        let ok: Vec<bool> = (0..fine.len())
            .map(|i| ev.evaluate(fine.point(i)).status == PointStatus::Feasible)
            .collect();
        let [nx, ny, nz] = fine.counts;
        let at = |x: u64, y: u64, z: u64| ok[(x + nx * (y + ny * z)) as usize];
        let cell = fine.step.iter().product::<f64>();
        let mut full = 0.0;
        for z in 0..nz - 1 {
            for y in 0..ny - 1 {
                for x in 0..nx - 1 {
                    let n = (0..8u64)
                        .filter(|m| at(x + (m & 1), y + ((m >> 1) & 1), z + ((m >> 2) & 1)))
                        .count();
                    full += cell * n as f64 / 8.0;
                }
            }
        }
        assert!(
            full > 0.0 && full < 0.6 * 0.6 * 0.4,
            "the test needs a boundary"
        );
        assert!(
            (stats.feasible_volume - full).abs() <= 1e-12 * full,
            "refined {} against full {full}",
            stats.feasible_volume
        );

        // Everything feasible (a light load, no upper bound in reach): the whole box.
        let all = Config::load(
            "configs/paper.toml".as_ref(),
            &["cable.model=rigid".to_string(), "grid.step=0.1".to_string()],
        )
        .unwrap();
        let analysis =
            Analysis::new(&all).with_load_cases(vec![acceleration_case(Vector3::zeros())]);
        let (_, _, stats) = refine(&analysis, all.grid.as_ref().unwrap(), 1);
        assert_eq!(stats.boundary_cells_per_level, vec![0]);
        let box_volume = 0.6 * 0.6 * 0.6;
        assert!(
            (stats.feasible_volume - box_volume).abs() < 1e-12,
            "{}",
            stats.feasible_volume
        );
    }
}
