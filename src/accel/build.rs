//! Binned SAH build (Wald 2007): decisions in `f64`, node boxes exact in `R`.

use crate::real::Real;
use crate::shapes::Aabb;

use super::bvh::{BuildOptions, Bvh, BvhStats, Link, Node, Root, MAX_DEPTH};

/// A primitive as the build sees it: its box approximated in `f64` and its id.
#[derive(Clone, Copy, Debug)]
struct BuildPrim {
    lo: [f64; 3],
    hi: [f64; 3],
    id: u32,
}

impl BuildPrim {
    /// Centroid coordinate on `axis`.
    #[inline]
    fn centroid(&self, axis: usize) -> f64 {
        0.5 * (self.lo[axis] + self.hi[axis])
    }
}

/// An `f64` box for the SAH (approximate, decisions only).
#[derive(Clone, Copy, Debug)]
struct BoxF {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl BoxF {
    const EMPTY: BoxF = BoxF {
        lo: [f64::INFINITY; 3],
        hi: [f64::NEG_INFINITY; 3],
    };

    /// Grows to contain `[lo, hi]`. Plain comparisons rather than `f64::min` (which handles NaN
    /// and costs several instructions more): the inputs are NaN-free by precondition, and this is
    /// the build's innermost operation.
    #[inline]
    fn grow(&mut self, lo: &[f64; 3], hi: &[f64; 3]) {
        for a in 0..3 {
            if lo[a] < self.lo[a] {
                self.lo[a] = lo[a];
            }
            if hi[a] > self.hi[a] {
                self.hi[a] = hi[a];
            }
        }
    }

    #[inline]
    fn union(&self, o: &BoxF) -> BoxF {
        let mut u = *self;
        u.grow(&o.lo, &o.hi);
        u
    }

    /// Surface area (0 for an empty box).
    #[inline]
    fn area(&self) -> f64 {
        let d = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        if d[0] < 0.0 || d[1] < 0.0 || d[2] < 0.0 {
            return 0.0;
        }
        2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
    }
}

/// One SAH bin: count and box of the primitives whose centroid falls in it.
#[derive(Clone, Copy, Debug)]
struct Bin {
    count: u32,
    bounds: BoxF,
}

const EMPTY_BIN: Bin = Bin {
    count: 0,
    bounds: BoxF::EMPTY,
};

/// How a node is finished.
enum Decision {
    Leaf,
    /// Split so that `prims[start..mid]` and `prims[mid..end]` are the children.
    Split(usize),
}

/// `⌈log₂ n⌉` for `n ≥ 1`.
fn ceil_log2(n: usize) -> usize {
    (usize::BITS - (n.max(1) - 1).leading_zeros()) as usize
}

/// The bin of centroid coordinate `c` given the centroid range's lower end and `bins/extent`.
/// Saturating casts make NaN and negative values bin 0, +∞ the last bin: never out of range.
#[inline]
fn bin_of(c: f64, lo: f64, scale: f64, bins: usize) -> usize {
    (((c - lo) * scale) as usize).min(bins - 1)
}

struct Builder<'a, R> {
    bounds: &'a [Aabb<R>],
    prims: Vec<BuildPrim>,
    nodes: Vec<Node<R>>,
    max_leaf: usize,
    bins: usize,
    c_trav: f64,
    c_isect: f64,
    /// Bins for the three axes, `3·bins`, reused across nodes.
    bin_buf: Vec<Bin>,
    /// Right-to-left sweep: area and count of bins `i..` (reused).
    right_area: Vec<f64>,
    depth: usize,
}

impl<R: Real> Builder<'_, R> {
    /// Builds the subtree over `prims[start..end]` at `depth`; returns its box (the exact union
    /// of its primitives' boxes) and where it is.
    fn node(&mut self, start: usize, end: usize, depth: usize) -> (Aabb<R>, Link) {
        match self.decide(start, end, depth) {
            Decision::Leaf => {
                // Leaf box: the exact union of the primitives' boxes in R (selections only).
                let mut b = self.bounds[self.prims[start].id as usize].clone();
                for p in &self.prims[start + 1..end] {
                    let pb = &self.bounds[p.id as usize];
                    b = Aabb {
                        min: b.min.min(&pb.min),
                        max: b.max.max(&pb.max),
                    };
                }
                self.depth = self.depth.max(depth);
                let link = Link {
                    offset: start as u32,
                    count: (end - start) as u32,
                };
                (b, link)
            }
            Decision::Split(mid) => {
                // Pre-order: the node's slot precedes its subtrees (a placeholder, overwritten
                // once the children's boxes are known), so an interior first child is the next
                // node in memory.
                let idx = self.nodes.len();
                let first = &self.bounds[self.prims[start].id as usize];
                self.nodes
                    .push(Node::pair(first, first, [Link::default(); 2]));
                let (left, l_link) = self.node(start, mid, depth + 1);
                let (right, r_link) = self.node(mid, end, depth + 1);
                // Interior box: the exact union of the children's boxes.
                let b = Aabb {
                    min: left.min.min(&right.min),
                    max: left.max.max(&right.max),
                };
                self.nodes[idx] = Node::pair(&left, &right, [l_link, r_link]);
                let link = Link {
                    offset: idx as u32,
                    count: 0,
                };
                (b, link)
            }
        }
    }

    /// Leaf or split (partitioning `prims[start..end]` for a split).
    fn decide(&mut self, start: usize, end: usize, depth: usize) -> Decision {
        let n = end - start;
        if n == 1 {
            return Decision::Leaf;
        }
        // Node box and centroid box, in f64.
        let mut node_box = BoxF::EMPTY;
        let mut cent_box = BoxF::EMPTY;
        for p in &self.prims[start..end] {
            node_box.grow(&p.lo, &p.hi);
            let c = [p.centroid(0), p.centroid(1), p.centroid(2)];
            cent_box.grow(&c, &c);
        }
        // Depth guard: from here median splits reach single primitives in ⌈log₂ n⌉ levels; use
        // them once SAH splits (which may peel off one primitive at a time) could exceed
        // MAX_DEPTH, so the traversal's fixed stack always suffices.
        if depth + ceil_log2(n) >= MAX_DEPTH {
            if n <= self.max_leaf {
                return Decision::Leaf;
            }
            return Decision::Split(self.median_split(start, end, &cent_box));
        }
        match self.sah_split(start, end, &node_box, &cent_box) {
            Some((cost, axis, split, scale, bins)) => {
                // SAH termination: a small node stays a leaf when splitting does not pay.
                let leaf_cost = self.c_isect * n as f64 * node_box.area();
                if n <= self.max_leaf && leaf_cost <= cost {
                    return Decision::Leaf;
                }
                let lo = cent_box.lo[axis];
                let mid = start
                    + partition(&mut self.prims[start..end], |p| {
                        bin_of(p.centroid(axis), lo, scale, bins) < split
                    });
                debug_assert!(mid > start && mid < end);
                Decision::Split(mid)
            }
            None if n <= self.max_leaf => Decision::Leaf,
            None => Decision::Split(self.median_split(start, end, &cent_box)),
        }
    }

    /// Object median on the axis of largest centroid extent; the middle of the list when all
    /// centroids are equal (any split is as good, and halving bounds the depth).
    fn median_split(&mut self, start: usize, end: usize, cent_box: &BoxF) -> usize {
        let mid = start + (end - start) / 2;
        let ext = |a: usize| cent_box.hi[a] - cent_box.lo[a];
        let axis = (0..3)
            .filter(|&a| ext(a) > 0.0)
            .max_by(|&a, &b| ext(a).total_cmp(&ext(b)));
        if let Some(axis) = axis {
            self.prims[start..end].select_nth_unstable_by(mid - start, |p, q| {
                p.centroid(axis).total_cmp(&q.centroid(axis))
            });
        }
        mid
    }

    /// The best binned SAH split over the three axes: `(cost·A_node, axis, bin, scale, bins)`,
    /// where primitives with bin `< bin` (of `bins`) go left. `None` when no axis has a usable centroid extent or
    /// every cost is NaN.
    fn sah_split(
        &mut self,
        start: usize,
        end: usize,
        node_box: &BoxF,
        cent_box: &BoxF,
    ) -> Option<(f64, usize, usize, f64, usize)> {
        // Small nodes get fewer bins: 2n bins still separate n distinct centroids well, and the
        // fixed cost of sweeping empty bins would otherwise dominate the bottom of the tree.
        let bins = self.bins.min(2 * (end - start));
        // Bin scale per axis; 0 marks an axis with no extent (or a non-finite one).
        let mut scale = [0.0f64; 3];
        for (a, s) in scale.iter_mut().enumerate() {
            let ext = cent_box.hi[a] - cent_box.lo[a];
            if ext > 0.0 && ext.is_finite() {
                *s = bins as f64 / ext;
            }
        }
        if scale == [0.0; 3] {
            return None;
        }
        // Bin all three axes in one pass over the primitives.
        self.bin_buf.clear();
        self.bin_buf.resize(3 * bins, EMPTY_BIN);
        for p in &self.prims[start..end] {
            for (a, &sc) in scale.iter().enumerate() {
                if sc > 0.0 {
                    let b = &mut self.bin_buf
                        [a * bins + bin_of(p.centroid(a), cent_box.lo[a], sc, bins)];
                    b.count += 1;
                    b.bounds.grow(&p.lo, &p.hi);
                }
            }
        }
        // SAH sweep. Costs are kept multiplied by the node's area (no division, so zero-area
        // nodes, e.g. coincident points, need no special case); ties prefer the balanced split.
        let n = (end - start) as u32;
        let mut best: Option<(f64, u32, usize, usize)> = None;
        for (a, &sc) in scale.iter().enumerate() {
            if sc == 0.0 {
                continue;
            }
            let bin = &self.bin_buf[a * bins..(a + 1) * bins];
            // Right-to-left: area of the union of bins i.. .
            let mut acc = BoxF::EMPTY;
            self.right_area.clear();
            self.right_area.resize(bins, 0.0);
            for i in (1..bins).rev() {
                acc = acc.union(&bin[i].bounds);
                self.right_area[i] = acc.area();
            }
            // Left-to-right: split before bin i.
            let mut left = BoxF::EMPTY;
            let mut n_left = 0u32;
            for i in 1..bins {
                left = left.union(&bin[i - 1].bounds);
                n_left += bin[i - 1].count;
                let n_right = n - n_left;
                if n_left == 0 || n_right == 0 {
                    continue;
                }
                let cost = self.c_trav * node_box.area()
                    + self.c_isect
                        * (left.area() * f64::from(n_left)
                            + self.right_area[i] * f64::from(n_right));
                let imbalance = n_left.abs_diff(n_right);
                let better = match best {
                    None => !cost.is_nan(),
                    Some((c, imb, _, _)) => cost < c || (cost == c && imbalance < imb),
                };
                if better {
                    best = Some((cost, imbalance, a, i));
                }
            }
        }
        best.map(|(cost, _, a, i)| (cost, a, i, scale[a], bins))
    }
}

/// Moves the elements satisfying `left` to the front; returns how many there are.
fn partition<T>(v: &mut [T], left: impl Fn(&T) -> bool) -> usize {
    let mut i = 0;
    let mut j = v.len();
    loop {
        while i < j && left(&v[i]) {
            i += 1;
        }
        while i < j && !left(&v[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        v.swap(i, j - 1);
        i += 1;
        j -= 1;
    }
}

/// The SAH cost and shape figures of a finished tree.
fn tree_stats<R: Real>(
    nodes: &[Node<R>],
    root: Option<&Root<R>>,
    prims: usize,
    depth: usize,
    o: &BuildOptions,
) -> BvhStats {
    let area = |b: &Aabb<R>| {
        let f = BoxF {
            lo: b.min.to_f64(),
            hi: b.max.to_f64(),
        };
        f.area()
    };
    let mut stats = BvhStats {
        primitives: prims,
        // Every interior node has two children: 2·interior + 1 nodes in all, leaves included.
        nodes: 2 * nodes.len() + usize::from(root.is_some()),
        depth,
        ..BvhStats::default()
    };
    let Some(root) = root else {
        return stats;
    };
    let root_area = area(&root.bounds);
    let norm = if root_area > 0.0 { root_area } else { 1.0 };
    let mut sah = 0.0;
    // Summed in pre-order (node, first subtree, second subtree), the order of a tree stored one
    // box per node, so the sum's roundings do not depend on the layout.
    let mut stack = vec![(root.bounds.clone(), root.link)];
    while let Some((b, link)) = stack.pop() {
        let rel = area(&b) / norm;
        if link.count > 0 {
            stats.leaves += 1;
            stats.max_leaf_primitives = stats.max_leaf_primitives.max(link.count as usize);
            sah += rel * o.intersection_cost * f64::from(link.count);
        } else {
            sah += rel * o.traversal_cost;
            let n = &nodes[link.offset as usize];
            stack.push((n.child_box(1), n.links[1]));
            stack.push((n.child_box(0), n.links[0]));
        }
    }
    stats.sah_cost = sah;
    stats
}

impl<R: Real> Bvh<R> {
    /// Builds a BVH over primitive boxes given in `R`: box `i` is primitive `i` and must contain
    /// the primitive as represented in `R` (see [`crate::accel`] for the preconditions).
    ///
    /// # Panics
    /// When there are more than `u32::MAX` primitives.
    #[must_use]
    pub fn build(bounds: &[Aabb<R>], options: &BuildOptions) -> Self {
        assert!(
            u32::try_from(bounds.len()).is_ok(),
            "Bvh::build: {} primitives exceed u32 ids",
            bounds.len()
        );
        let prims: Vec<BuildPrim> = bounds
            .iter()
            .enumerate()
            .map(|(i, b)| BuildPrim {
                lo: b.min.to_f64(),
                hi: b.max.to_f64(),
                id: i as u32,
            })
            .collect();
        let bins = options.bins.clamp(2, 256);
        let mut builder = Builder {
            bounds,
            prims,
            // A binary tree with ≥ 1 primitive per leaf has at most n − 1 interior nodes.
            nodes: Vec::with_capacity(bounds.len().saturating_sub(1)),
            max_leaf: options.max_leaf_size.clamp(1, usize::from(u16::MAX)),
            bins,
            c_trav: options.traversal_cost,
            c_isect: options.intersection_cost,
            bin_buf: Vec::with_capacity(3 * bins),
            right_area: Vec::with_capacity(bins),
            depth: 0,
        };
        let root = (!bounds.is_empty()).then(|| {
            let (bounds, link) = builder.node(0, bounds.len(), 0);
            Root { bounds, link }
        });
        let depth = builder.depth;
        let nodes = builder.nodes;
        let prims: Vec<u32> = builder.prims.iter().map(|p| p.id).collect();
        let stats = tree_stats(&nodes, root.as_ref(), prims.len(), depth, options);
        Bvh {
            nodes,
            root,
            prims,
            stats,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ceil_log2_values() {
        assert_eq!(ceil_log2(1), 0);
        assert_eq!(ceil_log2(2), 1);
        assert_eq!(ceil_log2(3), 2);
        assert_eq!(ceil_log2(4), 2);
        assert_eq!(ceil_log2(5), 3);
        assert_eq!(ceil_log2(1 << 20), 20);
    }

    #[test]
    fn partition_splits_by_predicate() {
        for n in 0..40usize {
            let mut v: Vec<usize> = (0..n).map(|i| (i * 7919) % 13).collect();
            let k = partition(&mut v, |&x| x < 6);
            assert_eq!(k, v.iter().filter(|&&x| x < 6).count());
            assert!(v[..k].iter().all(|&x| x < 6));
            assert!(v[k..].iter().all(|&x| x >= 6));
        }
    }

    #[test]
    fn bin_of_never_out_of_range() {
        for c in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            1.0,
            2.0,
        ] {
            assert!(bin_of(c, 0.0, 16.0, 16) < 16);
        }
    }
}
