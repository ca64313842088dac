//! The tolerance specification: which parameters vary, how, and which vary together.

use crate::{Error, Result};
use driveline::{Driveline, ELEMENT_SET, Parameter, ParameterKind};
use linalg::random;
use serde::Deserialize;

/// A tolerance specification as written in RON (`data/tolerances/*.ron`).
///
/// ```ron
/// (
///     description: "±10 % on every inertia and stiffness",
///     parameter_set: "elements",
///     parameters: [
///         (select: AllInertias, distribution: Uniform(percent: 10.0)),
///         (select: AllStiffnesses, distribution: Uniform(percent: 10.0)),
///     ],
///     groups: [(name: "crank throws", members: ["J2", "J3", "J4", "J5"])],
/// )
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceSpec {
    /// One line for listings and the report.
    #[serde(default)]
    pub description: String,
    /// The parameter set the names refer to: `elements` (every inertia and stiffness on its
    /// own, the default) or a generator's set in the vehicle's RON, whose derived values follow.
    #[serde(default = "element_set")]
    pub parameter_set: String,
    /// Which parameters vary and how; a parameter matched by several entries takes the last.
    pub parameters: Vec<Tolerance>,
    /// Parameters that vary together: the members share one draw (fully correlated), each
    /// through its own distribution — the four crank throws machined in one set-up.
    #[serde(default)]
    pub groups: Vec<Group>,
}

fn element_set() -> String {
    ELEMENT_SET.to_owned()
}

/// One entry of [`ToleranceSpec::parameters`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// The parameters it applies to.
    pub select: Select,
    /// Their distribution, as a factor on the nominal value.
    pub distribution: Distribution,
}

/// Which parameters a [`Tolerance`] applies to.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum Select {
    /// One parameter by name (`k8`, `J12`, a set's scalar `x`).
    Name(String),
    /// Several by name.
    Names(Vec<String>),
    /// Every inertia of the set.
    AllInertias,
    /// Every stiffness of the set.
    AllStiffnesses,
}

/// A parameter's distribution as a factor `f` on its nominal value (`f > 0` always).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub enum Distribution {
    /// `f` uniform in `1 ± percent/100`.
    Uniform {
        /// Half-width \[%\], below 100.
        percent: f64,
    },
    /// `f = 1 + σ z`, `z` standard normal; `σ` at most [`MAX_NORMAL_SIGMA_PERCENT`] so that no
    /// draw reaches `f ≤ 0` (the deviates are bounded by `|z| < 8.6`).
    Normal {
        /// Standard deviation \[%\].
        sigma_percent: f64,
    },
    /// `f = 1 + σ z` with `z` standard normal truncated to `|z| ≤ limit_sigmas`
    /// (rejection on the counter-based draws).
    TruncatedNormal {
        /// Standard deviation of the untruncated normal \[%\].
        sigma_percent: f64,
        /// Where it is cut, in σ (at least [`MIN_TRUNCATION_SIGMAS`]).
        limit_sigmas: f64,
    },
}

/// Largest σ of an untruncated [`Distribution::Normal`] \[%\]: the Box–Muller deviates of
/// 53-bit uniforms stay below 8.6 in magnitude, so `1 − 8.6 σ > 0` needs σ < 11.6 %.
pub const MAX_NORMAL_SIGMA_PERCENT: f64 = 11.6;

/// Smallest truncation of a [`Distribution::TruncatedNormal`] \[σ\]: at 0.5 σ two draws in
/// five are kept, so the rejection loop ends fast (numerical choice).
pub const MIN_TRUNCATION_SIGMAS: f64 = 0.5;

/// Draws tried per truncated deviate before giving up: at the smallest truncation the chance
/// that all are rejected is 0.62^1024 ≈ 10⁻²¹² (numerical choice).
const MAX_REJECTIONS: u64 = 1024;

/// A set of parameters that share one draw.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Its name, for messages.
    pub name: String,
    /// The parameters (each must also be selected by a [`Tolerance`]).
    pub members: Vec<String>,
}

impl Distribution {
    fn check(&self) -> std::result::Result<(), String> {
        let ok = match *self {
            Distribution::Uniform { percent } => percent.is_finite() && (0.0..100.0).contains(&percent),
            Distribution::Normal { sigma_percent } => {
                sigma_percent.is_finite() && (0.0..=MAX_NORMAL_SIGMA_PERCENT).contains(&sigma_percent)
            }
            Distribution::TruncatedNormal { sigma_percent, limit_sigmas } => {
                sigma_percent.is_finite()
                    && sigma_percent >= 0.0
                    && limit_sigmas.is_finite()
                    && limit_sigmas >= MIN_TRUNCATION_SIGMAS
                    && sigma_percent / 100.0 * limit_sigmas < 1.0
            }
        };
        if ok {
            return Ok(());
        }
        Err(match self {
            Distribution::Uniform { .. } => "Uniform(percent) must lie in 0 … <100".to_owned(),
            Distribution::Normal { .. } => format!(
                "Normal(sigma_percent) must lie in 0 … {MAX_NORMAL_SIGMA_PERCENT} (a wider normal reaches factors ≤ 0): \
                 use TruncatedNormal(sigma_percent, limit_sigmas)"
            ),
            Distribution::TruncatedNormal { .. } => format!(
                "TruncatedNormal needs sigma_percent ≥ 0, limit_sigmas ≥ {MIN_TRUNCATION_SIGMAS} and \
                 sigma_percent/100 × limit_sigmas < 1 (factors stay positive)"
            ),
        })
    }

    /// The factor for draw `key` of sample `sample` of run `seed`.
    fn factor(&self, seed: u64, sample: u64, key: u64) -> f64 {
        let draw = |attempt: u64| key * MAX_REJECTIONS + attempt;
        match *self {
            Distribution::Uniform { percent } => {
                1.0 + percent / 100.0 * (2.0 * random::uniform(seed, sample, draw(0)) - 1.0)
            }
            Distribution::Normal { sigma_percent } => {
                1.0 + sigma_percent / 100.0 * random::normal(seed, sample, draw(0))
            }
            Distribution::TruncatedNormal { sigma_percent, limit_sigmas } => {
                let z = (0..MAX_REJECTIONS)
                    .map(|t| random::normal(seed, sample, draw(t)))
                    .find(|z| z.abs() <= limit_sigmas)
                    .unwrap_or(0.0);
                1.0 + sigma_percent / 100.0 * z
            }
        }
    }
}

/// A specification resolved against one driveline: the varied parameters in the set's
/// order, each with its distribution and the draw it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The varied parameters, in the parameter set's order.
    pub parameters: Vec<Parameter>,
    distributions: Vec<Distribution>,
    /// Draw key of each parameter: its own index, or `parameters.len() + g` for group `g`.
    keys: Vec<u64>,
}

impl ToleranceSpec {
    /// Parses the RON text of a specification; errors name the line and column.
    pub fn from_ron_str(text: &str) -> Result<Self> {
        ron::from_str(text).map_err(|e| Error::Ron {
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Resolves the names against `line`'s parameter set: every name must exist, every
    /// distribution be valid, every group member be selected and in one group only.
    pub fn resolve(&self, line: &Driveline) -> Result<Resolved> {
        let set = line.parameter_set(&self.parameter_set).map_err(|e| Error::Spec(format!("parameter_set: {e}")))?;
        let known = || set.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(", ");
        let mut chosen: Vec<Option<Distribution>> = vec![None; set.len()];
        for (i, t) in self.parameters.iter().enumerate() {
            t.distribution.check().map_err(|m| Error::Spec(format!("parameters[{i}]: {m}")))?;
            let hits: Vec<usize> = match &t.select {
                Select::Name(n) => vec![index_of(&set, n).ok_or_else(|| unknown(i, n, &known()))?],
                Select::Names(names) => names
                    .iter()
                    .map(|n| index_of(&set, n).ok_or_else(|| unknown(i, n, &known())))
                    .collect::<Result<_>>()?,
                Select::AllInertias => kind_indices(&set, ParameterKind::Inertia),
                Select::AllStiffnesses => kind_indices(&set, ParameterKind::Stiffness),
            };
            if hits.is_empty() {
                return Err(Error::Spec(format!(
                    "parameters[{i}] selects no parameter of set `{}`",
                    self.parameter_set
                )));
            }
            for h in hits {
                chosen[h] = Some(t.distribution);
            }
        }
        let varied: Vec<usize> = (0..set.len()).filter(|&i| chosen[i].is_some()).collect();
        let mut keys: Vec<u64> = (0..varied.len() as u64).collect();
        let mut grouped = vec![None::<&str>; varied.len()];
        for (g, group) in self.groups.iter().enumerate() {
            for m in &group.members {
                let at = varied.iter().position(|&v| set[v].name == *m).ok_or_else(|| {
                    Error::Spec(format!(
                        "group `{}`: `{m}` is not a varied parameter (select it in `parameters` first)",
                        group.name
                    ))
                })?;
                if let Some(other) = grouped[at] {
                    return Err(Error::Spec(format!("`{m}` is in groups `{other}` and `{}`: one only", group.name)));
                }
                grouped[at] = Some(&group.name);
                keys[at] = (varied.len() + g) as u64;
            }
        }
        Ok(Resolved {
            parameters: varied.iter().map(|&v| set[v].clone()).collect(),
            distributions: varied.iter().map(|&v| chosen[v].expect("varied")).collect(),
            keys,
        })
    }
}

fn index_of(set: &[Parameter], name: &str) -> Option<usize> {
    set.iter().position(|p| p.name == name)
}

fn kind_indices(set: &[Parameter], kind: ParameterKind) -> Vec<usize> {
    (0..set.len()).filter(|&i| set[i].kind == kind).collect()
}

fn unknown(entry: usize, name: &str, known: &str) -> Error {
    Error::Spec(format!("parameters[{entry}]: no parameter `{name}` in the set (known: {known})"))
}

impl Resolved {
    /// The factor of every varied parameter for sample `sample` of run `seed`: a pure
    /// function of the three (counter-based deviates, [`linalg::random`]).
    pub fn factors(&self, seed: u64, sample: u64) -> Vec<f64> {
        self.distributions.iter().zip(&self.keys).map(|(d, &k)| d.factor(seed, sample, k)).collect()
    }

    /// The variant of `line` with `factors` applied.
    pub fn variant(&self, line: &Driveline, factors: &[f64]) -> Result<Driveline> {
        let scaled: Vec<(&Parameter, f64)> = self.parameters.iter().zip(factors.iter().copied()).collect();
        line.with_scaled_all(&scaled).map_err(|e| Error::Model(e.to_string()))
    }
}
