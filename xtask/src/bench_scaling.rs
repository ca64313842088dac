//! `cargo xtask bench-scaling`: the large-model modal benchmarks (issue 11) as one table, with
//! the growth exponent fitted to each benchmark's sizes.
//!
//! It reads what `cargo bench -p wheelspeed-modal --bench large` left in criterion's output
//! (`<target>/criterion/large/<benchmark>/<n>/new/estimates.json`, the mean and its standard
//! error in nanoseconds) and runs nothing itself, so the table is always the benchmark's own
//! figures. The exponent `p` of `t ≈ c nᵖ` is the least-squares slope of `ln t` against
//! `ln n` over every size measured; the last step's slope (between the two largest sizes) is
//! shown beside it, since the small sizes carry fixed costs that flatten the fit.

use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Criterion's benchmark group of `crates/modal/benches/large.rs`.
const GROUP: &str = "large";

/// One benchmark's measured sizes: `n` → (mean, standard error) in seconds.
type Series = BTreeMap<u64, (f64, f64)>;

/// Prints the table for the criterion output under `criterion_dir` (default: the target
/// directory's `criterion`).
pub fn run(root: &Path, criterion_dir: Option<PathBuf>) -> Result<()> {
    let dir = criterion_dir.unwrap_or_else(|| default_criterion_dir(root));
    let series = read_group(&dir.join(GROUP))?;
    print!("{}", render(&series));
    Ok(())
}

/// `$CARGO_TARGET_DIR/criterion`, else `<workspace>/target/criterion`.
fn default_criterion_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from).join("criterion")
}

/// Every benchmark of the group with sizes (a directory per `n` holding `new/estimates.json`);
/// benchmarks without a size (`shaft10000_below_10khz`) are left out.
fn read_group(group: &Path) -> Result<BTreeMap<String, Series>> {
    let missing = || {
        format!(
            "no criterion results in {}: run `cargo bench -p wheelspeed-modal --bench large` first \
             (or pass --criterion-dir)",
            group.display()
        )
    };
    let entries = std::fs::read_dir(group).with_context(missing)?;
    let mut out = BTreeMap::new();
    for entry in entries {
        let bench = entry.with_context(missing)?.path();
        let Some(name) = bench.file_name().and_then(|n| n.to_str()).map(str::to_owned) else { continue };
        let mut series = Series::new();
        for size in std::fs::read_dir(&bench).with_context(|| format!("reading {}", bench.display()))? {
            let size = size.with_context(|| format!("reading {}", bench.display()))?.path();
            let Some(n) = size.file_name().and_then(|n| n.to_str()).and_then(|n| n.parse::<u64>().ok()) else {
                continue;
            };
            let file = size.join("new").join("estimates.json");
            if file.is_file() {
                series.insert(n, read_mean(&file)?);
            }
        }
        if !series.is_empty() {
            out.insert(name, series);
        }
    }
    if out.is_empty() {
        bail!(missing());
    }
    Ok(out)
}

/// The mean and its standard error \[s\] from a criterion `estimates.json`.
fn read_mean(file: &Path) -> Result<(f64, f64)> {
    let text = std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not criterion's JSON", file.display()))?;
    let field = |key: &str| {
        json["mean"][key]
            .as_f64()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .with_context(|| format!("{}: no finite `mean.{key}`", file.display()))
    };
    Ok((field("point_estimate")? * 1e-9, field("standard_error")? * 1e-9))
}

/// The least-squares slope of `ln t` against `ln n` (`None` for fewer than two sizes).
fn fitted_exponent(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let logs: Vec<(f64, f64)> = points.iter().map(|&(n, t)| (n.ln(), t.ln())).collect();
    let k = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|p| p.0).sum::<f64>() / k, logs.iter().map(|p| p.1).sum::<f64>() / k);
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A duration with a unit that keeps three or four significant digits.
fn duration(seconds: f64) -> String {
    match seconds {
        s if s >= 1.0 => format!("{s:.3} s"),
        s if s >= 1e-3 => format!("{:.2} ms", s * 1e3),
        s => format!("{:.1} µs", s * 1e6),
    }
}

/// The table: a column per size measured by any benchmark, the fitted and the last step's
/// exponent.
fn render(series: &BTreeMap<String, Series>) -> String {
    use comfy_table::{ContentArrangement, Table, presets};
    let sizes: std::collections::BTreeSet<u64> = series.values().flat_map(|s| s.keys().copied()).collect();
    let mut table = Table::new();
    table.load_preset(presets::ASCII_MARKDOWN).set_content_arrangement(ContentArrangement::Disabled);
    let mut header = vec!["benchmark (mean ± s.e.)".to_owned()];
    header.extend(sizes.iter().map(|n| format!("n = {n}")));
    header.extend(["fitted exponent".to_owned(), "last step".to_owned()]);
    table.set_header(header);
    for (name, s) in series {
        let mut row = vec![name.clone()];
        row.extend(
            sizes
                .iter()
                .map(|n| s.get(n).map_or("–".to_owned(), |&(t, e)| format!("{} ± {}", duration(t), duration(e)))),
        );
        let points: Vec<(f64, f64)> = s.iter().map(|(&n, &(t, _))| (n as f64, t)).collect();
        let exponent = |p: Option<f64>| p.map_or("–".to_owned(), |p| format!("{p:.2}"));
        row.push(exponent(fitted_exponent(&points)));
        row.push(exponent(fitted_exponent(&points[points.len().saturating_sub(2)..])));
        table.add_row(row);
    }
    format!("{table}\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A power law `t = c n^p` is fitted back to `p` (to rounding of the logarithms), and a
    /// single size gives no exponent.
    #[test]
    fn the_exponent_of_a_power_law_is_recovered() {
        for p in [1.0, 1.7, 2.0, 3.0] {
            let points: Vec<(f64, f64)> =
                [19.0, 100.0, 1000.0, 10_000.0].iter().map(|&n| (n, 3e-8 * f64::powf(n, p))).collect();
            let fitted = fitted_exponent(&points).unwrap();
            assert!((fitted - p).abs() < 1e-12, "{fitted} against {p}");
        }
        assert_eq!(fitted_exponent(&[(100.0, 1.0)]), None);
    }

    /// Criterion's layout read back: sizes of each benchmark in order, the mean in seconds,
    /// benchmarks without sizes left out, and a clear error for a directory without results.
    #[test]
    fn criterion_output_is_read_by_benchmark_and_size() {
        let dir = tempfile::tempdir().unwrap();
        let group = dir.path().join(GROUP);
        let write = |bench: &str, n: &str, mean_ns: f64| {
            let d = group.join(bench).join(n).join("new");
            std::fs::create_dir_all(&d).unwrap();
            let json = format!(r#"{{"mean": {{"point_estimate": {mean_ns}, "standard_error": 1000.0}}}}"#);
            std::fs::write(d.join("estimates.json"), json).unwrap();
        };
        write("all_undamped_chain", "1000", 2.0e7);
        write("all_undamped_chain", "100", 4.0e5);
        write("all_undamped_chain", "19", 1.8e4);
        std::fs::create_dir_all(group.join("shaft10000_below_10khz").join("new")).unwrap();
        let series = read_group(&group).unwrap();
        assert_eq!(series.keys().collect::<Vec<_>>(), ["all_undamped_chain"]);
        let chain = &series["all_undamped_chain"];
        assert_eq!(chain.keys().copied().collect::<Vec<_>>(), [19, 100, 1000]);
        assert!((chain[&1000].0 - 0.02).abs() < 1e-15);
        let table = render(&series);
        assert!(table.contains("20.00 ms ± 1.0 µs"), "{table}");
        assert!(table.contains("1.70"), "last step ln(50)/ln(10) = 1.70: {table}");
        let empty = tempfile::tempdir().unwrap();
        let error = read_group(&empty.path().join(GROUP)).unwrap_err().to_string();
        assert!(error.contains("cargo bench -p wheelspeed-modal --bench large"), "{error}");
    }
}
