//! Direct solves for symmetric matrices whose off-diagonal pattern is a forest (MODEL.md §8).
//!
//! A driveline that hangs from ground as a tree has `K`, `C` and the dynamic stiffness
//! `Z(ω) = K − ω²M + iωC` with the sparsity of that tree. Eliminating leaves towards the
//! roots is Gaussian elimination without fill-in: `O(n)` work per solve instead of the
//! `O(n³)` of a dense LU. [`Forest::from_edges`] finds the elimination order (or reports that
//! the pattern has a loop, in which case the caller uses the dense route).
//!
//! ```
//! use linalg::tree::{Forest, TreeSystem};
//! // A chain 0 – 1 – 2: [[2, -1, 0], [-1, 2, -1], [0, -1, 2]] x = [1, 0, 1] has x = [1, 1, 1].
//! let forest = Forest::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
//! let mut sys = TreeSystem::new(&forest);
//! sys.set_diagonal(&[2.0, 2.0, 2.0]);
//! sys.set_coupling(0, 1, -1.0);
//! sys.set_coupling(1, 2, -1.0);
//! let mut x = [1.0, 0.0, 1.0];
//! sys.factor_solve(&mut x).unwrap();
//! assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-15));
//! ```

use crate::{Error, Result, c64};
use std::ops::{Add, Div, Mul, Sub};

/// The elimination structure of a forest on `n` vertices: a parent per vertex (roots have
/// none) and an order in which every vertex comes before its parent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Forest {
    parent: Vec<Option<usize>>,
    order: Vec<usize>,
}

impl Forest {
    /// The forest with the given undirected edges, or `None` if the edges contain a loop
    /// (or a repeated edge). Self-loops are ignored. Each component is rooted at its centre.
    ///
    /// # Panics
    /// If an edge names a vertex `≥ n`.
    #[track_caller]
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Option<Self> {
        // Counts first: a forest on n vertices has fewer than n edges.
        let mut links = 0;
        for &(a, b) in edges {
            assert!(a < n && b < n, "edge ({a}, {b}) out of range for {n} vertices");
            links += usize::from(a != b);
        }
        if links >= n.max(1) {
            return None;
        }
        // One scratch allocation for the compressed adjacency and the peeling (three vectors
        // of `n` and the neighbour list; separate, they were 4 of the 7 allocations of each of
        // the three forests a damped solve of the 19-body car builds).
        let mut scratch = vec![0usize; (n + 2) + 2 * links + 2 * n];
        let (start, rest) = scratch.split_at_mut(n + 2);
        let (neighbours, rest) = rest.split_at_mut(2 * links);
        let (degree, centres) = rest.split_at_mut(n);
        // Compressed adjacency, each vertex's neighbours in edge order: the neighbours of `v`
        // end up at `neighbours[start[v]..start[v + 1]]` (counted two places up, summed, then
        // filled by advancing each vertex's cursor `start[v + 1]` to its end).
        for &(a, b) in edges.iter().filter(|(a, b)| a != b) {
            start[a + 2] += 1;
            start[b + 2] += 1;
        }
        for v in 2..n + 2 {
            start[v] += start[v - 1];
        }
        for &(a, b) in edges.iter().filter(|(a, b)| a != b) {
            neighbours[start[a + 1]] = b;
            start[a + 1] += 1;
            neighbours[start[b + 1]] = a;
            start[b + 1] += 1;
        }
        let (start, neighbours) = (&*start, &*neighbours);
        let adjacency = |v: usize| &neighbours[start[v]..start[v + 1]];
        // Root each component at its centre (the middle of a longest path), which minimises
        // the tree's height: the eliminations along independent branches then overlap and the
        // dependent chain of a solve is as short as it can be. The centre is what peeling
        // leaves layer by layer (first-in, first-out, so layer after layer) removes last in
        // its component: one pass, where finding a longest path takes two searches and a walk
        // along it (measured: the three searches were 1.8 µs of the 19-body car's 20 µs of
        // undamped modes, which build three forests). A vertex on a loop is never a leaf.
        for (v, d) in degree.iter_mut().enumerate() {
            *d = start[v + 1] - start[v];
        }
        let mut peeled = Vec::with_capacity(n);
        peeled.extend((0..n).rev().filter(|&v| degree[v] <= 1));
        let mut components = 0;
        let mut head = 0;
        while head < peeled.len() {
            let v = peeled[head];
            head += 1;
            // `degree` counts the neighbours not yet peeled; the last of a component has none.
            if degree[v] == 0 {
                centres[components] = v;
                components += 1;
            }
            degree[v] = 0;
            for &w in adjacency(v) {
                if degree[w] > 0 {
                    degree[w] -= 1;
                    if degree[w] == 1 {
                        peeled.push(w);
                    }
                }
            }
        }
        // Connected components of a graph without loops (or repeated edges) have one edge
        // fewer than vertices each, and every vertex is peeled.
        if peeled.len() != n || links != n - components {
            return None;
        }
        // Breadth first from each centre: parents, and the reverse of an elimination order.
        // (`degree` is all zeros now: it marks the vertices seen.)
        let mut parent = vec![None; n];
        let seen = degree;
        let mut bfs = peeled;
        bfs.clear();
        for &centre in &centres[..components] {
            seen[centre] = 1;
            let mut head = bfs.len();
            bfs.push(centre);
            while head < bfs.len() {
                let v = bfs[head];
                head += 1;
                for &w in adjacency(v) {
                    if seen[w] == 0 {
                        seen[w] = 1;
                        parent[w] = Some(v);
                        bfs.push(w);
                    }
                }
            }
        }
        bfs.reverse();
        Some(Self { parent, order: bfs })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// True for the empty forest.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Parent of vertex `v` (`None` for a root).
    pub fn parent(&self, v: usize) -> Option<usize> {
        self.parent[v]
    }

    /// Elimination order: leaves first, every vertex before its parent.
    pub fn order(&self) -> &[usize] {
        &self.order
    }
}

/// The scalars a [`TreeSystem`] works with: `f64` (implicit time steps) and `c64` (dynamic
/// stiffness).
pub trait TreeScalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + std::fmt::Debug
{
    /// Additive identity.
    fn zero() -> Self;
    /// Multiplicative identity.
    fn one() -> Self;
    /// Magnitude, for the pivot check.
    fn magnitude(self) -> f64;
}

impl TreeScalar for f64 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl TreeScalar for c64 {
    fn zero() -> Self {
        c64::new(0.0, 0.0)
    }
    fn one() -> Self {
        c64::new(1.0, 0.0)
    }
    /// `√(re² + im²)` rather than `hypot` (measured: `hypot` took a fifth of a tolerance
    /// study's time in the pivot checks): the pivots of a driveline's dynamic stiffness stay
    /// far inside `1e±150`, and one that overflows reads `inf`, which only sends the solve
    /// to the pivoting dense route.
    fn magnitude(self) -> f64 {
        self.norm_sqr().sqrt()
    }
}

/// Relative size below which a pivot counts as zero: the tree route then reports
/// [`Error::ZeroPivot`] and the caller falls back to a pivoting dense solve.
pub const TREE_PIVOT_TOLERANCE: f64 = 1e-13;

/// A symmetric matrix with the sparsity of a [`Forest`]: its diagonal and, per vertex, the
/// coupling to its parent. Factorization and solve are `O(n)` and branch-free: a root is
/// stored as its own parent with a zero coupling.
#[derive(Debug, Clone)]
pub struct TreeSystem<T> {
    /// (vertex, parent or itself) in elimination order.
    steps: Vec<(usize, usize)>,
    parent: Vec<Option<usize>>,
    diagonal: Vec<T>,
    coupling: Vec<T>,
    inverse_pivots: Vec<T>,
    multipliers: Vec<T>,
    step_factors: Vec<(T, T)>,
    factored: bool,
}

impl<T: TreeScalar> TreeSystem<T> {
    /// A zero matrix with the structure of `forest`.
    pub fn new(forest: &Forest) -> Self {
        let n = forest.len();
        let steps = forest.order.iter().map(|&v| (v, forest.parent[v].unwrap_or(v))).collect();
        Self {
            steps,
            parent: forest.parent.clone(),
            diagonal: vec![T::zero(); n],
            coupling: vec![T::zero(); n],
            inverse_pivots: vec![T::zero(); n],
            multipliers: vec![T::zero(); n],
            step_factors: Vec::with_capacity(n),
            factored: false,
        }
    }

    /// Sets the whole diagonal.
    ///
    /// # Panics
    /// If the length differs from the forest's.
    #[track_caller]
    pub fn set_diagonal(&mut self, diagonal: &[T]) {
        self.diagonal.copy_from_slice(diagonal);
        self.factored = false;
    }

    /// Mutable access to the diagonal.
    pub fn diagonal_mut(&mut self) -> &mut [T] {
        self.factored = false;
        &mut self.diagonal
    }

    /// Mutable access to the couplings: entry `v` is `A[v, parent(v)]`; entries of roots
    /// must stay zero.
    pub fn coupling_mut(&mut self) -> &mut [T] {
        self.factored = false;
        &mut self.coupling
    }

    /// Sets `A[a, b] = A[b, a] = value` for a forest edge.
    ///
    /// # Panics
    /// If `(a, b)` is not an edge of the forest.
    #[track_caller]
    pub fn set_coupling(&mut self, a: usize, b: usize, value: T) {
        let v = if self.parent[a] == Some(b) {
            a
        } else if self.parent[b] == Some(a) {
            b
        } else {
            panic!("({a}, {b}) is not an edge of the forest");
        };
        self.coupling[v] = value;
        self.factored = false;
    }

    /// Factors `A = L D Lᵀ` (no conjugation: complex symmetric) by eliminating leaves first.
    pub fn factor(&mut self) -> Result<()> {
        let scale = self.diagonal.iter().map(|d| d.magnitude()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        // inverse_pivots holds the running pivots until each is final.
        self.inverse_pivots.copy_from_slice(&self.diagonal);
        for &(v, p) in &self.steps {
            let d = self.inverse_pivots[v];
            let size = d.magnitude();
            if size.is_nan() || size <= TREE_PIVOT_TOLERANCE * scale {
                self.factored = false;
                return Err(Error::ZeroPivot { index: v });
            }
            let inv = T::one() / d;
            let l = self.coupling[v] * inv;
            self.multipliers[v] = l;
            self.inverse_pivots[v] = inv;
            if p != v {
                self.inverse_pivots[p] = self.inverse_pivots[p] - l * self.coupling[v];
            }
        }
        // The solve walks the steps in order: keep its factors in that order too.
        self.step_factors.clear();
        let (multipliers, inverse_pivots) = (&self.multipliers, &self.inverse_pivots);
        self.step_factors.extend(self.steps.iter().map(|&(v, _)| (multipliers[v], inverse_pivots[v])));
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the current factorization.
    ///
    /// # Panics
    /// If the system is not factored or `b` has the wrong length.
    #[track_caller]
    pub fn solve_in_place(&self, b: &mut [T]) {
        assert!(self.factored, "factor() the system before solving");
        assert_eq!(b.len(), self.parent.len(), "right-hand side length");
        // Roots are their own parent with multiplier 0: both loops are branch-free.
        for (&(v, p), &(l, _)) in self.steps.iter().zip(&self.step_factors) {
            b[p] = b[p] - l * b[v];
        }
        for (&(v, p), &(l, inv)) in self.steps.iter().zip(&self.step_factors).rev() {
            b[v] = b[v] * inv - l * b[p];
        }
    }

    /// Solves `A x = b` in place like [`TreeSystem::solve_in_place`] and calls `done(v, x_v)`
    /// as soon as each component is final (roots first), so a caller can fuse its own update
    /// into the back substitution.
    ///
    /// # Panics
    /// If the system is not factored or `b` has the wrong length.
    #[track_caller]
    pub fn solve_in_place_with(&self, b: &mut [T], mut done: impl FnMut(usize, T)) {
        assert!(self.factored, "factor() the system before solving");
        assert_eq!(b.len(), self.parent.len(), "right-hand side length");
        for (&(v, p), &(l, _)) in self.steps.iter().zip(&self.step_factors) {
            b[p] = b[p] - l * b[v];
        }
        for (&(v, p), &(l, inv)) in self.steps.iter().zip(&self.step_factors).rev() {
            let x = b[v] * inv - l * b[p];
            b[v] = x;
            done(v, x);
        }
    }

    /// Factors and solves in one call (one right-hand side per matrix, as in a frequency
    /// sweep).
    pub fn factor_solve(&mut self, b: &mut [T]) -> Result<()> {
        self.factor()?;
        self.solve_in_place(b);
        Ok(())
    }

    /// `y = A x`.
    pub fn multiply(&self, x: &[T], y: &mut [T]) {
        for v in 0..self.parent.len() {
            y[v] = self.diagonal[v] * x[v];
        }
        self.add_couplings(x, y);
    }

    /// `y += A x`.
    pub fn multiply_add(&self, x: &[T], y: &mut [T]) {
        for v in 0..self.parent.len() {
            y[v] = y[v] + self.diagonal[v] * x[v];
        }
        self.add_couplings(x, y);
    }

    fn add_couplings(&self, x: &[T], y: &mut [T]) {
        for &(v, p) in &self.steps {
            if p != v {
                y[v] = y[v] + self.coupling[v] * x[p];
                y[p] = y[p] + self.coupling[v] * x[v];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// A random-ish tree: vertex v > 0 hangs from (v * 7 + 3) % v.
    fn sample(n: usize) -> (Forest, Vec<(usize, usize)>) {
        let edges: Vec<(usize, usize)> = (1..n).map(|v| ((v * 7 + 3) % v, v)).collect();
        (Forest::from_edges(n, &edges).unwrap(), edges)
    }

    #[test]
    fn components_are_rooted_at_their_centre() {
        // A path 0 – 1 – 2 – 3 – 4: the centre 2 is the root, so the height is 2, not 4.
        let f = Forest::from_edges(5, &[(0, 1), (1, 2), (2, 3), (3, 4)]).unwrap();
        assert_eq!(f.parent(2), None);
        assert_eq!(*f.order().last().unwrap(), 2);
    }

    /// Random forests (random parents, vertices shuffled, a few components): the order is a
    /// permutation with every vertex before its parent, each parent is a neighbour, each
    /// component has one root, and its height is the component's radius — ⌈d / 2⌉ for
    /// diameter `d`, the least any root gives (diameters by brute-force searches from every
    /// vertex). Adding any edge between two vertices of one component makes a loop.
    #[test]
    fn random_forests_are_rooted_at_their_centres() {
        use crate::random::uniform;
        for case in 0..40u64 {
            let n = 1 + (uniform(7, case, 0) * 60.0) as usize;
            let label: Vec<usize> = {
                let mut l: Vec<usize> = (0..n).collect();
                l.sort_by(|&a, &b| uniform(7, case, 100 + a as u64).total_cmp(&uniform(7, case, 100 + b as u64)));
                l
            };
            // Vertex i > 0 hangs from a random earlier one, except where a new component starts.
            let mut edges = Vec::new();
            for i in 1..n {
                if uniform(7, case, 1000 + i as u64) > 0.1 {
                    let p = (uniform(7, case, 2000 + i as u64) * i as f64) as usize;
                    edges.push((label[i], label[p]));
                }
            }
            let f = Forest::from_edges(n, &edges).unwrap();
            let mut adjacency = vec![Vec::new(); n];
            for &(a, b) in &edges {
                adjacency[a].push(b);
                adjacency[b].push(a);
            }
            let mut sorted = f.order().to_vec();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "case {case}: not a permutation");
            let position: Vec<usize> = {
                let mut p = vec![0; n];
                f.order().iter().enumerate().for_each(|(k, &v)| p[v] = k);
                p
            };
            let distances = |from: usize| {
                let mut d = vec![usize::MAX; n];
                let mut queue = std::collections::VecDeque::from([from]);
                d[from] = 0;
                while let Some(v) = queue.pop_front() {
                    for &w in &adjacency[v] {
                        if d[w] == usize::MAX {
                            d[w] = d[v] + 1;
                            queue.push_back(w);
                        }
                    }
                }
                d
            };
            for v in 0..n {
                match f.parent(v) {
                    Some(p) => {
                        assert!(adjacency[v].contains(&p), "case {case}: parent not a neighbour");
                        assert!(position[v] < position[p], "case {case}: parent before child");
                    }
                    None => {
                        let d = distances(v);
                        let component: Vec<usize> = (0..n).filter(|&w| d[w] != usize::MAX).collect();
                        assert_eq!(component.iter().filter(|&&w| f.parent(w).is_none()).count(), 1);
                        let height = component.iter().map(|&w| d[w]).max().unwrap();
                        let diameter = component
                            .iter()
                            .map(|&w| *distances(w).iter().filter(|&&x| x != usize::MAX).max().unwrap())
                            .max()
                            .unwrap();
                        assert_eq!(height, diameter.div_ceil(2), "case {case}: root {v} is not a centre");
                        if component.len() > 1 {
                            let (a, b) = (component[0], component[component.len() - 1]);
                            let mut looped = edges.clone();
                            looped.push((a, b));
                            assert!(Forest::from_edges(n, &looped).is_none(), "case {case}: loop not found");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn loops_are_detected() {
        assert!(Forest::from_edges(3, &[(0, 1), (1, 2), (2, 0)]).is_none());
        assert!(Forest::from_edges(2, &[(0, 1), (1, 0)]).is_none());
        let f = Forest::from_edges(4, &[(0, 1), (2, 3)]).unwrap();
        assert_eq!(f.order().len(), 4);
        for (k, &v) in f.order().iter().enumerate() {
            if let Some(p) = f.parent(v) {
                assert!(f.order()[k + 1..].contains(&p), "parent after child");
            }
        }
    }

    #[test]
    fn complex_tree_solve_matches_dense_lu() {
        let n = 19;
        let (forest, edges) = sample(n);
        let mut sys = TreeSystem::<c64>::new(&forest);
        let mut dense = Mat::<c64>::zeros(n, n);
        for v in 0..n {
            let d = c64::new(3.0 + v as f64, 0.3 * v as f64 - 1.0);
            sys.diagonal_mut()[v] = d;
            dense[(v, v)] = d;
        }
        for (k, &(a, b)) in edges.iter().enumerate() {
            let z = c64::new(-1.0 - 0.1 * k as f64, 0.05 * k as f64);
            sys.set_coupling(a, b, z);
            dense[(a, b)] = z;
            dense[(b, a)] = z;
        }
        let rhs: Vec<c64> = (0..n).map(|i| c64::new(i as f64, 1.0 - i as f64)).collect();
        let mut x = rhs.clone();
        sys.factor_solve(&mut x).unwrap();
        let lu = crate::ComplexLu::new(dense.as_ref()).unwrap();
        let xd = lu.solve(Mat::from_fn(n, 1, |i, _| rhs[i]).as_ref());
        for i in 0..n {
            // Both backward stable on a well-conditioned matrix: agreement to ~1e-13.
            assert!((x[i] - xd[(i, 0)]).norm() < 1e-12, "{i}");
        }
        let mut y = vec![c64::new(0.0, 0.0); n];
        sys.multiply(&x, &mut y);
        for i in 0..n {
            assert!((y[i] - rhs[i]).norm() < 1e-12);
        }
    }

    #[test]
    fn zero_pivot_is_reported() {
        let forest = Forest::from_edges(2, &[(0, 1)]).unwrap();
        let mut sys = TreeSystem::<f64>::new(&forest);
        // [[1, 1], [1, 1]] is singular: whichever vertex goes first, the second pivot is 0.
        sys.set_diagonal(&[1.0, 1.0]);
        sys.set_coupling(0, 1, 1.0);
        assert!(matches!(sys.factor(), Err(Error::ZeroPivot { .. })));
    }
}
