//! The certificate itself. For a polynomial barrier (Definition 3.2): `B(x)` over the state
//! space of one subsystem with `X0` and `Xu` shaded and the levels `η` (sos2: `B ≤ η` on `X0`)
//! and `β` (sos3: `B ≥ β` on `Xu`) drawn, as a curve on a log scale for one state and as a heat
//! map over the first two states otherwise. For a tube certificate: its invariant box beside
//! the state set, `X0` and `Xu`, per state coordinate.

use super::{
    both, decade_below, legend, log_label, split_legend, Band, BandKind, DrawResult, Mark,
    PlotError, H, W,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// `B` along one state.
pub struct BarrierCurve {
    /// Title.
    pub title: String,
    /// The state.
    pub state: String,
    /// `(x, B(x))`, increasing `x`.
    pub points: Vec<(f64, f64)>,
    /// `η`.
    pub eta: f64,
    /// `β`.
    pub beta: f64,
    /// `X0` and `Xu` on the state axis.
    pub bands: Vec<Band>,
}

/// An axis-aligned rectangle of the plane, outlined in its region's colour.
pub struct Rect2 {
    /// Legend label.
    pub label: String,
    /// Its region.
    pub kind: BandKind,
    /// `(lo, hi)` along the first state.
    pub x: (f64, f64),
    /// `(lo, hi)` along the second state.
    pub y: (f64, f64),
}

/// `B` over the plane of two states (the others at their centre).
pub struct BarrierMap {
    /// Title.
    pub title: String,
    /// The two states.
    pub states: (String, String),
    /// The plotted range of the first state.
    pub x: (f64, f64),
    /// The plotted range of the second state.
    pub y: (f64, f64),
    /// `grid[i][j] = B` at cell `(i, j)`, `i` along the first state.
    pub grid: Vec<Vec<f64>>,
    /// `η`.
    pub eta: f64,
    /// `β`.
    pub beta: f64,
    /// `X0` and `Xu`.
    pub rects: Vec<Rect2>,
}

/// A tube certificate's invariant box with the sets it relates.
pub struct TubeBoxes {
    /// Title.
    pub title: String,
    /// State names, one panel each.
    pub states: Vec<String>,
    /// The sets, drawn top-down.
    pub rows: Vec<TubeRow>,
}

/// `(label, colour kind or None for the state set, per-state interval)`.
pub type TubeRow = (String, Option<BandKind>, Vec<(f64, f64)>);

const ETA: RGBColor = RGBColor(44, 160, 44);
const BETA: RGBColor = RGBColor(214, 39, 40);
const CURVE: RGBColor = RGBColor(31, 119, 180);

fn draw_curve<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &BarrierCurve) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let x0 = c.points.first().map(|p| p.0).unwrap_or(0.0);
    let x1 = c.points.last().map(|p| p.0).unwrap_or(1.0).max(x0 + 1e-9);
    let smallest = c
        .points
        .iter()
        .map(|p| p.1)
        .filter(|v| *v > 0.0)
        .fold(c.eta.max(1e-300), f64::min);
    let y_lo = decade_below(smallest) / 10.0;
    let y_hi = 100.0 * c.beta.max(1e-300);
    let mut chart = ChartBuilder::on(&area)
        .caption(&c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            x0..x1,
            (y_lo..y_hi)
                .log_scale()
                .with_key_points(super::decade_ticks(y_lo, y_hi, super::LOG_TICKS)),
        )?;
    chart
        .configure_mesh()
        .x_desc(&c.state)
        .y_desc("B(x)")
        .y_label_formatter(&log_label)
        .light_line_style(WHITE.mix(0.0))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    // The levels: B ≤ η (what sos2 proves on X0) and B ≥ β (sos3 on Xu), shaded.
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x0, y_lo), (x1, c.eta.max(y_lo))],
        ETA.mix(0.08).filled(),
    )))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x0, c.beta.min(y_hi)), (x1, y_hi)],
        BETA.mix(0.08).filled(),
    )))?;
    for b in &c.bands {
        let (lo, hi) = (b.lo.max(x0), b.hi.min(x1));
        if lo < hi {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(lo, y_lo), (hi, y_hi)],
                b.kind.color().mix(0.2).filled(),
            )))?;
        }
    }
    for (level, color) in [(c.eta, ETA), (c.beta, BETA)] {
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, level), (x1, level)],
            8,
            5,
            color.stroke_width(2),
        ))?;
    }
    chart.draw_series(LineSeries::new(
        c.points.iter().map(|(x, b)| (*x, b.max(y_lo))),
        CURVE.stroke_width(3),
    ))?;
    let mut items = vec![("B(x), the certificate".to_string(), Mark::Line(CURVE))];
    items.push((
        format!("η = {:.3e} (B ≤ η on X0)", c.eta),
        Mark::Dashed(ETA),
    ));
    items.push((format!("β = {} (B ≥ β on Xu)", c.beta), Mark::Dashed(BETA)));
    items.extend(super::band_legend(&c.bands));
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with `B` along one state.
pub fn curve(stem: &Path, c: &BarrierCurve) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, H), &|r| draw_curve(r, c), &|r| draw_curve(r, c))
}

/// A cell's colour: green at or below `η`, red at or above `β`, a blue ramp on a log scale
/// between.
fn heat(v: f64, eta: f64, beta: f64) -> RGBColor {
    if v <= eta {
        return RGBColor(170, 220, 170);
    }
    if v >= beta {
        return RGBColor(240, 160, 160);
    }
    let t = ((v / eta).ln() / (beta / eta).ln()).clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(235.0, 8.0), mix(242.0, 48.0), mix(250.0, 107.0))
}

fn draw_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, m: &BarrierMap) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(&m.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(m.x.0..m.x.1, m.y.0..m.y.1)?;
    chart
        .configure_mesh()
        .x_desc(&m.states.0)
        .y_desc(&m.states.1)
        .disable_mesh()
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let nx = m.grid.len().max(1);
    let ny = m.grid.first().map(Vec::len).unwrap_or(1).max(1);
    let (dx, dy) = ((m.x.1 - m.x.0) / nx as f64, (m.y.1 - m.y.0) / ny as f64);
    chart.draw_series(m.grid.iter().enumerate().flat_map(|(i, col)| {
        col.iter().enumerate().map(move |(j, v)| {
            let (x, y) = (m.x.0 + i as f64 * dx, m.y.0 + j as f64 * dy);
            Rectangle::new([(x, y), (x + dx, y + dy)], heat(*v, m.eta, m.beta).filled())
        })
    }))?;
    for r in &m.rects {
        chart.draw_series(std::iter::once(Rectangle::new(
            [(r.x.0, r.y.0), (r.x.1, r.y.1)],
            r.kind.color().stroke_width(3),
        )))?;
    }
    let mut items = vec![
        (
            format!("B ≤ η = {:.3e}", m.eta),
            Mark::Fill(RGBColor(170, 220, 170), 1.0),
        ),
        (
            "η < B < β (log scale, dark = near β)".to_string(),
            Mark::Fill(RGBColor(8, 48, 107), 0.8),
        ),
        (
            format!("B ≥ β = {}", m.beta),
            Mark::Fill(RGBColor(240, 160, 160), 1.0),
        ),
    ];
    for r in &m.rects {
        if !items.iter().any(|i| i.0 == r.label) {
            items.push((r.label.clone(), Mark::Line(r.kind.color())));
        }
    }
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the heat map of `B`.
pub fn map(stem: &Path, m: &BarrierMap) -> Result<Vec<PathBuf>, PlotError> {
    both(stem, (W, 640), &|r| draw_map(r, m), &|r| draw_map(r, m))
}

fn draw_tube<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &TubeBoxes) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (area, side) = split_legend(root)?;
    let area = area.titled(&t.title, ("sans-serif", 20))?;
    let panels = area.split_evenly((t.states.len().max(1), 1));
    let rows = t.rows.len().max(1);
    for (s, (panel, state)) in panels.iter().zip(&t.states).enumerate() {
        let finite = t
            .rows
            .iter()
            .filter_map(|r| r.2.get(s))
            .flat_map(|iv| [iv.0, iv.1])
            .filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
            (a.0.min(v), a.1.max(v))
        });
        let (lo, hi) = if lo < hi { (lo, hi) } else { (0.0, 1.0) };
        let pad = 0.03 * (hi - lo);
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(20)
            .build_cartesian_2d(lo - pad..hi + pad, 0f64..rows as f64)?;
        chart
            .configure_mesh()
            .x_desc(state)
            .disable_y_mesh()
            .y_labels(0)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        for (k, (_, kind, ivs)) in t.rows.iter().enumerate() {
            let Some(&(a, b)) = ivs.get(s) else { continue };
            let (a, b) = (a.max(lo - pad), b.min(hi + pad));
            let y = (rows - 1 - k) as f64;
            let c = kind.map(BandKind::color).unwrap_or(RGBColor(150, 150, 150));
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, y + 0.2), (b, y + 0.8)],
                c.mix(0.45).filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, y + 0.2), (b, y + 0.8)],
                c.stroke_width(2),
            )))?;
        }
    }
    let items: Vec<(String, Mark)> = t
        .rows
        .iter()
        .map(|(label, kind, _)| {
            let c = kind.map(BandKind::color).unwrap_or(RGBColor(150, 150, 150));
            (label.clone(), Mark::Fill(c, 0.45))
        })
        .collect();
    legend(&side, &items)
}

/// Writes `stem.svg` and `stem.png` with the tube's box beside the case's sets.
pub fn tube(stem: &Path, t: &TubeBoxes) -> Result<Vec<PathBuf>, PlotError> {
    let h = (40 * t.rows.len() as u32 + 110) * t.states.len().max(1) as u32 + 50;
    both(stem, (W, h.max(300)), &|r| draw_tube(r, t), &|r| {
        draw_tube(r, t)
    })
}
