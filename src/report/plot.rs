//! A [`Chart`] drawn as one inline SVG document with `plotters`' SVG backend.
//!
//! Text is SVG `<text>` in the generic `sans-serif` family (plotters is built without its font
//! features, so it measures text with its built-in estimate and needs no font file). The plot
//! takes the left part of the canvas and a legend the right part, so no entry covers a point.
//! Every drawn point also gets an invisible circle carrying a `<title>` (its label and
//! coordinates), which a browser shows as a tooltip. The SVG's `xmlns` attribute is dropped: an
//! SVG inline in HTML needs none, and the report holds no URL of any kind.
//!
//! The output depends on the chart alone (no clock, no random state, no hash order): the same
//! model gives the same bytes.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use super::model::{Chart, SeriesStyle};
use super::ReportError;

/// Canvas width, px.
pub const WIDTH: u32 = 780;
/// Canvas height, px.
pub const HEIGHT: u32 = 440;
/// Width of the legend strip at the right, px.
const LEGEND_WIDTH: u32 = 200;

/// A chart's points split into what can be drawn and what cannot.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawable {
    /// Per series, the drawable points with their labels.
    pub series: Vec<Vec<(f64, f64, String)>>,
    /// Points left out: non-finite, or ≤ 0 on a logarithmic axis.
    pub skipped: usize,
}

/// The points of `chart` that its axes can show (finite, and positive on a log axis), labelled
/// for tooltips (`label: (x, y)`, or the series name when a point has no label).
#[must_use]
pub fn drawable(chart: &Chart) -> Drawable {
    let mut skipped = 0;
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let series = chart
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .enumerate()
                .filter_map(|(i, &[x, y])| {
                    if ok(x, chart.x_log) && ok(y, chart.y_log) {
                        let name = s.labels.get(i).map_or(s.name.as_str(), String::as_str);
                        Some((x, y, format!("{name}: ({}, {})", tick(x), tick(y))))
                    } else {
                        skipped += 1;
                        None
                    }
                })
                .collect()
        })
        .collect();
    Drawable { series, skipped }
}

/// The caption's note on points not drawn, when there are any.
#[must_use]
pub fn skipped_note(chart: &Chart) -> Option<String> {
    let n = drawable(chart).skipped;
    (n > 0).then(|| {
        let axes = match (chart.x_log, chart.y_log) {
            (true, true) => "the logarithmic axes",
            (true, false) => "the logarithmic x axis",
            (false, true) => "the logarithmic y axis",
            (false, false) => "the axes",
        };
        format!(
            "{n} point{} not drawn: zero, negative or not finite on {axes} (they are in the table and in data.json).",
            if n == 1 { " is" } else { "s are" }
        )
    })
}

/// A number for a tick or a tooltip: 3 significant digits, scientific outside [10⁻³, 10⁵).
#[must_use]
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // `1.00e3` → `1e3`: the mantissa's trailing zeros say nothing.
        match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        }
    } else {
        let digits = (2 - libm::log10(a).floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// The axis range of `values`: whole decades on a log axis; on a linear one the data with a 5 %
/// margin, from 0 when the data are non-negative and start below half their maximum.
fn axis_range(values: &[f64], log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        // Whole decades around the data (a single decade widened to two).
        let (a, b) = (libm::log10(lo).floor(), libm::log10(hi).ceil());
        let b = if b <= a { a + 1.0 } else { b };
        return (libm::pow(10.0, a), libm::pow(10.0, b));
    }
    if lo >= 0.0 && lo <= 0.5 * hi {
        lo = 0.0;
    }
    let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
    hi += 0.05 * span;
    if lo != 0.0 {
        lo -= 0.05 * span;
    }
    (lo, hi)
}

/// The colour of series `i`: the Front style in black, the others from a fixed palette.
fn colour(i: usize, style: SeriesStyle) -> RGBColor {
    const PALETTE: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    match style {
        SeriesStyle::Front => RGBColor(0, 0, 0),
        _ => PALETTE[i % PALETTE.len()],
    }
}

/// Draws `chart` as an SVG document (a string starting with `<svg`).
///
/// # Errors
/// [`ReportError::Plot`] if plotters fails (it does not on finite data; the message names the
/// chart).
pub fn svg(chart: &Chart) -> Result<String, ReportError> {
    let d = drawable(chart);
    let xs: Vec<f64> = d.series.iter().flatten().map(|p| p.0).collect();
    let ys: Vec<f64> = d.series.iter().flatten().map(|p| p.1).collect();
    let (x0, x1) = axis_range(&xs, chart.x_log);
    let (y0, y1) = axis_range(&ys, chart.y_log);
    // One generic drawing routine; the four axis combinations are four coordinate types.
    let drawn = match (chart.x_log, chart.y_log) {
        (false, false) => draw(chart, &d, x0..x1, y0..y1),
        (true, false) => draw(chart, &d, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw(chart, &d, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw(chart, &d, (x0..x1).log_scale(), (y0..y1).log_scale()),
    };
    drawn.map_err(|message| ReportError::Plot {
        chart: chart.title.clone(),
        message,
    })
}

/// Escapes text for an SVG `<title>`.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn draw<XR, YR>(chart: &Chart, d: &Drawable, xr: XR, yr: YR) -> Result<String, String>
where
    XR: AsRangedCoord<Value = f64>,
    YR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
    YR::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let mut buf = String::new();
    let mut tips: Vec<((i32, i32), String)> = Vec::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (plot, legend) = root.split_horizontally(WIDTH - LEGEND_WIDTH);
        let mut cc = ChartBuilder::on(&plot)
            .margin(12)
            .caption(&chart.title, ("sans-serif", 16))
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| err(&e))?;
        let fmt = |v: &f64| tick(*v);
        cc.configure_mesh()
            .x_desc(chart.x_label.as_str())
            .y_desc(chart.y_label.as_str())
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(210, 210, 210))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, (s, pts)) in chart.series.iter().zip(&d.series).enumerate() {
            let c = colour(i, s.style);
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            // Step: the line first (Line and Front), the markers over it.
            match s.style {
                SeriesStyle::Points => {}
                SeriesStyle::Line => {
                    cc.draw_series(LineSeries::new(xy.clone(), c.stroke_width(1)))
                        .map_err(|e| err(&e))?;
                }
                SeriesStyle::Front => {
                    cc.draw_series(LineSeries::new(xy.clone(), c.stroke_width(2)))
                        .map_err(|e| err(&e))?;
                }
            }
            let marker = |p: (f64, f64)| match s.style {
                SeriesStyle::Front => Circle::new(p, 6, c.stroke_width(2)),
                _ => Circle::new(p, 4, c.filled()),
            };
            cc.draw_series(xy.iter().map(|&p| marker(p)))
                .map_err(|e| err(&e))?;
            for p in pts {
                tips.push((cc.backend_coord(&(p.0, p.1)), p.2.clone()));
            }
        }
        // Step: the legend in its own strip, one entry per series, in the series' order.
        for (i, s) in chart.series.iter().enumerate() {
            let c = colour(i, s.style);
            let y = 40 + 20 * i32::try_from(i).unwrap_or(i32::MAX / 40);
            let mark = match s.style {
                SeriesStyle::Front => Circle::new((14, y), 5, c.stroke_width(2)),
                _ => Circle::new((14, y), 4, c.filled()),
            };
            legend.draw(&mark).map_err(|e| err(&e))?;
            if s.style != SeriesStyle::Points {
                legend
                    .draw(&PathElement::new(vec![(4, y), (24, y)], c.stroke_width(2)))
                    .map_err(|e| err(&e))?;
            }
            let name: String = s.name.chars().take(26).collect();
            legend
                .draw(&Text::new(name, (32, y - 6), ("sans-serif", 12)))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    // Step: no URL in the report, not even the SVG namespace (inline SVG in HTML needs none).
    let mut svg = buf.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    // Step: one invisible hover target per point, carrying its tooltip.
    let mut hover = String::from("<g fill=\"#000\" fill-opacity=\"0\">\n");
    for ((x, y), label) in &tips {
        hover += &format!(
            "<circle cx=\"{x}\" cy=\"{y}\" r=\"6\"><title>{}</title></circle>\n",
            escape(label)
        );
    }
    hover += "</g>\n";
    match svg.rfind("</svg>") {
        Some(at) => svg.insert_str(at, &hover),
        None => return Err("plotters wrote no closing </svg>".into()),
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::model::{ChartKind, Series};

    fn chart(x_log: bool, y_log: bool) -> Chart {
        Chart {
            title: "t <x>".into(),
            kind: ChartKind::Xy,
            x_label: "ns".into(),
            y_label: "ulp".into(),
            x_log,
            y_log,
            series: vec![
                Series {
                    name: "a".into(),
                    style: SeriesStyle::Points,
                    points: vec![[1.0, 0.0], [10.0, 2.0], [100.0, 3.0]],
                    labels: vec!["p<1>".into(), "p2".into(), "p3".into()],
                },
                Series {
                    name: "front".into(),
                    style: SeriesStyle::Front,
                    points: vec![[1.0, 5.0], [100.0, 1.0]],
                    labels: vec![],
                },
            ],
            caption: String::new(),
        }
    }

    #[test]
    fn draws_deterministic_self_contained_svg_with_tooltips() {
        for (xl, yl) in [(false, false), (true, false), (false, true), (true, true)] {
            let c = chart(xl, yl);
            let a = svg(&c).unwrap();
            assert_eq!(a, svg(&c).unwrap(), "same model, same bytes");
            assert!(a.starts_with("<svg"), "{}", &a[..40]);
            assert!(!a.contains("://"), "no URL");
            assert!(a.contains("<text"), "text as SVG text");
            assert!(a.contains("t &lt;x&gt;"), "title escaped");
            let drawn = 5 - usize::from(yl);
            assert_eq!(
                a.matches("<title>").count(),
                drawn,
                "one tooltip per drawn point"
            );
            assert!(
                a.contains("p&lt;1&gt;") != yl,
                "labels escaped, skipped point absent"
            );
        }
    }

    #[test]
    fn log_axes_skip_non_positive_values_and_say_so() {
        assert_eq!(skipped_note(&chart(true, false)), None);
        let note = skipped_note(&chart(true, true)).unwrap();
        assert!(note.starts_with("1 point is not drawn"), "{note}");
        assert_eq!(drawable(&chart(false, true)).skipped, 1);
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(1000.0), "1000");
        assert_eq!(tick(1e6), "1e6");
        assert_eq!(tick(0.0123), "0.0123");
        assert_eq!(tick(2.5e-7), "2.5e-7");
        assert_eq!(tick(12.34), "12.3");
    }
}
