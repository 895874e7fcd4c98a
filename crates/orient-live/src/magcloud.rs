//! The magnetometer samples so far, decimated and bounded, for the calibration-coverage view:
//! one point per cell of a cubic grid, the cell size doubled (and the points thinned to one
//! per larger cell) whenever the count would pass the bound. Every sample ever added stays
//! within one cell diagonal (√3 × the current cell size) of a kept point, so the cloud shows
//! every direction the sensor has been turned to, however long the session.

use std::collections::HashSet;

/// The decimated point set.
#[derive(Clone, Debug)]
pub struct MagCloud {
    cap: usize,
    cell: f64,
    keys: HashSet<[i64; 3]>,
    points: Vec<[f64; 3]>,
    offered: u64,
}

/// Cells across the field's magnitude at the start: the first sample sets the cell size to
/// its length over this.
const CELLS_PER_FIELD: f64 = 64.0;

impl MagCloud {
    /// An empty cloud that keeps at most `cap` points (at least 8).
    pub fn new(cap: usize) -> Self {
        Self {
            cap: cap.max(8),
            cell: 0.0,
            keys: HashSet::new(),
            points: Vec::new(),
            offered: 0,
        }
    }

    /// Adds a sample (any unit); a non-finite one is ignored. True when it became a point.
    pub fn add(&mut self, m: [f64; 3]) -> bool {
        if !m.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.offered += 1;
        if self.cell == 0.0 {
            let norm = m.iter().map(|v| v * v).sum::<f64>().sqrt();
            self.cell = (norm / CELLS_PER_FIELD).max(1e-12);
        }
        if !self.keys.insert(key(&m, self.cell)) {
            return false;
        }
        self.points.push(m);
        while self.points.len() > self.cap {
            self.coarsen();
        }
        true
    }

    /// Doubles the cell size and keeps the first point of each new cell.
    fn coarsen(&mut self) {
        self.cell *= 2.0;
        self.keys.clear();
        let cell = self.cell;
        let keys = &mut self.keys;
        self.points.retain(|p| keys.insert(key(p, cell)));
    }

    /// The points kept, in the order they were first seen.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The current cell size (in the samples' unit; 0 before the first sample).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Finite samples added so far.
    pub fn offered(&self) -> u64 {
        self.offered
    }
}

fn key(m: &[f64; 3], cell: f64) -> [i64; 3] {
    m.map(|v| (v / cell).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic walk over the sphere of radius 48 around a hard-iron offset.
    fn sample(i: u64) -> [f64; 3] {
        let t = i as f64 * 0.013;
        let (az, el) = (t * 7.1, (t * 0.37).sin() * 1.5);
        [
            12.0 + 48.0 * el.cos() * az.cos(),
            -30.0 + 48.0 * el.cos() * az.sin(),
            5.0 + 48.0 * el.sin(),
        ]
    }

    #[test]
    fn bounded_and_every_sample_is_near_a_kept_point() {
        let mut c = MagCloud::new(500);
        let n = 100_000;
        for i in 0..n {
            c.add(sample(i));
            assert!(c.points().len() <= 500);
        }
        assert_eq!(c.offered(), n);
        assert!(c.points().len() > 100, "{} points", c.points().len());
        let reach = c.cell() * 3f64.sqrt();
        for i in (0..n).step_by(97) {
            let s = sample(i);
            let near = c.points().iter().any(|p| {
                let d: f64 = (0..3).map(|k| (p[k] - s[k]).powi(2)).sum();
                d.sqrt() <= reach
            });
            assert!(near, "sample {i} is farther than {reach} from every point");
        }
    }

    #[test]
    fn repeats_and_non_finite_samples_add_nothing() {
        let mut c = MagCloud::new(100);
        assert!(c.add([20.0, 0.0, 40.0]));
        assert!(!c.add([20.0, 0.0, 40.0]));
        assert!(!c.add([f64::NAN, 0.0, 1.0]));
        assert!(!c.add([f64::INFINITY, 0.0, 1.0]));
        assert_eq!(c.points().len(), 1);
        assert_eq!(c.offered(), 2);
        assert!((c.cell() - 20f64.hypot(40.0) / 64.0).abs() < 1e-12);
    }
}
