//! Tolerance studies: the draws' distributions, a closed form through the whole pipeline,
//! an independent recomputation of every variant, sharding, and the refusals.

use driveline::Driveline;
use engine::Load;
use tolerance::{ShardId, StudyOptions, ToleranceSpec, merge, nearest_rank, run, sketch::RELATIVE_ACCURACY};
use wheelspeed::{Car, SearchOptions, SteadyOptions};

fn car() -> Car {
    Car::new(
        Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap()
}

fn options() -> StudyOptions {
    StudyOptions {
        gears: vec![Some(2), Some(4)],
        speeds_rpm: vec![1200.0, 1800.0, 2400.0, 3000.0, 3600.0],
        load: Load::Preset,
        search: SearchOptions::default(),
    }
}

fn spec(text: &str) -> ToleranceSpec {
    ToleranceSpec::from_ron_str(text).unwrap()
}

const TEN_PERCENT: &str = "(
    description: \"±10 % on every inertia and stiffness, the crank throws together\",
    parameters: [
        (select: AllInertias, distribution: Uniform(percent: 10.0)),
        (select: AllStiffnesses, distribution: Uniform(percent: 10.0)),
    ],
    groups: [(name: \"crank throws\", members: [\"J2\", \"J3\", \"J4\", \"J5\"])],
)";

/// Uniform, normal and truncated normal factors have their distributions' moments, within
/// four standard errors of 20 000 draws; group members share one draw.
#[test]
fn draws_have_their_distributions() {
    let line = car().driveline().clone();
    let s = spec(
        "(parameters: [
            (select: Name(\"k8\"), distribution: Uniform(percent: 10.0)),
            (select: Name(\"k6\"), distribution: Normal(sigma_percent: 5.0)),
            (select: Name(\"J12\"), distribution: TruncatedNormal(sigma_percent: 8.0, limit_sigmas: 1.0)),
            (select: Names([\"J2\", \"J3\"]), distribution: Uniform(percent: 3.0)),
        ], groups: [(name: \"throws\", members: [\"J2\", \"J3\"])])",
    );
    let r = s.resolve(&line).unwrap();
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    let at = |n: &str| names.iter().position(|&x| x == n).unwrap();
    let n = 20_000;
    let draws: Vec<Vec<f64>> = (0..n).map(|i| r.factors(7, i)).collect();
    let column = |p: usize| draws.iter().map(|d| d[p]).collect::<Vec<f64>>();
    let moments = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (m, v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64)
    };
    let se = 1.0 / (n as f64).sqrt();
    // Uniform ±10 %: mean 1, variance 0.1²/3, all within the bounds.
    let (m, v) = moments(&column(at("k8")));
    let sd = (0.01f64 / 3.0).sqrt();
    assert!((m - 1.0).abs() < 4.0 * sd * se, "uniform mean {m}");
    assert!((v / (sd * sd) - 1.0).abs() < 4.0 * (0.8f64).sqrt() * se, "uniform variance {v}"); // kurtosis 1.8
    assert!(column(at("k8")).iter().all(|f| (0.9..=1.1).contains(f)));
    // Normal σ 5 %.
    let (m, v) = moments(&column(at("k6")));
    assert!((m - 1.0).abs() < 4.0 * 0.05 * se && (v.sqrt() / 0.05 - 1.0).abs() < 4.0 * se, "normal {m} {v}");
    // Truncated at 1σ: inside the limits, symmetric, σ of the cut normal 0.538·8 % (closed
    // form √(1 − 2φ(1)/(2Φ(1) − 1)) = 0.5377).
    let t = column(at("J12"));
    assert!(t.iter().all(|f| (0.92..=1.08).contains(f)));
    let (m, v) = moments(&t);
    assert!((m - 1.0).abs() < 4.0 * 0.043 * se && (v.sqrt() / (0.5377 * 0.08) - 1.0).abs() < 0.02, "{m} {v}");
    // The group shares its draw.
    assert!(draws.iter().all(|d| d[at("J2")] == d[at("J3")]));
    // Keyed: sample 123 is the same alone.
    assert_eq!(r.factors(7, 123), draws[123]);
    assert_ne!(r.factors(8, 123), draws[123]);
}

/// Every stiffness scaled by one shared factor f moves every natural frequency by exactly √f
/// (ω² is an eigenvalue of M⁻¹K): the pipeline's percentiles are the nominal frequency times
/// √ of the factors' percentiles, and each frequency's driver is a stiffness with ρ = 1.
#[test]
fn one_shared_stiffness_factor_scales_every_frequency_by_its_root() {
    let car = car();
    let all: Vec<String> = car
        .driveline()
        .parameters()
        .into_iter()
        .filter(|p| p.kind == driveline::ParameterKind::Stiffness)
        .map(|p| format!("{:?}", p.name))
        .collect();
    let s = spec(&format!(
        "(parameters: [(select: AllStiffnesses, distribution: Uniform(percent: 20.0))],
          groups: [(name: \"all\", members: [{}])])",
        all.join(", ")
    ));
    let shard = run(&car, &s, 60, 3, ShardId::WHOLE, &options(), &|_| {}).unwrap();
    let summary = merge(std::slice::from_ref(&shard)).unwrap();
    let factors: Vec<f64> = shard.samples.iter().map(|x| x.factors[0]).collect();
    for (g, gear) in summary.per_gear.iter().enumerate() {
        for m in &gear.modes {
            for (k, &q) in summary.quantiles.iter().enumerate() {
                let expected = m.nominal_hz * nearest_rank(&factors, q).sqrt();
                // Rounding of two eigen solves: 1e-10 relative (the modes' own accuracy bound).
                assert!((m.percentiles_hz[k] / expected - 1.0).abs() < 1e-10, "gear {g} mode {}", m.mode);
            }
            assert!((m.drivers[0].spearman - 1.0).abs() < 1e-12);
        }
    }
}

/// Each variant recomputed on another route (one `with_scaled_parameter` per factor, then
/// the modal crate and a steady-state sweep directly) gives the shard's frequencies exactly
/// and its amplitudes within the sketch's accuracy; a 0 % study is the nominal search
/// pattern's free bands.
#[test]
fn variants_recomputed_independently_agree() {
    let car = car();
    let s = spec(TEN_PERCENT);
    let o = options();
    let shard = run(&car, &s, 12, 11, ShardId::WHOLE, &o, &|_| {}).unwrap();
    let summary = merge(std::slice::from_ref(&shard)).unwrap();
    let mut amplitudes = vec![Vec::new(); shard.amplitudes.len()];
    for sample in &shard.samples {
        let mut line = car.driveline().clone();
        for (name, &f) in shard.header.parameters.iter().zip(&sample.factors) {
            line = line.with_scaled_parameter(name, f).unwrap();
        }
        let variant = car.with_driveline(line.clone()).unwrap();
        for (g, &gear) in o.gears.iter().enumerate() {
            let modes = modal::Modes::new(&line.assemble(gear).unwrap()).unwrap();
            let elastic: Vec<f64> = modes.frequencies_hz().into_iter().filter(|&f| f > 0.0).collect();
            assert_eq!(elastic, sample.frequencies_hz[g]);
        }
        let states = variant.sweep(&o.gears, &o.speeds_rpm, &o.load, SteadyOptions::default()).unwrap();
        let values = states.iter().flat_map(|st| st.wheels.iter().flat_map(|w| w.amplitudes()));
        for (cell, v) in values.enumerate() {
            amplitudes[cell].push(v);
        }
    }
    let (speeds, wheels, orders) = (o.speeds_rpm.len(), 4, shard.header.orders.len());
    for (g, gear) in summary.per_gear.iter().enumerate() {
        for (w, wheel) in gear.amplitudes_rad_s.iter().enumerate() {
            for (k, &q) in summary.quantiles.iter().enumerate() {
                for r in 0..speeds {
                    for order in 0..orders {
                        let exact = nearest_rank(&amplitudes[((g * speeds + r) * wheels + w) * orders + order], q);
                        let got = wheel.percentiles[k][r][order];
                        assert!((got - exact).abs() <= RELATIVE_ACCURACY * exact * (1.0 + 1e-9), "{got} vs {exact}");
                    }
                }
            }
        }
    }
    // No tolerance: every variant is the nominal car.
    let none = spec("(parameters: [(select: AllStiffnesses, distribution: Uniform(percent: 0.0))])");
    let summary = merge(&[run(&car, &none, 3, 1, ShardId::WHOLE, &o, &|_| {}).unwrap()]).unwrap();
    let nominal = car.search_pattern(&o.gears, &o.speeds_rpm, &o.load, &o.search).unwrap();
    let bands: Vec<_> = summary.robust_free_bands.iter().map(|b| (b.gear, b.from_rpm, b.to_rpm)).collect();
    let expected: Vec<_> = nominal.free_bands.iter().map(|b| (b.gear, b.from_rpm, b.to_rpm)).collect();
    assert_eq!(bands, expected);
    assert!(summary.per_gear.iter().flat_map(|g| &g.free_probability).all(|&p| p == 0.0 || p == 1.0));
}

/// Shards 1/3, 2/3, 3/3 merged, in any order, print exactly what the unsharded run prints.
#[test]
fn sharded_runs_merge_to_the_unsharded_summary() {
    let car = car();
    let s = spec(TEN_PERCENT);
    let o = options();
    let whole =
        serde_json::to_string(&merge(&[run(&car, &s, 10, 5, ShardId::WHOLE, &o, &|_| {}).unwrap()]).unwrap()).unwrap();
    let shards: Vec<_> =
        (1..=3).map(|i| run(&car, &s, 10, 5, ShardId { index: i, count: 3 }, &o, &|_| {}).unwrap()).collect();
    let merged =
        serde_json::to_string(&merge(&[shards[2].clone(), shards[0].clone(), shards[1].clone()]).unwrap()).unwrap();
    assert!(merged == whole, "the merged summary differs from the unsharded one");
    // Through the shard files' JSON too.
    let back: Vec<tolerance::Shard> =
        shards.iter().map(|x| serde_json::from_str(&serde_json::to_string(x).unwrap()).unwrap()).collect();
    assert!(serde_json::to_string(&merge(&back).unwrap()).unwrap() == whole, "differs after the JSON round trip");
    // Refusals: a shard missing, a shard twice, another study.
    let err = merge(&shards[..2]).unwrap_err().to_string();
    assert!(err.contains("samples 6…9 are missing"), "{err}");
    let err = merge(&[shards[0].clone(), shards[2].clone()]).unwrap_err().to_string();
    assert!(err.contains("sample 3 is missing"), "{err}");
    let err =
        merge(&[shards[0].clone(), shards[0].clone(), shards[1].clone(), shards[2].clone()]).unwrap_err().to_string();
    assert!(err.contains("is twice"), "{err}");
    let other = run(&car, &s, 10, 6, ShardId { index: 3, count: 3 }, &o, &|_| {}).unwrap();
    let err = merge(&[shards[0].clone(), shards[1].clone(), other]).unwrap_err().to_string();
    assert!(err.contains("another study"), "{err}");
    // A shard whose sketches are keyed otherwise (another version's) is refused, not misread.
    let mut keyed_otherwise = shards[2].clone();
    keyed_otherwise.header.amplitude_keys = "ddsketch log, alpha 0.005".to_owned();
    let err = merge(&[shards[0].clone(), shards[1].clone(), keyed_otherwise]).unwrap_err().to_string();
    assert!(err.contains("keys its amplitude sketches as"), "{err}");
}

#[test]
fn bad_specifications_are_named() {
    let line = car().driveline().clone();
    let err = |text: &str| match ToleranceSpec::from_ron_str(text) {
        Ok(s) => s.resolve(&line).unwrap_err().to_string(),
        Err(e) => e.to_string(),
    };
    assert!(
        err("(parameters: [(select: Name(\"k99\"), distribution: Uniform(percent: 5.0))])")
            .contains("no parameter `k99` in the set (known: J1,")
    );
    assert!(err("(parameters: [(select: Name(\"k8\"), distribution: Uniform(percent: 120.0))])").contains("0 … <100"));
    assert!(
        err("(parameters: [(select: Name(\"k8\"), distribution: Normal(sigma_percent: 30.0))])")
            .contains("use TruncatedNormal")
    );
    assert!(
        err("(parameters: [(select: Name(\"k8\"), distribution: Uniform(percent: 5.0))],
              groups: [(name: \"g\", members: [\"k6\"])])")
        .contains("group `g`: `k6` is not a varied parameter")
    );
    assert!(
        err("(parameters: [(select: Name(\"k8\"), distribution: Uniform(percent: 5.0))], parameter_set: \"rabeih\")")
            .contains("parameter_set")
    );
    let e = err("(parameters: [(select: Name(\"k8\"),\n  distribution: Uniform(pct: 5.0))])");
    assert!(e.starts_with("line 2, column"), "{e}");
}
