//! The table's extent as a lookup grid: [`TableMap::contains`] asks every
//! edge of the hull, which costs as much as the rest of a pixel's test;
//! most cells of a coarse grid lie wholly inside or wholly outside, and
//! only where the hull crosses a cell is it asked.

use super::table_map::{Grid, TableMap};

/// Edge of a cell of [`Extent`]'s lookup grid, m.
const EXTENT_LOOKUP_CELL: f64 = 0.04;

#[derive(Clone, Copy, PartialEq)]
enum CellSide {
    Inside,
    Outside,
    /// The hull crosses the cell: ask it.
    Edge,
}

/// The table's extent within a margin: the same answers as
/// [`TableMap::contains`], most of them from a lookup grid.
pub struct Extent<'a> {
    map: &'a TableMap,
    margin: f64,
    grid: Grid,
    class: Vec<CellSide>,
}

impl<'a> Extent<'a> {
    /// [`TableMap::contains`] of `map` with `margin`.
    pub fn new(map: &'a TableMap, margin: f64) -> Extent<'a> {
        let inf = f64::INFINITY;
        let (mut lo, mut hi) = ((inf, inf), (-inf, -inf));
        for (a, _) in map.hull() {
            lo = (lo.0.min(a.0), lo.1.min(a.1));
            hi = (hi.0.max(a.0), hi.1.max(a.1));
        }
        let pad = margin.max(0.0) + EXTENT_LOOKUP_CELL;
        let grid = Grid {
            x0: lo.0 - pad,
            y0: lo.1 - pad,
            cell: EXTENT_LOOKUP_CELL,
            nx: ((hi.0 - lo.0 + 2.0 * pad) / EXTENT_LOOKUP_CELL).ceil() as usize,
            ny: ((hi.1 - lo.1 + 2.0 * pad) / EXTENT_LOOKUP_CELL).ceil() as usize,
        };
        // A cell is wholly inside when every corner is inside every edge's
        // half-plane (they are convex) with room to spare, wholly outside
        // when all its corners are outside one edge; the room (1e-9 m)
        // dwarfs the rounding of the test (1e-15 m).
        const ROOM: f64 = 1e-9;
        let class = (0..grid.nx * grid.ny)
            .map(|c| {
                let (x, y) = grid.centre(c);
                let h = grid.cell / 2.0;
                let corners = [
                    (x - h, y - h),
                    (x + h, y - h),
                    (x - h, y + h),
                    (x + h, y + h),
                ];
                let mut inside = true;
                for (a, n) in map.hull() {
                    let side = corners.map(|(x, y)| n.0 * (x - a.0) + n.1 * (y - a.1));
                    if side.iter().all(|&s| s < -margin - ROOM) {
                        return CellSide::Outside;
                    }
                    inside &= side.iter().all(|&s| s >= -margin + ROOM);
                }
                if inside {
                    CellSide::Inside
                } else {
                    CellSide::Edge
                }
            })
            .collect();
        Extent {
            map,
            margin,
            grid,
            class,
        }
    }

    /// True when (x, y) lies on the table's extent, within the margin.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match self.grid.cell_of(x, y).map(|c| self.class[c]) {
            Some(CellSide::Inside) => true,
            Some(CellSide::Outside) => false,
            _ => self.map.contains(x, y, self.margin),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;
    use crate::perception::segment::table_map::TablePixel;

    #[test]
    fn the_extent_lookup_answers_as_the_hull_does() {
        let mut rng = Rng::new(6);
        // A round table, so the hull has many edges.
        let px: Vec<TablePixel> = (0..20000)
            .map(|k| {
                let (r, a) = (0.4 * (k as f64 / 20000.0).sqrt(), k as f64 * 2.399_963);
                TablePixel {
                    x: 0.6 + r * a.cos(),
                    y: r * a.sin(),
                    height: 0.002 * rng.normal(),
                    chroma: [0.4, 0.33],
                    depth: 0.7,
                }
            })
            .collect();
        let map = TableMap::learn(&px, |_| 0.002).unwrap();
        assert!(map.hull().len() > 8, "{}", map.hull().len());
        for margin in [0.02, 0.0, 0.3] {
            let extent = Extent::new(&map, margin);
            let (mut inside, mut outside) = (0, 0);
            for k in 0..100_000 {
                // Half of them within a millimetre of a hull corner.
                let (x, y) = if k % 2 == 0 {
                    (rng.range(-0.6, 1.8), rng.range(-1.0, 1.0))
                } else {
                    let (a, _) = map.hull()[k / 2 % map.hull().len()];
                    (a.0 + rng.range(-1e-3, 1e-3), a.1 + rng.range(-1e-3, 1e-3))
                };
                let truth = map.contains(x, y, margin);
                assert_eq!(extent.contains(x, y), truth, "({x}, {y}), margin {margin}");
                inside += truth as usize;
                outside += !truth as usize;
            }
            assert!(inside > 10_000 && outside > 10_000, "{inside} {outside}");
            assert!(!extent.contains(f64::NAN, 0.0) && !map.contains(f64::NAN, 0.0, margin));
        }
    }
}
