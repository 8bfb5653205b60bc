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
    // The axis ends just past the data: the last marked size (where the bound reaches 1) or
    // this report's N, whichever is larger (not a decade or two beyond it).
    let n_hi = (2.0 * s.crossing(1.0))
        .max(2.0 * s.current as f64)
        .clamp(10.0, 1e300);
    let y_lo = (decade_below(s.violation(1.0)) / 10.0).min(1e-3);
    let mut chart = ChartBuilder::on(&area)
        .caption(&s.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (1f64..n_hi)
                .log_scale()
                .with_key_points(super::decade_ticks(1.0, n_hi, super::LOG_TICKS)),
            (y_lo..2.0).log_scale().with_key_points(super::decade_ticks(
                y_lo,
                2.0,
                super::LOG_TICKS,
            )),
        )?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The SVG's text elements (tick labels, legend, titles).
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..];
                Some(body[..body.find("</text>")?].trim().to_string())
            })
            .collect()
    }

    /// The room's bound is ~4e-100 per subsystem: the y axis spans 100 decades and carries a
    /// labelled decade every 10 or 20, the x axis ends just past where the bound reaches 1
    /// (2.5e99), not decades beyond it.
    #[test]
    fn the_scaling_plot_has_decade_ticks_and_ends_near_the_data() {
        let dir = tempfile::tempdir().expect("tmp");
        let s = Scaling {
            title: "certified bound against network size N".into(),
            per_subsystem: 4e-100,
            current: 1000,
        };
        let files = scaling(&dir.path().join("scaling"), &s).expect("drawn");
        assert_eq!(files.len(), 2);
        let svg = std::fs::read_to_string(dir.path().join("scaling.svg")).expect("svg");
        let t = texts(&svg);
        let decades: Vec<&String> = t.iter().filter(|x| x.starts_with("1e-")).collect();
        assert!(decades.len() >= 5, "y tick labels: {t:?}");
        for label in ["1e-100", "1e-80", "1e-60", "1e-40", "1e-20"] {
            assert!(t.iter().any(|x| x == label), "no y tick {label} in {t:?}");
        }
        // The x axis: labelled decades up to 1e99, none past the data.
        assert!(t.iter().any(|x| x == "1e90"), "{t:?}");
        assert!(!t.iter().any(|x| x == "1e100" || x == "1e101"), "{t:?}");
        assert!(t.iter().any(|x| x.contains("network size N")), "{t:?}");
        assert!(t.iter().any(|x| x.contains("P(violation)")), "{t:?}");
    }
}
