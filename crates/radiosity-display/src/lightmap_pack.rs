//! Packing charts into an atlas by their outlines: each chart's texel footprint (per row, the
//! texels its triangles cover) goes to the first free place in row order, in whichever of its
//! two orientations (a quarter turn is free, charts being flat projections) lands first, with
//! [`PADDING`] texels between it and every other footprint and the border. Largest charts go
//! first; the smaller fill the gaps the outlines of the larger leave.

use std::collections::HashMap;

use glam::DVec2;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::lightmap::{Chart, PADDING};

/// The largest atlas side, shared or per object.
pub(crate) const MAX_ATLAS: u32 = 16_384;

/// Bisection steps on the density of a shared atlas: the density found is within 2⁻¹² of the
/// upper bound from the surface's area.
const STEPS: usize = 12;

/// One chart's footprint at one density and orientation.
struct Mask {
    /// Per row, the texels covered, `[start, end)` from the footprint's corner (empty rows
    /// `(0, 0)`).
    rows: Vec<(u32, u32)>,
    /// The footprint grown by [`PADDING`] on every side, per row from the grown corner: where
    /// no other footprint may be.
    grown: Vec<(u32, u32)>,
    /// The grown footprint's width.
    width: u32,
}

/// Where a chart lands: its footprint's corner in texels, and whether it is turned.
#[derive(Clone, Copy)]
struct Place {
    at: (u32, u32),
    turned: bool,
}

/// A chart's point in texels from its footprint's corner at `scale`, turned a quarter turn
/// (`u` becomes `v`, `v` becomes `−u`) or not; [`turn`] gives the chart the same map.
fn local(chart: &Chart, q: DVec2, scale: f64, turned: bool) -> DVec2 {
    if turned {
        DVec2::new((q.y - chart.lo.y) * scale, (chart.hi.x - q.x) * scale)
    } else {
        (q - chart.lo) * scale
    }
}

/// Turns a chart a quarter turn in its plane, so that its coordinates are those [`local`]
/// gives turned.
fn turn(chart: &mut Chart) {
    let (u, v) = (chart.v, -chart.u);
    let (lo, hi) = (
        DVec2::new(chart.lo.y, -chart.hi.x),
        DVec2::new(chart.hi.y, -chart.lo.x),
    );
    chart.u = u;
    chart.v = v;
    chart.lo = lo;
    chart.hi = hi;
    for q in &mut chart.points {
        *q = DVec2::new(q.y, -q.x);
    }
}

/// The footprint of `chart` at `scale`: every texel a triangle overlaps with positive area
/// (the span of the triangle's part in each row, whole texels), at least one.
fn mask(chart: &Chart, scale: f64, turned: bool) -> Mask {
    let e = (chart.hi - chart.lo) * scale;
    let e = if turned { DVec2::new(e.y, e.x) } else { e };
    let (w, h) = (e.x.ceil().max(1.0) as u32, e.y.ceil().max(1.0) as u32);
    let mut rows = vec![(u32::MAX, 0u32); h as usize];
    for t in chart.points.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| local(chart, t[k], scale, turned));
        let (ymin, ymax) = (
            p[0].y.min(p[1].y).min(p[2].y),
            p[0].y.max(p[1].y).max(p[2].y),
        );
        let j0 = (ymin.floor().max(0.0) as u32).min(h - 1);
        let j1 = (ymax.ceil() as u32).max(j0 + 1).min(h);
        for j in j0..j1 {
            let (y0, y1) = (f64::from(j), f64::from(j) + 1.0);
            let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..3 {
                let (a, b) = (p[k], p[(k + 1) % 3]);
                if (y0..=y1).contains(&a.y) {
                    xl = xl.min(a.x);
                    xr = xr.max(a.x);
                }
                for y in [y0, y1] {
                    if (a.y - y) * (b.y - y) < 0.0 {
                        let x = a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x);
                        xl = xl.min(x);
                        xr = xr.max(x);
                    }
                }
            }
            if xl > xr {
                continue;
            }
            let a = (xl.floor().max(0.0) as u32).min(w - 1);
            let b = (xr.ceil() as u32).max(a + 1).min(w);
            let row = &mut rows[j as usize];
            *row = (row.0.min(a), row.1.max(b));
        }
    }
    for row in &mut rows {
        if row.0 >= row.1 {
            *row = (0, 0);
        }
    }
    let p = PADDING as usize;
    let grown: Vec<(u32, u32)> = (0..rows.len() + 2 * p)
        .map(|r| {
            rows[r.saturating_sub(2 * p)..(r + 1).min(rows.len())]
                .iter()
                .filter(|s| s.0 < s.1)
                .fold((0, 0), |acc: (u32, u32), s| {
                    if acc.0 >= acc.1 {
                        (s.0, s.1 + 2 * PADDING)
                    } else {
                        (acc.0.min(s.0), acc.1.max(s.1 + 2 * PADDING))
                    }
                })
        })
        .collect();
    let width = grown.iter().map(|s| s.1).max().unwrap_or(0);
    Mask { rows, grown, width }
}

/// The atlas's texels, one bit each: set where a footprint is.
struct Coverage {
    size: u32,
    words: usize,
    bits: Vec<u64>,
    /// Per row, its first clear texel (`size` when full).
    first_clear: Vec<u32>,
    /// Per row, its longest run of clear texels, `[start, end)`.
    longest: Vec<(u32, u32)>,
    /// The longest runs' lengths in a max-tree over the rows (leaves from `leaves` on), to
    /// find the next row with room for a run.
    tree: Vec<u32>,
    leaves: usize,
    /// Rows above this one have no room for any chart.
    top: u32,
}

impl Coverage {
    fn new(size: u32) -> Coverage {
        let words = (size as usize).div_ceil(64);
        let leaves = (size as usize).next_power_of_two();
        let mut tree = vec![0; 2 * leaves];
        tree[leaves..leaves + size as usize].fill(size);
        for k in (1..leaves).rev() {
            tree[k] = tree[2 * k].max(tree[2 * k + 1]);
        }
        Coverage {
            size,
            words,
            bits: vec![0; words * size as usize],
            first_clear: vec![0; size as usize],
            longest: vec![(0, size); size as usize],
            tree,
            leaves,
            top: 0,
        }
    }

    fn row(&self, y: u32) -> &[u64] {
        &self.bits[y as usize * self.words..(y as usize + 1) * self.words]
    }

    /// The first set texel of row `y` in `[from, to)`.
    fn first_set(&self, y: u32, from: u32, to: u32) -> Option<u32> {
        let row = self.row(y);
        let mut i = from;
        while i < to {
            let w = (i / 64) as usize;
            let word = row[w] >> (i % 64);
            if word != 0 {
                let at = i + word.trailing_zeros();
                return (at < to).then_some(at);
            }
            i = (w as u32 + 1) * 64;
        }
        None
    }

    /// The first clear texel of row `y` from `from` on (`size` when none).
    fn next_clear(&self, y: u32, from: u32) -> u32 {
        let row = self.row(y);
        let mut i = from;
        while i < self.size {
            let w = (i / 64) as usize;
            let word = !row[w] >> (i % 64);
            if word != 0 {
                return (i + word.trailing_zeros()).min(self.size);
            }
            i = (w as u32 + 1) * 64;
        }
        self.size
    }

    /// The last set texel of row `y` before `to`.
    fn last_set(&self, y: u32, to: u32) -> Option<u32> {
        let row = self.row(y);
        let mut i = to;
        while i > 0 {
            let w = ((i - 1) / 64) as usize;
            let keep = i - w as u32 * 64;
            let word = if keep == 64 {
                row[w]
            } else {
                row[w] & ((1 << keep) - 1)
            };
            if word != 0 {
                return Some(w as u32 * 64 + 63 - word.leading_zeros());
            }
            i = w as u32 * 64;
        }
        None
    }

    /// Sets the texels `[from, to)` of row `y`, and the clear runs beside them too short for
    /// any grown footprint (`1 + 2 PADDING` texels), which only [`Coverage::find`] reads.
    fn fill(&mut self, y: u32, from: u32, to: u32) {
        let least = 1 + 2 * PADDING;
        let left = self.last_set(y, from).map_or(0, |i| i + 1);
        let from = if from - left < least { left } else { from };
        let right = self.first_set(y, to, self.size).unwrap_or(self.size);
        let to = if right - to < least { right } else { to };
        let base = y as usize * self.words;
        for i in from..to {
            self.bits[base + (i / 64) as usize] |= 1 << (i % 64);
        }
        let r = y as usize;
        if (from..to).contains(&self.first_clear[r]) {
            self.first_clear[r] = self.next_clear(y, to);
        }
        let (ls, le) = self.longest[r];
        if from < le && ls < to {
            // The longest run was cut: find the new one.
            let (mut best, mut i) = ((0, 0), self.first_clear[r]);
            while i < self.size {
                let end = self.first_set(y, i, self.size).unwrap_or(self.size);
                if end - i > best.1 - best.0 {
                    best = (i, end);
                }
                i = self.next_clear(y, end);
            }
            self.longest[r] = best;
            let mut k = self.leaves + r;
            self.tree[k] = best.1 - best.0;
            while k > 1 {
                k /= 2;
                self.tree[k] = self.tree[2 * k].max(self.tree[2 * k + 1]);
            }
        }
    }

    /// The first row from `from` on with a clear run of `len` texels (`size` when none).
    fn next_row(&self, from: u32, len: u32) -> u32 {
        let (mut k, mut lo, mut span) = (1, 0usize, self.leaves);
        let from = from as usize;
        // Descend to the leftmost leaf at or after `from` whose value is at least `len`.
        let mut stack = Vec::new();
        loop {
            if lo + span > from && self.tree[k] >= len {
                if span == 1 {
                    return (lo as u32).min(self.size);
                }
                span /= 2;
                stack.push((2 * k + 1, lo + span, span));
                k *= 2;
                continue;
            }
            match stack.pop() {
                Some((nk, nlo, nspan)) => (k, lo, span) = (nk, nlo, nspan),
                None => return self.size,
            }
        }
    }

    /// The first place, in row order from `start` (row, column) and no lower than row `last`,
    /// where `mask`'s grown footprint is clear and inside the atlas: the grown footprint's
    /// corner.
    fn find(&self, mask: &Mask, start: (u32, u32), last: u32) -> Option<(u32, u32)> {
        let h = mask.grown.len() as u32;
        if h > self.size || mask.width > self.size {
            return None;
        }
        let last = (self.size - h).min(last);
        let (widest, len) = mask
            .grown
            .iter()
            .enumerate()
            .map(|(r, s)| (r as u32, s.1 - s.0))
            .max_by_key(|&(r, n)| (n, std::cmp::Reverse(r)))
            .unwrap_or((0, 0));
        let mut y = self.top.max(start.0);
        'rows: loop {
            y = self.next_row(y + widest, len).saturating_sub(widest).max(y);
            if y > last {
                return None;
            }
            let mut x = if y == start.0 { start.1 } else { 0 };
            for (r, s) in mask.grown.iter().enumerate() {
                if s.0 < s.1 {
                    let row = y as usize + r;
                    if self.longest[row].1 - self.longest[row].0 < s.1 - s.0 {
                        y += 1;
                        continue 'rows;
                    }
                    x = x.max(self.first_clear[row].saturating_sub(s.0));
                }
            }
            'columns: loop {
                if x + mask.width > self.size {
                    y += 1;
                    continue 'rows;
                }
                // The widest row first: it skips the most.
                let rows = std::iter::once(widest as usize).chain(0..mask.grown.len());
                for r in rows {
                    let (s, row) = (mask.grown[r], y + r as u32);
                    if let Some(mut c) = self.first_set(row, x + s.0, x + s.1) {
                        // On to the next clear run long enough for this row.
                        loop {
                            let from = self.next_clear(row, c);
                            let end = self.first_set(row, from, self.size).unwrap_or(self.size);
                            if end - from >= s.1 - s.0 || end == self.size {
                                x = from - s.0;
                                continue 'columns;
                            }
                            c = end;
                        }
                    }
                }
                return Some((x, y));
            }
        }
    }

    /// Marks `mask`'s footprint with its grown corner at `at`.
    fn put(&mut self, mask: &Mask, at: (u32, u32)) {
        for (j, s) in mask.rows.iter().enumerate() {
            let y = at.1 + PADDING + j as u32;
            self.fill(y, at.0 + PADDING + s.0, at.0 + PADDING + s.1);
        }
        let least = 1 + 2 * PADDING;
        while self.top < self.size && self.first_clear[self.top as usize] + least > self.size {
            self.top += 1;
        }
    }
}

/// The packing order: the largest bounding box (by its half perimeter) first, ties by index.
fn order(charts: &[Chart]) -> Vec<usize> {
    let size = |c: &Chart| (c.hi - c.lo).x + (c.hi - c.lo).y;
    let mut order: Vec<usize> = (0..charts.len()).collect();
    order.sort_by(|&a, &b| {
        size(&charts[b])
            .total_cmp(&size(&charts[a]))
            .then(a.cmp(&b))
    });
    order
}

/// Both orientations' footprints of every chart at `scale`.
fn masks(charts: &[Chart], scale: f64) -> Vec<[Mask; 2]> {
    charts
        .par_iter()
        .map(|c| [mask(c, scale, false), mask(c, scale, true)])
        .collect()
}

/// Packs the footprints `masks` into a `size` × `size` atlas in `order`; every chart's place,
/// or `None` when one does not fit.
fn place(masks: &[[Mask; 2]], order: &[usize], size: u32) -> Option<Vec<Place>> {
    let mut coverage = Coverage::new(size);
    let mut places = vec![
        Place {
            at: (0, 0),
            turned: false
        };
        masks.len()
    ];
    // Per grown footprint's size, where the last such was placed: a footprint of the same
    // size is sought from there on, the atlas before it being mostly as full as it was then.
    let mut cursors: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    let cursor = |cursors: &HashMap<(u32, u32), (u32, u32)>, m: &Mask| {
        cursors
            .get(&(m.width, m.grown.len() as u32))
            .copied()
            .unwrap_or((0, 0))
    };
    for &c in order {
        let [flat, turned] = &masks[c];
        let first = coverage.find(flat, cursor(&cursors, flat), u32::MAX);
        let second = coverage.find(
            turned,
            cursor(&cursors, turned),
            first.map_or(u32::MAX, |p| p.1),
        );
        let (at, turn) = match (first, second) {
            (Some(a), Some(b)) if (b.1, b.0) < (a.1, a.0) => (b, true),
            (Some(a), _) => (a, false),
            (None, Some(b)) => (b, true),
            (None, None) => return None,
        };
        let m = &masks[c][usize::from(turn)];
        coverage.put(m, at);
        cursors.insert((m.width, m.grown.len() as u32), (at.1, at.0));
        places[c] = Place {
            at: (at.0 + PADDING, at.1 + PADDING),
            turned: turn,
        };
    }
    Some(places)
}

/// Moves every chart to its place, turning those placed turned.
fn settle(charts: &mut [Chart], places: &[Place]) {
    for (chart, place) in charts.iter_mut().zip(places) {
        if place.turned {
            turn(chart);
        }
        chart.at = DVec2::new(f64::from(place.at.0), f64::from(place.at.1));
    }
}

/// The smallest square atlas (a multiple of 4 texels) that holds `charts` at `scale`, their
/// places set; refused beyond [`MAX_ATLAS`].
pub(crate) fn fit(charts: &mut [Chart], scale: f64, name: &str) -> Result<u32> {
    let order = order(charts);
    let masks = masks(charts, scale);
    // Each footprint with a ring of half the padding: no atlas is smaller.
    let area: f64 = masks
        .iter()
        .map(|[m, _]| {
            let ring = f64::from(PADDING / 2);
            m.rows
                .iter()
                .map(|s| f64::from(s.1 - s.0) + 2.0 * ring)
                .sum::<f64>()
                + 2.0 * ring * (f64::from(m.width) - 2.0 * f64::from(PADDING) + 2.0 * ring)
        })
        .sum();
    let mut size = (area.sqrt() as u32).max(8).next_multiple_of(4);
    loop {
        if let Some(places) = place(&masks, &order, size) {
            settle(charts, &places);
            return Ok(size);
        }
        if size >= MAX_ATLAS {
            return Err(Error::Mismatch(format!(
                "{name}: its lightmap at {scale} texels per unit would exceed {MAX_ATLAS} × {MAX_ATLAS} texels; give a smaller --lightmap-texel"
            )));
        }
        size = (size + size / 8).next_multiple_of(4).min(MAX_ATLAS);
    }
}

/// Places every chart at the largest scale (texels per unit) that fits a `size` × `size`
/// atlas, by bisection; returns the scale.
pub(crate) fn pack(charts: &mut [Chart], size: u32) -> Result<f64> {
    if charts.is_empty() {
        return Ok(1.0);
    }
    let area: f64 = charts
        .iter()
        .flat_map(|c| c.points.chunks_exact(3))
        .map(|t| 0.5 * (t[1] - t[0]).perp_dot(t[2] - t[0]).abs())
        .sum();
    let order = order(charts);
    // No scale beyond the one at which the surface alone fills the atlas.
    let (mut lo, mut hi) = (0.0f64, f64::from(size) / area.max(f64::MIN_POSITIVE).sqrt());
    let mut best = place(&masks(charts, lo), &order, size).ok_or_else(|| {
        Error::Mismatch(format!(
            "a lightmap of {size} × {size} texels cannot hold the {} charts with their padding; give a larger --lightmap",
            charts.len()
        ))
    })?;
    for _ in 0..STEPS {
        let mid = 0.5 * (lo + hi);
        match place(&masks(charts, mid), &order, size) {
            Some(places) => {
                best = places;
                lo = mid;
            }
            None => hi = mid,
        }
    }
    settle(charts, &best);
    Ok(lo)
}
