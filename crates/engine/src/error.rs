//! Errors of engine reading, validation and load solving.

/// What is wrong with an engine description or an operating point. Every variant names the
/// field and, where it helps, the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The RON text does not parse or does not match the schema.
    #[error("line {line}, column {column}: {message}")]
    Ron {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected or found.
        message: String,
    },
    /// The slider-crank geometry is impossible.
    #[error("geometry: {0}")]
    Geometry(#[from] crank::Error),
    /// A number is NaN or infinite.
    #[error("`{field}` = {value}: every number must be finite")]
    NonFinite {
        /// Field path, e.g. `thermo.cv_j_per_kg_k`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A number that must be positive is not.
    #[error("`{field}` = {value}: it must be positive")]
    NotPositive {
        /// Field path.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A number is outside its physical range.
    #[error("`{field}` = {value}: it must lie in {range}")]
    OutOfRange {
        /// Field path.
        field: String,
        /// The value found.
        value: f64,
        /// The allowed range, as printed.
        range: String,
    },
    /// The valve and combustion angles are not in cycle order.
    #[error(
        "angles out of order: need IVC ({ivc_deg}°) < SOC ({soc_deg}°) < θ_c ({theta_c_deg:.1}°) < EVO ({evo_deg}°) \
         within [−360°, 360°) (firing-TDC convention; θ_c = SOC + Δθ_d + Δθ_b/2 − MFB50_opt)"
    )]
    PhasingOrder {
        /// θ_IVC \[deg\].
        ivc_deg: f64,
        /// θ_SOC \[deg\].
        soc_deg: f64,
        /// θ_c \[deg\].
        theta_c_deg: f64,
        /// θ_EVO \[deg\].
        evo_deg: f64,
    },
    /// The firing order is not a permutation of the cylinder numbers.
    #[error("firing_order {found:?} must list each cylinder 1..={cylinders} exactly once")]
    FiringOrder {
        /// Number of cylinders.
        cylinders: usize,
        /// The order given.
        found: Vec<usize>,
    },
    /// A per-cylinder list has the wrong length.
    #[error("`{field}` has {found} entries for {cylinders} cylinders: give one per cylinder, cylinder 1 first")]
    PerCylinderLength {
        /// Field.
        field: &'static str,
        /// Number of cylinders.
        cylinders: usize,
        /// Entries found.
        found: usize,
    },
    /// The residual gas loop has no consistent solution (`1 − x_r r_c r_e ≤ 0`).
    #[error(
        "no consistent residual temperature: x_r = {residual_gas_fraction} times the temperature gain {gain:.3} \
         from IVC to EVO is ≥ 1; lower x_r or use `residual_temperature: Fixed(…)`"
    )]
    ResidualTemperature {
        /// x_r.
        residual_gas_fraction: f64,
        /// r_c · r_e.
        gain: f64,
    },
    /// A load target cannot be met within the range of the control variable.
    #[error(
        "a mean torque of {target_nm:.1} N m is unreachable: {variable} in [{low}, {high}] gives \
         {min_nm:.1} to {max_nm:.1} N m"
    )]
    Unreachable {
        /// The target \[N m\].
        target_nm: f64,
        /// The variable that was varied ("intake pressure \[Pa\]" or "λ").
        variable: &'static str,
        /// Lower end of its range.
        low: f64,
        /// Upper end of its range.
        high: f64,
        /// Mean torque at the weak end \[N m\].
        min_nm: f64,
        /// Mean torque at the strong end \[N m\].
        max_nm: f64,
    },
}

impl Error {
    /// Converts a `ron` parse error, keeping its line and column.
    pub(crate) fn from_ron(e: ron::error::SpannedError) -> Self {
        Error::Ron { line: e.span.start.line, column: e.span.start.col, message: e.code.to_string() }
    }
}
