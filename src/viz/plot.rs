//! Plots with axes, units and a legend (plotters, drawn into memory with an embedded DejaVu Sans
//! font, so no system fonts are needed), encoded as PNG.

use plotters::prelude::*;

/// Registers the embedded font once (before any text is drawn).
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// A plotting failure (plotters' error, as text).
pub type PlotError = String;

/// Draws into an RGB buffer of `w`×`h` and encodes it as PNG bytes.
pub fn png(
    w: u32,
    h: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    register_fonts();
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    crate::io::png::encode_rgb(w, h, &rgb)
}

fn err(e: impl std::fmt::Display) -> PlotError {
    e.to_string()
}

/// A strip plot: one row per category, each value a dot (jittered vertically), with marks
/// (vertical bars: a mean, a limit) per row, a legend for the dot series and the marks.
#[derive(Clone, Debug, Default)]
pub struct StripPlot {
    pub title: String,
    /// The x axis' description with its unit.
    pub x_desc: String,
    /// Names of the dot series (colours in this order).
    pub series: Vec<String>,
    /// Names of the mark kinds (colours in this order).
    pub marks: Vec<String>,
    pub rows: Vec<StripRow>,
    /// The largest x shown; larger values are drawn at the right edge.
    pub x_max: f64,
}

/// One row of a [`StripPlot`].
#[derive(Clone, Debug, Default)]
pub struct StripRow {
    pub label: String,
    /// Index into [`StripPlot::series`].
    pub series: usize,
    pub values: Vec<f64>,
    /// (index into [`StripPlot::marks`], x).
    pub marks: Vec<(usize, f64)>,
}

const SERIES: [RGBColor; 4] = [
    RGBColor(0, 110, 220),
    RGBColor(220, 80, 0),
    RGBColor(0, 160, 160),
    RGBColor(160, 160, 0),
];
const MARKS: [RGBColor; 4] = [
    RGBColor(0, 0, 0),
    RGBColor(120, 0, 120),
    RGBColor(0, 150, 0),
    RGBColor(200, 0, 0),
];

/// Draws a [`StripPlot`] as PNG bytes.
pub fn strip_plot(p: &StripPlot) -> Result<Vec<u8>, PlotError> {
    let n = p.rows.len().max(1);
    let x_max = if p.x_max.is_finite() && p.x_max > 0.0 {
        p.x_max
    } else {
        1.0
    };
    let labels: Vec<String> = p.rows.iter().map(|r| r.label.clone()).collect();
    png(960, 120 + 60 * n as u32, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(&p.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(280)
            .build_cartesian_2d(0.0..x_max * 1.05, -0.5..(n as f64 - 0.5))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(p.x_desc.as_str())
            .y_labels(n)
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .disable_y_mesh()
            .draw()
            .map_err(err)?;
        let clip = |x: f64| x.clamp(0.0, x_max * 1.04);
        for (si, name) in p.series.iter().enumerate() {
            let col = SERIES[si % SERIES.len()];
            let dots: Vec<(f64, f64)> = p
                .rows
                .iter()
                .enumerate()
                .filter(|(_, r)| r.series == si)
                .flat_map(|(ri, r)| {
                    r.values.iter().enumerate().map(move |(j, v)| {
                        let jitter = (((j * 7919) % 13) as f64 - 6.0) / 30.0;
                        (clip(*v), ri as f64 + jitter)
                    })
                })
                .collect();
            chart
                .draw_series(dots.into_iter().map(|d| Circle::new(d, 3, col.filled())))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, col.filled()));
        }
        for (mi, name) in p.marks.iter().enumerate() {
            let col = MARKS[mi % MARKS.len()];
            let lines: Vec<Vec<(f64, f64)>> = p
                .rows
                .iter()
                .enumerate()
                .flat_map(|(ri, r)| {
                    r.marks
                        .iter()
                        .filter(move |m| m.0 == mi && m.1.is_finite())
                        .map(move |m| {
                            vec![(clip(m.1), ri as f64 - 0.35), (clip(m.1), ri as f64 + 0.35)]
                        })
                })
                .collect();
            chart
                .draw_series(
                    lines
                        .into_iter()
                        .map(|l| PathElement::new(l, col.stroke_width(3))),
                )
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        Ok(())
    })
}
