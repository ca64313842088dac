//! The parameters a study varies: the built-in `elements` set (every inertia and stiffness
//! on its own) and the named [`ParameterSet`]s of a topology, whose derived component values
//! follow their independent parameters as the generator that wrote them would.

use crate::topology::{ParameterSet, Topology};
use crate::{Error, Result};
use std::collections::{HashMap, HashSet};

/// The name of the built-in parameter set: every inertia and stiffness on its own.
pub const ELEMENT_SET: &str = "elements";

/// How closely a derived value stored in a file must equal its rule's value (relative):
/// a few ulps of the generator's own arithmetic (`a/x` against `a·x⁻¹`), far below any
/// digit a person types, so a hand edit of one side is always caught.
pub const DERIVED_VALUE_RELATIVE_TOLERANCE: f64 = 1e-12;

/// Which kind of parameter a [`Parameter`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParameterKind {
    /// A body's inertia [kg m²].
    Inertia,
    /// An element's or ground spring's stiffness [N m/rad].
    Stiffness,
    /// A parameter set's scalar (the thesis's length ratio `x`), no component's value.
    Scalar,
}

impl ParameterKind {
    /// `inertia`, `stiffness` or `scalar`.
    pub fn label(self) -> &'static str {
        match self {
            ParameterKind::Inertia => "inertia",
            ParameterKind::Stiffness => "stiffness",
            ParameterKind::Scalar => "scalar",
        }
    }
}

/// A parameter that a sensitivity or tolerance study can vary.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its name (`J12`, `k6`, `x`).
    pub name: String,
    /// Inertia, stiffness or scalar.
    pub kind: ParameterKind,
    /// Its value in SI units.
    pub value: f64,
    /// What scaling it by `s` changes: each named component (or scalar) is multiplied by
    /// `s^exponent`. The first entry is the parameter itself, with exponent 1.
    pub moves: Vec<(String, i32)>,
}

impl Parameter {
    /// The components (bodies, elements, ground springs) it moves, with their exponents:
    /// [`Parameter::moves`] without a scalar's own entry.
    pub fn components(&self) -> impl Iterator<Item = (&str, i32)> {
        let skip = usize::from(self.kind == ParameterKind::Scalar);
        self.moves.iter().skip(skip).map(|(n, e)| (n.as_str(), *e))
    }
}

/// Every inertia and stiffness of `t`, in file order (bodies, then elements, then ground
/// springs); components with zero stiffness are left out.
pub(crate) fn element_parameters(t: &Topology) -> Vec<Parameter> {
    let one =
        |name: &str, kind, value| Parameter { name: name.to_owned(), kind, value, moves: vec![(name.to_owned(), 1)] };
    let inertias = t.bodies.iter().map(|b| one(&b.name, ParameterKind::Inertia, b.inertia_kg_m2));
    let elements = t.elements.iter().map(|e| (e.name.as_str(), e.stiffness_nm_per_rad));
    let grounds = t.grounds.iter().map(|g| (g.name.as_str(), g.stiffness_nm_per_rad));
    let stiffnesses =
        elements.chain(grounds).filter(|(_, k)| *k > 0.0).map(|(name, k)| one(name, ParameterKind::Stiffness, k));
    inertias.chain(stiffnesses).collect()
}

/// Structural checks of the parameter sets (names, kinds, no chains); the values are
/// checked by [`set_parameters`] when a set is used.
pub(crate) fn validate_sets(t: &Topology) -> Result<()> {
    let components: HashMap<String, Parameter> =
        element_parameters(t).into_iter().map(|p| (p.name.clone(), p)).collect();
    let component_names: HashSet<&str> = t
        .bodies
        .iter()
        .map(|b| b.name.as_str())
        .chain(t.elements.iter().map(|e| e.name.as_str()))
        .chain(t.grounds.iter().map(|g| g.name.as_str()))
        .chain(t.dampers.iter().map(|d| d.name.as_str()))
        .collect();
    let mut set_names = HashSet::new();
    for set in &t.parameter_sets {
        let invalid = |reason: String| Error::InvalidParameterSet { set: set.name.clone(), reason };
        if set.name == ELEMENT_SET {
            return Err(invalid(format!(
                "`{ELEMENT_SET}` is the built-in set of every inertia and stiffness: rename it"
            )));
        }
        if !set_names.insert(set.name.as_str()) {
            return Err(invalid("the name is used by two parameter sets".into()));
        }
        let mut scalars = HashSet::new();
        for s in &set.scalars {
            if component_names.contains(s.name.as_str()) {
                return Err(invalid(format!("scalar `{}` has the name of a component: rename it", s.name)));
            }
            if !scalars.insert(s.name.as_str()) {
                return Err(invalid(format!("scalar `{}` is listed twice", s.name)));
            }
            if !(s.value.is_finite() && s.value > 0.0) {
                return Err(invalid(format!(
                    "scalar `{}` = {}: a scalar must be positive and finite",
                    s.name, s.value
                )));
            }
        }
        let targets: HashSet<&str> = set.derived.iter().map(|d| d.target.as_str()).collect();
        if targets.len() != set.derived.len() {
            return Err(invalid("a component is the target of two `derived` rules".into()));
        }
        for d in &set.derived {
            let rule = || format!("the rule for `{}`", d.target);
            let target = components.get(&d.target).ok_or_else(|| {
                invalid(format!("{}: `{}` is no inertia or nonzero stiffness of this driveline", rule(), d.target))
            })?;
            let from = components.get(&d.from).ok_or_else(|| {
                invalid(format!(
                    "{}: `from: \"{}\"` is no inertia or nonzero stiffness of this driveline",
                    rule(),
                    d.from
                ))
            })?;
            if from.kind != target.kind {
                return Err(invalid(format!(
                    "{}: a {} cannot follow a {} (`{}`)",
                    rule(),
                    target.kind.label(),
                    from.kind.label(),
                    d.from
                )));
            }
            if targets.contains(d.from.as_str()) {
                return Err(invalid(format!(
                    "{}: `{}` is itself derived; derive both from an independent parameter",
                    rule(),
                    d.from
                )));
            }
            for p in &d.powers {
                if !scalars.contains(p.scalar.as_str()) {
                    return Err(invalid(format!("{}: unknown scalar `{}`; add it to `scalars`", rule(), p.scalar)));
                }
            }
        }
    }
    Ok(())
}

/// The rule's value of a derived component.
fn derived_value(set: &ParameterSet, from_value: f64, powers: &[crate::topology::Power]) -> f64 {
    powers.iter().fold(from_value, |v, p| {
        let s = set.scalars.iter().find(|s| s.name == p.scalar).expect("validated scalar").value;
        v * s.powi(p.exponent)
    })
}

/// The independent parameters of set `name` of `t` (`elements` or one of its sets): every
/// inertia and stiffness that no rule derives, in file order, then the scalars.
pub(crate) fn set_parameters(t: &Topology, name: &str) -> Result<Vec<Parameter>> {
    let components = element_parameters(t);
    if name == ELEMENT_SET {
        return Ok(components);
    }
    let set = t.parameter_sets.iter().find(|s| s.name == name).ok_or_else(|| Error::UnknownParameterSet {
        name: name.to_owned(),
        known: std::iter::once(ELEMENT_SET.to_owned()).chain(t.parameter_sets.iter().map(|s| s.name.clone())).collect(),
    })?;
    let value_of = |n: &str| components.iter().find(|p| p.name == n).expect("validated component").value;
    for d in &set.derived {
        let expected = derived_value(set, value_of(&d.from), &d.powers);
        let value = value_of(&d.target);
        if (value - expected).abs() > DERIVED_VALUE_RELATIVE_TOLERANCE * expected.abs() {
            let rule = d.powers.iter().fold(d.from.clone(), |r, p| match p.exponent {
                1 => format!("{r}·{}", p.scalar),
                -1 => format!("{r}/{}", p.scalar),
                e => format!("{r}·{}^{e}", p.scalar),
            });
            return Err(Error::DerivedMismatch {
                set: set.name.clone(),
                target: d.target.clone(),
                value,
                expected,
                rule,
            });
        }
    }
    let mut out: Vec<Parameter> = components
        .into_iter()
        .filter(|p| !set.derived.iter().any(|d| d.target == p.name))
        .map(|mut p| {
            p.moves.extend(set.derived.iter().filter(|d| d.from == p.name).map(|d| (d.target.clone(), 1)));
            p
        })
        .collect();
    for s in &set.scalars {
        let mut moves = vec![(s.name.clone(), 1)];
        for d in &set.derived {
            let exponent: i32 = d.powers.iter().filter(|p| p.scalar == s.name).map(|p| p.exponent).sum();
            if exponent != 0 {
                moves.push((d.target.clone(), exponent));
            }
        }
        out.push(Parameter { name: s.name.clone(), kind: ParameterKind::Scalar, value: s.value, moves });
    }
    Ok(out)
}

/// Multiplies every value `p` moves by `factor^exponent`, scalars of every set included.
pub(crate) fn scale(t: &mut Topology, p: &Parameter, factor: f64) -> Result<()> {
    for (name, exponent) in &p.moves {
        let f = factor.powi(*exponent);
        let mut found = false;
        if let Some(b) = t.bodies.iter_mut().find(|b| &b.name == name) {
            b.inertia_kg_m2 *= f;
            found = true;
        } else if let Some(e) = t.elements.iter_mut().find(|e| &e.name == name) {
            e.stiffness_nm_per_rad *= f;
            found = true;
        } else if let Some(g) = t.grounds.iter_mut().find(|g| &g.name == name) {
            g.stiffness_nm_per_rad *= f;
            found = true;
        }
        for s in t.parameter_sets.iter_mut().flat_map(|s| s.scalars.iter_mut()).filter(|s| &s.name == name) {
            s.value *= f;
            found = true;
        }
        if !found {
            return Err(Error::UnknownParameter {
                name: name.clone(),
                known: element_parameters(t).into_iter().map(|p| p.name).collect(),
            });
        }
    }
    Ok(())
}
