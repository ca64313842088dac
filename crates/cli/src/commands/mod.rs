//! One module per command: its clap arguments, the report it computes, and how that report
//! reads as text. Rendering to JSON, CSV and files is shared ([`crate::render`]).

pub mod calibration;
pub mod campbell;
pub mod fit;
pub mod modes;
pub mod orders;
pub mod presets;
pub mod pressure;
pub mod report;
pub mod search_pattern;
pub mod sensitivity;
pub mod simulate;
pub mod spectrum;
pub mod tolerance;
pub mod torque;
pub mod tpms_sim;
