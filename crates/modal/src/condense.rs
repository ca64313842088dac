//! Static condensation of massless junctions (`inertia_kg_m2: 0`): a body that only joins
//! springs has no dynamics of its own, its angle follows from static equilibrium with its
//! neighbours, and the modes are those of the driveline without it.
//!
//! A massless body with one spring is eliminated with that spring (it takes no energy); with
//! two it turns them into one equivalent spring in series, `k = k₁k₂/(k₁b₁² + k₂a₂²)` on the
//! strain `a₁a₂ θᵢ − b₁b₂ θⱼ` for springs `k₁(a₁θᵢ + b₁θ₀)`, `k₂(a₂θ₀ + b₂θⱼ)` (minimising the
//! energy over `θ₀`; a spring to ground is the case `b₂ = 0`). Either keeps a tree a tree and
//! the spring form that the accurate eigen route needs. A massless body with three or more
//! springs is condensed by the dense Schur complement `K_rr − K_r0 K_00⁻¹ K_0r` instead.
//! Every eliminated angle is recovered from its neighbours afterwards:
//! `θ₀ = −Σ k c₀ (strain without θ₀) / Σ k c₀²`.

use linalg::{Mat, SpringTerm, SymmetricDefiniteEigen};

/// A spring term with its ends; `second` is `None` for ground.
fn coefficient_at(s: &SpringTerm, body: usize) -> f64 {
    if s.first.0 == body { s.first.1 } else { s.second.filter(|(j, _)| *j == body).map_or(0.0, |(_, b)| b) }
}

/// The rest of a term's strain when body `body` is held at 0.
fn strain_without(s: &SpringTerm, body: usize, x: &[f64]) -> f64 {
    let mut r = 0.0;
    if s.first.0 != body {
        r += s.first.1 * x[s.first.0];
    }
    if let Some((j, b)) = s.second
        && j != body
    {
        r += b * x[j];
    }
    r
}

/// The condensed eigenproblem, ready to be solved and expanded.
pub(crate) struct Condensed {
    n: usize,
    /// The massive bodies, in order: reduced index → full index.
    kept: Vec<usize>,
    /// Series eliminations in order: the body and the terms it had then.
    eliminated: Vec<(usize, Vec<SpringTerm>)>,
    /// Bodies left for the dense Schur complement, with the live terms at that point.
    schur: Option<(Vec<usize>, Vec<SpringTerm>)>,
    /// Reduced inertias and springs (reduced indices), when no Schur step is needed.
    reduced_inertias: Vec<f64>,
    reduced_springs: Vec<SpringTerm>,
}

impl Condensed {
    /// Condenses every body of zero inertia out of `springs`.
    pub(crate) fn new(inertias: &[f64], springs: &[SpringTerm]) -> Self {
        let n = inertias.len();
        let mut live: Vec<Option<SpringTerm>> = springs.iter().copied().map(Some).collect();
        let touches = |s: &SpringTerm, b: usize| s.first.0 == b || s.second.is_some_and(|(j, _)| j == b);
        let mut eliminated = Vec::new();
        let mut pending: Vec<usize> = (0..n).filter(|&i| inertias[i] == 0.0).collect();
        loop {
            let mut progress = false;
            let mut still = Vec::new();
            for &b in &pending {
                let at: Vec<usize> = (0..live.len()).filter(|&e| live[e].is_some_and(|s| touches(&s, b))).collect();
                if at.len() > 2 {
                    still.push(b);
                    continue;
                }
                progress = true;
                let terms: Vec<SpringTerm> = at.iter().map(|&e| live[e].expect("live")).collect();
                at.iter().for_each(|&e| live[e] = None);
                if let [s1, s2] = terms[..] {
                    // Orient both: s1 = k1 (a1 θi + b1 θ0), s2 = k2 (a2 θ0 + b2 θj).
                    let other = |s: &SpringTerm| {
                        if s.first.0 == b { s.second } else { Some(s.first) }
                    };
                    let (b1, a2) = (coefficient_at(&s1, b), coefficient_at(&s2, b));
                    let (k1, k2) = (s1.stiffness, s2.stiffness);
                    let denominator = k1 * b1 * b1 + k2 * a2 * a2;
                    let k = k1 * k2 / denominator;
                    let ends: Vec<(usize, f64)> = [(other(&s1), a2), (other(&s2), -b1)]
                        .into_iter()
                        .filter_map(|(end, factor)| end.map(|(i, c)| (i, c * factor)))
                        .collect();
                    match ends[..] {
                        [first, second] => live.push(Some(SpringTerm { stiffness: k, first, second: Some(second) })),
                        [first] => live.push(Some(SpringTerm { stiffness: k, first, second: None })),
                        _ => {} // both springs to ground: no stiffness left for anyone else
                    }
                }
                eliminated.push((b, terms));
            }
            pending = still;
            if pending.is_empty() || !progress {
                break;
            }
        }
        let kept: Vec<usize> = (0..n).filter(|&i| inertias[i] > 0.0).collect();
        let live: Vec<SpringTerm> = live.into_iter().flatten().collect();
        if !pending.is_empty() {
            return Self {
                n,
                kept,
                eliminated,
                schur: Some((pending, live)),
                reduced_inertias: Vec::new(),
                reduced_springs: Vec::new(),
            };
        }
        let mut index = vec![usize::MAX; n];
        kept.iter().enumerate().for_each(|(r, &f)| index[f] = r);
        let reduced_springs = live
            .iter()
            .map(|s| SpringTerm {
                stiffness: s.stiffness,
                first: (index[s.first.0], s.first.1),
                second: s.second.map(|(j, b)| (index[j], b)),
            })
            .collect();
        let reduced_inertias = kept.iter().map(|&i| inertias[i]).collect();
        Self { n, kept, eliminated, schur: None, reduced_inertias, reduced_springs }
    }

    /// Solves the condensed problem; the shapes are expanded to every body.
    pub(crate) fn solve(
        &self,
        inertias: &[f64],
        selection: linalg::Selection,
    ) -> linalg::Result<SymmetricDefiniteEigen> {
        match &self.schur {
            None => {
                SymmetricDefiniteEigen::of_springs_selected(&self.reduced_inertias, &self.reduced_springs, selection)
            }
            Some((zero, live)) => {
                let k = self.schur_complement(zero, live)?;
                let r = self.kept.len();
                let m = Mat::from_fn(r, r, |i, j| if i == j { inertias[self.kept[i]] } else { 0.0 });
                SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref())
            }
        }
    }

    fn dense_k(&self, live: &[SpringTerm]) -> Mat<f64> {
        let mut k = Mat::zeros(self.n, self.n);
        live.iter().for_each(|s| s.add_to(&mut k));
        k
    }

    /// `K_rr − K_r0 K_00⁻¹ K_0r` over the kept bodies.
    fn schur_complement(&self, zero: &[usize], live: &[SpringTerm]) -> linalg::Result<Mat<f64>> {
        let k = self.dense_k(live);
        let (r, z) = (self.kept.len(), zero.len());
        let k00 = Mat::from_fn(z, z, |i, j| linalg::c64::new(k[(zero[i], zero[j])], 0.0));
        let k0r = Mat::from_fn(z, r, |i, j| linalg::c64::new(k[(zero[i], self.kept[j])], 0.0));
        let x = linalg::ComplexLu::new(k00.as_ref())?.solve(k0r.as_ref());
        Ok(Mat::from_fn(r, r, |i, j| {
            let (a, b) = (self.kept[i], self.kept[j]);
            k[(a, b)] - (0..z).map(|p| k[(a, zero[p])] * x[(p, j)].re).sum::<f64>()
        }))
    }

    /// The full `n × modes` shapes from the reduced ones: kept rows copied, eliminated angles
    /// recovered from static equilibrium (Schur set first, then the series eliminations in
    /// reverse).
    pub(crate) fn expand(&self, reduced: linalg::MatRef<'_, f64>) -> Mat<f64> {
        let modes = reduced.ncols();
        let mut full = Mat::zeros(self.n, modes);
        for (r, &f) in self.kept.iter().enumerate() {
            for c in 0..modes {
                full[(f, c)] = reduced[(r, c)];
            }
        }
        if let Some((zero, live)) = &self.schur {
            let k = self.dense_k(live);
            let z = zero.len();
            let k00 = Mat::from_fn(z, z, |i, j| linalg::c64::new(k[(zero[i], zero[j])], 0.0));
            if let Ok(lu) = linalg::ComplexLu::new(k00.as_ref()) {
                let rhs = Mat::from_fn(z, modes, |i, c| {
                    linalg::c64::new(-self.kept.iter().map(|&f| k[(zero[i], f)] * full[(f, c)]).sum::<f64>(), 0.0)
                });
                let x = lu.solve(rhs.as_ref());
                for (i, &b) in zero.iter().enumerate() {
                    for c in 0..modes {
                        full[(b, c)] = x[(i, c)].re;
                    }
                }
            }
        }
        for (b, terms) in self.eliminated.iter().rev() {
            let weight: f64 = terms.iter().map(|s| s.stiffness * coefficient_at(s, *b).powi(2)).sum();
            for c in 0..modes {
                let x = full.col_as_slice(c);
                let value = if weight > 0.0 {
                    -terms.iter().map(|s| s.stiffness * coefficient_at(s, *b) * strain_without(s, *b, x)).sum::<f64>()
                        / weight
                } else {
                    0.0
                };
                full[(*b, c)] = value;
            }
        }
        full
    }
}
