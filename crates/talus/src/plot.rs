//! PNG plots of heap profiles for the angle-of-repose validation.
//!
//! A number such as "31.2°" says little about whether a heap looks right; a
//! picture of its radial profile and the fitted flank line shows at a glance
//! whether the fit window caught the straight flank (see the
//! *validation.md heap metrics*, implemented in `repose.rs`). This module
//! draws one or more such profiles, each as dots plus its fitted line, into
//! a 900 × 600 PNG with a legend giving every series' label and angle.
//!
//! Rendering uses `plotters` with only its bitmap backend and the `ab_glyph`
//! text renderer, so no system font library is needed: the font is embedded
//! at compile time ([`FONT_BYTES`]) and registered once as `"sans-serif"`.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The font for all plot text, embedded at compile time. The path is taken
/// from the crate root (the directory of `Cargo.toml`); change this one line
/// if the font moves.
pub const FONT_BYTES: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/DejaVuSans.ttf"));

/// Image size in pixels (width, height).
pub const PLOT_SIZE: (u32, u32) = (900, 600);

/// Colours given to the series in order; they repeat after the last one.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One heap profile to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileSeries {
    /// Legend label, e.g. the run or material name.
    pub label: String,
    /// Scatter points `(radial distance r, height h)`, e.g. every particle's
    /// `(rho, h + r)` or the bin tops; the caller decides. Non-finite points
    /// are skipped.
    pub points: Vec<(f64, f64)>,
    /// The fitted flank line as a segment `(r0, h0, r1, h1)`, if any.
    pub fit: Option<(f64, f64, f64, f64)>,
    /// Angle shown in the legend, in degrees; NaN is shown as `nan`.
    pub angle_deg: f64,
    /// Flank angle of the fit shown after it in the legend (NaN: not shown).
    pub flank_deg: f64,
    /// The fixed-base cone `(0, H)`–`(R_base, h_base)` the repose angle measures, drawn thin.
    pub cone: Option<(f64, f64, f64, f64)>,
}

/// Registers [`FONT_BYTES`] as `"sans-serif"` the first time it is called;
/// later calls return the first call's outcome.
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font("sans-serif", FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "embedded plot font is not a valid TrueType/OpenType font".to_string())
        })
        .clone()
}

/// Legend text of a series: its label and angle, `nan` when undefined.
fn legend_text(s: &ProfileSeries) -> String {
    let a = if s.angle_deg.is_finite() {
        format!("{:.1}°", s.angle_deg)
    } else {
        "nan".into()
    };
    if s.flank_deg.is_finite() {
        format!("{}: {a} (flank fit {:.1}°)", s.label, s.flank_deg)
    } else {
        format!("{}: {a}", s.label)
    }
}

/// Axis ranges covering every finite point and fit end, starting at 0 (or
/// below, for negative data), with head-room above for the legend.
fn ranges(series: &[ProfileSeries]) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                xs.push(x);
                ys.push(y);
            }
        }
        if let Some((r0, h0, r1, h1)) = s.fit {
            for (x, y) in [(r0, h0), (r1, h1)] {
                if x.is_finite() && y.is_finite() {
                    xs.push(x);
                    ys.push(y);
                }
            }
        }
    }
    let span = |v: &[f64], head: f64| {
        let lo = v.iter().copied().fold(0.0, f64::min);
        let hi = v.iter().copied().fold(0.0, f64::max);
        let width = if hi > lo { hi - lo } else { 1.0 };
        let pad_lo = if lo < 0.0 { 0.05 * width } else { 0.0 };
        (lo - pad_lo)..(hi + head * width)
    };
    (span(&xs, 0.05), span(&ys, 0.15))
}

/// Draws `series` (dots for the points, a line for each fit, one colour per
/// series, a legend with label and angle) into a 900 × 600 PNG at `path`.
///
/// The path should end in `.png` (the encoder picks the format from the
/// extension). Any failure, such as a missing directory or an unwritable
/// file, is returned as an error naming the path.
pub fn plot_profiles(path: &Path, series: &[ProfileSeries], title: &str) -> Result<(), String> {
    plot_profiles_with(path, series, title, ("radial distance r [m]", "height [m]"))
}

/// [`plot_profiles`] with the axes' labels (x, y).
pub fn plot_profiles_with(
    path: &Path,
    series: &[ProfileSeries],
    title: &str,
    (x_label, y_label): (&str, &str),
) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| format!("cannot write plot {}: {e}", path.display());
    ensure_font().map_err(|e| fail(&e))?;

    let root = BitMapBackend::new(path, PLOT_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (x_range, y_range) = ranges(series);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| fail(&e))?;

    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let dots = s
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| x.is_finite() && y.is_finite())
            .map(move |p| Circle::new(p, 2, colour.filled()));
        if let Some((r0, h0, r1, h1)) = s.cone {
            chart
                .draw_series(LineSeries::new([(r0, h0), (r1, h1)], colour.mix(0.6).stroke_width(1)))
                .map_err(|e| fail(&e))?;
        }
        let drawn = chart.draw_series(dots).map_err(|e| fail(&e))?;
        match s.fit {
            Some((r0, h0, r1, h1)) => {
                // The legend entry goes on the line: it shows both a dot
                // and a line segment in the series' colour.
                let line = LineSeries::new([(r0, h0), (r1, h1)], colour.stroke_width(2));
                chart
                    .draw_series(line)
                    .map_err(|e| fail(&e))?
                    .label(legend_text(s))
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], colour.stroke_width(2))
                            + Circle::new((10, 0), 3, colour.filled())
                    });
            }
            None => {
                drawn
                    .label(legend_text(s))
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            }
        }
    }

    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A fresh directory under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> Self {
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0);
            let dir = std::env::temp_dir().join(format!("talus-plot-{tag}-{}-{nanos}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("create temp dir");
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A jagged cone profile of `angle` degrees and its exact fit segment.
    fn series(label: &str, angle: f64, radius: f64) -> ProfileSeries {
        let tan = angle.to_radians().tan();
        let d = 0.02;
        let points: Vec<(f64, f64)> = (0..(radius / d) as usize)
            .map(|k| {
                let r = (k as f64 + 0.5) * d;
                let jitter = 0.004 * ((k * 7 % 5) as f64 - 2.0);
                (r, (radius - r) * tan + 0.01 + jitter)
            })
            .collect();
        ProfileSeries {
            label: label.to_string(),
            points,
            fit: Some((
                0.1 * radius,
                0.9 * radius * tan + 0.01,
                0.9 * radius,
                0.1 * radius * tan + 0.01,
            )),
            angle_deg: angle,
            flank_deg: f64::NAN,
            cone: Some((0.0, radius * tan, radius, 0.0)),
        }
    }

    #[test]
    fn writes_a_png() {
        let dir = TempDir::new("ok");
        let path = dir.0.join("profiles.png");
        let mut no_fit = series("no fit", 20.0, 1.2);
        no_fit.fit = None;
        no_fit.angle_deg = f64::NAN;
        no_fit.points.push((f64::NAN, 1.0)); // skipped, not an error
        let all = [series("glass beads", 24.0, 1.0), series("sand", 33.0, 0.9), no_fit];
        plot_profiles(&path, &all, "Heap profiles").expect("plot");
        let bytes = std::fs::read(&path).expect("read png");
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
        assert!(bytes.len() > 10_000, "PNG too small: {} bytes", bytes.len());
        if let Ok(keep) = std::env::var("TALUS_KEEP_PLOT") {
            let _ = std::fs::copy(&path, keep);
        }
    }

    #[test]
    fn empty_series_still_plots() {
        let dir = TempDir::new("empty");
        let path = dir.0.join("empty.png");
        plot_profiles(&path, &[], "nothing").expect("plot");
        assert!(path.exists());
    }

    #[test]
    fn unwritable_path_names_the_path() {
        let dir = TempDir::new("bad");
        let path = dir.0.join("no-such-dir").join("x.png");
        let err = plot_profiles(&path, &[series("a", 30.0, 1.0)], "t").unwrap_err();
        assert!(err.contains(&path.display().to_string()), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn legend_text_formats_nan() {
        let mut s = series("a", 30.04, 1.0);
        assert_eq!(legend_text(&s), "a: 30.0°");
        s.angle_deg = f64::NAN;
        assert_eq!(legend_text(&s), "a: nan");
        s.angle_deg = 16.04;
        s.flank_deg = 20.0;
        assert_eq!(legend_text(&s), "a: 16.0° (flank fit 20.0°)");
    }
}
