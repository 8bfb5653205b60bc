//! The certified bound against the network size `N`: with the same classes in the same
//! proportions the union bound gives `P(violation) ≤ min(1, N·ϰ̄)` (`ϰ̄` the members-weighted
//! mean subsystem bound), drawn on log scales with the sizes where `P(satisfy)` falls to
//! 0.99, 0.9 and 0 marked.

use super::{
    both, decade_below, legend, log_label, split_legend, DrawResult, Mark, PlotError, H, W,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The bound-versus-size plot's data.
pub struct Scaling {
    /// Title.
    pub title: String,
    /// `ϰ̄`: the mean subsystem bound (members-weighted over the classes).
    pub per_subsystem: f64,
    /// The report's network size.
    pub current: usize,
}

impl Scaling {
    /// `N` at which `P(satisfy) ≥ 1 − level` stops holding: `level / ϰ̄`.
    pub fn crossing(&self, level: f64) -> f64 {
        level / self.per_subsystem
    }

    /// The proved bound on `P(violation)` at size `n`.
    pub fn violation(&self, n: f64) -> f64 {
        (n * self.per_subsystem).min(1.0)
    }
}

/// A network size for the legend: an integer below 10⁷, else `1.234e9`.
fn size(n: f64) -> String {
    if n < 1e7 {
        format!("{:.0}", n)
    } else {
        format!("{n:.3e}")
    }
}

/// Levels marked: `P(violation) = 0.01, 0.1, 1`, i.e. `P(satisfy) = 0.99, 0.9, 0`.
const LEVELS: [(f64, &str, RGBColor); 3] = [
    (0.01, "P(satisfy) = 0.99", RGBColor(44, 160, 44)),
    (0.1, "P(satisfy) = 0.9", RGBColor(255, 127, 14)),
    (1.0, "P(satisfy) = 0 (trivial)", RGBColor(214, 39, 40)),
];

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Scaling) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let n_hi = (10.0 * s.crossing(1.0))
        .max(10.0 * s.current as f64)
        .min(1e300);
    let n_hi = 10f64.powf(n_hi.log10().ceil());
    let y_lo = (decade_below(s.violation(1.0)) / 10.0).min(1e-3);
    let mut chart = ChartBuilder::on(&area)
        .caption(&s.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((1f64..n_hi).log_scale(), (y_lo..2.0).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("network size N (subsystems)")
        .y_desc("certified P(violation) bound")
        .x_label_formatter(&log_label)
        .y_label_formatter(&log_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let blue = super::INVARIANT;
    let pts: Vec<(f64, f64)> = (0..=200)
        .map(|i| 10f64.powf(n_hi.log10() * i as f64 / 200.0))
        .map(|n| (n, s.violation(n).max(y_lo)))
        .collect();
    chart.draw_series(LineSeries::new(pts, blue.stroke_width(2)))?;
    let mut items = vec![(
        format!("N × {:.3e} (same classes and proportions)", s.per_subsystem),
        Mark::Line(blue),
    )];
    for (level, label, c) in LEVELS {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(1.0, level), (n_hi, level)],
            c.mix(0.6).stroke_width(1),
        )))?;
        let n = s.crossing(level);
        if n >= 1.0 && n <= n_hi {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(n, y_lo), (n, level)],
                c.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Circle::new((n, level), 5, c.filled())))?;
        }
        items.push((format!("{label} at N = {}", size(n)), Mark::Dashed(c)));
    }
    let now = s.current as f64;
    chart.draw_series(std::iter::once(Circle::new(
        (now, s.violation(now).max(y_lo)),
        6,
        BLACK.filled(),
    )))?;
    items.push((format!("this report: N = {}", s.current), Mark::Dot(BLACK)));
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the bound against the network size.
pub fn scaling(stem: &Path, s: &Scaling) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, H), &|r| draw(r, s), &|r| draw(r, s))
}
