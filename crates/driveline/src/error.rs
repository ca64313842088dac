//! Errors of topology reading, validation and assembly.

/// What is wrong with a driveline description. Every variant names the component and,
/// where it helps, the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The RON text does not parse or does not match the schema.
    #[error("line {line}, column {column}: {message}")]
    Ron {
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the parser expected or found.
        message: String,
    },
    /// The driveline has no bodies.
    #[error("the driveline has no bodies: add at least one entry to `bodies`")]
    NoBodies,
    /// Two components share a name.
    #[error("the name `{name}` is used twice ({first} and {second}): names must be unique")]
    DuplicateName {
        /// The repeated name.
        name: String,
        /// Kind of the first use ("body", "element", …).
        first: &'static str,
        /// Kind of the second use.
        second: &'static str,
    },
    /// A connection names a body that does not exist.
    #[error("{place} names unknown body `{name}`; known bodies: {}", known.join(", "))]
    UnknownBody {
        /// Where the name appears, e.g. "element `k3` field `to`".
        place: String,
        /// The unknown name.
        name: String,
        /// The bodies that do exist.
        known: Vec<String>,
    },
    /// A gearbox or final drive names an element that does not exist.
    #[error("{place} names unknown element `{name}`; known elements: {}", known.join(", "))]
    UnknownElement {
        /// Where the name appears.
        place: String,
        /// The unknown name.
        name: String,
        /// The elements that do exist.
        known: Vec<String>,
    },
    /// An inertia is negative.
    #[error(
        "body `{body}` has inertia_kg_m2 = {value}: an inertia must be positive, or 0 for a massless junction \
         that only joins springs and dampers"
    )]
    NonPositiveInertia {
        /// The body.
        body: String,
        /// The value found.
        value: f64,
    },
    /// A stiffness or damping is negative.
    #[error("{place} has {field} = {value}: it must be zero or positive")]
    Negative {
        /// The component.
        place: String,
        /// The field.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A number is NaN or infinite.
    #[error("{place} has {field} = {value}: every number must be finite")]
    NonFinite {
        /// The component.
        place: String,
        /// The field.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A speed ratio is zero or negative.
    #[error("{place} has ratio {value}: a speed ratio ω_from/ω_to must be positive")]
    NonPositiveRatio {
        /// The component.
        place: String,
        /// The value found.
        value: f64,
    },
    /// An element joins a body to itself.
    #[error("element `{element}` joins body `{body}` to itself: `from` and `to` must differ")]
    SelfLoop {
        /// The element.
        element: String,
        /// The body.
        body: String,
    },
    /// An element's ratio is set in more than one place.
    #[error("element `{element}` gets its ratio from {first} and from {second}: give it in one place only")]
    RatioTwice {
        /// The element.
        element: String,
        /// The first source.
        first: &'static str,
        /// The second source.
        second: &'static str,
    },
    /// A gearbox lists no gears.
    #[error("the gearbox on element `{element}` lists no ratios")]
    NoGears {
        /// The gearbox element.
        element: String,
    },
    /// Part of the driveline is not connected to the rest by any spring.
    #[error(
        "bodies {} are not connected to the rest of the driveline by any spring: \
         add an element or ground spring that joins them, or remove them",
        bodies.iter().map(|b| format!("`{b}`")).collect::<Vec<_>>().join(", ")
    )]
    Floating {
        /// The bodies of the disconnected part(s).
        bodies: Vec<String>,
    },
    /// A gear was selected but the driveline has no gearbox.
    #[error("gear {gear} was selected, but this driveline has no gearbox")]
    NoGearbox {
        /// The gear asked for.
        gear: usize,
    },
    /// The driveline has a gearbox but no gear was selected.
    #[error("this driveline has a {count}-speed gearbox: select a gear from 1 to {count}")]
    GearRequired {
        /// Number of gears.
        count: usize,
    },
    /// The selected gear does not exist.
    #[error("gear {gear} does not exist: this gearbox has gears 1 to {count}")]
    GearOutOfRange {
        /// The gear asked for.
        gear: usize,
        /// Number of gears.
        count: usize,
    },
    /// A parameter to change does not exist.
    #[error("unknown parameter `{name}`; known parameters: {}", known.join(", "))]
    UnknownParameter {
        /// The name asked for.
        name: String,
        /// The inertias and stiffnesses that exist.
        known: Vec<String>,
    },
    /// An excitation port or an output sits on a massless junction.
    #[error(
        "{kind} `{port}` is on body `{body}`, which has inertia_kg_m2 = 0: a massless junction only joins \
         springs and dampers; give `{body}` its inertia or move the {kind} to a body that has one"
    )]
    PortOnMasslessBody {
        /// The port.
        port: String,
        /// "excitation" or "output".
        kind: &'static str,
        /// The body.
        body: String,
    },
    /// A port's kind does not fit its list (a cylinder among the outputs, a wheel among the
    /// excitations), or two ports claim the same cylinder or wheel.
    #[error("{list} `{port}`: {reason}")]
    PortKind {
        /// The port.
        port: String,
        /// "excitation" or "output".
        list: &'static str,
        /// What is wrong and the fix.
        reason: &'static str,
    },
    /// A shaft's geometry or material is not physical.
    #[error("shaft `{shaft}`: {reason}")]
    InvalidShaft {
        /// The shaft.
        shaft: String,
        /// What is wrong.
        reason: String,
    },
    /// The tyre model cannot be applied.
    #[error("tyres: {reason}")]
    InvalidTyres {
        /// What is wrong and the fix.
        reason: String,
    },
    /// A disturbance source cannot be used.
    #[error("sources: {reason}")]
    InvalidSources {
        /// What is wrong and the fix.
        reason: String,
    },
    /// Every body is massless.
    #[error("every body has inertia_kg_m2 = 0: at least one body needs an inertia")]
    NoInertia,
    /// No parameter set of that name.
    #[error("no parameter set `{name}`; this driveline has: {}", known.join(", "))]
    UnknownParameterSet {
        /// The name asked for.
        name: String,
        /// The sets that exist (`elements` first).
        known: Vec<String>,
    },
    /// A parameter set is malformed.
    #[error("parameter set `{set}`: {reason}")]
    InvalidParameterSet {
        /// The set.
        set: String,
        /// What is wrong, and the fix.
        reason: String,
    },
    /// A derived value stored in the topology differs from its rule's value.
    #[error(
        "parameter set `{set}` derives `{target}` = {rule} = {expected}, but the driveline has {value}: \
         set `{target}` to the derived value, or remove its rule from the set"
    )]
    DerivedMismatch {
        /// The set.
        set: String,
        /// The derived component.
        target: String,
        /// Its value in the topology.
        value: f64,
        /// The rule's value.
        expected: f64,
        /// The rule, e.g. `J10/x`.
        rule: String,
    },
}

impl Error {
    /// Converts a `ron` parse error, keeping its line and column.
    pub(crate) fn from_ron(e: ron::error::SpannedError) -> Self {
        Error::Ron { line: e.span.start.line, column: e.span.start.col, message: e.code.to_string() }
    }
}
