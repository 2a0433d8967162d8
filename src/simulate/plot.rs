//! SVG plots of a simulated run, written directly (no plotting crate, no font library): the
//! trajectories in the plane (equal scale on both axes, start marked by a circle, end by a
//! square, the reference path dashed) and the formation error against time (fleet mean in black,
//! one colour per ship; logarithmic axis when the error falls by more than two decades).
//!
//! Trajectories are drawn in the file's frame unless the fleet is so far from the origin that
//! tick labels could not tell the positions apart (`|origin| > 1e4 x span`); then the axes show
//! positions relative to the fleet's mean start (`x - 1e17 (m)`). Ticks are enumerated by
//! index, at most 40 per axis, so no coordinate can stall the axis loop; each line
//! is thinned to at most 5000 points.

use super::outcome::Series;
use crate::format::short;
use std::fmt::Write;

/// One colour per ship (Tableau 10), cycled beyond ten ships.
const COLOURS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// Most ticks drawn on one axis.
const MAX_TICKS: usize = 40;

/// Most points drawn per line.
const MAX_POINTS: usize = 5000;

/// The multiples of `step` in `[lo, hi]` (at most [`MAX_TICKS`], all distinct); empty when
/// there would be more, or when they cannot be told apart in floating point.
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if !(step > 0.0 && lo.is_finite() && hi.is_finite() && hi >= lo) {
        return Vec::new();
    }
    let (k0, k1) = ((lo / step).ceil(), (hi / step + 1e-9).floor());
    let count = k1 - k0 + 1.0;
    if !(count.is_finite() && count >= 1.0 && count <= MAX_TICKS as f64) {
        return Vec::new();
    }
    let v: Vec<f64> = (0..count as usize)
        .map(|i| (k0 + i as f64) * step)
        .collect();
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Vec::new();
    }
    v
}

/// A "nice" tick step (1, 2 or 5 times a power of ten) for about `target` ticks on `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = (span / target).max(1e-300);
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    mag * if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    }
}

fn fmt_tick(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    format!(
        "{:.*}",
        decimals,
        if v.abs() < step * 1e-9 { 0.0 } else { v }
    )
}

/// A rectangle of the picture mapped to data coordinates.
struct Panel {
    id: &'static str,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    xmin: f64,
    xmax: f64,
    ymin: f64,
    ymax: f64,
    log_y: bool,
}

impl Panel {
    fn px(&self, x: f64) -> f64 {
        self.x0 + (x - self.xmin) / (self.xmax - self.xmin) * self.w
    }
    fn py(&self, y: f64) -> f64 {
        let y = if self.log_y { y.max(1e-300).log10() } else { y };
        self.y0 + self.h - (y - self.ymin) / (self.ymax - self.ymin) * self.h
    }

    fn axes(&self, s: &mut String, xlabel: &str, ylabel: &str, title: &str) {
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="{}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}"/></clipPath></defs>"#,
            self.id, self.x0, self.y0, self.w, self.h
        );
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white" stroke="#333"/>"##,
            self.x0, self.y0, self.w, self.h
        );
        let xs = nice_step(self.xmax - self.xmin, 6.0);
        for v in ticks(self.xmin, self.xmax, xs) {
            let x = self.px(v);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                self.y0,
                self.y0 + self.h,
                self.y0 + self.h + 16.0,
                fmt_tick(v, xs)
            );
        }
        if self.log_y {
            let every = ((self.ymax - self.ymin) / 8.0).ceil().max(1.0);
            for d in ticks(self.ymin.ceil() / every, self.ymax / every, 1.0) {
                let d = d * every;
                let y = self.y0 + self.h - (d - self.ymin) / (self.ymax - self.ymin) * self.h;
                let _ = writeln!(
                    s,
                    r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">1e{}</text>"##,
                    self.x0,
                    self.x0 + self.w,
                    self.x0 - 5.0,
                    y + 4.0,
                    d as i64
                );
            }
        } else {
            let ys = nice_step(self.ymax - self.ymin, 6.0);
            for v in ticks(self.ymin, self.ymax, ys) {
                let y = self.py(v);
                let _ = writeln!(
                    s,
                    r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                    self.x0,
                    self.x0 + self.w,
                    self.x0 - 5.0,
                    y + 4.0,
                    fmt_tick(v, ys)
                );
            }
        }
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#333"/>"##,
            self.x0, self.y0, self.w, self.h
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            self.x0 + self.w / 2.0,
            self.y0 + self.h + 36.0,
            xlabel
        );
        let (lx, ly) = (self.x0 - 48.0, self.y0 + self.h / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{lx:.1}" y="{ly:.1}" text-anchor="middle" transform="rotate(-90 {lx:.1} {ly:.1})">{ylabel}</text>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-weight="bold">{}</text>"#,
            self.x0 + self.w / 2.0,
            self.y0 - 10.0,
            title
        );
    }

    fn polyline(
        &self,
        s: &mut String,
        pts: impl Iterator<Item = (f64, f64)>,
        colour: &str,
        width: f64,
        dash: bool,
    ) {
        let pts: Vec<(f64, f64)> = pts.collect();
        let stride = pts.len().div_ceil(MAX_POINTS).max(1);
        let mut d = String::new();
        let last = pts.len().saturating_sub(1);
        for (k, &(x, y)) in pts.iter().enumerate() {
            if (k % stride == 0 || k == last) && x.is_finite() && y.is_finite() {
                let _ = write!(d, "{:.2},{:.2} ", self.px(x), self.py(y));
            }
        }
        let dash = if dash {
            r#" stroke-dasharray="6,4""#
        } else {
            ""
        };
        let _ = writeln!(
            s,
            r#"<polyline points="{d}" fill="none" stroke="{colour}" stroke-width="{width}"{dash} clip-path="url(#{})"/>"#,
            self.id
        );
    }
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn legend(s: &mut String, x: f64, y: f64, entries: &[(String, String, bool)]) {
    let h = 18.0 * entries.len() as f64 + 8.0;
    let _ = writeln!(
        s,
        r##"<rect x="{x:.1}" y="{y:.1}" width="130" height="{h:.1}" fill="white" fill-opacity="0.9" stroke="#999"/>"##
    );
    for (k, (name, colour, dash)) in entries.iter().enumerate() {
        let yy = y + 16.0 + 18.0 * k as f64;
        let dash = if *dash {
            r#" stroke-dasharray="6,4""#
        } else {
            ""
        };
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2.5"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
            x + 8.0,
            yy - 4.0,
            x + 34.0,
            yy - 4.0,
            x + 40.0,
            yy,
            escape(name)
        );
    }
}

/// The SVG document with both plots. `title` heads the picture (file name, model, delay).
pub fn svg(series: &Series, names: &[String], title: &str) -> String {
    let n = names.len();
    let colour = |i: usize| COLOURS[i % COLOURS.len()];
    let (width, height) = (1100.0, 560.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="24" text-anchor="middle" font-size="15" font-weight="bold">{}</text>"#,
        width / 2.0,
        escape(title)
    );

    // Trajectories: equal scale on x and y, in the file's frame unless that cannot be labelled.
    let all = series.pos.iter().flatten().chain(series.reference.iter());
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in all.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        xmin = xmin.min(p[0]);
        xmax = xmax.max(p[0]);
        ymin = ymin.min(p[1]);
        ymax = ymax.max(p[1]);
    }
    if !xmin.is_finite() {
        (xmin, xmax, ymin, ymax) = (-1.0, 1.0, -1.0, 1.0);
    }
    let (pw, ph) = (440.0, 440.0);
    let span = ((xmax - xmin) / pw).max((ymax - ymin) / ph).max(1e-9) * 1.08;
    let o = series.origin;
    let far = o[0].abs().max(o[1].abs()) > 1e4 * (span * pw).max(1.0);
    // Shift added to the stored (relative) positions for drawing.
    let shift = if far { [0.0, 0.0] } else { o };
    let (cx, cy) = (
        (xmin + xmax) / 2.0 + shift[0],
        (ymin + ymax) / 2.0 + shift[1],
    );
    let (xlabel, ylabel) = if far {
        (
            format!("x - {} (m)", short(o[0])),
            format!("y - {} (m)", short(o[1])),
        )
    } else {
        ("x (m)".to_string(), "y (m)".to_string())
    };
    let traj = Panel {
        id: "clip-trajectories",
        x0: 80.0,
        y0: 60.0,
        w: pw,
        h: ph,
        xmin: cx - span * pw / 2.0,
        xmax: cx + span * pw / 2.0,
        ymin: cy - span * ph / 2.0,
        ymax: cy + span * ph / 2.0,
        log_y: false,
    };
    traj.axes(&mut s, &xlabel, &ylabel, "Trajectories");
    if !series.reference.is_empty() {
        traj.polyline(
            &mut s,
            series
                .reference
                .iter()
                .map(|p| (p[0] + shift[0], p[1] + shift[1])),
            "#999",
            1.5,
            true,
        );
    }
    for i in 0..n {
        traj.polyline(
            &mut s,
            series.pos[i]
                .iter()
                .map(|p| (p[0] + shift[0], p[1] + shift[1])),
            colour(i),
            2.0,
            false,
        );
        if let (Some(a), Some(b)) = (series.pos[i].first(), series.pos[i].last()) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="white" stroke="{}" stroke-width="2"/><rect x="{:.1}" y="{:.1}" width="8" height="8" fill="{}"/>"#,
                traj.px(a[0] + shift[0]),
                traj.py(a[1] + shift[1]),
                colour(i),
                traj.px(b[0] + shift[0]) - 4.0,
                traj.py(b[1] + shift[1]) - 4.0,
                colour(i)
            );
        }
    }
    let mut entries: Vec<(String, String, bool)> = names
        .iter()
        .enumerate()
        .map(|(i, m)| (m.clone(), colour(i).to_string(), false))
        .collect();
    entries.push(("reference".into(), "#999".into(), true));
    legend(&mut s, traj.x0 + 8.0, traj.y0 + 8.0, &entries);
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" fill="#555">circle: start, square: end</text>"##,
        traj.x0,
        traj.y0 + traj.h + 52.0
    );

    // Formation error against time.
    let t_end = series.t.last().copied().unwrap_or(1.0).max(1e-9);
    let emax = series
        .error
        .iter()
        .flatten()
        .chain(&series.fleet_error)
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let efinal = series.fleet_error.last().copied().unwrap_or(0.0);
    let log_y = emax > 0.0 && efinal < 1e-2 * emax;
    let (ylo, yhi) = if log_y {
        let positive_min = series
            .fleet_error
            .iter()
            .copied()
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        (
            (positive_min.max(emax * 1e-12)).log10().floor(),
            emax.log10().ceil(),
        )
    } else {
        (0.0, (emax * 1.05).max(1e-9))
    };
    let err = Panel {
        id: "clip-error",
        x0: 640.0,
        y0: 60.0,
        w: 420.0,
        h: 440.0,
        xmin: 0.0,
        xmax: t_end,
        ymin: ylo,
        ymax: yhi.max(ylo + 1e-9),
        log_y,
    };
    err.axes(
        &mut s,
        "time (s)",
        if log_y {
            "formation error (m, log scale)"
        } else {
            "formation error (m)"
        },
        "Formation error",
    );
    for i in 0..n {
        err.polyline(
            &mut s,
            series
                .t
                .iter()
                .copied()
                .zip(series.error[i].iter().copied()),
            colour(i),
            1.5,
            false,
        );
    }
    err.polyline(
        &mut s,
        series
            .t
            .iter()
            .copied()
            .zip(series.fleet_error.iter().copied()),
        "#000",
        2.5,
        false,
    );
    let mut entries: Vec<(String, String, bool)> = names
        .iter()
        .enumerate()
        .map(|(i, m)| (m.clone(), colour(i).to_string(), false))
        .collect();
    entries.push(("fleet mean".into(), "#000".into(), false));
    legend(&mut s, err.x0 + err.w - 138.0, err.y0 + 8.0, &entries);
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(100.0, 6.0), 20.0);
        assert_eq!(nice_step(1.0, 6.0), 0.2);
        assert_eq!(nice_step(7.0, 6.0), 1.0);
        assert_eq!(fmt_tick(0.4, 0.2), "0.4");
    }

    #[test]
    fn ticks_near_1e17_do_not_stall() {
        // Regression (simulate-svg-tick-loop-hang): 1e17 + 5 == 1e17, the old loop never ended.
        assert!(ticks(1e17 - 15.0, 1e17 + 15.0, 5.0).is_empty());
        assert_eq!(ticks(0.0, 1.0, 0.2).len(), 6);
        assert!(ticks(0.0, 1e6, 1.0).is_empty());
        assert!(ticks(f64::NAN, 1.0, 0.2).is_empty());
    }

    #[test]
    fn far_fleet_is_drawn_relative_to_its_origin() {
        let series = Series {
            t: vec![0.0, 1.0],
            origin: [1e17, 0.0],
            pos: vec![vec![[0.0, 0.0], [1.0, 1.0]], vec![[0.0, 30.0], [1.0, 29.0]]],
            vel: vec![vec![[0.0; 2]; 2]; 2],
            heading: vec![vec![0.0; 2]; 2],
            error: vec![vec![1.0, 0.5]; 2],
            fleet_error: vec![1.0, 0.5],
            velocity_disagreement: vec![0.0; 2],
            heading_disagreement: vec![0.0; 2],
            reference: vec![[0.0, 15.0], [1.0, 15.0]],
        };
        let pic = svg(&series, &["a".into(), "b".into()], "far");
        assert!(pic.contains("x - 1e17 (m)"), "{pic}");
        // Tick labels on the trajectory axes (relative frame) are small numbers.
        assert!(pic.contains(">10<") || pic.contains(">20<"), "{pic}");
    }
}
