//! SVG figures with plotters: axes with units, labelled series, phases marked. Each function
//! returns the SVG text; the caller writes it atomically.

use anyhow::{Result, anyhow};
use plotters::prelude::*;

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

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the SVG failed: {e:?}")
}

fn range(values: impl Iterator<Item = f64>, pad_fraction: f64) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((hi - lo) * pad_fraction).max(1e-9);
    (lo - pad, hi + pad)
}

/// One cylinder's pressure over the cycle with its phases shaded and named, and the motored
/// (no combustion) trace for reference.
pub struct PressureFigure<'a> {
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
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::MiddleLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Engine torque over one cycle (total, per cylinder, mean) above its order spectrum.
pub struct TorqueFigure<'a> {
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
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(err)?;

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
