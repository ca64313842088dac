//! The two routes against closed forms: the harmonic solve against the 2×2 inverse of a
//! two-inertia system's dynamic stiffness, Newmark against the exact forced response of a
//! single degree of freedom (second-order convergence), energy conservation when undamped,
//! and tree and dense routes against each other.

use integrate::{HarmonicSolver, LinearSystem, Newmark, State};
use linalg::{Mat, c64};

fn two_inertia(j1: f64, j2: f64, k: f64, c: f64, kg: f64, cg: f64) -> LinearSystem {
    // J1 –(k, c)– J2 –(kg, cg)– ground.
    let m = Mat::from_fn(2, 2, |i, j| if i == j { [j1, j2][i] } else { 0.0 });
    let cm = Mat::from_fn(2, 2, |i, j| [[c, -c], [-c, c + cg]][i][j]);
    let km = Mat::from_fn(2, 2, |i, j| [[k, -k], [-k, k + kg]][i][j]);
    LinearSystem::new(&m, &cm, &km).unwrap()
}

#[test]
fn two_inertia_frequency_response_is_the_closed_form() {
    let (j1, j2, k, c, kg, cg) = (1.0, 0.3, 5e4, 4.0, 2e3, 10.0);
    let sys = two_inertia(j1, j2, k, c, kg, cg);
    assert!(sys.is_tree());
    let mut solver = HarmonicSolver::new(&sys);
    for f_hz in [1.0, 7.3, 20.0, 45.0, 70.0, 200.0] {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let i = c64::new(0.0, 1.0);
        let z11 = k - w * w * j1 + i * w * c;
        let z12 = -(k + i * w * c);
        let z22 = k + kg - w * w * j2 + i * w * (c + cg);
        let det = z11 * z22 - z12 * z12;
        // Unit torque on J1: X = Z⁻¹ e₁ = [z22, −z12]/det.
        let expected = [z22 / det, -z12 / det];
        let mut x = [c64::new(1.0, 0.0), c64::new(0.0, 0.0)];
        solver.solve(w, &mut x).unwrap();
        for d in 0..2 {
            // Rounding of a 2×2 elimination relative to the response size.
            assert!((x[d] - expected[d]).norm() < 1e-12 * expected[d].norm(), "{f_hz} Hz dof {d}");
        }
    }
}

#[test]
fn tree_and_dense_routes_agree() {
    // A chain of 6 with a ground spring (tree) and the same with an extra spring closing a
    // loop (dense); the loop spring is tiny so both describe nearly the same system, but the
    // check is each route against its own residual.
    let n = 6;
    let chain = |loop_k: f64| {
        let inertias: Vec<f64> = (0..n).map(|i| 0.1 + 0.05 * i as f64).collect();
        let mut springs: Vec<Spring> = (0..n - 1).map(|i| (i, Some(i + 1), 1e5 * (1.0 + i as f64), 1.0)).collect();
        springs.push((n - 1, None, 2e3, 5.0));
        if loop_k > 0.0 {
            springs.push((0, Some(n - 1), loop_k, 0.0));
        }
        assemble(&inertias, &springs)
    };
    for (sys, tree) in [(chain(0.0), true), (chain(1e3), false)] {
        assert_eq!(sys.is_tree(), tree);
        let mut solver = HarmonicSolver::new(&sys);
        let w = 2.0 * std::f64::consts::PI * 33.0;
        let f: Vec<c64> = (0..n).map(|i| c64::new(if i == 0 { 10.0 } else { 0.0 }, 0.0)).collect();
        let mut x = f.clone();
        solver.solve(w, &mut x).unwrap();
        // Residual ‖Z x − f‖ against ε · ‖Z‖ ‖x‖.
        let (m, c, k) = (sys.mass(), sys.damping(), sys.stiffness());
        let mut worst: f64 = 0.0;
        let xmax = x.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..n {
            let mut r = -f[i];
            for j in 0..n {
                r += c64::new(k[(i, j)] - w * w * m[(i, j)], w * c[(i, j)]) * x[j];
            }
            worst = worst.max(r.norm());
        }
        assert!(worst < 1e3 * f64::EPSILON * 1e6 * xmax.max(1e-30) + 1e-12, "tree={tree}: residual {worst}");
    }
}

/// Single degree of freedom J ẍ + c ẋ + k x = F cos(ωt), started on its steady orbit.
fn sdof_error(step: f64) -> f64 {
    let (j, c, k, f, w) = (0.2, 3.0, 4e4, 10.0, 2.0 * std::f64::consts::PI * 60.0);
    let sys =
        LinearSystem::new(&Mat::from_fn(1, 1, |_, _| j), &Mat::from_fn(1, 1, |_, _| c), &Mat::from_fn(1, 1, |_, _| k))
            .unwrap();
    let x_amp = c64::new(f, 0.0) / c64::new(k - w * w * j, w * c);
    let exact = |t: f64| (x_amp * c64::from_polar(1.0, w * t)).re;
    let v0 = (x_amp * c64::new(0.0, w)).re;
    let mut nm = Newmark::new(&sys, step, State { position: vec![exact(0.0)], velocity: vec![v0] }, &[f]).unwrap();
    let steps = (0.1 / step).round() as usize;
    let mut err: f64 = 0.0;
    for s in 1..=steps {
        let t = s as f64 * step;
        nm.step(&[f * (w * t).cos()]);
        err = err.max((nm.position()[0] - exact(t)).abs());
    }
    assert_eq!(nm.factorizations(), 1, "the effective matrix is factored once");
    assert_eq!(nm.steps(), steps);
    err / x_amp.norm()
}

#[test]
fn newmark_converges_at_second_order_to_the_exact_forced_response() {
    let e1 = sdof_error(1e-4);
    let e2 = sdof_error(5e-5);
    // Trapezoidal rule: phase error ∝ (ωh)²; halving h divides the error by 4 (± 10 %).
    let ratio = e1 / e2;
    assert!((ratio - 4.0).abs() < 0.4, "ratio {ratio} ({e1:e}, {e2:e})");
    // At ωh = 0.038 the relative error over 6 periods is below 1e-3.
    assert!(e1 < 1e-3, "{e1}");
}

#[test]
fn undamped_newmark_conserves_energy() {
    let sys = two_inertia(1.0, 0.3, 5e4, 0.0, 2e3, 0.0);
    let mut nm =
        Newmark::new(&sys, 1e-4, State { position: vec![0.01, -0.02], velocity: vec![1.0, 0.0] }, &[0.0, 0.0]).unwrap();
    let e0 = sys.energy(nm.position(), nm.velocity());
    for _ in 0..20_000 {
        nm.step(&[0.0, 0.0]);
    }
    let e1 = sys.energy(nm.position(), nm.velocity());
    // The trapezoidal rule conserves the quadratic invariant of a linear system exactly;
    // what remains is rounding accumulated over 2e4 steps (≈ √steps · ε · stiffness ratio).
    assert!((e1 - e0).abs() < 1e-10 * e0, "{e0} → {e1}");
}

#[test]
fn static_response_and_bad_input() {
    let sys = two_inertia(1.0, 0.3, 5e4, 4.0, 2e3, 10.0);
    // Torque T on J1 twists k by T/k and the ground spring by T/kg.
    let x = sys.static_response(&[100.0, 0.0]).unwrap();
    assert!((x[1] - 100.0 / 2e3).abs() < 1e-14);
    assert!((x[0] - x[1] - 100.0 / 5e4).abs() < 1e-14);
    let free = two_inertia(1.0, 0.3, 5e4, 4.0, 0.0, 0.0);
    assert!(matches!(free.static_response(&[1.0, 0.0]), Err(integrate::Error::Singular { .. })));
    let bad = Mat::from_fn(1, 1, |_, _| f64::NAN);
    assert!(LinearSystem::new(&bad, &bad, &bad).is_err());
    assert!(matches!(Newmark::new(&sys, 0.0, State::rest(2), &[0.0, 0.0]), Err(integrate::Error::Step(_))));
}

/// A spring and damper from a body to another or to ground: (body, other, k, c).
type Spring = (usize, Option<usize>, f64, f64);

/// `M`, `C`, `K` of bodies on springs with parallel dampers.
fn assemble(inertias: &[f64], springs: &[Spring]) -> LinearSystem {
    let n = inertias.len();
    let m = Mat::from_fn(n, n, |i, j| if i == j { inertias[i] } else { 0.0 });
    let mut k = Mat::<f64>::zeros(n, n);
    let mut c = Mat::<f64>::zeros(n, n);
    for &(a, b, kv, cv) in springs {
        k[(a, a)] += kv;
        c[(a, a)] += cv;
        if let Some(b) = b {
            k[(b, b)] += kv;
            k[(a, b)] -= kv;
            k[(b, a)] -= kv;
            c[(b, b)] += cv;
            c[(a, b)] -= cv;
            c[(b, a)] -= cv;
        }
    }
    LinearSystem::new(&m, &c, &k).unwrap()
}

/// A branched tree (a comb of 9 with ground springs at both ends of its spine), or with one
/// more spring closing a loop.
fn comb(loop_spring: bool) -> LinearSystem {
    let n = 9;
    let inertias: Vec<f64> = (0..n).map(|i| 0.05 + 0.1 * (i % 4) as f64).collect();
    let mut springs: Vec<Spring> = (1..n)
        .map(|i| (if i % 3 == 2 { i - 2 } else { i - 1 }, Some(i), 3e4 * (1.0 + (i % 5) as f64), 0.3 * i as f64))
        .collect();
    springs.extend([(0, None, 1e3, 2.0), (n - 1, None, 5e2, 1.0)]);
    if loop_spring {
        springs.push((2, Some(7), 1e2, 0.0));
    }
    assemble(&inertias, &springs)
}

/// `solve_many` is `solve` frequency by frequency, bit for bit, on the interleaved route
/// (a block count that is not a multiple of the lanes, ω = 0 among them, extra damping), on
/// the dense route (a loop), and where a lane meets a zero pivot.
#[test]
fn solving_many_frequencies_at_once_is_solving_each() {
    let omegas = [0.0, 31.0, 77.5, 120.0, 260.0, 400.0, 1e3];
    for (sys, tree) in [(comb(false), true), (comb(true), false)] {
        assert_eq!(sys.is_tree(), tree);
        let n = sys.len();
        let extra: Vec<f64> = (0..n).map(|i| if i % 4 == 1 { 7.5 } else { 0.0 }).collect();
        let rhs: Vec<c64> = (0..omegas.len() * n).map(|i| c64::new((i % 5) as f64 - 1.5, (i % 3) as f64)).collect();
        let mut many = rhs.clone();
        HarmonicSolver::with_added_damping(&sys, &extra).solve_many(&omegas, &mut many).unwrap();
        let copied = sys.with_added_damping(&extra);
        let mut one = HarmonicSolver::new(&copied);
        for (f, (&w, x)) in omegas.iter().zip(many.chunks(n)).enumerate() {
            let mut y = rhs[f * n..(f + 1) * n].to_vec();
            one.solve(w, &mut y).unwrap();
            assert_eq!(x, &y[..], "ω = {w}, tree {tree}");
        }
    }
    // J1 = 1 on a spring of 4 to J2 = 2, J2 grounded by 4: at ω = 2 both diagonal entries of
    // K − ω²M vanish, so the first pivot is zero whichever end is eliminated first, yet the
    // matrix [[0, −4], [−4, 0]] is regular: the block falls back to the pivoting LU.
    let m = Mat::from_fn(2, 2, |i, j| if i == j { [1.0, 2.0][i] } else { 0.0 });
    let k = Mat::from_fn(2, 2, |i, j| [[4.0, -4.0], [-4.0, 8.0]][i][j]);
    let sys = LinearSystem::new(&m, &Mat::zeros(2, 2), &k).unwrap();
    let omegas = [1.0, 2.0, 3.0];
    let rhs = [c64::new(1.0, 0.0), c64::new(0.0, 0.0)].repeat(3);
    let mut many = rhs.clone();
    HarmonicSolver::new(&sys).solve_many(&omegas, &mut many).unwrap();
    // At ω = 2: x = [[0, −4], [−4, 0]]⁻¹ e₁ = [0, −1/4].
    assert!((many[2] - c64::new(0.0, 0.0)).norm() < 1e-15 && (many[3] - c64::new(-0.25, 0.0)).norm() < 1e-15);
    for (f, &w) in omegas.iter().enumerate() {
        let mut y = rhs[2 * f..2 * f + 2].to_vec();
        HarmonicSolver::new(&sys).solve(w, &mut y).unwrap();
        assert_eq!(&many[2 * f..2 * f + 2], &y[..], "ω = {w}");
    }
}
