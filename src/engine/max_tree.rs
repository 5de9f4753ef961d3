//! A tournament tree over a slice of numbers: the index of the largest (the first one on ties,
//! as a linear scan finds it) in O(1), kept up to date in O(log n) when one value changes.
//! Subtractive clustering picks its next candidate this way: most candidates are rejected and
//! only their own potential changes, so a rescan of every line per candidate is wasted work.

/// Winners of a complete binary tree, each node holding its winner's value and index; leaf i
/// sits at `size + i`, unused leaves hold −∞ (they lie after every real one, so never win).
#[derive(Debug, Default, Clone)]
pub struct MaxTree {
    size: usize,
    len: usize,
    val: Vec<f64>,
    idx: Vec<u32>,
}

impl MaxTree {
    /// Rebuilds the tree over `values` (all of them changed).
    pub fn rebuild(&mut self, values: &[f64]) {
        self.len = values.len();
        self.size = values.len().next_power_of_two().max(1);
        self.val.clear();
        self.val.resize(2 * self.size, f64::NEG_INFINITY);
        self.idx.clear();
        self.idx.resize(2 * self.size, u32::MAX);
        self.val[self.size..self.size + values.len()].copy_from_slice(values);
        for (i, x) in self.idx[self.size..self.size + values.len()]
            .iter_mut()
            .enumerate()
        {
            *x = i as u32;
        }
        for node in (1..self.size).rev() {
            self.play(node);
        }
    }

    /// Index of the largest value, the lowest index among equals; `None` when empty.
    pub fn best(&self) -> Option<usize> {
        match self.idx.get(1) {
            Some(&w) if w != u32::MAX => Some(w as usize),
            _ => None,
        }
    }

    /// Value `i` changed to `values[i]`: replays its path to the root.
    pub fn update(&mut self, values: &[f64], i: usize) {
        self.update_range(values, i, i);
    }

    /// Values `lo..=hi` changed: replays the nodes above them, level by level.
    pub fn update_range(&mut self, values: &[f64], lo: usize, hi: usize) {
        if lo > hi || hi >= self.len {
            return;
        }
        self.val[self.size + lo..=self.size + hi].copy_from_slice(&values[lo..=hi]);
        let (mut a, mut b) = ((self.size + lo) / 2, (self.size + hi) / 2);
        while a >= 1 {
            for node in a..=b {
                self.play(node);
            }
            a /= 2;
            b /= 2;
        }
    }

    /// Node `node` takes the better of its children: the right one only when strictly larger,
    /// as a scan in index order keeps the first of equals.
    #[inline(always)]
    fn play(&mut self, node: usize) {
        let (l, r) = (2 * node, 2 * node + 1);
        let right = self.val[r] > self.val[l];
        let w = if right { r } else { l };
        self.val[node] = self.val[w];
        self.idx[node] = self.idx[w];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scan the tree stands in for.
    fn first_max(v: &[f64]) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, &x) in v.iter().enumerate() {
            if best.is_none_or(|b| x > v[b]) {
                best = Some(i);
            }
        }
        best
    }

    #[test]
    fn agrees_with_a_linear_scan_through_random_updates_and_ties() {
        let mut bits = crate::engine::test_rng::high_bits(7);
        let mut r = move || bits() as usize;
        for n in [0usize, 1, 2, 3, 5, 8, 13, 100] {
            // Few distinct values, so ties are common; -0.0 and 0.0 compare equal.
            let pick = |x: usize| [0.0, -0.0, 1.0, 2.5, 2.5, -1.0][x % 6];
            let mut v: Vec<f64> = (0..n).map(|_| pick(r())).collect();
            let mut t = MaxTree::default();
            t.rebuild(&v);
            assert_eq!(t.best(), first_max(&v), "n {n}");
            for _ in 0..200 {
                if n == 0 {
                    break;
                }
                let i = r() % n;
                if r() % 3 == 0 {
                    // A run of values, as a centre's subtraction changes them.
                    let hi = (i + r() % 9).min(n - 1);
                    for x in &mut v[i..=hi] {
                        *x = pick(r());
                    }
                    t.update_range(&v, i, hi);
                } else {
                    v[i] = pick(r());
                    t.update(&v, i);
                }
                assert_eq!(t.best(), first_max(&v), "n {n} after {i}");
            }
        }
    }
}
