//! PNG line plots of a run's time series (plotters, bitmap backend, DejaVu Sans from Debian's
//! fonts-dejavu-core).

use crate::metrics::Sample;
use plotters::prelude::*;
use std::path::Path;

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Registers DejaVu Sans as the plots' sans-serif font (once).
pub fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = std::fs::read(FONT).map_err(|e| format!("{FONT}: {e} (install fonts-dejavu-core)"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| "invalid font".to_string())
    })
    .clone()
}

/// Plots the components of `series(sample)` against time into a PNG.
pub fn time_series(
    path: &Path,
    title: &str,
    samples: &[Sample],
    series: impl Fn(&Sample) -> Vec<f64>,
    labels: &[&str],
) -> Result<(), String> {
    register_font()?;
    let e = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let values: Vec<Vec<f64>> = samples.iter().map(&series).collect();
    let (lo, hi) =
        values.iter().flatten().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-30);
    let t_end = samples.last().map_or(1.0, |s| s.t).max(1e-9);
    let root = BitMapBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_label_formatter(&|v| format!("{v:.2e}"))
        .draw()
        .map_err(|x| e(&x))?;
    let colors = [RED, BLUE, GREEN, BLACK];
    for (k, label) in labels.iter().enumerate() {
        let c = colors[k % colors.len()];
        // Thin the series to at most ~4000 points per line.
        let stride = (samples.len() / 4000).max(1);
        let pts = samples.iter().zip(&values).step_by(stride).map(|(s, v)| (s.t, v[k]));
        chart
            .draw_series(LineSeries::new(pts, c))
            .map_err(|x| e(&x))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
