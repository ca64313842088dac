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
        let mut union = (0..n).collect::<Vec<_>>();
        fn find(u: &mut [usize], mut x: usize) -> usize {
            while u[x] != x {
                u[x] = u[u[x]];
                x = u[x];
            }
            x
        }
        let mut degree = vec![0usize; n + 1];
        for &(a, b) in edges {
            assert!(a < n && b < n, "edge ({a}, {b}) out of range for {n} vertices");
            if a == b {
                continue;
            }
            let (ra, rb) = (find(&mut union, a), find(&mut union, b));
            if ra == rb {
                return None;
            }
            union[ra] = rb;
            degree[a] += 1;
            degree[b] += 1;
        }
        // Compressed adjacency, each vertex's neighbours in edge order.
        let mut start = vec![0usize; n + 1];
        for v in 0..n {
            start[v + 1] = start[v] + degree[v];
        }
        let mut next = start.clone();
        let mut neighbours = vec![0usize; start[n]];
        for &(a, b) in edges.iter().filter(|(a, b)| a != b) {
            neighbours[next[a]] = b;
            next[a] += 1;
            neighbours[next[b]] = a;
            next[b] += 1;
        }
        let adjacency = |v: usize| &neighbours[start[v]..start[v + 1]];
        // Breadth-first search from `root` over vertices not yet `seen`, appending to `out`.
        let bfs_from = |root: usize, seen: &mut [bool], parent: &mut [Option<usize>], out: &mut Vec<usize>| {
            seen[root] = true;
            parent[root] = None;
            let mut head = out.len();
            out.push(root);
            while head < out.len() {
                let v = out[head];
                head += 1;
                for &w in adjacency(v) {
                    if !seen[w] {
                        seen[w] = true;
                        parent[w] = Some(v);
                        out.push(w);
                    }
                }
            }
        };
        let mut parent = vec![None; n];
        let mut visited = vec![false; n];
        let mut bfs = Vec::with_capacity(n);
        // Scratch for the two searches that find a component's centre, reset after each.
        let mut seen = vec![false; n];
        let mut path_parent = vec![None; n];
        let mut component = Vec::with_capacity(n);
        for seed in (0..n).rev() {
            if visited[seed] {
                continue;
            }
            // Root each component at its centre (the middle of a longest path), which
            // minimises the tree's height: the eliminations along independent branches then
            // overlap and the dependent chain of a solve is as short as it can be.
            component.clear();
            bfs_from(seed, &mut seen, &mut path_parent, &mut component);
            let far = *component.last().expect("component has its seed");
            component.iter().for_each(|&v| seen[v] = false);
            component.clear();
            bfs_from(far, &mut seen, &mut path_parent, &mut component);
            component.iter().for_each(|&v| seen[v] = false);
            let mut path = vec![*component.last().expect("component has a vertex")];
            while let Some(p) = path_parent[*path.last().expect("non-empty")] {
                path.push(p);
            }
            let centre = path[path.len() / 2];
            bfs_from(centre, &mut visited, &mut parent, &mut bfs);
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
