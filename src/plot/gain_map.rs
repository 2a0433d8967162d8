//! The gain map of a sweep, for a design review: for every pinning value (one row each), a
//! heatmap of the certified delay over (eta1, eta2) with the contour where it equals the
//! required delay, and a second panel with the exact delay margin on the same colour scale,
//! its own required-delay contour and the iso-lines of the ratio certified / exact. The file's
//! own gains, the best cell and the refined best are marked; one colour bar in seconds serves
//! every panel. Without a criterion (`--criterion none`) only the exact-margin panel is drawn.
//!
//! [`render`] returns the SVG and a [`MapLayout`]: where every cell, contour point and marker
//! was drawn, so that tests (and anyone checking a figure) can look at those pixels.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::contour::segments;
use super::{draw_err, ensure_font, short, viridis, PlotError, Px};
use crate::report::sweep::{Spacing, SweepReport, MARGIN_ONLY};
use crate::report::MarginValue;

/// A value to colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MapValue {
    /// Seconds (0 included).
    Seconds(f64),
    /// Stable for every delay: drawn in the top colour.
    Infinite,
    /// Unstable without delay or not computed: drawn grey.
    Missing,
}

/// One axis of the map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapAxis {
    /// Its label (`eta1`).
    pub name: String,
    /// The grid values, increasing (at least one).
    pub values: Vec<f64>,
    /// Logarithmic axis (the values are log-spaced and positive).
    pub log: bool,
}

/// One row of panels: the cells of one pinning value, `x` fastest (`i + nx j`).
#[derive(Clone, Debug, PartialEq)]
pub struct MapSlice {
    /// Shown in the panel titles (`pinning b = 0.8`), if any.
    pub label: Option<String>,
    /// Certified delays (None: no criterion, the panel is not drawn).
    pub certified: Option<Vec<MapValue>>,
    /// Exact delay margins.
    pub exact: Vec<MapValue>,
    /// Certified / exact, where both are finite.
    pub ratio: Vec<Option<f64>>,
    /// The best cell, when it lies in this slice.
    pub best: Option<(f64, f64)>,
    /// The refined best, when it lies in this slice.
    pub refined: Option<(f64, f64)>,
}

/// Everything the figure shows.
#[derive(Clone, Debug, PartialEq)]
pub struct GainMap {
    /// Title line (name of the fleet, criterion, delay class).
    pub title: String,
    /// The criterion's name in panel titles (`eq. 66`); None with `--criterion none`.
    pub criterion: Option<String>,
    /// Horizontal axis (eta1).
    pub x: MapAxis,
    /// Vertical axis (eta2).
    pub y: MapAxis,
    /// One row per pinning value.
    pub slices: Vec<MapSlice>,
    /// The required delay, seconds (draws the contours).
    pub required: Option<f64>,
    /// The file's own (eta1, eta2), marked in every panel.
    pub file_gains: Option<(f64, f64)>,
}

/// Which quantity a panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PanelKind {
    /// The certified delay.
    Certified,
    /// The exact margin (with the ratio lines).
    Exact,
}

/// A marked point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// The file's gains (white circle).
    File,
    /// The best cell (red triangle).
    Best,
    /// The refined best (red cross).
    Refined,
}

/// Where one panel's content was drawn, in SVG pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelLayout {
    /// What it shows.
    pub kind: PanelKind,
    /// Its row (slice).
    pub slice: usize,
    /// Its plotting area, top-left and bottom-right.
    pub area: (Px, Px),
    /// Centre pixel and fill of every cell, in the slice's order.
    pub cells: Vec<(Px, RGBColor)>,
    /// Segments of the required-delay contour.
    pub contour: Vec<(Px, Px)>,
    /// Segments of the ratio iso-lines and their labels' anchors (exact panel).
    pub ratio_lines: Vec<(Px, Px)>,
    /// The markers drawn.
    pub markers: Vec<(Marker, Px)>,
}

/// Where the figure's parts were drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct MapLayout {
    /// SVG width, pixels.
    pub width: u32,
    /// SVG height, pixels.
    pub height: u32,
    /// Every panel.
    pub panels: Vec<PanelLayout>,
    /// The colour bar's bar, top-left and bottom-right, and its top value in seconds.
    pub colour_bar: ((Px, Px), f64),
}

/// Most rows (pinning values) one figure holds.
pub const MAX_SLICES: usize = 12;

const PANEL_W: u32 = 500;
const ROW_H: u32 = 440;
const BAR_W: u32 = 130;
const TITLE_H: u32 = 40;
const LEGEND_H: u32 = 56;
const GREY: RGBColor = RGBColor(205, 205, 205);
const RED: RGBColor = RGBColor(215, 25, 28);

/// Cell edges along an axis (midpoints; the outer cells as wide as their neighbours).
fn edges(axis: &MapAxis) -> Vec<f64> {
    let tf = |v: f64| if axis.log { v.ln() } else { v };
    let back = |u: f64| if axis.log { u.exp() } else { u };
    let u: Vec<f64> = axis.values.iter().map(|&v| tf(v)).collect();
    let n = u.len();
    if n == 1 {
        let half = if axis.log {
            0.05
        } else {
            0.05 * u[0].abs().max(1e-9)
        };
        return vec![back(u[0] - half), back(u[0] + half)];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(u[0] - (u[1] - u[0]) / 2.0);
    for k in 0..n - 1 {
        e.push((u[k] + u[k + 1]) / 2.0);
    }
    e.push(u[n - 1] + (u[n - 1] - u[n - 2]) / 2.0);
    if !axis.log && axis.values[0] > 0.0 && e[0] <= 0.0 {
        e[0] = axis.values[0] / 2.0;
    }
    e.into_iter().map(back).collect()
}

/// The value at fractional grid position `t` (between grid values: linear, or geometric on a
/// log axis).
fn at(axis: &MapAxis, t: f64) -> f64 {
    let n = axis.values.len();
    let t = t.clamp(0.0, (n - 1) as f64);
    let k = (t.floor() as usize).min(n.saturating_sub(2));
    if n == 1 {
        return axis.values[0];
    }
    let f = t - k as f64;
    let (a, b) = (axis.values[k], axis.values[k + 1]);
    if axis.log {
        (a.ln() + f * (b.ln() - a.ln())).exp()
    } else {
        a + f * (b - a)
    }
}

fn check(map: &GainMap) -> Result<(), PlotError> {
    let (nx, ny) = (map.x.values.len(), map.y.values.len());
    if nx == 0 || ny == 0 || map.slices.is_empty() {
        return Err(PlotError::Input("the map has no cells to draw".into()));
    }
    if map.slices.len() > MAX_SLICES {
        return Err(PlotError::Input(format!(
            "the map would need one row of panels per pinning value, {} rows, more than {MAX_SLICES}; \
             plot a sweep with at most {MAX_SLICES} pinning values",
            map.slices.len()
        )));
    }
    for axis in [&map.x, &map.y] {
        let ok = axis
            .values
            .iter()
            .all(|v| v.is_finite() && (!axis.log || *v > 0.0))
            && axis.values.windows(2).all(|w| w[0] < w[1]);
        if !ok {
            return Err(PlotError::Input(format!(
                "the {} values must be finite and increasing{}",
                axis.name,
                if axis.log {
                    ", and positive on a log axis"
                } else {
                    ""
                }
            )));
        }
    }
    for s in &map.slices {
        let sizes_ok = s.exact.len() == nx * ny
            && s.ratio.len() == nx * ny
            && s.certified.as_ref().is_none_or(|c| c.len() == nx * ny);
        if !sizes_ok {
            return Err(PlotError::Input(format!(
                "a slice does not have {nx} x {ny} values"
            )));
        }
    }
    Ok(())
}

/// Draws the map. The SVG is `width x height` pixels (see [`MapLayout`]).
pub fn render(map: &GainMap) -> Result<(String, MapLayout), PlotError> {
    check(map)?;
    ensure_font();
    let with_certified = map.slices.iter().any(|s| s.certified.is_some());
    let columns = if with_certified { 2 } else { 1 };
    let width = PANEL_W * columns + BAR_W;
    let height = TITLE_H + ROW_H * map.slices.len() as u32 + LEGEND_H;
    let values = map
        .slices
        .iter()
        .flat_map(|s| s.exact.iter().chain(s.certified.iter().flatten()).copied());
    let mut finite = Vec::new();
    let mut any_infinite = false;
    let mut any_missing = false;
    for v in values {
        match v {
            MapValue::Seconds(x) if x.is_finite() => finite.push(x),
            MapValue::Infinite => any_infinite = true,
            _ => any_missing = true,
        }
    }
    // The colour scale ends at the 95th percentile (and at least 1.5 x the requirement), so
    // that a few very large margins do not crush the range a design is judged in; larger
    // values take the top colour and the bar says so.
    finite.sort_by(f64::total_cmp);
    let mut vmax = match finite.len() {
        0 => 0.0,
        n => finite[((n - 1) as f64 * 0.95).round() as usize],
    };
    if let Some(r) = map.required.filter(|r| r.is_finite() && *r > 0.0) {
        vmax = vmax.max(1.5 * r);
    }
    if vmax <= 0.0 || !vmax.is_finite() {
        vmax = 1.0;
    }
    let saturated = any_infinite || finite.last().is_some_and(|m| *m > vmax);
    let mut svg = String::new();
    let mut layout = MapLayout {
        width,
        height,
        panels: Vec::new(),
        colour_bar: (((0, 0), (0, 0)), vmax),
    };
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (title, rest) = root.split_vertically(TITLE_H);
        title
            .draw(&Text::new(
                map.title.clone(),
                (12, 12),
                ("sans-serif", 17).into_font().color(&BLACK),
            ))
            .map_err(draw_err)?;
        let (body, legend) = rest.split_vertically(ROW_H * map.slices.len() as u32);
        let (panels, bar) = body.split_horizontally(PANEL_W * columns);
        let rows = panels.split_evenly((map.slices.len(), columns as usize));
        for (k, slice) in map.slices.iter().enumerate() {
            let mut col = 0;
            if let Some(cert) = &slice.certified {
                let name = map.criterion.as_deref().unwrap_or("criterion");
                let t = match &slice.label {
                    Some(l) => format!("certified delay ({name}), {l}"),
                    None => format!("certified delay ({name})"),
                };
                let p = panel(
                    &rows[k * columns as usize + col],
                    map,
                    slice,
                    cert,
                    PanelKind::Certified,
                    &t,
                    vmax,
                )?;
                layout.panels.push(PanelLayout { slice: k, ..p });
                col += 1;
            }
            let t = match &slice.label {
                Some(l) => format!("exact delay margin, {l}"),
                None => "exact delay margin".to_string(),
            };
            let p = panel(
                &rows[k * columns as usize + col],
                map,
                slice,
                &slice.exact,
                PanelKind::Exact,
                &t,
                vmax,
            )?;
            layout.panels.push(PanelLayout { slice: k, ..p });
        }
        layout.colour_bar = (
            colour_bar(&bar, vmax, map.required, saturated, any_infinite)?,
            vmax,
        );
        draw_legend(&legend, map, with_certified, any_missing)?;
        root.present().map_err(draw_err)?;
    }
    Ok((svg, layout))
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn panel(
    area: &Area,
    map: &GainMap,
    slice: &MapSlice,
    values: &[MapValue],
    kind: PanelKind,
    title: &str,
    vmax: f64,
) -> Result<PanelLayout, PlotError> {
    let xe = edges(&map.x);
    let ye = edges(&map.y);
    let (x0, x1) = (xe[0], xe[xe.len() - 1]);
    let (y0, y1) = (ye[0], ye[ye.len() - 1]);
    match (map.x.log, map.y.log) {
        (false, false) => panel_in(area, x0..x1, y0..y1, map, slice, values, kind, title, vmax),
        (true, false) => panel_in(
            area,
            (x0..x1).log_scale(),
            y0..y1,
            map,
            slice,
            values,
            kind,
            title,
            vmax,
        ),
        (false, true) => panel_in(
            area,
            x0..x1,
            (y0..y1).log_scale(),
            map,
            slice,
            values,
            kind,
            title,
            vmax,
        ),
        (true, true) => panel_in(
            area,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
            map,
            slice,
            values,
            kind,
            title,
            vmax,
        ),
    }
}

fn colour_of(v: MapValue, vmax: f64) -> RGBColor {
    match v {
        MapValue::Seconds(x) if x.is_finite() => viridis(x / vmax),
        MapValue::Seconds(_) | MapValue::Missing => GREY,
        MapValue::Infinite => viridis(1.0),
    }
}

#[allow(clippy::too_many_arguments)]
fn panel_in<X, Y>(
    area: &Area,
    xr: X,
    yr: Y,
    map: &GainMap,
    slice: &MapSlice,
    values: &[MapValue],
    kind: PanelKind,
    title: &str,
    vmax: f64,
) -> Result<PanelLayout, PlotError>
where
    X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 15))
        .margin_top(6)
        .margin_right(18)
        .margin_left(6)
        .x_label_area_size(44)
        .y_label_area_size(58)
        .build_cartesian_2d(xr, yr)
        .map_err(draw_err)?;
    let (nx, ny) = (map.x.values.len(), map.y.values.len());
    let xe = edges(&map.x);
    let ye = edges(&map.y);
    let mut cells = Vec::with_capacity(nx * ny);
    let mut rects = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let c = colour_of(values[i + nx * j], vmax);
            rects.push(Rectangle::new(
                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                c.filled(),
            ));
            cells.push((chart.backend_coord(&(map.x.values[i], map.y.values[j])), c));
        }
    }
    chart.draw_series(rects).map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x.name.as_str())
        .y_desc(map.y.name.as_str())
        .x_labels(6)
        .y_labels(6)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .x_label_formatter(&|v| short(*v, 3))
        .y_label_formatter(&|v| short(*v, 3))
        .draw()
        .map_err(draw_err)?;
    let to_xy = |p: (f64, f64)| (at(&map.x, p.0), at(&map.y, p.1));
    // The required-delay contour: a white line edged in black, visible on every colour.
    let mut contour = Vec::new();
    if let Some(level) = map.required {
        let z: Vec<Option<f64>> = values
            .iter()
            .map(|v| match v {
                MapValue::Seconds(x) => Some(*x),
                MapValue::Infinite => Some(f64::MAX),
                MapValue::Missing => Some(0.0),
            })
            .collect();
        let segs = segments(nx, ny, &z, level);
        for (width, colour) in [(4, BLACK), (2, WHITE)] {
            chart
                .draw_series(segs.iter().map(|s| {
                    PathElement::new(vec![to_xy(s[0]), to_xy(s[1])], colour.stroke_width(width))
                }))
                .map_err(draw_err)?;
        }
        for s in &segs {
            contour.push((
                chart.backend_coord(&to_xy(s[0])),
                chart.backend_coord(&to_xy(s[1])),
            ));
        }
    }
    // Ratio iso-lines on the exact panel.
    let mut ratio_lines = Vec::new();
    if kind == PanelKind::Exact && slice.certified.is_some() {
        let present: Vec<f64> = slice.ratio.iter().flatten().copied().collect();
        let lo = present.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = present.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut levels: Vec<f64> = (1..10)
            .map(|k| k as f64 / 10.0)
            .filter(|l| *l > lo && *l < hi)
            .collect();
        while levels.len() > 4 {
            levels = levels.iter().copied().step_by(2).collect();
        }
        let line = RGBColor(30, 30, 30);
        for level in levels {
            let segs = segments(nx, ny, &slice.ratio, level);
            chart
                .draw_series(segs.iter().map(|s| {
                    PathElement::new(vec![to_xy(s[0]), to_xy(s[1])], line.stroke_width(1))
                }))
                .map_err(draw_err)?;
            // Label at the segment furthest right, where the line usually leaves the panel.
            if let Some(s) = segs
                .iter()
                .max_by(|a, b| (a[0].0 + a[1].0).total_cmp(&(b[0].0 + b[1].0)))
            {
                let (a, b) = (to_xy(s[0]), to_xy(s[1]));
                let p = chart.backend_coord(&((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0));
                chart
                    .plotting_area()
                    .draw(&Text::new(
                        format!("{level}"),
                        ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0),
                        ("sans-serif", 12).into_font().color(&WHITE),
                    ))
                    .map_err(draw_err)?;
                // The label reaches about 20 px right and 12 px down of its anchor.
                ratio_lines.push((p, (p.0 + 20, p.1 + 12)));
            }
            for s in &segs {
                ratio_lines.push((
                    chart.backend_coord(&to_xy(s[0])),
                    chart.backend_coord(&to_xy(s[1])),
                ));
            }
        }
    }
    // Markers, where they fall inside the panel (plotters does not clip: the file's gains may
    // lie outside the grid).
    let inside = |p: &(f64, f64)| {
        p.0 >= xe[0] && p.0 <= xe[xe.len() - 1] && p.1 >= ye[0] && p.1 <= ye[ye.len() - 1]
    };
    let mut markers = Vec::new();
    if let Some(p) = map.file_gains.filter(inside) {
        chart
            .draw_series([
                Circle::new(p, 6, WHITE.filled()),
                Circle::new(p, 6, BLACK.stroke_width(2)),
            ])
            .map_err(draw_err)?;
        markers.push((Marker::File, chart.backend_coord(&p)));
    }
    if let Some(p) = slice.best.filter(inside) {
        chart
            .draw_series([
                TriangleMarker::new(p, 9, BLACK.filled()),
                TriangleMarker::new(p, 7, RED.filled()),
            ])
            .map_err(draw_err)?;
        markers.push((Marker::Best, chart.backend_coord(&p)));
    }
    if let Some(p) = slice.refined.filter(inside) {
        chart
            .draw_series([
                Cross::new(p, 6, BLACK.stroke_width(4)),
                Cross::new(p, 6, RED.stroke_width(2)),
            ])
            .map_err(draw_err)?;
        markers.push((Marker::Refined, chart.backend_coord(&p)));
    }
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    Ok(PanelLayout {
        kind,
        slice: 0,
        area: ((xs.start, ys.start), (xs.end, ys.end)),
        cells,
        contour,
        ratio_lines,
        markers,
    })
}

fn colour_bar(
    area: &Area,
    vmax: f64,
    required: Option<f64>,
    saturated: bool,
    any_infinite: bool,
) -> Result<(Px, Px), PlotError> {
    let h = area.dim_in_pixel().1 as i32;
    let bar_h = (h - 60).clamp(120, 420) as u32;
    let (bar_area, _) = area.split_vertically(bar_h + 50);
    let mut chart = ChartBuilder::on(&bar_area)
        .caption("seconds", ("sans-serif", 14))
        .margin_top(18)
        .margin_left(10)
        .margin_right(62)
        .margin_bottom(8)
        .y_label_area_size(0)
        .right_y_label_area_size(44)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)
        .map_err(draw_err)?;
    let steps = 200;
    chart
        .draw_series((0..steps).map(|k| {
            let a = vmax * k as f64 / steps as f64;
            let b = vmax * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], viridis((a + b) / 2.0 / vmax).filled())
        }))
        .map_err(draw_err)?;
    let (xs, _) = chart.plotting_area().get_pixel_range();
    let base = bar_area.get_base_pixel();
    let tick = |v: f64, text: String, colour: RGBColor| -> Result<(), PlotError> {
        let (x, y) = chart.backend_coord(&(1.0, v));
        let (x, y) = (x - base.0, y - base.1);
        let left = xs.start - base.0;
        let width = if colour == BLACK { 1 } else { 2 };
        bar_area
            .draw(&PathElement::new(
                vec![(if colour == BLACK { x } else { left }, y), (x + 4, y)],
                colour.stroke_width(width),
            ))
            .map_err(draw_err)?;
        bar_area
            .draw(&Text::new(
                text,
                (x + 7, y - 7),
                ("sans-serif", 12).into_font().color(&colour),
            ))
            .map_err(draw_err)
    };
    let ticks = nice_ticks(vmax, 6);
    for &v in &ticks {
        // The top label says when larger values share the top colour.
        if saturated && v > 0.9 * vmax {
            continue;
        }
        tick(v, short(v, 3), BLACK)?;
    }
    if saturated {
        let more = if any_infinite { " (and inf)" } else { "" };
        tick(vmax, format!(">= {}{more}", short(vmax, 3)), BLACK)?;
    }
    if let Some(r) = required.filter(|r| r.is_finite() && *r <= vmax) {
        tick(r, format!("required {}", short(r, 4)), RED)?;
    }
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    Ok(((xs.start, ys.start), (xs.end, ys.end)))
}

/// Up to about `n` round tick values in `[0, max]`.
fn nice_ticks(max: f64, n: usize) -> Vec<f64> {
    if !(max.is_finite() && max > 0.0) {
        return vec![0.0];
    }
    let raw = max / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| max / s <= n as f64)
        .unwrap_or(10.0 * mag);
    (0..=n * 2)
        .map(|k| k as f64 * step)
        .take_while(|v| *v <= max * (1.0 + 1e-9))
        .collect()
}

fn draw_legend(
    area: &Area,
    map: &GainMap,
    with_certified: bool,
    any_missing: bool,
) -> Result<(), PlotError> {
    let font = ("sans-serif", 13).into_font().color(&BLACK);
    let mut x = 14;
    let y = 22;
    let item = |x: &mut i32, text: String| -> Result<(), PlotError> {
        area.draw(&Text::new(text.clone(), (*x + 16, y - 7), font.clone()))
            .map_err(draw_err)?;
        let w = area
            .estimate_text_size(&text, &font)
            .map(|(w, _)| w as i32)
            .unwrap_or(8 * text.len() as i32);
        *x += 16 + w + 24;
        Ok(())
    };
    if let Some((a, b)) = map.file_gains {
        area.draw(&Circle::new((x + 5, y), 6, WHITE.filled()))
            .map_err(draw_err)?;
        area.draw(&Circle::new((x + 5, y), 6, BLACK.stroke_width(2)))
            .map_err(draw_err)?;
        item(
            &mut x,
            format!("file's gains ({}, {})", short(a, 4), short(b, 4)),
        )?;
    }
    if map.slices.iter().any(|s| s.best.is_some()) {
        area.draw(&TriangleMarker::new((x + 5, y), 7, RED.filled()))
            .map_err(draw_err)?;
        item(&mut x, "best cell".into())?;
    }
    if map.slices.iter().any(|s| s.refined.is_some()) {
        area.draw(&Cross::new((x + 5, y), 6, RED.stroke_width(2)))
            .map_err(draw_err)?;
        item(&mut x, "refined best".into())?;
    }
    if let Some(r) = map.required {
        for (w, c) in [(4, BLACK), (2, WHITE)] {
            area.draw(&PathElement::new(
                vec![(x - 4, y), (x + 12, y)],
                c.stroke_width(w),
            ))
            .map_err(draw_err)?;
        }
        item(&mut x, format!("delay = required {} s", short(r, 4)))?;
    }
    if with_certified {
        area.draw(&PathElement::new(
            vec![(x - 4, y), (x + 12, y)],
            RGBColor(30, 30, 30).stroke_width(1),
        ))
        .map_err(draw_err)?;
        item(&mut x, "certified / exact".into())?;
    }
    if any_missing {
        area.draw(&Rectangle::new(
            [(x, y - 6), (x + 11, y + 5)],
            GREY.filled(),
        ))
        .map_err(draw_err)?;
        item(&mut x, "unstable without delay".into())?;
    }
    Ok(())
}

impl GainMap {
    /// The map of a complete sweep (unsharded or merged): one row per pinning value.
    pub fn from_report(r: &SweepReport) -> Result<GainMap, PlotError> {
        if let Some(s) = r.shard {
            return Err(PlotError::Input(format!(
                "this file is shard {}/{} of the grid; plot the merged sweep (delaycert merge ... \
                 --svg FILE)",
                s.index, s.count
            )));
        }
        let (n1, n2) = (r.grid.eta1.count, r.grid.eta2.count);
        let per_slice = n1 * n2;
        let pinning: Vec<f64> = r.grid.pinning.as_ref().map_or(Vec::new(), |a| a.values());
        let slices_n = pinning.len().max(1);
        if r.cells.len() != per_slice * slices_n
            || r.cells.iter().enumerate().any(|(k, c)| c.index != k as u64)
        {
            return Err(PlotError::Input(format!(
                "the sweep holds {} cells but its grid has {}; plot a complete sweep",
                r.cells.len(),
                per_slice * slices_n
            )));
        }
        if slices_n > MAX_SLICES {
            return Err(PlotError::Input(format!(
                "the map would need one row of panels per pinning value, {slices_n} rows, more than \
                 {MAX_SLICES}; plot a sweep with at most {MAX_SLICES} pinning values"
            )));
        }
        let with_certified = r.settings.criterion != MARGIN_ONLY;
        let nearest_slice = |b: Option<f64>| match b {
            Some(b) if !pinning.is_empty() => (0..pinning.len())
                .min_by(|&i, &j| (pinning[i] - b).abs().total_cmp(&(pinning[j] - b).abs()))
                .unwrap_or(0),
            _ => 0,
        };
        let mut slices = Vec::with_capacity(slices_n);
        for k in 0..slices_n {
            let cells = &r.cells[k * per_slice..(k + 1) * per_slice];
            let exact: Vec<MapValue> = cells
                .iter()
                .map(|c| match c.exact_margin {
                    MarginValue::Finite(t) => MapValue::Seconds(t),
                    MarginValue::Infinite => MapValue::Infinite,
                    MarginValue::None => MapValue::Missing,
                })
                .collect();
            let certified = with_certified.then(|| {
                cells
                    .iter()
                    .map(|c| match c.certified_delay {
                        Some(h) if h > 0.0 => MapValue::Seconds(h),
                        _ if c.exact_margin == MarginValue::None => MapValue::Missing,
                        _ => MapValue::Seconds(0.0),
                    })
                    .collect()
            });
            let best = r
                .best
                .as_ref()
                .and_then(|b| (b.index as usize / per_slice == k).then_some((b.eta1, b.eta2)));
            let refined = r
                .best
                .as_ref()
                .and_then(|b| b.refined.as_ref())
                .and_then(|f| (nearest_slice(f.pinning) == k).then_some((f.eta1, f.eta2)));
            slices.push(MapSlice {
                label: pinning
                    .get(k)
                    .map(|b| format!("pinning b = {}", short(*b, 4))),
                certified,
                exact,
                ratio: cells.iter().map(|c| c.ratio).collect(),
                best,
                refined,
            });
        }
        let axis = |name: &str, a: &crate::report::sweep::Axis| MapAxis {
            name: name.to_string(),
            values: a.values(),
            log: a.spacing == Spacing::Log && a.count > 1,
        };
        let what = if with_certified {
            format!(
                "{}, {} delays",
                r.settings.criterion, r.settings.delay_class
            )
        } else {
            "exact delay margin only".to_string()
        };
        Ok(GainMap {
            title: format!(
                "{}: which gains survive the delay ({what}; {n1} x {n2} gains)",
                r.name
            ),
            criterion: with_certified.then(|| r.settings.criterion.clone()),
            x: axis("eta1", &r.grid.eta1),
            y: axis("eta2", &r.grid.eta2),
            slices,
            required: r.required_delay,
            file_gains: Some((r.file_gains.eta1, r.file_gains.eta2)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_bracket_every_value() {
        let lin = MapAxis {
            name: "x".into(),
            values: vec![1.0, 2.0, 3.0],
            log: false,
        };
        assert_eq!(edges(&lin), vec![0.5, 1.5, 2.5, 3.5]);
        let log = MapAxis {
            name: "x".into(),
            values: vec![0.1, 1.0, 10.0],
            log: true,
        };
        let e = edges(&log);
        assert!(
            (e[1] - 0.1f64.sqrt()).abs() < 1e-12 && (e[3] - 10.0 * 10f64.sqrt()).abs() < 1e-9,
            "{e:?}"
        );
        let one = MapAxis {
            name: "x".into(),
            values: vec![0.7],
            log: false,
        };
        let e = edges(&one);
        assert!(e[0] < 0.7 && e[1] > 0.7);
        assert!((at(&log, 0.5) - 0.1f64.sqrt()).abs() < 1e-12);
        assert_eq!(at(&lin, 1.5), 2.5);
    }

    #[test]
    fn ticks_are_round() {
        assert_eq!(nice_ticks(2.6, 6), vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5]);
        assert_eq!(nice_ticks(10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(nice_ticks(f64::NAN, 5), vec![0.0]);
    }

    fn near(a: RGBColor, p: resvg::tiny_skia::PremultipliedColorU8) -> bool {
        let d = |x: u8, y: u8| (x as i32 - y as i32).abs();
        d(a.0, p.red()) <= 3 && d(a.1, p.green()) <= 3 && d(a.2, p.blue()) <= 3
    }

    /// Distance in pixels from `p` to the segment `s`.
    fn distance(p: Px, s: (Px, Px)) -> f64 {
        let (p, a, b) = (
            (p.0 as f64, p.1 as f64),
            (s.0 .0 as f64, s.0 .1 as f64),
            (s.1 .0 as f64, s.1 .1 as f64),
        );
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let t = if len2 == 0.0 {
            0.0
        } else {
            (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
        };
        ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
    }

    fn pixel(p: &resvg::tiny_skia::Pixmap, at: Px) -> resvg::tiny_skia::PremultipliedColorU8 {
        p.pixel(at.0 as u32, at.1 as u32).expect("inside the image")
    }

    /// A synthetic map with a requirement contour, ratio lines and every marker, on a linear
    /// x and a log y axis, rendered by resvg: every cell leaves its colour in its panel (away
    /// from lines and markers), the contour and the markers leave theirs.
    #[test]
    fn every_cell_contour_and_marker_leaves_pixels_in_its_panel() {
        let (nx, ny) = (7, 5);
        let x = MapAxis {
            name: "eta1".into(),
            values: (0..nx).map(|i| 0.2 + 0.3 * i as f64).collect(),
            log: false,
        };
        let y = MapAxis {
            name: "eta2".into(),
            values: (0..ny).map(|j| 0.5 * 2f64.powi(j as i32)).collect(),
            log: true,
        };
        let mut exact = Vec::new();
        let mut cert = Vec::new();
        let mut ratio = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let e = 0.5 + 0.4 * j as f64 + 0.1 * i as f64;
                let r = 0.5 + 0.05 * i as f64;
                exact.push(if i == 0 && j == 0 {
                    MapValue::Missing
                } else {
                    MapValue::Seconds(e)
                });
                cert.push(MapValue::Seconds(e * r));
                ratio.push(Some(r));
            }
        }
        let map = GainMap {
            title: "test map".into(),
            criterion: Some("eq66".into()),
            x: x.clone(),
            y: y.clone(),
            slices: vec![MapSlice {
                label: None,
                certified: Some(cert),
                exact,
                ratio,
                best: Some((x.values[6], y.values[4])),
                refined: Some((x.values[5], y.values[3])),
            }],
            required: Some(1.2),
            file_gains: Some((x.values[2], y.values[2])),
        };
        let (svg, layout) = render(&map).unwrap();
        let p = crate::plot::rasterize(&svg, 1.0).unwrap();
        assert_eq!((p.width(), p.height()), (layout.width, layout.height));
        assert_eq!(layout.panels.len(), 2);
        for panel in &layout.panels {
            let ((x0, y0), (x1, y1)) = panel.area;
            assert_eq!(panel.cells.len(), nx * ny);
            let busy: Vec<(Px, Px)> = panel
                .contour
                .iter()
                .chain(&panel.ratio_lines)
                .copied()
                .chain(panel.markers.iter().map(|m| (m.1, m.1)))
                .collect();
            let mut checked = 0;
            for (k, (at, colour)) in panel.cells.iter().enumerate() {
                assert!(
                    at.0 >= x0 && at.0 < x1 && at.1 >= y0 && at.1 < y1,
                    "cell {k} outside its panel"
                );
                // Lines and markers may cover a cell's centre; those cells are checked by them.
                if busy.iter().any(|seg| distance(*at, *seg) < 12.0) {
                    continue;
                }
                assert!(
                    near(*colour, pixel(&p, *at)),
                    "{:?} cell {k}: {:?} drawn, {:?} expected",
                    panel.kind,
                    pixel(&p, *at),
                    colour
                );
                checked += 1;
            }
            assert!(
                checked * 2 > nx * ny,
                "{:?}: only {checked} cells free of lines",
                panel.kind
            );
            assert!(
                !panel.contour.is_empty(),
                "{:?}: the required-delay contour is drawn",
                panel.kind
            );
            for (a, b) in &panel.contour {
                let c = ((a.0 + b.0) / 2, (a.1 + b.1) / 2);
                let lined = (-2..=2).any(|dx| {
                    (-2..=2).any(|dy| {
                        let q = pixel(&p, (c.0 + dx, c.1 + dy));
                        q.red() > 235 && q.green() > 235 && q.blue() > 235
                            || q.red() < 30 && q.green() < 30 && q.blue() < 30
                    })
                });
                assert!(lined, "{:?}: no contour pixel at {c:?}", panel.kind);
            }
            let markers: Vec<Marker> = panel.markers.iter().map(|m| m.0).collect();
            assert_eq!(markers, vec![Marker::File, Marker::Best, Marker::Refined]);
            let file = pixel(&p, panel.markers[0].1);
            assert!(
                file.red() > 240 && file.green() > 240 && file.blue() > 240,
                "file marker {file:?}"
            );
            for m in &panel.markers[1..] {
                let red = (-2..=2).any(|d| {
                    let q = pixel(&p, (m.1 .0 + d, m.1 .1));
                    near(RED, q)
                });
                assert!(red, "{:?} marker not red at {:?}", m.0, m.1);
            }
        }
        // The file's gains outside the grid: not drawn (plotters would draw over the axes).
        let outside = GainMap {
            file_gains: Some((10.0, 100.0)),
            ..map.clone()
        };
        let (_, l) = render(&outside).unwrap();
        assert!(l.panels.iter().all(|p| p.markers[0].0 == Marker::Best));
        let exact = &layout.panels[1];
        assert_eq!(exact.kind, PanelKind::Exact);
        assert!(!exact.ratio_lines.is_empty(), "ratio iso-lines drawn");
        // The unstable cell is grey in both panels.
        assert!(near(GREY, pixel(&p, exact.cells[0].0)));
        // The colour bar: bottom and top colours of viridis.
        let ((bx0, by0), (bx1, by1)) = layout.colour_bar.0;
        let mid = (bx0 + bx1) / 2;
        let top = pixel(&p, (mid, by0 + 1));
        let top_colour = viridis(1.0);
        assert!(
            top.red().abs_diff(top_colour.0) < 8 && top.green().abs_diff(top_colour.1) < 8,
            "{top:?}"
        );
        assert!(near(viridis(0.0), pixel(&p, (mid, by1 - 2))));
    }

    #[test]
    fn bad_maps_are_refused_with_a_reason() {
        let axis = |v: Vec<f64>| MapAxis {
            name: "eta1".into(),
            values: v,
            log: false,
        };
        let slice = MapSlice {
            label: None,
            certified: None,
            exact: vec![MapValue::Missing; 2],
            ratio: vec![None; 2],
            best: None,
            refined: None,
        };
        let map = GainMap {
            title: "t".into(),
            criterion: None,
            x: axis(vec![1.0, 0.5]),
            y: axis(vec![1.0]),
            slices: vec![slice.clone()],
            required: None,
            file_gains: None,
        };
        assert!(matches!(render(&map), Err(PlotError::Input(m)) if m.contains("increasing")));
        let map = GainMap {
            x: axis(vec![0.5, 1.0, 2.0]),
            ..map
        };
        assert!(matches!(render(&map), Err(PlotError::Input(m)) if m.contains("3 x 1")));
        let map = GainMap {
            x: axis(vec![0.5, 1.0]),
            slices: vec![slice; MAX_SLICES + 1],
            ..map
        };
        assert!(matches!(render(&map), Err(PlotError::Input(m)) if m.contains("13 rows")));
    }
}
