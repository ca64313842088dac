//! # figures — SVG figures an engineer would put in a report
//!
//! Built with plotters' SVG backend (text stays text, no font files needed): axes with units,
//! legends, log scales where amplitudes span decades, the thesis's value marked where it gave
//! one. Every function returns the SVG document as a `String`; writing it (atomically) is
//! the caller's business, so this crate never touches the file system.
//!
//! ```
//! let svg = figures::bar_chart_svg("Δf of mode 6 [%]", "change [%]", &[("k6".into(), -6.2), ("J12".into(), 4.0)])?;
//! assert!(svg.starts_with("<svg") && svg.contains("k6"));
//! # Ok::<(), figures::Error>(())
//! ```

use plotters::prelude::*;

/// A figure could not be drawn (plotters reported an error).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("drawing the SVG failed: {0}")]
pub struct Error(String);

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Figure size in pixels.
const SIZE: (u32, u32) = (960, 600);
const FONT: &str = "sans-serif";

/// Light fills for the cycle phases, in cycle order.
const PHASE_FILLS: [RGBColor; 6] = [
    RGBColor(200, 225, 255),
    RGBColor(210, 240, 210),
    RGBColor(255, 215, 190),
    RGBColor(255, 240, 200),
    RGBColor(225, 225, 225),
    RGBColor(235, 220, 245),
];

/// Series colours.
const SERIES: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn err<E: std::fmt::Debug>(e: E) -> Error {
    Error(format!("{e:?}"))
}

/// Draws each [`Marker`] as a black cross with its label (a macro: the charts' coordinate
/// types differ, linear and logarithmic).
macro_rules! draw_markers {
    ($chart:expr, $markers:expr) => {
        for m in $markers {
            $chart.draw_series(std::iter::once(Cross::new((m.x, m.y), 6, BLACK.stroke_width(2)))).map_err(err)?;
            $chart
                .draw_series(std::iter::once(Text::new(
                    m.label.clone(),
                    (m.x, m.y),
                    (FONT, 13).into_font().color(&BLACK),
                )))
                .map_err(err)?;
        }
    };
}

/// The legend every chart uses: boxed, on a translucent white ground, at `position`.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, font_size))
        .draw()
        .map_err(err)
}

fn range(values: impl Iterator<Item = f64>, pad_fraction: f64) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((hi - lo) * pad_fraction).max(1e-9);
    (lo - pad, hi + pad)
}

/// One cylinder's pressure over the cycle with its phases shaded and named, and the motored
/// (no combustion) trace for reference.
pub struct PressureFigure<'a> {
    /// Title.
    pub title: &'a str,
    /// (crank angle \[deg\], pressure \[bar\]).
    pub trace: &'a [(f64, f64)],
    /// The same cylinder without combustion.
    pub motored: &'a [(f64, f64)],
    /// (phase name, start \[deg\], end \[deg\]).
    pub phases: &'a [(&'static str, f64, f64)],
    /// (angle \[deg\], pressure \[bar\]) of the peak.
    pub peak: (f64, f64),
}

/// The pressure figure.
pub fn pressure_svg(fig: &PressureFigure) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (_, y_max) = range(fig.trace.iter().chain(fig.motored).map(|p| p.1), 0.08);
        let mut chart = ChartBuilder::on(&root)
            .caption(fig.title, (FONT, 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-360.0..360.0, 0.0..y_max)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("crank angle from firing TDC [deg]")
            .y_desc("cylinder pressure [bar]")
            .x_labels(17)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        // All bands first, then the names, so no band covers a neighbour's name.
        for (k, &(_, a, b)) in fig.phases.iter().enumerate() {
            let fill = PHASE_FILLS[k % PHASE_FILLS.len()];
            if b > a {
                chart
                    .draw_series(std::iter::once(Rectangle::new([(a, 0.0), (b, y_max)], fill.filled())))
                    .map_err(err)?;
            }
        }
        for (k, &(name, a, b)) in fig.phases.iter().enumerate() {
            if b > a {
                // Alternate two rows so the names of narrow neighbouring phases do not collide.
                let label_y = y_max * (0.97 - 0.05 * (k % 2) as f64);
                let text = Text::new(name.to_string(), (a + 2.0, label_y), (FONT, 13).into_font().color(&BLACK));
                chart.draw_series(std::iter::once(text)).map_err(err)?;
            }
        }
        chart
            .draw_series(LineSeries::new(fig.motored.iter().copied(), SERIES[7].stroke_width(1)))
            .map_err(err)?
            .label("motored (no combustion)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SERIES[7]));
        chart
            .draw_series(LineSeries::new(fig.trace.iter().copied(), SERIES[0].stroke_width(2)))
            .map_err(err)?
            .label("cylinder pressure")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SERIES[0].stroke_width(2)));
        let (pa, pp) = fig.peak;
        chart
            .draw_series(std::iter::once(Circle::new((pa, pp), 4, SERIES[3].filled())))
            .map_err(err)?
            .label(format!("peak {pp:.1} bar at {pa:.1}°"))
            .legend(|(x, y)| Circle::new((x + 12, y), 4, SERIES[3].filled()));
        draw_legend(&mut chart, SeriesLabelPosition::MiddleLeft, 14)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Engine torque over one cycle (total, per cylinder, mean) above its order spectrum.
pub struct TorqueFigure<'a> {
    /// Title.
    pub title: &'a str,
    /// First cylinder's crank angle of each sample \[deg\].
    pub angles_deg: &'a [f64],
    /// Engine torque \[N m\].
    pub total: &'a [f64],
    /// (label, torque \[N m\]) per cylinder.
    pub cylinders: &'a [(String, Vec<f64>)],
    /// Cycle mean \[N m\].
    pub mean: f64,
    /// (engine order, amplitude \[N m\], frequency \[Hz\]).
    pub orders: &'a [(f64, f64, f64)],
}

/// The torque figure: cycle above, order spectrum below.
pub fn torque_svg<'a>(fig: &TorqueFigure<'a>) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (SIZE.0, SIZE.1 + 240)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (upper, lower) = root.split_vertically(SIZE.1 - 40);
        let (y_lo, y_hi) = range(fig.total.iter().chain(fig.cylinders.iter().flat_map(|c| c.1.iter())).copied(), 0.05);
        let (x_lo, x_hi) = (fig.angles_deg[0], fig.angles_deg[0] + 720.0);
        let mut chart = ChartBuilder::on(&upper)
            .caption(fig.title, (FONT, 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("crank angle of the first firing cylinder from its firing TDC [deg]")
            .y_desc("crank torque [N m]")
            .x_labels(17)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let series = |values: &'a [f64]| fig.angles_deg.iter().copied().zip(values.iter().copied());
        for (k, (label, values)) in fig.cylinders.iter().enumerate() {
            let color = SERIES[(k + 1) % SERIES.len()];
            chart
                .draw_series(LineSeries::new(series(values), color.stroke_width(1)))
                .map_err(err)?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color));
        }
        chart
            .draw_series(LineSeries::new(series(fig.total), SERIES[0].stroke_width(3)))
            .map_err(err)?
            .label("engine (sum)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SERIES[0].stroke_width(3)));
        chart
            .draw_series(LineSeries::new([(x_lo, fig.mean), (x_hi, fig.mean)], BLACK.stroke_width(1)))
            .map_err(err)?
            .label(format!("mean {:.1} N m", fig.mean))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;

        let top = fig.orders.iter().map(|o| o.1).fold(0.0, f64::max) * 1.15;
        let last = fig.orders.last().map_or(1.0, |o| o.0) + 0.5;
        let mut bars = ChartBuilder::on(&lower)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..last, 0.0..top.max(1e-9))
            .map_err(err)?;
        bars.configure_mesh()
            .x_desc("engine order (multiples of crank speed; frequency = order × rpm / 60)")
            .y_desc("amplitude [N m]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        bars.draw_series(
            fig.orders.iter().map(|&(o, a, _)| Rectangle::new([(o - 0.15, 0.0), (o + 0.15, a)], SERIES[0].filled())),
        )
        .map_err(err)?;
        // Label the strongest orders with their frequency.
        let mut strongest: Vec<_> = fig.orders.to_vec();
        strongest.sort_by(|a, b| b.1.total_cmp(&a.1));
        bars.draw_series(strongest.iter().take(4).map(|&(o, a, f)| {
            Text::new(format!("{o} ({f:.1} Hz)"), (o + 0.2, a), (FONT, 13).into_font().color(&BLACK))
        }))
        .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A named curve of (x, y) points.
pub type Curve = (String, Vec<(f64, f64)>);

fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| *v > 0.0 && v.is_finite()).fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if hi.is_nan() || hi <= 0.0 {
        return (1e-12, 1.0);
    }
    // At most nine decades below the largest value: rounding-level orders are not shown.
    (lo.max(hi * 1e-9) / 2.0, hi * 2.0)
}

/// Wheel-speed amplitude per engine order against frequency, log scale, with the sensor's
/// Nyquist frequency marked.
pub fn order_spectrum_svg(title: &str, series: &[Curve], nyquist_hz: f64) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let f_max = series.iter().flat_map(|s| s.1.iter().map(|p| p.0)).fold(nyquist_hz, f64::max) * 1.05;
        let (lo, hi) = log_range(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 18))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..f_max, (lo..hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("frequency [Hz] (engine order × rpm / 60)")
            .y_desc("wheel-speed amplitude [rad/s]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(err)?;
        let width = f_max / 400.0;
        for (k, (name, points)) in series.iter().enumerate() {
            let color = SERIES[k % SERIES.len()];
            let dx = (k as f64 - (series.len() as f64 - 1.0) / 2.0) * width;
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|p| p.1 > lo)
                        .map(|&(f, a)| PathElement::new(vec![(f + dx, lo), (f + dx, a)], color.stroke_width(2))),
                )
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
            chart
                .draw_series(
                    points.iter().filter(|p| p.1 > lo).map(|&(f, a)| Circle::new((f + dx, a), 3, color.filled())),
                )
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(nyquist_hz, lo), (nyquist_hz, hi)],
                SERIES[3].stroke_width(1),
            )))
            .map_err(err)?
            .label(format!("sensor Nyquist {nyquist_hz} Hz: above it orders alias"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SERIES[3]));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Wheel speeds over time, and (optionally) their Welch PSDs on a log scale below.
pub fn time_series_svg(
    title: &str,
    lines: &[Curve],
    spectra: Option<&[Curve]>,
    spectrum_caption: Option<&str>,
) -> Result<String> {
    series_svg(&SeriesFigure {
        title,
        y_desc: "wheel speed, linear trend removed [rad/s]",
        lines,
        markers: &[],
        levels: &[],
        spectra,
        spectrum_caption,
        band_hz: None,
    })
}

/// Curves over time above, optionally their spectra below (see [`series_svg`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesFigure<'a> {
    /// Title.
    pub title: &'a str,
    /// The upper panel's y axis description with unit.
    pub y_desc: &'a str,
    /// Curves over time \[s\].
    pub lines: &'a [Curve],
    /// Points to mark on the upper panel.
    pub markers: &'a [Marker],
    /// Horizontal reference lines on the upper panel: `(k, y)` in curve `k`'s colour, thin.
    pub levels: &'a [(usize, f64)],
    /// PSDs \[(rad/s)²/Hz\] over frequency \[Hz\], drawn on a log scale below.
    pub spectra: Option<&'a [Curve]>,
    /// The lower panel's caption.
    pub spectrum_caption: Option<&'a str>,
    /// A frequency band \[Hz\] to mark on the lower panel (two vertical lines).
    pub band_hz: Option<(f64, f64)>,
}

/// Curves over time with markers, and (optionally) spectra on a log scale below with a band.
pub fn series_svg(fig: &SeriesFigure) -> Result<String> {
    let (lines, spectra) = (fig.lines, fig.spectra);
    let mut svg = String::new();
    {
        let height = if spectra.is_some() { SIZE.1 + 360 } else { SIZE.1 };
        let root = SVGBackend::with_string(&mut svg, (SIZE.0, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (upper, lower) =
            if spectra.is_some() { root.split_vertically(SIZE.1 - 40) } else { (root.clone(), root.clone()) };
        let t_max = lines.iter().flat_map(|l| l.1.last().map(|p| p.0)).fold(0.0, f64::max).max(1e-9);
        let t_min = lines.iter().flat_map(|l| l.1.first().map(|p| p.0)).fold(f64::INFINITY, f64::min).min(t_max);
        let (y_lo, y_hi) = range(
            lines
                .iter()
                .flat_map(|l| l.1.iter().map(|p| p.1))
                .chain(fig.markers.iter().map(|m| m.y))
                .chain(fig.levels.iter().map(|l| l.1)),
            0.05,
        );
        let mut chart = ChartBuilder::on(&upper)
            .caption(fig.title, (FONT, 18))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(t_min..t_max, y_lo..y_hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(fig.y_desc)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        for (k, (name, points)) in lines.iter().enumerate() {
            let color = SERIES[k % SERIES.len()];
            chart
                .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(1)))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
        }
        for &(k, y) in fig.levels {
            let color = SERIES[k % SERIES.len()].mix(0.6);
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(t_min, y), (t_max, y)], color.stroke_width(1))))
                .map_err(err)?;
        }
        draw_markers!(chart, fig.markers);
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
        if let Some(spectra) = spectra {
            let f_max = spectra.iter().flat_map(|s| s.1.last().map(|p| p.0)).fold(1.0, f64::max);
            let (lo, hi) = log_range(spectra.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
            let mut psd = ChartBuilder::on(&lower)
                .caption(fig.spectrum_caption.unwrap_or(""), (FONT, 12))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..f_max, (lo..hi).log_scale())
                .map_err(err)?;
            psd.configure_mesh()
                .x_desc("frequency [Hz]")
                .y_desc("PSD [(rad/s)²/Hz]")
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 16))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(err)?;
            for (k, (_, points)) in spectra.iter().enumerate() {
                let color = SERIES[k % SERIES.len()];
                psd.draw_series(LineSeries::new(points.iter().copied().filter(|p| p.1 > lo), color.stroke_width(1)))
                    .map_err(err)?;
            }
            if let Some((a, b)) = fig.band_hz {
                for f in [a, b] {
                    psd.draw_series(std::iter::once(PathElement::new(vec![(f, lo), (f, hi)], BLACK.stroke_width(1))))
                        .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The modes of one gear in a Campbell diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellGear {
    /// Legend label (`gear 4`).
    pub label: String,
    /// Natural frequencies \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Where order lines meet them: `(speed [rpm], frequency [Hz])`.
    pub crossings: Vec<(f64, f64)>,
}

/// A Campbell diagram: natural frequencies per gear against the engine-order lines.
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellFigure<'a> {
    /// Caption.
    pub title: &'a str,
    /// Engine speed range \[rpm\].
    pub speed_range_rpm: (f64, f64),
    /// Highest engine order drawn (half orders from 0.5).
    pub max_order: f64,
    /// The gears.
    pub gears: &'a [CampbellGear],
    /// The wheel-speed sensor's Nyquist frequency \[Hz\], drawn as a line.
    pub nyquist_hz: f64,
    /// Also draw, faint, where each order line above the Nyquist frequency shows in the
    /// sensor's spectrum (its alias).
    pub aliases: bool,
}

/// Where a frequency `f` shows after sampling with Nyquist frequency `nyquist_hz`: folded
/// into `[0, nyquist_hz]` (the same rule as `spectral::alias_frequency_hz`, kept here so the
/// figures need no model crate).
fn folded(f: f64, nyquist_hz: f64) -> f64 {
    let fs = 2.0 * nyquist_hz;
    (f - fs * (f / fs).round()).abs()
}

/// Natural frequencies per gear (horizontal lines) against the engine-order lines (whole
/// orders bold), with the crossings marked and the sensor's Nyquist frequency; optionally the
/// aliases of the order lines.
pub fn campbell_svg(fig: &CampbellFigure) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (lo, hi) = fig.speed_range_rpm;
        let nyquist_hz = fig.nyquist_hz;
        // Up to 2.5 × the sensor's Nyquist frequency: what folds into the sensor band from
        // the first alias, without the kHz crank modes that crowd the picture.
        let f_top = (fig.max_order * hi / 60.0).min(2.5 * nyquist_hz);
        let mut chart = ChartBuilder::on(&root)
            .caption(fig.title, (FONT, 18))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(lo..hi, 0.0..f_top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("engine speed [rpm]")
            .y_desc("frequency [Hz]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let alias_style = SERIES[1].mix(0.3).stroke_width(1);
        let mut order = 0.5;
        let mut aliases_drawn = false;
        while order <= fig.max_order + 1e-9 {
            let style =
                if (order * 2.0).round() as usize % 4 == 0 { BLACK.stroke_width(2) } else { SERIES[7].stroke_width(1) };
            // Clip the line at the top of the chart (plotters clamps, it does not clip).
            let x_end = hi.min(60.0 * f_top / order);
            if x_end > lo {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(lo, order * lo / 60.0), (x_end, order * x_end / 60.0)],
                        style,
                    )))
                    .map_err(err)?;
            }
            let (x, y) =
                if order * hi / 60.0 <= f_top { (hi, order * hi / 60.0) } else { (60.0 * f_top / order, f_top) };
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{order}"),
                    (x - (hi - lo) * 0.02, y * 0.98),
                    (FONT, 11),
                )))
                .map_err(err)?;
            if fig.aliases && order * hi / 60.0 > nyquist_hz {
                // The folded line is linear between the speeds where the order meets a
                // multiple of the Nyquist frequency: exact with those as its vertices. Only the
                // part above the Nyquist frequency is an alias; below it the line is itself.
                let start = lo.max(60.0 * nyquist_hz / order);
                let first = (order * start / 60.0 / nyquist_hz).floor() as usize + 1;
                let last = (order * hi / 60.0 / nyquist_hz).floor() as usize;
                let rpms = std::iter::once(start)
                    .chain((first..=last).map(|m| 60.0 * m as f64 * nyquist_hz / order))
                    .chain(std::iter::once(hi));
                let points: Vec<(f64, f64)> = rpms.map(|r| (r, folded(order * r / 60.0, nyquist_hz))).collect();
                // Solid and faint, not dashed: plotters writes every dash as its own element,
                // which made each diagram 400 kB.
                let series = chart.draw_series(std::iter::once(PathElement::new(points, alias_style))).map_err(err)?;
                if !aliases_drawn {
                    series
                        .label("order lines as the sensor sees them (aliased)")
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], alias_style));
                    aliases_drawn = true;
                }
            }
            order += 0.5;
        }
        for (k, g) in fig.gears.iter().enumerate() {
            let color = SERIES[k % SERIES.len()];
            chart
                .draw_series(
                    g.frequencies_hz
                        .iter()
                        .filter(|&&f| f <= f_top)
                        .map(|&f| PathElement::new(vec![(lo, f), (hi, f)], color.stroke_width(1))),
                )
                .map_err(err)?
                .label(g.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
            chart
                .draw_series(
                    g.crossings.iter().filter(|x| x.1 <= f_top).map(|&(r, f)| Circle::new((r, f), 3, color.filled())),
                )
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(lo, nyquist_hz), (hi, nyquist_hz)],
                SERIES[3].stroke_width(2),
            )))
            .map_err(err)?
            .label(format!("sensor Nyquist {nyquist_hz} Hz"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SERIES[3].stroke_width(2)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A point to mark and label, e.g. the thesis's published value.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Label next to the point.
    pub label: String,
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
}

/// A line chart of named curves.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart<'a> {
    /// Title.
    pub title: &'a str,
    /// X axis description with unit.
    pub x_desc: &'a str,
    /// Y axis description with unit.
    pub y_desc: &'a str,
    /// The curves.
    pub curves: &'a [Curve],
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Points to mark (drawn as black diamonds-ish crosses with labels).
    pub markers: &'a [Marker],
    /// Draw the points as dots too.
    pub points: bool,
}

/// A line chart (curves over a common x axis), linear or log y.
pub fn line_chart_svg(chart_spec: &LineChart) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let xs = chart_spec
            .curves
            .iter()
            .flat_map(|c| c.1.iter().map(|p| p.0))
            .chain(chart_spec.markers.iter().map(|m| m.x));
        let (x_lo, x_hi) = range(xs, 0.02);
        let ys = chart_spec
            .curves
            .iter()
            .flat_map(|c| c.1.iter().map(|p| p.1))
            .chain(chart_spec.markers.iter().map(|m| m.y));
        let mut builder = ChartBuilder::on(&root);
        builder.caption(chart_spec.title, (FONT, 18)).margin(16).x_label_area_size(48).y_label_area_size(80);
        macro_rules! draw_all {
            ($chart:expr, $lo:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(chart_spec.x_desc)
                    .y_desc(chart_spec.y_desc)
                    .label_style((FONT, 14))
                    .axis_desc_style((FONT, 16))
                    .draw()
                    .map_err(err)?;
                for (k, (name, pts)) in chart_spec.curves.iter().enumerate() {
                    let color = SERIES[k % SERIES.len()];
                    let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1 > $lo).collect();
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                        .map_err(err)?
                        .label(name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
                    if chart_spec.points {
                        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(err)?;
                    }
                }
                draw_markers!(chart, chart_spec.markers);
                draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
            }};
        }
        if chart_spec.log_y {
            let (lo, hi) = log_range(ys);
            draw_all!(builder.build_cartesian_2d(x_lo..x_hi, (lo..hi).log_scale()).map_err(err)?, lo);
        } else {
            let (lo, hi) = range(ys, 0.08);
            draw_all!(builder.build_cartesian_2d(x_lo..x_hi, lo..hi).map_err(err)?, f64::NEG_INFINITY);
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A bar chart of named values (e.g. a ranked sensitivity), bars coloured by sign.
pub fn bar_chart_svg(title: &str, y_desc: &str, bars: &[(String, f64)]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let n = bars.len().max(1);
        let (lo, hi) = range(bars.iter().map(|b| b.1).chain([0.0]), 0.1);
        let labels: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 18))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(y_desc)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(bars.iter().enumerate().map(|(i, (_, v))| {
                let color = if *v < 0.0 { SERIES[3] } else { SERIES[0] };
                Rectangle::new([(i as f64 - 0.35, 0.0), (i as f64 + 0.35, *v)], color.filled())
            }))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A colour map `values[i][j]` over `x[i]` × `y[j]` on a log colour scale (dark = small,
/// yellow = large), e.g. a spectrogram or a search pattern. Non-positive or missing cells
/// are left white.
pub fn heatmap_svg(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    x: &[f64],
    y: &[f64],
    values: &[Vec<Option<f64>>],
    value_desc: &str,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (x_lo, x_hi) = (x.first().copied().unwrap_or(0.0), x.last().copied().unwrap_or(1.0));
        let (y_lo, y_hi) = (y.first().copied().unwrap_or(0.0), y.last().copied().unwrap_or(1.0));
        let dx = if x.len() > 1 { (x_hi - x_lo) / (x.len() - 1) as f64 } else { 1.0 };
        let dy = if y.len() > 1 { (y_hi - y_lo) / (y.len() - 1) as f64 } else { 1.0 };
        let (lo, hi) = log_range(values.iter().flatten().flatten().copied());
        let (l_lo, l_hi) = (lo.log10(), hi.log10());
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{title} — colour: {value_desc}, log scale {lo:.1e} … {hi:.1e}"), (FONT, 16))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d((x_lo - dx / 2.0)..(x_hi + dx / 2.0), (y_lo - dy / 2.0)..(y_hi + dy / 2.0))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let mut cells = Vec::new();
        for (i, row) in values.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                if let Some(v) = v.filter(|v| *v > 0.0) {
                    let t = ((v.log10() - l_lo) / (l_hi - l_lo)).clamp(0.0, 1.0);
                    let color = colour_map(t);
                    let (cx, cy) = (x[i], y[j]);
                    cells.push(Rectangle::new(
                        [(cx - dx / 2.0, cy - dy / 2.0), (cx + dx / 2.0, cy + dy / 2.0)],
                        color.filled(),
                    ));
                }
            }
        }
        chart.draw_series(cells).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The search pattern of one gear as a tyre-pressure engineer reads it: every disturbance
/// above the threshold where the sensor shows it, coloured by amplitude; the tyre band
/// shaded; the driveline's modes as faint lines at the frequency the sensor shows them; the main
/// orders labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchMapFigure<'a> {
    /// Caption.
    pub title: &'a str,
    /// Engine speed range \[rpm\].
    pub speed_range_rpm: (f64, f64),
    /// The sensor's Nyquist frequency \[Hz\]: the top of the chart.
    pub nyquist_hz: f64,
    /// The tyre band \[Hz\], shaded.
    pub band_hz: (f64, f64),
    /// The disturbances: `(speed [rpm], sensor-seen frequency [Hz], amplitude)`.
    pub points: &'a [(f64, f64, f64)],
    /// The lowest amplitude of the colour scale (the search threshold).
    pub threshold: f64,
    /// What the colour measures, with its unit.
    pub value_desc: &'a str,
    /// Modes: `(label, sensor-seen frequency [Hz])`, drawn as faint lines.
    pub modes: &'a [(String, f64)],
    /// Order labels: `(label, speed [rpm], sensor-seen frequency [Hz])`.
    pub labels: &'a [(String, f64, f64)],
}

/// Draws a [`SearchMapFigure`].
pub fn search_map_svg(fig: &SearchMapFigure) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (lo, hi) = fig.speed_range_rpm;
        let top = fig.nyquist_hz;
        let amplitudes = fig.points.iter().map(|p| p.2);
        let max = amplitudes.fold(fig.threshold, f64::max);
        let (l_lo, l_hi) = (fig.threshold.max(f64::MIN_POSITIVE).log10(), max.log10().max(fig.threshold.log10() + 1.0));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{} — colour: {}, log scale {:.0e} … {:.1e}", fig.title, fig.value_desc, fig.threshold, max),
                (FONT, 16),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("engine speed [rpm]")
            .y_desc("frequency in the sensor signal [Hz]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let band = RGBColor(120, 200, 120);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(lo, fig.band_hz.0.min(top)), (hi, fig.band_hz.1.min(top))],
                band.mix(0.18).filled(),
            )))
            .map_err(err)?
            .label(format!("tyre band {}–{} Hz", fig.band_hz.0, fig.band_hz.1))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 24, y + 5)], band.mix(0.4).filled()));
        let mode_style = SERIES[7].mix(0.6).stroke_width(1);
        let mut first = true;
        // Labels closer than this to the previous one (a fraction of the chart height) are
        // left out: near-equal modes would print on top of each other.
        let min_label_gap = 0.025 * top;
        let mut last_label = f64::NEG_INFINITY;
        let mut modes: Vec<&(String, f64)> = fig.modes.iter().filter(|m| m.1 <= top).collect();
        modes.sort_by(|a, b| a.1.total_cmp(&b.1));
        for (label, f) in modes {
            let series = chart
                .draw_series(std::iter::once(PathElement::new(vec![(lo, *f), (hi, *f)], mode_style)))
                .map_err(err)?;
            if first {
                series
                    .label("driveline modes (as the sensor sees them)")
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], mode_style));
                first = false;
            }
            if *f - last_label >= min_label_gap {
                last_label = *f;
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (hi - (hi - lo) * 0.12, *f + top * 0.005),
                        (FONT, 11),
                    )))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(fig.points.iter().map(|&(r, f, a)| {
                let t = ((a.log10() - l_lo) / (l_hi - l_lo)).clamp(0.0, 1.0);
                Circle::new((r, f), 3, colour_map(t).filled())
            }))
            .map_err(err)?;
        chart
            .draw_series(
                fig.labels
                    .iter()
                    .map(|(label, r, f)| Text::new(label.clone(), (*r, (*f + top * 0.012).min(top)), (FONT, 12))),
            )
            .map_err(err)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A perceptually ordered dark-blue → green → yellow ramp (viridis-like), `t ∈ [0, 1]`.
fn colour_map(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let u = t * (STOPS.len() - 1) as f64;
    let i = (u.floor() as usize).min(STOPS.len() - 2);
    let s = u - i as f64;
    let lerp = |a: f64, b: f64| (a + s * (b - a)).round() as u8;
    RGBColor(lerp(STOPS[i].0, STOPS[i + 1].0), lerp(STOPS[i].1, STOPS[i + 1].1), lerp(STOPS[i].2, STOPS[i + 1].2))
}
