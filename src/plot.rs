//! Line charts of benchmark results, as SVG and PNG, with plotters.
//!
//! One line per solver over |M|, optionally on a logarithmic y axis, with a legend.
//! A cell where the solver hit the limit has no point: a `T/O` mark in the solver's
//! colour stands at the top of the chart instead, and the solver stays in the legend
//! even when it timed out everywhere. A solver's colour comes from its label alone
//! ([`colour_of`]), so `dp` is drawn in the same colour in every chart and every run.
//! Text in the PNG is drawn with the DejaVu Sans subset in `assets/fonts` (embedded;
//! no system font is looked up); the SVG names the generic `sans-serif` family.
//!
//! # Example
//! ```
//! use copath_tools::plot::{Chart, Series, render_png, render_svg};
//! let series = vec![Series { label: "dp".into(), points: vec![(5.0, Some(0.01)), (6.0, Some(0.02))], timed_out: vec![7.0] }];
//! let chart = Chart { title: "time", x_label: "|M|", y_label: "ms", log_y: true, series: &series };
//! let svg = render_svg(&chart)?;
//! assert!(svg.starts_with("<svg"));
//! let png = render_png(&chart)?;
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), String>(())
//! ```

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

/// The embedded font: DejaVu Sans, cut to ASCII and a few symbols (see
/// `assets/fonts/README.md`).
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans-subset.ttf");

/// Picture size in pixels.
pub const SIZE: (u32, u32) = (960, 600);

/// Line colours, distinguishable and print-safe (Okabe–Ito, then a few more).
pub const COLOURS: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(160, 160, 0),
    RGBColor(120, 60, 160),
    RGBColor(150, 75, 0),
];

/// The solvers of the paper's line-up, each with its own entry of [`COLOURS`], so
/// they never share a colour; any other label is hashed onto the palette.
const KNOWN: [(&str, usize); 12] = [
    ("dp", 0),
    ("bnb:pi+none", 1),
    ("bnb:pi+local-search", 2),
    ("bnb:pi+gcn", 3),
    ("bnb+none", 4),
    ("bnb", 4),
    ("bnb+local-search", 5),
    ("bnb+gcn", 6),
    ("astar-mst", 7),
    ("milp", 8),
    ("bnc", 9),
    ("auto", 6),
];

/// The colour of the solver labelled `label`: fixed for the paper's line-up, else
/// an FNV-1a hash of the label onto the palette. It depends on the label alone, never
/// on which other solvers a chart shows, so one solver keeps its colour across runs.
pub fn colour_of(label: &str) -> RGBColor {
    if let Some(&(_, i)) = KNOWN.iter().find(|(l, _)| *l == label) {
        return COLOURS[i];
    }
    let hash = label.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    COLOURS[(hash % COLOURS.len() as u64) as usize]
}

/// One line: a label and `(x, y)` points, `None` where there is no value (the line
/// breaks there).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points in x order.
    pub points: Vec<(f64, Option<f64>)>,
    /// The x values where the solver hit the limit: a `T/O` mark, no point.
    pub timed_out: Vec<f64>,
}

/// What to draw.
#[derive(Debug, Clone, Copy)]
pub struct Chart<'a> {
    /// Caption.
    pub title: &'a str,
    /// X axis description.
    pub x_label: &'a str,
    /// Y axis description.
    pub y_label: &'a str,
    /// Logarithmic y axis (values ≤ 0 are left out).
    pub log_y: bool,
    /// The lines.
    pub series: &'a [Series],
}

fn register_font() -> Result<(), String> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded plot font does not parse".into())
    }
}

/// The drawable points of a series, split into runs without gaps.
fn runs(s: &Series, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &(x, y) in &s.points {
        match y.filter(|y| y.is_finite() && (!log_y || *y > 0.0)) {
            Some(y) => {
                if let Some(r) = out.last_mut() {
                    r.push((x, y));
                }
            }
            None => out.push(Vec::new()),
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// The axis ranges: x over every point, y over the drawable values with a margin.
fn ranges(chart: &Chart<'_>) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (0.0, 1.0) };
    let ys = chart
        .series
        .iter()
        .flat_map(|s| runs(s, chart.log_y).into_iter().flatten().map(|p| p.1));
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let y = if !y0.is_finite() {
        if chart.log_y { 0.1..10.0 } else { 0.0..1.0 }
    } else if chart.log_y {
        y0 / 2.0..y1 * 2.0
    } else {
        let pad = ((y1 - y0) * 0.08).max(y1.abs() * 0.05).max(1e-9);
        (y0 - pad).min(0.0)..y1 + pad
    };
    (x0 - 0.3..x1 + 0.3, y)
}

/// Tick values of a log axis over `lo..hi`: 1-2-5 steps within each decade when the
/// range spans at most three decades, else powers of ten (every other one beyond
/// eight decades).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = d1 - d0;
    let steps: &[f64] = if decades <= 3 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let stride = if decades > 8 { 2 } else { 1 };
    let mut out = Vec::new();
    for d in (d0..=d1).step_by(stride) {
        for &m in steps {
            let v = m * 10f64.powi(d);
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
    }
    out
}

/// A y tick label: plain numbers, as short as the value allows.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e7).contains(&a) {
        return format!("{v:.0e}");
    }
    let s = crate::bench::significant(v, 3);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (xr, yr) = ranges(chart);
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(chart.title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80);
    let x_ticks = |x: &f64| {
        if (x - x.round()).abs() < 1e-9 {
            format!("{x:.0}")
        } else {
            String::new()
        }
    };
    let x_count = ((xr.end - xr.start).round() as usize + 1).clamp(2, 30);
    // The two axis types differ, so the common body is a macro rather than a closure.
    macro_rules! body {
        ($ctx:expr) => {{
            let mut ctx = $ctx;
            ctx.configure_mesh()
                .x_desc(chart.x_label)
                .y_desc(chart.y_label)
                .x_labels(x_count)
                .max_light_lines(0)
                .x_label_formatter(&x_ticks)
                .y_label_formatter(&|y: &f64| tick(*y))
                .label_style(("sans-serif", 16))
                .axis_desc_style(("sans-serif", 18))
                .bold_line_style(RGBColor(205, 205, 205))
                .draw()?;
            // How many T/O marks already stand at each x, to stack the next below.
            let mut marks_at: Vec<(f64, i32)> = Vec::new();
            let top = ctx.plotting_area().get_y_range().end;
            for s in chart.series {
                let colour = colour_of(&s.label);
                let style = ShapeStyle::from(&colour).stroke_width(2);
                let runs = runs(s, chart.log_y);
                // The legend entry comes with the first line; a solver with no drawable
                // point at all gets an empty one, so it stays in the legend.
                let first: Vec<(f64, f64)> = runs.first().cloned().unwrap_or_default();
                ctx.draw_series(LineSeries::new(first, style))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                for (k, run) in runs.iter().enumerate() {
                    if k > 0 {
                        ctx.draw_series(LineSeries::new(run.iter().copied(), style))?;
                    }
                    ctx.draw_series(
                        run.iter()
                            .map(|&p| Circle::new(p, 4, ShapeStyle::from(&colour).filled())),
                    )?;
                }
                let font = ("sans-serif", 13).into_font().color(&colour);
                for &x in &s.timed_out {
                    let row = match marks_at.iter_mut().find(|(at, _)| (*at - x).abs() < 1e-9) {
                        Some((_, n)) => {
                            *n += 1;
                            *n - 1
                        }
                        None => {
                            marks_at.push((x, 1));
                            0
                        }
                    };
                    let mark = EmptyElement::at((x, top))
                        + Cross::new(
                            (0, 8 + 15 * row),
                            3,
                            ShapeStyle::from(&colour).stroke_width(2),
                        )
                        + Text::new("T/O", (6, 2 + 15 * row), font.clone());
                    ctx.plotting_area().draw(&mark)?;
                }
            }
            ctx.configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 16))
                .draw()?;
        }};
    }
    if chart.log_y {
        let ticks = log_ticks(yr.start, yr.end);
        body!(builder.build_cartesian_2d(xr, yr.log_scale().with_key_points(ticks))?);
    } else {
        body!(builder.build_cartesian_2d(xr, yr)?);
    }
    root.present()?;
    Ok(())
}

/// The chart as an SVG document.
///
/// # Errors
/// A message when drawing fails (the embedded font does not parse).
pub fn render_svg(chart: &Chart<'_>) -> Result<String, String> {
    register_font()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| format!("cannot draw the SVG chart: {e}"))?;
    }
    Ok(out)
}

/// The chart as a PNG file's bytes.
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn render_png(chart: &Chart<'_>) -> Result<Vec<u8>, String> {
    register_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| format!("cannot draw the PNG chart: {e}"))?;
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut wr| wr.write_image_data(&rgb))
        .map_err(|e| format!("cannot encode the PNG chart: {e}"))?;
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn series() -> Vec<Series> {
        vec![
            Series {
                label: "dp".into(),
                points: vec![(5.0, Some(0.01)), (6.0, Some(0.03)), (7.0, Some(0.1))],
                timed_out: Vec::new(),
            },
            Series {
                label: "bnb:pi+none".into(),
                points: vec![(5.0, Some(0.02)), (6.0, None), (7.0, Some(3.0))],
                timed_out: vec![6.0],
            },
        ]
    }

    #[test]
    fn runs_break_at_gaps_and_non_positive_log_values() {
        let s = Series {
            label: "x".into(),
            points: vec![
                (1.0, Some(1.0)),
                (2.0, None),
                (3.0, Some(0.0)),
                (4.0, Some(2.0)),
            ],
            timed_out: Vec::new(),
        };
        assert_eq!(
            runs(&s, false),
            vec![vec![(1.0, 1.0)], vec![(3.0, 0.0), (4.0, 2.0)]]
        );
        assert_eq!(runs(&s, true), vec![vec![(1.0, 1.0)], vec![(4.0, 2.0)]]);
    }

    #[test]
    fn svg_has_the_labels_and_one_path_per_run() {
        let s = series();
        let chart = Chart {
            title: "average time",
            x_label: "|M|",
            y_label: "ms",
            log_y: true,
            series: &s,
        };
        let svg = render_svg(&chart).unwrap();
        for needle in ["average time", "|M|", "bnb:pi+none", "\ndp\n", "polyline"] {
            assert!(svg.contains(needle), "{needle} missing");
        }
        let png = render_png(&chart).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn empty_and_flat_charts_still_render() {
        for log_y in [false, true] {
            let chart = Chart {
                title: "t",
                x_label: "x",
                y_label: "y",
                log_y,
                series: &[],
            };
            assert!(render_svg(&chart).is_ok());
            let one = [Series {
                label: "a".into(),
                points: vec![(5.0, Some(1.0))],
                timed_out: Vec::new(),
            }];
            let chart = Chart {
                series: &one,
                ..chart
            };
            assert!(render_png(&chart).is_ok());
        }
    }

    #[test]
    fn timed_out_cells_are_marked_and_their_solver_stays_in_the_legend() {
        let s = vec![
            Series {
                label: "dp".into(),
                points: vec![(5.0, Some(0.01)), (6.0, Some(0.03))],
                timed_out: Vec::new(),
            },
            Series {
                label: "milp".into(),
                points: vec![(5.0, None), (6.0, None)],
                timed_out: vec![5.0, 6.0],
            },
        ];
        let chart = Chart {
            title: "t",
            x_label: "|M|",
            y_label: "ms",
            log_y: true,
            series: &s,
        };
        let svg = render_svg(&chart).unwrap();
        assert_eq!(svg.matches("T/O").count(), 2, "one mark per timed-out cell");
        assert!(
            svg.contains("milp"),
            "a solver that always timed out stays in the legend"
        );
        let without = render_svg(&Chart {
            series: &s[..1],
            ..chart
        })
        .unwrap();
        assert!(!without.contains("T/O"));
    }

    #[test]
    fn a_solver_keeps_its_colour_whatever_else_is_drawn() {
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        let one = |labels: &[&str]| {
            let s: Vec<Series> = labels
                .iter()
                .map(|l| Series {
                    label: (*l).into(),
                    points: vec![(5.0, Some(1.0)), (6.0, Some(2.0))],
                    timed_out: Vec::new(),
                })
                .collect();
            render_svg(&Chart {
                title: "t",
                x_label: "x",
                y_label: "y",
                log_y: false,
                series: &s,
            })
            .unwrap()
        };
        let milp = hex(colour_of("milp"));
        assert!(one(&["milp"]).contains(&milp));
        assert!(one(&["dp", "bnb+none", "milp"]).contains(&milp));
        // The paper's line-up never shares a colour.
        let lineup = [
            "dp",
            "bnb:pi+none",
            "bnb:pi+local-search",
            "bnb:pi+gcn",
            "bnb+none",
            "bnb+local-search",
            "bnb+gcn",
            "astar-mst",
            "milp",
            "bnc",
        ];
        let colours: std::collections::HashSet<String> =
            lineup.iter().map(|l| hex(colour_of(l))).collect();
        assert_eq!(colours.len(), lineup.len());
        assert_eq!(colour_of("my-solver"), colour_of("my-solver"));
    }

    #[test]
    fn log_ticks_step_1_2_5_or_by_decades() {
        assert_eq!(log_ticks(0.004, 0.3), [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]);
        assert_eq!(log_ticks(0.5, 2e4), [1.0, 10.0, 100.0, 1000.0, 1e4]);
        assert!(log_ticks(0.0, 1.0).is_empty());
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.001), "0.001");
        assert_eq!(tick(100.0), "100");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(2.5e-7), "2e-7");
    }
}
