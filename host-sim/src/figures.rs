//! The paper's figures, drawn from a [`Recording`]: the arena and trajectory (Figs. 3, 7, 10,
//! 13), the MB membrane potentials (Figs. 4, 14), the plastic weights (Figs. 5, 15), the
//! punishment values of watched features (Fig. 8), the EB estimate of the position (Figs. 9,
//! 16) and the BSN (Fig. 12). [`write_figures`] writes each as SVG and as PNG.
//!
//! Text is set in DejaVu Sans, embedded in the binary (crate `dejavu`), so rendering needs no
//! system font and no fontconfig: plotters' pure-Rust `ab_glyph` font backend measures it (and
//! lays out the SVGs, whose `<text>` the viewer renders), and the PNGs' glyphs are rasterised
//! by a small wrapper backend with `ab_glyph` directly, each at its true side bearing
//! (plotters 0.3.7's own `ab_glyph` drawing drops it, which spaces letters unevenly).
//! The same wrapper draws thick lines without plotters' miter spikes at sharp turns.

use std::error::Error;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::{RangedCoordf64, RangedCoordi32};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::record::{ArenaSketch, NeuronSample, Recording, StepRecord};

/// A figure file that could not be written, and why.
#[derive(Debug)]
pub struct FigureError {
    path: PathBuf,
    message: String,
}

impl FigureError {
    fn new(path: &Path, message: impl fmt::Display) -> Self {
        Self {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }

    /// The file (or output directory) that failed.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What went wrong.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot write figure {}: {}",
            self.path.display(),
            self.message
        )
    }
}

impl Error for FigureError {}

/// Writes every figure whose data `rec` holds into `out_dir` (created if missing), each as
/// `NAME.svg` and `NAME.png`, and returns the paths written, in order.
///
/// The figures: `trajectory` (skipped when the arena width is 0), `mb_potentials` and `bsn`
/// (skipped without neuron samples; `bsn` also without WTA neurons), `weights` and
/// `eb_estimate` (skipped without steps) and `punishment_values` (skipped without steps or
/// without `rec.watched_pvs`).
pub fn write_figures(rec: &Recording, out_dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    std::fs::create_dir_all(out_dir).map_err(|e| FigureError::new(out_dir, e))?;
    register_fonts().map_err(|e| FigureError::new(out_dir, e))?;
    let mut written = Vec::new();
    for fig in Figure::ALL {
        if !fig.present_in(rec) {
            continue;
        }
        let size = fig.size(rec);
        let svg = out_dir.join(format!("{}.svg", fig.name()));
        {
            let root = SVGBackend::new(&svg, size).into_drawing_area();
            fig.draw(&root, rec)
                .and_then(|()| root.present())
                .map_err(|e| FigureError::new(&svg, e))?;
        }
        written.push(svg);
        let png = out_dir.join(format!("{}.png", fig.name()));
        {
            let root = PngBackend(BitMapBackend::new(&png, size)).into_drawing_area();
            fig.draw(&root, rec)
                .and_then(|()| root.present())
                .map_err(|e| FigureError::new(&png, e))?;
        }
        written.push(png);
    }
    Ok(written)
}

/// A horizontal bar chart of a few measured quantities (robot steps per second of each link,
/// bytes of flash and RAM against a budget): one bar per row, its value written at its end.
#[derive(Clone, Debug, PartialEq)]
pub struct Bars {
    /// Title.
    pub title: String,
    /// Subtitle: how it was measured.
    pub subtitle: String,
    /// The x axis, with its unit.
    pub x_label: String,
    /// Rows, top to bottom: name, value (> 0 on a log axis), the text at the bar's end.
    pub rows: Vec<(String, f64, String)>,
    /// A logarithmic x axis (values that differ by orders of magnitude).
    pub log: bool,
    /// A vertical reference line (a budget) and its label.
    pub limit: Option<(f64, String)>,
}

/// Writes `bars` as `NAME.svg` and `NAME.png` into `out_dir`; returns the two paths.
pub fn write_bars(bars: &Bars, out_dir: &Path, name: &str) -> Result<Vec<PathBuf>, FigureError> {
    std::fs::create_dir_all(out_dir).map_err(|e| FigureError::new(out_dir, e))?;
    register_fonts().map_err(|e| FigureError::new(out_dir, e))?;
    let size = (
        1200,
        TITLE_H + X_AXIS_H + 40 + 70 * bars.rows.len().max(1) as u32,
    );
    let svg = out_dir.join(format!("{name}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_bars(&root, bars)
            .and_then(|()| root.present())
            .map_err(|e| FigureError::new(&svg, e))?;
    }
    let png = out_dir.join(format!("{name}.png"));
    {
        let root = PngBackend(BitMapBackend::new(&png, size)).into_drawing_area();
        draw_bars(&root, bars)
            .and_then(|()| root.present())
            .map_err(|e| FigureError::new(&png, e))?;
    }
    Ok(vec![svg, png])
}

/// `v` rounded, with thin spaces between thousands (`12 500`).
fn thousands(v: f64) -> String {
    let digits = format!("{:.0}", v.abs());
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push('\u{2009}');
        }
        out.push(c);
    }
    if v < 0.0 { format!("-{out}") } else { out }
}

/// Width of the row-name column of a bar chart.
const BAR_NAME_W: u32 = 250;

fn draw_bars<DB: DrawingBackend>(root: &Area<DB>, bars: &Bars) -> DResult<DB> {
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(&title, &bars.title, &bars.subtitle)?;
    let n = bars.rows.len().max(1);
    let values = bars
        .rows
        .iter()
        .map(|r| r.1)
        .chain(bars.limit.iter().map(|l| l.0))
        .filter(|v| v.is_finite() && (!bars.log || *v > 0.0));
    let hi = values.clone().fold(f64::MIN, f64::max);
    let lo = values.fold(f64::MAX, f64::min);
    let (hi, lo) = if hi < lo { (1.0, 1.0) } else { (hi, lo) };
    let color = |i: usize| PALETTE[i % PALETTE.len()];
    let names = |v: &f64| {
        let i = (n as f64 - 0.5 - v).round();
        if (v - (n as f64 - 0.5 - i)).abs() < 1e-6 && i >= 0.0 {
            bars.rows
                .get(i as usize)
                .map_or(String::new(), |r| r.0.clone())
        } else {
            String::new()
        }
    };
    let y_range = 0.0..n as f64;
    // Rows from the top: row i is centred at n - 0.5 - i.
    let y_keys: Vec<f64> = (0..n).map(|i| n as f64 - 0.5 - i as f64).collect();
    macro_rules! chart_body {
        ($chart:ident, $x0:expr, $inside:ident) => {{
            $chart
                .configure_mesh()
                .x_desc(bars.x_label.as_str())
                .label_style(txt(16))
                .axis_desc_style(txt(17))
                .bold_line_style(GRID_BOLD)
                .light_line_style(GRID_LIGHT)
                .disable_y_mesh()
                .x_label_formatter(&|v: &f64| thousands(*v))
                .y_labels(n * 2 + 1)
                .y_label_formatter(&names)
                .draw()?;
            for (i, (_, v, text)) in bars.rows.iter().enumerate() {
                let yc = y_keys[i];
                $chart.draw_series(std::iter::once(Rectangle::new(
                    [($x0, yc - 0.32), (*v, yc + 0.32)],
                    color(i).filled(),
                )))?;
                // The value beside the bar, or inside its end when the bar is long.
                if $inside(*v) {
                    $chart.draw_series(std::iter::once(Text::new(
                        format!("{text}  "),
                        (*v, yc),
                        anchored(txt(17).color(&WHITE), HPos::Right, VPos::Center),
                    )))?;
                } else {
                    $chart.draw_series(std::iter::once(Text::new(
                        format!("  {text}"),
                        (*v, yc),
                        anchored(txt(17).color(&C_INK), HPos::Left, VPos::Center),
                    )))?;
                }
            }
            if let Some((x, label)) = &bars.limit {
                $chart.draw_series(std::iter::once(DashedPathElement::new(
                    vec![(*x, 0.0), (*x, n as f64)],
                    10,
                    6,
                    stroke(C_RED, 2),
                )))?;
                $chart.draw_series(std::iter::once(Text::new(
                    format!(" {label}"),
                    (*x, n as f64 - 0.05),
                    anchored(txt(16).color(&C_RED), HPos::Left, VPos::Top),
                )))?;
            }
        }};
    }
    let mut builder = ChartBuilder::on(&body);
    builder
        .margin_top(10)
        .margin_bottom(8)
        .margin_left(12)
        .margin_right(40)
        .x_label_area_size(X_AXIS_H)
        .y_label_area_size(BAR_NAME_W);
    // A bar reaching past 55 % of the axis carries its text inside.
    const INSIDE_FROM: f64 = 0.55;
    if bars.log {
        // Whole decades around the data, with room for the value text at the longest bar.
        let x0 = 10f64.powf(lo.log10().floor());
        let x1 = 10f64.powf((hi * 20.0).log10().ceil());
        let inside = |v: f64| (v / x0).log10() / (x1 / x0).log10() > INSIDE_FROM;
        let mut chart = builder.build_cartesian_2d((x0..x1).log_scale(), y_range)?;
        chart_body!(chart, x0, inside);
    } else {
        let x1 = hi * 1.3;
        let inside = |v: f64| v / x1 > INSIDE_FROM;
        let mut chart = builder.build_cartesian_2d(0.0..x1, y_range)?;
        chart_body!(chart, 0.0, inside);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Fonts, colours, styles

/// The family every text uses; registered with the embedded DejaVu Sans.
const FONT: &str = "sans-serif";

fn register_fonts() -> Result<(), &'static str> {
    static DONE: OnceLock<Result<(), &'static str>> = OnceLock::new();
    *DONE.get_or_init(|| {
        let bad = |_| "the embedded DejaVu Sans font cannot be read";
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(bad)?;
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).map_err(bad)?;
        Ok(())
    })
}

fn txt(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, f64::from(size)).into_font())
}

fn bold(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, f64::from(size), FontStyle::Bold).into_font())
}

fn anchored<'a>(style: TextStyle<'a>, h: HPos, v: VPos) -> TextStyle<'a> {
    style.pos(Pos::new(h, v))
}

// A colour-blind-friendly-ish categorical palette (the usual "tab10").
const C_BLUE: RGBColor = RGBColor(31, 119, 180);
const C_ORANGE: RGBColor = RGBColor(255, 127, 14);
const C_GREEN: RGBColor = RGBColor(44, 160, 44);
const C_RED: RGBColor = RGBColor(214, 39, 40);
const C_PURPLE: RGBColor = RGBColor(148, 103, 189);
const C_BROWN: RGBColor = RGBColor(140, 86, 75);
const C_PINK: RGBColor = RGBColor(227, 119, 194);
const C_GREY: RGBColor = RGBColor(127, 127, 127);
const C_OLIVE: RGBColor = RGBColor(188, 189, 34);
const C_CYAN: RGBColor = RGBColor(23, 190, 207);
const C_INK: RGBColor = RGBColor(30, 30, 30);
const C_HOME: RGBColor = RGBColor(20, 60, 140);
const C_BOX: RGBColor = RGBColor(170, 170, 170);
const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
const GRID_LIGHT: RGBColor = RGBColor(240, 240, 240);

const PALETTE: [RGBColor; 10] = [
    C_BLUE, C_RED, C_GREEN, C_PURPLE, C_ORANGE, C_BROWN, C_PINK, C_GREY, C_OLIVE, C_CYAN,
];

/// MB neuron names and colours, in the record's order.
const MB_NAMES: [&str; 6] = [
    "Odor1",
    "Odor2",
    "Punishment",
    "Reward",
    "Escape",
    "Approach",
];
const MB_COLORS: [RGBColor; 6] = [C_PURPLE, C_BROWN, C_RED, C_GREEN, C_ORANGE, C_BLUE];

/// Odor channel colours (channel 1, 2, ...), shared by the map and the MB odor neurons.
fn odor_color(channel: u8) -> RGBColor {
    match channel {
        1 => C_PURPLE,
        2 => C_BROWN,
        n => PALETTE[usize::from(n) % PALETTE.len()],
    }
}

fn stroke(color: RGBColor, width: u32) -> ShapeStyle {
    color.stroke_width(width)
}

fn faint(color: RGBColor, alpha: f64, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: color.mix(alpha),
        filled: false,
        stroke_width: width,
    }
}

/// A number with a real minus sign, as the paper prints it.
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.trim_start_matches(['-', '0', '.']).is_empty() {
        s.trim_start_matches('-').to_string()
    } else {
        s
    };
    s.replacen('-', "\u{2212}", 1)
}

type DResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;
type Area<DB> = DrawingArea<DB, Shift>;
type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// A linear axis with the ticks chosen here (labelled ones and light grid lines).
#[derive(Clone)]
struct Axis {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Tick positions of an axis: labelled (grid lines) and light ones between them.
#[derive(Clone, Debug)]
struct Ticks {
    bold: Vec<f64>,
    light: Vec<f64>,
    decimals: usize,
}

impl Ticks {
    /// About `n` round ticks (1, 2 or 5 × 10^k apart, at least `min_step`) over `range`.
    fn nice(range: (f64, f64), n: usize, min_step: f64) -> Self {
        let span = (range.1 - range.0).abs().max(f64::MIN_POSITIVE);
        let raw = span / n.max(1) as f64;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw * 0.999)
            .unwrap_or(10.0 * mag)
            .max(min_step);
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        Self::every(range, step, decimals)
    }

    /// Ticks at the multiples of `step` in `range`, light ones half-way.
    fn every(range: (f64, f64), step: f64, decimals: usize) -> Self {
        let sane = step.is_finite()
            && step > 0.0
            && range.0.is_finite()
            && range.1.is_finite()
            && (range.1 - range.0) / step <= 1000.0;
        if !sane {
            return Ticks {
                bold: vec![range.0, range.1],
                light: Vec::new(),
                decimals,
            };
        }
        let first = (range.0 / step).ceil() as i64;
        let last = (range.1 / step).floor() as i64;
        let bold = (first..=last).map(|i| i as f64 * step).collect();
        let lfirst = (range.0 / step - 0.5).ceil() as i64;
        let llast = (range.1 / step - 0.5).floor() as i64;
        let light = (lfirst..=llast).map(|i| (i as f64 + 0.5) * step).collect();
        Ticks {
            bold,
            light,
            decimals,
        }
    }

    fn axis(&self, range: (f64, f64)) -> Axis {
        Axis {
            inner: (range.0..range.1).into(),
            bold: self.bold.clone(),
            light: self.light.clone(),
        }
    }

    fn format(&self, v: f64) -> String {
        num(v, self.decimals)
    }
}

// ---------------------------------------------------------------------------------------------
// The PNG backend

use png_backend::PngBackend;

mod png_backend {
    use std::error::Error;
    use std::fmt;
    use std::sync::OnceLock;

    use plotters::prelude::{DrawingBackend, FontStyle};
    use plotters::style::text_anchor::{HPos, VPos};
    use plotters_backend::{
        BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
    };

    /// The embedded face for a style: DejaVu Sans Bold for bold text, DejaVu Sans otherwise.
    fn face(style: FontStyle) -> Result<&'static ab_glyph::FontRef<'static>, BadFont> {
        static REGULAR: OnceLock<Option<ab_glyph::FontRef<'static>>> = OnceLock::new();
        static BOLD: OnceLock<Option<ab_glyph::FontRef<'static>>> = OnceLock::new();
        let (cell, bytes) = match style {
            FontStyle::Bold => (&BOLD, dejavu::sans::bold()),
            _ => (&REGULAR, dejavu::sans::regular()),
        };
        cell.get_or_init(|| ab_glyph::FontRef::try_from_slice(bytes).ok())
            .as_ref()
            .ok_or(BadFont)
    }

    /// The embedded font could not be parsed.
    #[derive(Debug)]
    struct BadFont;

    impl fmt::Display for BadFont {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("the embedded DejaVu Sans font cannot be read")
        }
    }

    impl Error for BadFont {}

    /// Horizontal advance of `text`, and the ascent and descent of the face, in pixels.
    fn text_metrics(font: &ab_glyph::FontRef<'static>, size: f64, text: &str) -> (f32, f32, f32) {
        use ab_glyph::{Font, ScaleFont};
        let scaled = font.as_scaled(size as f32);
        let mut width = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                width += scaled.kern(p, id);
            }
            width += scaled.h_advance(id);
            prev = Some(id);
        }
        (width, scaled.ascent(), scaled.descent())
    }

    /// A bitmap backend whose text is rasterised here, with `ab_glyph`, from the embedded fonts:
    /// every glyph at its caret position plus its own side bearing, anti-aliased, in any of
    /// plotters' four rotations; and whose thick paths have no miter spikes. Everything else
    /// goes to the wrapped backend.
    pub(super) struct PngBackend<B>(pub(super) B);

    impl<B: DrawingBackend> DrawingBackend for PngBackend<B> {
        type ErrorType = B::ErrorType;

        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }

        fn ensure_prepared(&mut self) -> Result<(), BackendError<B>> {
            self.0.ensure_prepared()
        }

        fn present(&mut self) -> Result<(), BackendError<B>> {
            self.0.present()
        }

        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), BackendError<B>> {
            self.0.draw_pixel(point, color)
        }

        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), BackendError<B>> {
            self.0.draw_line(from, to, style)
        }

        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), BackendError<B>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }

        /// Thick paths segment by segment: plotters joins the segments of a thick path with
        /// unlimited miters, which at a sharp turn (a robot turning back) shoot out as long
        /// spikes. Segments drawn apart have no joins; from 3 px on, discs round the corners.
        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> Result<(), BackendError<B>> {
            let width = style.stroke_width();
            if width <= 1 {
                return self.0.draw_path(path, style);
            }
            let mut pts: Vec<BackendCoord> = path.into_iter().collect();
            pts.dedup();
            if pts.len() <= 2 {
                return self.0.draw_path(pts, style);
            }
            for seg in pts.windows(2) {
                self.0.draw_path(seg.iter().copied(), style)?;
            }
            if width >= 3 {
                for &p in &pts[1..pts.len() - 1] {
                    self.0.draw_circle(p, width / 2, &style.color(), true)?;
                }
            }
            Ok(())
        }

        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> Result<(), BackendError<B>> {
            self.0.draw_circle(center, radius, style, fill)
        }

        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> Result<(), BackendError<B>> {
            self.0.fill_polygon(vert, style)
        }

        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> Result<(), BackendError<B>> {
            self.0.blit_bitmap(pos, size, src)
        }

        fn estimate_text_size<S: BackendTextStyle>(
            &self,
            text: &str,
            style: &S,
        ) -> Result<(u32, u32), BackendError<B>> {
            let font = face(style.style()).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
            let (w, ascent, descent) = text_metrics(font, style.size(), text);
            Ok((w.ceil() as u32, (ascent - descent).ceil() as u32))
        }

        fn draw_text<S: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &S,
            pos: BackendCoord,
        ) -> Result<(), BackendError<B>> {
            use ab_glyph::{Font, ScaleFont};
            let color = style.color();
            if color.alpha == 0.0 || text.is_empty() {
                return Ok(());
            }
            let font = face(style.style()).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
            let (width, ascent, descent) = text_metrics(font, style.size(), text);
            let height = ascent - descent;
            let anchor = style.anchor();
            let dx = match anchor.h_pos {
                HPos::Left => 0.0,
                HPos::Center => -width / 2.0,
                HPos::Right => -width,
            };
            let dy = match anchor.v_pos {
                VPos::Top => 0.0,
                VPos::Center => -height / 2.0,
                VPos::Bottom => -height,
            };
            let trans = style.transform();
            let scaled = font.as_scaled(style.size() as f32);
            // The text box's top left is at (dx, dy) from the anchor; the baseline `ascent` below.
            let mut caret = dx;
            let mut prev = None;
            let mut failed = None;
            for c in text.chars() {
                let id = scaled.glyph_id(c);
                if let Some(p) = prev {
                    caret += scaled.kern(p, id);
                }
                prev = Some(id);
                let glyph =
                    id.with_scale_and_position(scaled.scale(), ab_glyph::point(caret, dy + ascent));
                caret += scaled.h_advance(id);
                let Some(outline) = font.outline_glyph(glyph) else {
                    continue;
                };
                let bounds = outline.px_bounds();
                let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
                outline.draw(|gx, gy, coverage| {
                    if failed.is_some() || coverage <= 0.0 {
                        return;
                    }
                    let (tx, ty) = trans.transform(x0 + gx as i32, y0 + gy as i32);
                    let pixel = BackendColor {
                        alpha: color.alpha * f64::from(coverage.min(1.0)),
                        rgb: color.rgb,
                    };
                    if let Err(e) = self.0.draw_pixel((pos.0 + tx, pos.1 + ty), pixel) {
                        failed = Some(e);
                    }
                });
                if let Some(e) = failed {
                    return Err(e);
                }
            }
            Ok(())
        }
    }

    type BackendError<B> = DrawingErrorKind<<B as DrawingBackend>::ErrorType>;
}

// ---------------------------------------------------------------------------------------------
// The figures

/// The name of every figure a run can draw, each written as `NAME.svg` and `NAME.png`.
pub const FIGURE_NAMES: [&str; Figure::ALL.len()] = {
    let mut names = [""; Figure::ALL.len()];
    let mut k = 0;
    while k < names.len() {
        names[k] = Figure::ALL[k].name();
        k += 1;
    }
    names
};

#[derive(Clone, Copy, Debug)]
enum Figure {
    Trajectory,
    MbPotentials,
    Weights,
    PunishmentValues,
    EbEstimate,
    Bsn,
}

impl Figure {
    const ALL: [Figure; 6] = [
        Figure::Trajectory,
        Figure::MbPotentials,
        Figure::Weights,
        Figure::PunishmentValues,
        Figure::EbEstimate,
        Figure::Bsn,
    ];

    const fn name(self) -> &'static str {
        match self {
            Figure::Trajectory => "trajectory",
            Figure::MbPotentials => "mb_potentials",
            Figure::Weights => "weights",
            Figure::PunishmentValues => "punishment_values",
            Figure::EbEstimate => "eb_estimate",
            Figure::Bsn => "bsn",
        }
    }

    fn present_in(self, rec: &Recording) -> bool {
        match self {
            Figure::Trajectory => rec.arena.width_mm > 0.0 && rec.arena.height_mm > 0.0,
            Figure::MbPotentials => !rec.neurons.is_empty(),
            Figure::Weights | Figure::EbEstimate => !rec.steps.is_empty(),
            Figure::PunishmentValues => !rec.steps.is_empty() && !rec.watched_pvs.is_empty(),
            Figure::Bsn => rec.neurons.iter().any(|n| !n.bsn_wta_v.is_empty()),
        }
    }

    fn size(self, rec: &Recording) -> (u32, u32) {
        match self {
            Figure::Trajectory => MapLayout::new(rec).image_size(),
            Figure::MbPotentials => (1200, TITLE_H + 6 * MB_ROW_H + X_AXIS_H),
            Figure::Weights | Figure::PunishmentValues | Figure::EbEstimate => (1200, 800),
            Figure::Bsn => {
                let n = wta_count(&rec.neurons) as u32;
                (1200, TITLE_H + n * BSN_ROW_H + BSN_SEL_H + X_AXIS_H)
            }
        }
    }

    fn draw<DB: DrawingBackend>(self, root: &Area<DB>, rec: &Recording) -> DResult<DB> {
        root.fill(&WHITE)?;
        match self {
            Figure::Trajectory => draw_trajectory(root, rec),
            Figure::MbPotentials => draw_mb_potentials(root, rec),
            Figure::Weights => draw_weights(root, rec),
            Figure::PunishmentValues => draw_punishment_values(root, rec),
            Figure::EbEstimate => draw_eb_estimate(root, rec),
            Figure::Bsn => draw_bsn(root, rec),
        }
    }
}

/// Height of the title strip (title and subtitle or legend row).
const TITLE_H: u32 = 84;
/// Extra height of the bottom panel of a stack, for the x axis labels.
const X_AXIS_H: u32 = 56;
/// Width of the y label area of every chart.
const Y_AXIS_W: u32 = 78;
/// Width of the legend column at the right of a chart.
const LEGEND_W: u32 = 300;
/// Width of the name column at the right of stacked panels.
const NAME_W: u32 = 170;
const MB_ROW_H: u32 = 128;
/// Space between stacked panels (room for the tick labels at their edges).
const PANEL_GAP: u32 = 20;
const BSN_ROW_H: u32 = 128;
const BSN_SEL_H: u32 = 190;

fn draw_title<DB: DrawingBackend>(area: &Area<DB>, title: &str, subtitle: &str) -> DResult<DB> {
    let (w, _) = area.dim_in_pixel();
    let cx = (w / 2) as i32;
    area.draw(&Text::new(
        title.to_string(),
        (cx, 14),
        anchored(bold(26), HPos::Center, VPos::Top),
    ))?;
    if !subtitle.is_empty() {
        area.draw(&Text::new(
            subtitle.to_string(),
            (cx, 50),
            anchored(txt(17).color(&C_INK), HPos::Center, VPos::Top),
        ))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Legends

#[derive(Clone, Debug)]
enum Swatch {
    Line {
        color: RGBColor,
        width: u32,
        dashed: bool,
        marker: bool,
    },
    Tick(RGBColor),
    Fill(RGBColor, f64),
    Cross(RGBColor),
    Glyph(String, RGBColor),
    Home,
    Heading,
    Note,
}

#[derive(Clone, Debug)]
struct Entry {
    swatch: Swatch,
    label: String,
}

fn entry(swatch: Swatch, label: impl Into<String>) -> Entry {
    Entry {
        swatch,
        label: label.into(),
    }
}

fn line_entry(color: RGBColor, dashed: bool, marker: bool, label: impl Into<String>) -> Entry {
    entry(
        Swatch::Line {
            color,
            width: 2,
            dashed,
            marker,
        },
        label,
    )
}

const SWATCH_W: i32 = 44;

fn draw_swatch<DB: DrawingBackend>(area: &Area<DB>, x: i32, y: i32, s: &Swatch) -> DResult<DB> {
    let x1 = x + SWATCH_W;
    let xc = x + SWATCH_W / 2;
    match s {
        Swatch::Line {
            color,
            width,
            dashed,
            marker,
        } => {
            if *dashed {
                area.draw(&DashedPathElement::new(
                    vec![(x, y), (x1, y)],
                    8,
                    5,
                    stroke(*color, *width),
                ))?;
            } else {
                area.draw(&PathElement::new(
                    vec![(x, y), (x1, y)],
                    stroke(*color, *width),
                ))?;
            }
            if *marker {
                area.draw(&Circle::new((xc, y), 4, color.filled()))?;
            }
        }
        Swatch::Tick(color) => {
            area.draw(&PathElement::new(
                vec![(xc, y - 10), (xc, y + 10)],
                stroke(*color, 2),
            ))?;
        }
        Swatch::Fill(color, alpha) => {
            area.draw(&Rectangle::new(
                [(x + 4, y - 9), (x1 - 4, y + 9)],
                color.mix(*alpha).filled(),
            ))?;
            area.draw(&Rectangle::new(
                [(x + 4, y - 9), (x1 - 4, y + 9)],
                faint(*color, 0.8, 1),
            ))?;
        }
        Swatch::Cross(color) => {
            area.draw(&Cross::new((xc, y), 7, stroke(*color, 3)))?;
        }
        Swatch::Glyph(shape, rgb) => draw_glyph(area, (xc, y), shape, *rgb)?,
        Swatch::Home => draw_home_marker(area, (xc, y), 10)?,
        Swatch::Heading | Swatch::Note => {}
    }
    Ok(())
}

const LEGEND_ROW: i32 = 27;

/// A framed legend, one entry per row, at the top of `area`. Entries that do not fit are
/// summed up in a last row.
fn draw_legend<DB: DrawingBackend>(area: &Area<DB>, entries: &[Entry]) -> DResult<DB> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let pad = 10;
    let max_rows = ((h - 2 * pad) / LEGEND_ROW).max(1) as usize;
    let (shown, more) = if entries.len() > max_rows {
        (max_rows - 1, entries.len() - (max_rows - 1))
    } else {
        (entries.len(), 0)
    };
    let rows = shown + usize::from(more > 0);
    let box_h = rows as i32 * LEGEND_ROW + 2 * pad;
    area.draw(&Rectangle::new([(0, 0), (w - 1, box_h)], WHITE.filled()))?;
    area.draw(&Rectangle::new(
        [(0, 0), (w - 1, box_h)],
        faint(BLACK, 0.5, 1),
    ))?;
    for (i, e) in entries[..shown].iter().enumerate() {
        let y = pad + i as i32 * LEGEND_ROW + LEGEND_ROW / 2;
        match e.swatch {
            Swatch::Heading => {
                area.draw(&Text::new(
                    e.label.clone(),
                    (12, y),
                    anchored(bold(16), HPos::Left, VPos::Center),
                ))?;
            }
            Swatch::Note => {
                area.draw(&Text::new(
                    e.label.clone(),
                    (16, y),
                    anchored(txt(15).color(&C_INK), HPos::Left, VPos::Center),
                ))?;
            }
            _ => {
                draw_swatch(area, 12, y, &e.swatch)?;
                area.draw(&Text::new(
                    e.label.clone(),
                    (12 + SWATCH_W + 10, y),
                    anchored(txt(16), HPos::Left, VPos::Center),
                ))?;
            }
        }
    }
    if more > 0 {
        let y = pad + shown as i32 * LEGEND_ROW + LEGEND_ROW / 2;
        area.draw(&Text::new(
            format!("… and {more} more"),
            (12, y),
            anchored(txt(15), HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}

/// A one-row legend centred in `area` (used in the title strip of stacked figures).
fn draw_legend_row<DB: DrawingBackend>(area: &Area<DB>, y: i32, entries: &[Entry]) -> DResult<DB> {
    let (w, _) = area.dim_in_pixel();
    let widths: Vec<i32> = entries
        .iter()
        .map(|e| {
            let (tw, _) = area
                .estimate_text_size(&e.label, &txt(16))
                .unwrap_or((100, 16));
            SWATCH_W + 8 + tw as i32 + 30
        })
        .collect();
    let total: i32 = widths.iter().sum();
    let mut x = (w as i32 - total) / 2;
    for (e, ew) in entries.iter().zip(widths) {
        draw_swatch(area, x, y, &e.swatch)?;
        area.draw(&Text::new(
            e.label.clone(),
            (x + SWATCH_W + 8, y),
            anchored(txt(16), HPos::Left, VPos::Center),
        ))?;
        x += ew;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Glyphs

/// An object's visual shape at pixel `at`: an upright T, an inverted T, or a disc.
fn draw_glyph<DB: DrawingBackend>(
    area: &Area<DB>,
    (x, y): (i32, i32),
    shape: &str,
    rgb: RGBColor,
) -> DResult<DB> {
    // Upright T outline; the inverted T is its mirror image.
    let (a, b, s) = (11, 5, 3);
    let t = [
        (-a, -a),
        (a, -a),
        (a, -b),
        (s, -b),
        (s, a),
        (-s, a),
        (-s, -b),
        (-a, -b),
    ];
    let flip = match shape {
        "T" => 1,
        "inverted-T" => -1,
        _ => {
            area.draw(&Circle::new((x, y), 9, rgb.filled()))?;
            area.draw(&Circle::new((x, y), 9, stroke(BLACK, 1)))?;
            return Ok(());
        }
    };
    let pts: Vec<(i32, i32)> = t.iter().map(|&(dx, dy)| (x + dx, y + flip * dy)).collect();
    area.draw(&Polygon::new(pts.clone(), rgb.filled()))?;
    let mut outline = pts;
    outline.push(outline[0]);
    area.draw(&PathElement::new(outline, stroke(BLACK, 1)))?;
    Ok(())
}

fn draw_home_marker<DB: DrawingBackend>(
    area: &Area<DB>,
    (x, y): (i32, i32),
    r: i32,
) -> DResult<DB> {
    area.draw(&Circle::new((x, y), r, C_HOME.mix(0.15).filled()))?;
    area.draw(&Circle::new((x, y), r, stroke(C_HOME, 2)))?;
    area.draw(&Rectangle::new(
        [(x - 4, y - 4), (x + 4, y + 4)],
        C_HOME.filled(),
    ))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// 1. Trajectory on the arena (Figs. 3, 7, 10, 13)

const MAP_PLOT_H: f64 = 700.0;
const MAP_MARGIN: u32 = 16;
const MAP_X_AXIS: u32 = 60;
/// Room for the legend beside a low (wide) arena.
const MAP_MIN_CHART_H: u32 = 560;

/// The arena view: ranges in metres chosen so that one metre is as long on x as on y.
struct MapLayout {
    x: (f64, f64),
    y: (f64, f64),
    x_ticks: Ticks,
    y_ticks: Ticks,
    chart_w: u32,
    chart_h: u32,
}

impl MapLayout {
    fn new(rec: &Recording) -> Self {
        let a = &rec.arena;
        let (w, h) = (a.width_mm / 1000.0, a.height_mm / 1000.0);
        // Everything drawn, but no more than half an arena beyond the walls (an EB estimate
        // that ran far off must not shrink the arena to a stamp).
        let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, w, 0.0f64, h);
        let mut include = |x: f64, y: f64| {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x.max(-0.5 * w));
                x1 = x1.max(x.min(1.5 * w));
                y0 = y0.min(y.max(-0.5 * h));
                y1 = y1.max(y.min(1.5 * h));
            }
        };
        for s in &rec.steps {
            include(s.true_x_mm / 1000.0, s.true_y_mm / 1000.0);
            include(s.eb_world_x_mm / 1000.0, s.eb_world_y_mm / 1000.0);
        }
        for (_, x, y) in &rec.reported_targets {
            include(x / 1000.0, y / 1000.0);
        }
        for o in &a.objects {
            include(o.x_mm / 1000.0, o.y_mm / 1000.0);
        }
        let m = 0.04 * (x1 - x0).max(y1 - y0);
        let (x0, x1, y0, y1) = (x0 - m, x1 + m, y0 - m, y1 + m);
        // 700 px high, unless that makes a wide arena wider than 1150 px: then lower.
        let aspect = (x1 - x0) / (y1 - y0);
        let plot_h = if MAP_PLOT_H * aspect > 1150.0 {
            (1150.0 / aspect).max(360.0).round()
        } else {
            MAP_PLOT_H
        };
        let plot_w = (plot_h * aspect).clamp(480.0, 1150.0).round();
        // Equal scale: widen the range that has room to spare.
        let scale = ((x1 - x0) / plot_w).max((y1 - y0) / plot_h);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (hw, hh) = (scale * plot_w / 2.0, scale * plot_h / 2.0);
        // The same tick step on both axes.
        let ticks = Ticks::nice((0.0, (x1 - x0).max(y1 - y0)), 12, 0.0);
        let step = ticks.bold.get(1).copied().unwrap_or(1.0);
        let (x, y) = ((cx - hw, cx + hw), (cy - hh, cy + hh));
        MapLayout {
            x,
            y,
            x_ticks: Ticks::every(x, step, ticks.decimals),
            y_ticks: Ticks::every(y, step, ticks.decimals),
            chart_w: plot_w as u32 + 2 * MAP_MARGIN + Y_AXIS_W,
            chart_h: plot_h as u32 + 2 * MAP_MARGIN + MAP_X_AXIS,
        }
    }

    fn image_size(&self) -> (u32, u32) {
        // At least high enough for a legend of a dozen rows beside a low, wide arena.
        (
            self.chart_w + LEGEND_W + 20,
            TITLE_H + self.chart_h.max(MAP_MIN_CHART_H),
        )
    }

    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x.0 && x <= self.x.1 && y >= self.y.0 && y <= self.y.1
    }
}

/// How often the trajectory carries its step number.
/// The last step's label, closer than this to the first step's, is drawn on the other side, mm.
const LABEL_CLASH_MM: f64 = 1000.0;

fn label_every(n: usize) -> usize {
    match n {
        0..=30 => 1,
        31..=150 => 5,
        151..=300 => 10,
        _ => n.div_ceil(300) * 10,
    }
}

fn circle_points(cx: f64, cy: f64, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            (cx + r * t.cos(), cy + r * t.sin())
        })
        .collect()
}

/// Sutherland–Hodgman: the part of a polygon inside the view.
fn clip_polygon(pts: &[(f64, f64)], l: &MapLayout) -> Vec<(f64, f64)> {
    type Inside = fn((f64, f64), f64) -> bool;
    type Cut = fn((f64, f64), (f64, f64), f64) -> (f64, f64);
    let cut_x: Cut = |a, b, x| (x, a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0));
    let cut_y: Cut = |a, b, y| (a.0 + (b.0 - a.0) * (y - a.1) / (b.1 - a.1), y);
    let edges: [(Inside, Cut, f64); 4] = [
        (|p, v| p.0 >= v, cut_x, l.x.0),
        (|p, v| p.0 <= v, cut_x, l.x.1),
        (|p, v| p.1 >= v, cut_y, l.y.0),
        (|p, v| p.1 <= v, cut_y, l.y.1),
    ];
    let mut poly = pts.to_vec();
    for (inside, cut, v) in edges {
        if poly.is_empty() {
            break;
        }
        let mut out = Vec::with_capacity(poly.len() + 4);
        for i in 0..poly.len() {
            let cur = poly[i];
            let prev = poly[(i + poly.len() - 1) % poly.len()];
            match (inside(cur, v), inside(prev, v)) {
                (true, true) => out.push(cur),
                (true, false) => {
                    out.push(cut(prev, cur, v));
                    out.push(cur);
                }
                (false, true) => out.push(cut(prev, cur, v)),
                (false, false) => {}
            }
        }
        poly = out;
    }
    poly
}

/// The runs of a closed outline that lie inside the view.
fn clip_outline(pts: &[(f64, f64)], l: &MapLayout) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for &p in pts.iter().chain(pts.first()) {
        if l.contains(p) {
            cur.push(p);
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        // Join the last run to the first when the outline is inside across its start.
        if l.contains(pts[0]) && !runs.is_empty() {
            let first = runs.remove(0);
            cur.extend(first.into_iter().skip(1));
        }
        runs.push(cur);
    }
    runs.retain(|r| r.len() > 1);
    runs
}

fn effect_color(effect: &str) -> Option<RGBColor> {
    match effect {
        "punishment" => Some(C_RED),
        "reward" => Some(C_GREEN),
        _ => None,
    }
}

fn object_summary(o: &crate::record::ObjectSketch) -> String {
    let mut parts = Vec::new();
    if let Some(ch) = o.odor {
        parts.push(format!("odor {ch}"));
    }
    match o.effect.as_str() {
        "neutral" | "" => {
            if !o.target {
                parts.push("neutral".to_string());
            }
        }
        e => parts.push(e.to_string()),
    }
    if o.target {
        parts.push("target".to_string());
    }
    if parts.is_empty() {
        o.name.clone()
    } else {
        format!("{}: {}", o.name, parts.join(", "))
    }
}

fn trajectory_legend(rec: &Recording, every: usize) -> Vec<Entry> {
    let a = &rec.arena;
    let mut e = Vec::new();
    if !rec.steps.is_empty() {
        e.push(line_entry(C_BLUE, false, true, "true trajectory"));
        let note = if every == 1 {
            "numbers: robot step".to_string()
        } else {
            format!("numbers: every {every}th robot step")
        };
        e.push(entry(Swatch::Note, note));
        e.push(line_entry(C_ORANGE, true, false, "EB estimate"));
    }
    if !rec.reported_targets.is_empty() {
        e.push(entry(Swatch::Cross(C_INK), "reported target"));
    }
    e.push(entry(
        Swatch::Home,
        format!("Home (radius {} m)", num(a.home_radius_mm / 1000.0, 1)),
    ));
    for (effect, label) in [
        ("punishment", "punishment radius"),
        ("reward", "reward radius"),
    ] {
        if a.objects
            .iter()
            .any(|o| o.effect == effect && o.effect_radius_mm > 0.0)
        {
            if let Some(c) = effect_color(effect) {
                e.push(entry(Swatch::Fill(c, 0.2), label));
            }
        }
    }
    let mut channels: Vec<u8> = a
        .objects
        .iter()
        .filter(|o| o.odor_range_mm.is_some())
        .filter_map(|o| o.odor)
        .collect();
    channels.sort_unstable();
    channels.dedup();
    for ch in channels {
        e.push(line_entry(
            odor_color(ch),
            true,
            false,
            format!("odor {ch} range"),
        ));
    }
    if !a.boxes.is_empty() {
        e.push(entry(Swatch::Fill(C_BOX, 1.0), "obstacle"));
    }
    if !a.objects.is_empty() {
        e.push(entry(Swatch::Heading, "Objects"));
        for o in &a.objects {
            let rgb = RGBColor(o.rgb[0], o.rgb[1], o.rgb[2]);
            e.push(entry(
                Swatch::Glyph(o.shape.clone(), rgb),
                object_summary(o),
            ));
        }
    }
    e
}

fn draw_trajectory<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let a: &ArenaSketch = &rec.arena;
    let l = MapLayout::new(rec);
    let every = label_every(rec.steps.len());
    let (title, rest) = root.split_vertically(TITLE_H);
    let (chart_col, legend_area) = rest.split_horizontally(l.chart_w);
    // Exactly the planned height, so that the metre is as long on y as on x.
    let (chart_area, _) = chart_col.split_vertically(l.chart_h);
    let scenario = if a.scenario.is_empty() {
        "episode"
    } else {
        a.scenario.as_str()
    };
    let subtitle = format!(
        "Arena {} m × {} m, {} robot steps",
        num(a.width_mm / 1000.0, 1),
        num(a.height_mm / 1000.0, 1),
        rec.steps.len()
    );
    draw_title(&title, &format!("Trajectory — {scenario}"), &subtitle)?;

    let mut chart = ChartBuilder::on(&chart_area)
        .margin(MAP_MARGIN)
        .x_label_area_size(MAP_X_AXIS)
        .y_label_area_size(Y_AXIS_W)
        .build_cartesian_2d(l.x_ticks.axis(l.x), l.y_ticks.axis(l.y))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(txt(15))
        .axis_desc_style(txt(18))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .x_label_formatter(&|v| l.x_ticks.format(*v))
        .y_label_formatter(&|v| l.y_ticks.format(*v))
        .draw()?;

    let m = |v: f64| v / 1000.0;
    // Effect areas and odor ranges first, so that everything else lies on top.
    for o in &a.objects {
        if let Some(c) = effect_color(&o.effect) {
            if o.effect_radius_mm > 0.0 {
                let circle = circle_points(m(o.x_mm), m(o.y_mm), m(o.effect_radius_mm), 120);
                let fill = clip_polygon(&circle, &l);
                if fill.len() > 2 {
                    chart.draw_series(std::iter::once(Polygon::new(fill, c.mix(0.18).filled())))?;
                }
                for run in clip_outline(&circle, &l) {
                    chart.draw_series(std::iter::once(PathElement::new(run, faint(c, 0.6, 1))))?;
                }
            }
        }
    }
    for o in &a.objects {
        if let (Some(range), Some(ch)) = (o.odor_range_mm, o.odor) {
            let circle = circle_points(m(o.x_mm), m(o.y_mm), m(range), 240);
            for run in clip_outline(&circle, &l) {
                chart.draw_series(std::iter::once(DashedPathElement::new(
                    run,
                    9,
                    6,
                    stroke(odor_color(ch), 2),
                )))?;
            }
        }
    }
    // Home.
    let (hx, hy) = (m(a.home_mm[0]), m(a.home_mm[1]));
    if a.home_radius_mm > 0.0 {
        let circle = circle_points(hx, hy, m(a.home_radius_mm), 120);
        let fill = clip_polygon(&circle, &l);
        if fill.len() > 2 {
            chart.draw_series(std::iter::once(Polygon::new(
                fill,
                C_HOME.mix(0.12).filled(),
            )))?;
        }
        for run in clip_outline(&circle, &l) {
            chart.draw_series(std::iter::once(PathElement::new(run, stroke(C_HOME, 2))))?;
        }
    }
    // Obstacles and walls.
    chart.draw_series(
        a.boxes
            .iter()
            .map(|b| Rectangle::new([(m(b[0]), m(b[1])), (m(b[2]), m(b[3]))], C_BOX.filled())),
    )?;
    chart.draw_series(a.boxes.iter().map(|b| {
        Rectangle::new(
            [(m(b[0]), m(b[1])), (m(b[2]), m(b[3]))],
            stroke(RGBColor(90, 90, 90), 1),
        )
    }))?;
    // The walls as a path: SVG rectangles ignore the stroke width.
    let (w, h) = (m(a.width_mm), m(a.height_mm));
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)],
        stroke(BLACK, 3),
    )))?;

    // Trajectories.
    let truth: Vec<(f64, f64)> = rec
        .steps
        .iter()
        .map(|s| (m(s.true_x_mm), m(s.true_y_mm)))
        .collect();
    let eb: Vec<(f64, f64)> = rec
        .steps
        .iter()
        .map(|s| (m(s.eb_world_x_mm), m(s.eb_world_y_mm)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if eb.len() > 1 {
        chart.draw_series(DashedLineSeries::new(
            eb.iter().copied(),
            10,
            6,
            stroke(C_ORANGE, 2),
        ))?;
    }
    chart.draw_series(LineSeries::new(truth.iter().copied(), stroke(C_BLUE, 2)))?;
    let r = if truth.len() > 150 { 2 } else { 4 };
    chart.draw_series(truth.iter().map(|&p| Circle::new(p, r, C_BLUE.filled())))?;
    // Home marker on the path, then the labels on top of everything drawn so far.
    draw_home_marker(root, chart.backend_coord(&(hx, hy)), 9)?;
    let last = rec.steps.len().saturating_sub(1);
    let first_at = rec.steps.first().map(|s| (s.true_x_mm, s.true_y_mm));
    for (i, s) in rec.steps.iter().enumerate() {
        if i == 0 || i == last || (s.step as usize) % every == 0 {
            // The last step's label, near the first one (a mission back at home), goes to
            // the upper left of its point, the first one's to the upper right, so that the two
            // do not print over each other (nor over "Home", below the marker).
            let near_first = i == last
                && i > 0
                && first_at.is_some_and(|(x, y)| {
                    (s.true_x_mm - x).hypot(s.true_y_mm - y) < LABEL_CLASH_MM
                });
            let (offset, h) = if near_first {
                ((-6, -5), HPos::Right)
            } else {
                ((6, -5), HPos::Left)
            };
            halo_label(
                &mut chart,
                (m(s.true_x_mm), m(s.true_y_mm)),
                &s.step.to_string(),
                offset,
                anchored(bold(13).color(&C_HOME), h, VPos::Bottom),
            )?;
        }
    }
    let below = {
        let (_, cy) = chart.backend_coord(&(hx, hy));
        let (_, by) = chart.backend_coord(&(hx, hy - m(a.home_radius_mm)));
        (by - cy).max(10) + 3
    };
    halo_label(
        &mut chart,
        (hx, hy),
        "Home",
        (0, below),
        anchored(bold(15).color(&C_HOME), HPos::Center, VPos::Top),
    )?;

    // Objects and their names.
    for o in &a.objects {
        let p = (m(o.x_mm), m(o.y_mm));
        let rgb = RGBColor(o.rgb[0], o.rgb[1], o.rgb[2]);
        draw_glyph(root, chart.backend_coord(&p), &o.shape, rgb)?;
        halo_label(
            &mut chart,
            p,
            &o.name,
            (14, -12),
            anchored(bold(17), HPos::Left, VPos::Bottom),
        )?;
    }

    // Reported targets.
    chart.draw_series(
        rec.reported_targets
            .iter()
            .map(|(_, x, y)| Cross::new((m(*x), m(*y)), 8, stroke(C_INK, 3))),
    )?;
    chart.draw_series(rec.reported_targets.iter().map(|(name, x, y)| {
        EmptyElement::at((m(*x), m(*y)))
            + Text::new(
                format!("{name} reported"),
                (10, 6),
                anchored(txt(14).color(&C_INK), HPos::Left, VPos::Top),
            )
    }))?;

    let legend = legend_area.margin(MAP_MARGIN, 10, 4, 20);
    draw_legend(&legend, &trajectory_legend(rec, every))
}

// ---------------------------------------------------------------------------------------------
// Stacked panels of neuron traces (Figs. 4, 12, 14)

/// Network steps per robot step: from the samples (100 in the paper).
fn network_steps_per_robot_step(neurons: &[NeuronSample]) -> f64 {
    let Some(first) = neurons.first() else {
        return 100.0;
    };
    let n = neurons
        .iter()
        .filter(|s| s.robot_step == first.robot_step)
        .count();
    if n > 1 { n as f64 } else { 100.0 }
}

/// `n` rows of `row_h` pixels and the last one `last_extra` taller.
fn stack_rows<DB: DrawingBackend>(area: &Area<DB>, heights: &[u32]) -> Vec<Area<DB>> {
    let mut acc = 0;
    let breaks: Vec<u32> = heights[..heights.len().saturating_sub(1)]
        .iter()
        .map(|h| {
            acc += h;
            acc
        })
        .collect();
    area.split_by_breakpoints(Vec::<u32>::new(), breaks)
}

/// Keeps at most about two points per pixel column: the minimum and maximum of each bucket,
/// in their order (so that a long trace does not make a huge SVG but looks the same).
fn decimate(pts: &[(f64, f64)], x: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 4 * buckets || x.1 <= x.0 {
        return pts.to_vec();
    }
    let width = (x.1 - x.0) / buckets as f64;
    let bucket = |p: &(f64, f64)| ((p.0 - x.0) / width).floor() as i64;
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut i = 0;
    while i < pts.len() {
        let b = bucket(&pts[i]);
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j < pts.len() && bucket(&pts[j]) == b {
            if pts[j].1 < pts[lo].1 {
                lo = j;
            }
            if pts[j].1 > pts[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (a, c) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(pts[a]);
        if c != a {
            out.push(pts[c]);
        }
        i = j;
    }
    out
}

/// One trace panel: potential (mV) over `x`, with a tick up to the top of the range at each
/// spike.
struct Trace<'a> {
    name: &'a str,
    /// A second line under the name (the behavior of a WTA neuron).
    detail: Option<String>,
    color: RGBColor,
    /// (x, v) for each sample.
    points: Vec<(f64, f64)>,
    /// x of each spike.
    spikes: Vec<f64>,
}

fn draw_trace_panel<DB: DrawingBackend>(
    row: &Area<DB>,
    trace: &Trace<'_>,
    x: (f64, f64),
    y: (f64, f64),
    bottom: bool,
    x_desc: &str,
) -> DResult<DB> {
    let (w, h) = row.dim_in_pixel();
    let (panel, name_cell) = row.split_horizontally(w - NAME_W);
    let x_ticks = Ticks::nice(x, 12, 1.0);
    let y_ticks = if y == (-90.0, 30.0) {
        Ticks {
            bold: vec![-90.0, -30.0, 30.0],
            light: vec![-60.0, 0.0],
            decimals: 0,
        }
    } else {
        Ticks::nice(y, 3, 1.0)
    };
    let mut chart = ChartBuilder::on(&panel)
        .margin_top(PANEL_GAP / 2)
        .margin_bottom(PANEL_GAP / 2)
        .margin_left(12)
        .margin_right(8)
        .x_label_area_size(if bottom { X_AXIS_H } else { 0 })
        .y_label_area_size(Y_AXIS_W)
        .build_cartesian_2d(x_ticks.axis(x), y_ticks.axis(y))?;
    let x_fmt = |v: &f64| x_ticks.format(*v);
    let y_fmt = |v: &f64| y_ticks.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc("V (mV)")
        .label_style(txt(14))
        .axis_desc_style(txt(16))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .y_label_formatter(&y_fmt)
        .x_label_formatter(&x_fmt);
    if bottom {
        mesh.x_desc(x_desc);
    }
    mesh.draw()?;
    let clamp = |v: f64| v.clamp(y.0, y.1);
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    let pts: Vec<(f64, f64)> = decimate(&trace.points, x, pw as usize)
        .into_iter()
        .map(|(px, v)| (px, clamp(v)))
        .collect();
    chart.draw_series(LineSeries::new(pts, stroke(trace.color, 1)))?;
    let values: std::collections::HashMap<u64, f64> = trace
        .points
        .iter()
        .map(|&(px, v)| (px.to_bits(), clamp(v)))
        .collect();
    chart.draw_series(trace.spikes.iter().map(|&sx| {
        let from = values.get(&sx.to_bits()).copied().unwrap_or(y.0);
        PathElement::new(vec![(sx, from), (sx, y.1)], stroke(trace.color, 1))
    }))?;
    // Name, centred on the plot rows (not on the x axis labels of the bottom panel).
    let gap = PANEL_GAP as i32 / 2;
    let plot_h = h as i32 - 2 * gap - if bottom { X_AXIS_H as i32 } else { 0 };
    let mid = gap + plot_h / 2;
    let (name_y, spikes_y) = if trace.detail.is_some() {
        (mid - 21, mid + 21)
    } else {
        (mid - 10, mid + 12)
    };
    let max_w = NAME_W as i32 - 20;
    let style = anchored(bold(17).color(&trace.color), HPos::Left, VPos::Center);
    let name = fit(&name_cell, trace.name, &style, max_w);
    name_cell.draw(&Text::new(name, (14, name_y), style))?;
    if let Some(detail) = &trace.detail {
        let style = anchored(bold(15).color(&trace.color), HPos::Left, VPos::Center);
        let detail = fit(&name_cell, detail, &style, max_w);
        name_cell.draw(&Text::new(detail, (14, mid), style))?;
    }
    let n = trace.spikes.len();
    name_cell.draw(&Text::new(
        format!("{n} spike{}", if n == 1 { "" } else { "s" }),
        (14, spikes_y),
        anchored(txt(14).color(&C_INK), HPos::Left, VPos::Center),
    ))?;
    Ok(())
}

/// `text`, shortened with an ellipsis until it is at most `max_w` pixels wide.
fn fit<DB: DrawingBackend>(
    area: &Area<DB>,
    text: &str,
    style: &TextStyle<'_>,
    max_w: i32,
) -> String {
    let wide = |t: &str| {
        area.estimate_text_size(t, style)
            .is_ok_and(|(w, _)| w as i32 > max_w)
    };
    if !wide(text) {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let t: String = chars.iter().collect::<String>() + "…";
        if !wide(&t) {
            return t;
        }
    }
    "…".to_string()
}

fn potential_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((-90.0f64, 30.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    // Only widen for values well out of the paper's −90..30 mV (e.g. a different model).
    let lo = if lo < -120.0 { lo.floor() } else { -90.0 };
    let hi = if hi > 60.0 { hi.ceil() } else { 30.0 };
    (lo, hi)
}

fn draw_mb_potentials<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let ns = &rec.neurons;
    let per = network_steps_per_robot_step(ns);
    let xs: Vec<f64> = ns.iter().map(|s| f64::from(s.network_step) / per).collect();
    let x = (
        (f64::from(ns[0].network_step) - 1.0) / per,
        xs[xs.len() - 1].max(f64::from(ns[0].network_step) / per + 1.0),
    );
    let y = potential_range(ns.iter().flat_map(|s| s.mb_v));
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(&title, "Mushroom bodies: membrane potentials", "")?;
    draw_legend_row(
        &title,
        62,
        &[
            line_entry(C_INK, false, false, "membrane potential"),
            entry(Swatch::Tick(C_INK), "spike"),
            entry(
                Swatch::Note,
                format!("{} network steps per robot step", num(per, 0)),
            ),
        ],
    )?;
    let rows = stack_rows(
        &body,
        &[
            MB_ROW_H,
            MB_ROW_H,
            MB_ROW_H,
            MB_ROW_H,
            MB_ROW_H,
            MB_ROW_H + X_AXIS_H,
        ],
    );
    for (k, row) in rows.iter().enumerate() {
        let trace = Trace {
            name: MB_NAMES[k],
            detail: None,
            color: MB_COLORS[k],
            points: xs.iter().zip(ns).map(|(&t, s)| (t, s.mb_v[k])).collect(),
            spikes: xs
                .iter()
                .zip(ns)
                .filter(|(_, s)| s.mb_spiked[k])
                .map(|(&t, _)| t)
                .collect(),
        };
        draw_trace_panel(row, &trace, x, y, k == 5, "robot step")?;
    }
    Ok(())
}

fn wta_count(neurons: &[NeuronSample]) -> usize {
    neurons.iter().map(|n| n.bsn_wta_v.len()).max().unwrap_or(0)
}

/// A name for each WTA neuron (`selected` is its 0-based index): the behavior the steps it
/// won report most often (the BSN's own decisions first).
fn behavior_names(steps: &[StepRecord], n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            let won = |bsn_only: bool| {
                let mut counts: Vec<(&str, usize)> = Vec::new();
                for s in steps
                    .iter()
                    .filter(|s| s.selected == Some(i as u8) && (!bsn_only || s.reason == "Bsn"))
                {
                    match counts.iter_mut().find(|(b, _)| *b == s.behavior) {
                        Some((_, c)) => *c += 1,
                        None => counts.push((s.behavior.as_str(), 1)),
                    }
                }
                counts
                    .into_iter()
                    .max_by_key(|&(_, c)| c)
                    .map(|(b, _)| b.to_string())
            };
            won(true)
                .or_else(|| won(false))
                .unwrap_or_else(|| format!("behavior {}", i + 1))
        })
        .collect()
}

fn draw_bsn<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let ns = &rec.neurons;
    let n = wta_count(ns);
    let per = network_steps_per_robot_step(ns);
    let xs: Vec<f64> = ns.iter().map(|s| f64::from(s.network_step)).collect();
    let x = (xs[0] - 1.0, xs[xs.len() - 1].max(xs[0]));
    let y = potential_range(ns.iter().flat_map(|s| s.bsn_wta_v.iter().copied()));
    let names = behavior_names(&rec.steps, n);
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(&title, "Behavior selection network: WTA layer", "")?;
    draw_legend_row(
        &title,
        62,
        &[
            line_entry(C_INK, false, false, "membrane potential"),
            entry(Swatch::Tick(C_INK), "spike"),
            line_entry(C_INK, false, false, "selected behavior (bottom)").with_width(3),
        ],
    )?;
    let mut heights = vec![BSN_ROW_H; n];
    heights.push(BSN_SEL_H + X_AXIS_H);
    let rows = stack_rows(&body, &heights);
    for (k, row) in rows.iter().take(n).enumerate() {
        let name = format!("WTA {}", k + 1);
        let trace = Trace {
            name: &name,
            detail: Some(names[k].clone()),
            color: PALETTE[k % PALETTE.len()],
            points: xs
                .iter()
                .zip(ns)
                .filter_map(|(&t, s)| s.bsn_wta_v.get(k).map(|&v| (t, v)))
                .collect(),
            spikes: xs
                .iter()
                .zip(ns)
                .filter(|(_, s)| s.bsn_wta_spiked.get(k).copied().unwrap_or(false))
                .map(|(&t, _)| t)
                .collect(),
        };
        draw_trace_panel(row, &trace, x, y, false, "")?;
    }

    // The selected behavior as a step function over the same network steps.
    let row = &rows[n];
    let (w, h) = row.dim_in_pixel();
    let (panel, name_cell) = row.split_horizontally(w - NAME_W);
    let x_ticks = Ticks::nice(x, 12, 1.0);
    let mut chart: ChartContext<'_, DB, Cartesian2d<Axis, RangedCoordi32>> =
        ChartBuilder::on(&panel)
            .margin_top(14)
            .margin_bottom(6)
            .margin_left(12)
            .margin_right(8)
            .x_label_area_size(X_AXIS_H)
            .y_label_area_size(Y_AXIS_W)
            .build_cartesian_2d(x_ticks.axis(x), 0..(n as i32 + 1))?;
    let label_names = names.clone();
    chart
        .configure_mesh()
        .x_desc("network step")
        .y_desc("selected")
        .label_style(txt(14))
        .axis_desc_style(txt(16))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .y_labels(n + 2)
        .x_label_formatter(&|v| x_ticks.format(*v))
        .y_label_formatter(&move |v| match *v {
            0 => "none".to_string(),
            i if i >= 1 && (i as usize) <= label_names.len() => i.to_string(),
            _ => String::new(),
        })
        .draw()?;
    // Corners only: collinear runs make plotters' thick-line polygons ragged.
    let mut path: Vec<(f64, i32)> = Vec::new();
    let mut end = None;
    for s in &rec.steps {
        // Shown 1-based, 0 for none.
        let k = s.selected.map_or(0, |j| i32::from(j) + 1).min(n as i32 + 1);
        let t0 = ((f64::from(s.step) - 1.0) * per).max(x.0);
        let t1 = (f64::from(s.step) * per).min(x.1);
        if t1 <= t0 {
            continue;
        }
        match path.last() {
            None => path.push((t0, k)),
            Some(&(_, prev)) if prev != k => {
                path.push((t0, prev));
                path.push((t0, k));
            }
            Some(_) => {}
        }
        end = Some((t1, k));
    }
    path.extend(end);
    chart.draw_series(LineSeries::new(path, stroke(C_INK, 3)))?;
    for (i, name) in names.iter().enumerate() {
        let (_, py) = chart.backend_coord(&(x.0, i as i32 + 1));
        let (_, top) = row.get_base_pixel();
        let style = anchored(
            bold(15).color(&PALETTE[i % PALETTE.len()]),
            HPos::Left,
            VPos::Center,
        );
        let label = fit(
            &name_cell,
            &format!("{} = {}", i + 1, name),
            &style,
            NAME_W as i32 - 20,
        );
        name_cell.draw(&Text::new(label, (14, py - top), style))?;
    }
    let _ = h;
    Ok(())
}

impl Entry {
    fn with_width(mut self, w: u32) -> Self {
        if let Swatch::Line { width, .. } = &mut self.swatch {
            *width = w;
        }
        self
    }
}

// ---------------------------------------------------------------------------------------------
// Series over robot steps (Figs. 5, 8, 9, 15, 16)

fn step_range(steps: &[StepRecord]) -> (f64, f64) {
    let first = f64::from(steps[0].step);
    let last = f64::from(steps[steps.len() - 1].step);
    (first - 1.0, last.max(first) + 1.0)
}

/// Values' range, padded by 8 % and containing `always`.
fn value_range(values: impl Iterator<Item = f64>, always: &[f64]) -> (f64, f64) {
    let (lo, hi) = values
        .chain(always.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
    (lo - 0.08 * span, hi + 0.08 * span)
}

fn xy_chart<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    x: (f64, f64),
    y: (f64, f64),
    y_ticks: &Ticks,
    (x_desc, y_desc): (&str, &str),
    bottom: bool,
) -> Result<XyChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let x_ticks = Ticks::nice(x, 12, 1.0);
    let mut chart = ChartBuilder::on(area)
        .margin_top(10)
        .margin_bottom(8)
        .margin_left(12)
        .margin_right(16)
        .x_label_area_size(if bottom { X_AXIS_H } else { 0 })
        .y_label_area_size(Y_AXIS_W + 8)
        .build_cartesian_2d(x_ticks.axis(x), y_ticks.axis(y))?;
    let x_fmt = |v: &f64| x_ticks.format(*v);
    let y_fmt = |v: &f64| y_ticks.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc)
        .label_style(txt(15))
        .axis_desc_style(txt(17))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    if bottom {
        mesh.x_desc(x_desc);
    }
    mesh.draw()?;
    Ok(chart)
}

fn with_markers(n: usize) -> bool {
    n <= 120
}

fn draw_series_line<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    pts: &[(f64, f64)],
    color: RGBColor,
    width: u32,
    dashed: bool,
    markers: bool,
) -> DResult<DB> {
    let finite: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let pts = &finite;
    if dashed {
        chart.draw_series(DashedLineSeries::new(
            pts.iter().copied(),
            10,
            6,
            stroke(color, width),
        ))?;
    } else {
        chart.draw_series(LineSeries::new(pts.iter().copied(), stroke(color, width)))?;
    }
    if markers {
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    Ok(())
}

fn split_legend<DB: DrawingBackend>(body: &Area<DB>) -> (Area<DB>, Area<DB>) {
    let (w, _) = body.dim_in_pixel();
    let (chart, legend) = body.split_horizontally(w - LEGEND_W);
    (chart, legend.margin(10, 10, 4, 16))
}

fn draw_weights<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let steps = &rec.steps;
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(
        &title,
        "Mushroom bodies: plastic synaptic weights (STDP)",
        "weights after each robot step",
    )?;
    let (area, legend) = split_legend(&body);
    let x = step_range(steps);
    let y = value_range(
        steps
            .iter()
            .flat_map(|s| s.weights.iter().flatten().copied()),
        &[0.0],
    );
    let mut chart = xy_chart(
        &area,
        x,
        y,
        &Ticks::nice(y, 8, 0.0),
        ("robot step", "synaptic weight"),
        true,
    )?;
    // Escape weights solid, approach weights dashed (they often lie on top of each other);
    // Odor1→Escape, the one the paper follows (Fig. 15), drawn last and thickest.
    let series = [
        (0, 0, "Odor1→Escape", C_RED, 3),
        (0, 1, "Odor1→Approach", C_GREEN, 2),
        (1, 0, "Odor2→Escape", C_PURPLE, 2),
        (1, 1, "Odor2→Approach", C_BLUE, 2),
    ];
    let markers = with_markers(steps.len());
    let points = |o: usize, b: usize| -> Vec<(f64, f64)> {
        steps
            .iter()
            .map(|s| (f64::from(s.step), s.weights[o][b]))
            .collect()
    };
    for &(o, b, _, color, width) in series.iter().rev() {
        draw_series_line(&mut chart, &points(o, b), color, width, b == 1, markers)?;
    }
    let mut entries = Vec::new();
    for (_, b, label, color, width) in series {
        entries.push(line_entry(color, b == 1, markers, label).with_width(width));
    }
    let last = &steps[steps.len() - 1];
    entries.push(entry(Swatch::Heading, format!("After step {}", last.step)));
    for (o, b, label, _, _) in series {
        entries.push(entry(
            Swatch::Note,
            format!("{label}: {}", num(last.weights[o][b], 3)),
        ));
    }
    draw_legend(&legend, &entries)
}

/// The punishment value of the remembered feature value nearest `v` within ±30 (circular for
/// the hue, feature 0), or 0 when none is remembered.
fn watched_pv(step: &StepRecord, k: usize, v: i32) -> f64 {
    let Some(values) = step.fb_values.get(k) else {
        return 0.0;
    };
    let dist = |a: i32| {
        let d = (a - v).abs();
        if k == 0 {
            d.rem_euclid(360).min(360 - d.rem_euclid(360))
        } else {
            d
        }
    };
    values
        .iter()
        .filter(|(a, _)| dist(*a) <= 30)
        .min_by_key(|(a, _)| dist(*a))
        .map_or(0.0, |&(_, pv)| pv)
}

/// The escape threshold of a feature's punishment value (paper §IV-B).
const PV_THRESHOLD: f64 = 2.0;

fn draw_punishment_values<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let steps = &rec.steps;
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(
        &title,
        "Fan-shaped body: punishment values of features",
        "above the threshold the robot escapes from an object with that feature",
    )?;
    let (area, legend) = split_legend(&body);
    let series: Vec<(String, Vec<(f64, f64)>)> = rec
        .watched_pvs
        .iter()
        .map(|(label, k, v)| {
            let pts = steps
                .iter()
                .map(|s| (f64::from(s.step), watched_pv(s, *k, *v)))
                .collect();
            (label.clone(), pts)
        })
        .collect();
    let x = step_range(steps);
    let (y0, y1) = value_range(
        series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)),
        &[0.0, PV_THRESHOLD + 1.0],
    );
    let mut chart = xy_chart(
        &area,
        x,
        (y0, y1),
        &Ticks::nice((y0, y1), 8, 0.0),
        ("robot step", "punishment value"),
        true,
    )?;
    chart.draw_series(DashedLineSeries::new(
        [(x.0, PV_THRESHOLD), (x.1, PV_THRESHOLD)],
        12,
        7,
        stroke(C_INK, 2),
    ))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((x.1, PV_THRESHOLD))
            + Text::new(
                "threshold",
                (-8, -5),
                anchored(txt(15).color(&C_INK), HPos::Right, VPos::Bottom),
            ),
    ))?;
    let markers = with_markers(steps.len());
    let mut entries = Vec::new();
    for (i, (label, pts)) in series.iter().enumerate() {
        let color = [C_RED, C_BLUE, C_GREEN, C_PURPLE, C_ORANGE, C_BROWN][i % 6];
        draw_series_line(&mut chart, pts, color, 2, false, markers)?;
        entries.push(line_entry(color, false, markers, label.clone()));
    }
    entries.push(line_entry(
        C_INK,
        true,
        false,
        format!("threshold ({})", num(PV_THRESHOLD, 0)),
    ));
    draw_legend(&legend, &entries)
}

/// Splits a series of angles where it wraps around ±180°.
fn unwrap_runs(pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for &p in pts {
        match runs.last_mut() {
            Some(run) if (run[run.len() - 1].1 - p.1).abs() <= 180.0 => run.push(p),
            _ => runs.push(vec![p]),
        }
    }
    runs
}

fn draw_eb_estimate<DB: DrawingBackend>(root: &Area<DB>, rec: &Recording) -> DResult<DB> {
    let steps = &rec.steps;
    let last = &steps[steps.len() - 1];
    let (title, body) = root.split_vertically(TITLE_H);
    draw_title(
        &title,
        "Ellipsoid body: position relative to Home",
        &format!(
            "step {}: EB estimate r = {} mm, ν = {}°   (true r = {} mm, ν = {}°)",
            last.step,
            num(last.eb_r_mm, 0),
            num(last.eb_nu_deg, 2),
            num(last.true_r_mm, 0),
            num(last.true_nu_deg, 2),
        ),
    )?;
    let (area, legend) = split_legend(&body);
    let (w, h) = area.dim_in_pixel();
    let _ = w;
    let top_h = (h - X_AXIS_H) / 2;
    let (top, bottom) = area.split_vertically(top_h);
    let x = step_range(steps);
    let markers = with_markers(steps.len());

    let pts = |f: fn(&StepRecord) -> f64| -> Vec<(f64, f64)> {
        steps.iter().map(|s| (f64::from(s.step), f(s))).collect()
    };
    let true_r = pts(|s| s.true_r_mm);
    let eb_r = pts(|s| s.eb_r_mm);
    let y = value_range(true_r.iter().chain(&eb_r).map(|p| p.1), &[0.0]);
    let mut chart = xy_chart(
        &top,
        x,
        (y.0.max(-0.02 * y.1), y.1),
        &Ticks::nice(y, 8, 1.0),
        ("", "r (mm)"),
        false,
    )?;
    draw_series_line(&mut chart, &true_r, C_BLUE, 2, false, markers)?;
    draw_series_line(&mut chart, &eb_r, C_ORANGE, 2, true, markers)?;
    annotate_last(
        &mut chart,
        eb_r[eb_r.len() - 1],
        &format!("r = {} mm", num(last.eb_r_mm, 0)),
    )?;

    let true_nu = pts(|s| s.true_nu_deg);
    let eb_nu = pts(|s| s.eb_nu_deg);
    let mut chart = xy_chart(
        &bottom,
        x,
        (-195.0, 195.0),
        &Ticks::every((-195.0, 195.0), 90.0, 0),
        ("robot step", "ν (degrees)"),
        true,
    )?;
    for run in unwrap_runs(&true_nu) {
        draw_series_line(&mut chart, &run, C_BLUE, 2, false, markers)?;
    }
    for run in unwrap_runs(&eb_nu) {
        draw_series_line(&mut chart, &run, C_ORANGE, 2, true, markers)?;
    }
    annotate_last(
        &mut chart,
        eb_nu[eb_nu.len() - 1],
        &format!("ν = {}°", num(last.eb_nu_deg, 2)),
    )?;

    let entries = vec![
        line_entry(C_BLUE, false, markers, "true"),
        line_entry(C_ORANGE, true, markers, "EB estimate"),
        entry(Swatch::Heading, format!("Step {}", last.step)),
        entry(
            Swatch::Note,
            format!(
                "EB: r = {} mm, ν = {}°",
                num(last.eb_r_mm, 0),
                num(last.eb_nu_deg, 2)
            ),
        ),
        entry(
            Swatch::Note,
            format!(
                "true: r = {} mm, ν = {}°",
                num(last.true_r_mm, 0),
                num(last.true_nu_deg, 2)
            ),
        ),
        entry(
            Swatch::Note,
            format!("error: Δr = {} mm", num(last.eb_r_mm - last.true_r_mm, 0)),
        ),
    ];
    draw_legend(&legend, &entries)
}

/// `text` at pixel offset `offset` from the data point `p`, on a white halo so that it stays
/// legible over lines.
fn halo_label<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    p: (f64, f64),
    text: &str,
    offset: (i32, i32),
    style: TextStyle<'_>,
) -> DResult<DB> {
    let halo = style.color(&WHITE);
    for (dx, dy) in [
        (-1, -1),
        (1, -1),
        (-1, 1),
        (1, 1),
        (0, 2),
        (0, -2),
        (2, 0),
        (-2, 0),
    ] {
        chart.draw_series(std::iter::once(
            EmptyElement::at(p)
                + Text::new(
                    text.to_string(),
                    (offset.0 + dx, offset.1 + dy),
                    halo.clone(),
                ),
        ))?;
    }
    chart.draw_series(std::iter::once(
        EmptyElement::at(p) + Text::new(text.to_string(), offset, style),
    ))?;
    Ok(())
}

/// A label at the last point of a series, left of it.
fn annotate_last<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    p: (f64, f64),
    label: &str,
) -> DResult<DB> {
    chart.draw_series(std::iter::once(Circle::new(p, 6, stroke(C_INK, 2))))?;
    halo_label(
        chart,
        p,
        label,
        (-10, -10),
        anchored(bold(16).color(&C_INK), HPos::Right, VPos::Bottom),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::record::{ArenaSketch, NeuronSample, ObjectSketch, StepRecord};

    fn step(i: u32) -> StepRecord {
        let t = f64::from(i);
        StepRecord {
            step: i,
            true_x_mm: 1000.0 + 300.0 * t,
            true_y_mm: 1000.0 + 200.0 * t,
            true_heading_deg: 30.0,
            odom_x_mm: 0,
            odom_y_mm: 0,
            odom_heading_deg: 0.0,
            true_r_mm: 360.0 * t,
            true_nu_deg: 170.0 + 5.0 * t,
            eb_r_mm: 370.0 * t,
            eb_nu_deg: -175.0 + 5.0 * t,
            eb_world_x_mm: 1010.0 + 310.0 * t,
            eb_world_y_mm: 990.0 + 190.0 * t,
            odor: [0.0, 0.0],
            punishment: 0.0,
            reward: 0.0,
            battery: 1.0,
            detections: 0,
            behavior: "Explore".into(),
            mb_reaction: "None".into(),
            reason: "Bsn".into(),
            turn_deg: 0.0,
            forward_mm: 300,
            collided: false,
            mb_spikes: [0; 6],
            weights: [[0.05, 0.05], [0.05, 0.05 + 0.01 * t]],
            fb_values: vec![
                vec![(118, t)],
                vec![],
                vec![],
                vec![],
                vec![(200, 0.5)],
                vec![],
            ],
            drives: vec![1.0, 0.0],
            selected: Some(u8::from(i > 3)),
            bsn_spikes: vec![0, 0],
            digest: 0,
        }
    }

    fn recording(n: u32) -> Recording {
        let neurons = (1..=n * 100)
            .map(|k| NeuronSample {
                robot_step: (k - 1) / 100 + 1,
                network_step: k,
                mb_v: [-65.0; 6],
                mb_spiked: [k % 37 == 0; 6],
                bsn_input_v: vec![-65.0, -65.0],
                bsn_wta_v: vec![-65.0, -70.0],
                bsn_wta_spiked: vec![k % 50 == 0, false],
            })
            .collect();
        Recording {
            arena: ArenaSketch {
                scenario: "test".into(),
                width_mm: 8000.0,
                height_mm: 4000.0,
                boxes: vec![[3000.0, 3000.0, 3500.0, 3500.0]],
                objects: vec![ObjectSketch {
                    name: "S1".into(),
                    x_mm: 7000.0,
                    y_mm: 3500.0,
                    rgb: [0, 0, 255],
                    shape: "T".into(),
                    odor: Some(1),
                    odor_range_mm: Some(3000.0),
                    effect: "punishment".into(),
                    effect_radius_mm: 1000.0,
                    visible: true,
                    target: true,
                }],
                home_mm: [1000.0, 1000.0],
                home_radius_mm: 400.0,
                vision_range_mm: 2500.0,
            },
            steps: (1..=n).map(step).collect(),
            neurons,
            reported_targets: vec![("S1".into(), 6900.0, 3400.0)],
            watched_pvs: vec![("hue blue".into(), 0, 120), ("wideness".into(), 4, 200)],
        }
    }

    fn names(paths: &[PathBuf]) -> Vec<String> {
        paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn writes_every_figure_as_svg_and_png() {
        let dir = std::env::temp_dir().join(format!("flybrain-figures-{}", std::process::id()));
        let paths = write_figures(&recording(5), &dir).unwrap();
        let expected: Vec<String> = Figure::ALL
            .iter()
            .flat_map(|f| [format!("{}.svg", f.name()), format!("{}.png", f.name())])
            .collect();
        assert_eq!(names(&paths), expected);
        for p in &paths {
            assert!(
                std::fs::metadata(p).unwrap().len() > 1000,
                "{}",
                p.display()
            );
        }
        let svg = std::fs::read_to_string(dir.join("weights.svg")).unwrap();
        assert!(svg.contains("Odor1→Escape"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn skips_figures_without_data() {
        let mut rec = recording(1);
        rec.neurons.clear();
        rec.watched_pvs.clear();
        rec.arena.width_mm = 0.0;
        let dir = std::env::temp_dir().join(format!("flybrain-figures-s-{}", std::process::id()));
        let paths = write_figures(&rec, &dir).unwrap();
        assert_eq!(
            names(&paths),
            [
                "weights.svg",
                "weights.png",
                "eb_estimate.svg",
                "eb_estimate.png"
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bad_directory_names_the_file() {
        let file = std::env::temp_dir().join(format!("flybrain-figures-f-{}", std::process::id()));
        std::fs::write(&file, b"not a directory").unwrap();
        let err = write_figures(&recording(2), &file).unwrap_err();
        assert!(err.to_string().contains(&*file.to_string_lossy()), "{err}");
        std::fs::remove_file(&file).unwrap();
    }

    #[test]
    fn watched_pvs_match_within_30_and_wrap_the_hue() {
        let mut s = step(1);
        s.fb_values[0] = vec![(350, 3.0), (120, 1.0)];
        assert_eq!(watched_pv(&s, 0, 10), 3.0);
        assert_eq!(watched_pv(&s, 0, 140), 1.0);
        assert_eq!(watched_pv(&s, 0, 200), 0.0);
        assert_eq!(watched_pv(&s, 9, 200), 0.0);
    }

    #[test]
    fn numbers_use_a_real_minus() {
        assert_eq!(num(-12.234, 2), "\u{2212}12.23");
        assert_eq!(num(5730.0, 0), "5730");
        assert_eq!(num(-0.001, 1), "0.0");
    }

    #[test]
    fn step_labels_thin_out() {
        assert_eq!(label_every(30), 1);
        assert_eq!(label_every(60), 5);
        assert_eq!(label_every(200), 10);
        assert!(label_every(1000) >= 30);
    }

    #[test]
    fn angles_split_at_the_wrap() {
        let runs = unwrap_runs(&[(1.0, 170.0), (2.0, 179.0), (3.0, -178.0), (4.0, -170.0)]);
        assert_eq!(runs.len(), 2);
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (f64::from(i) / 100.0, if i == 5_000 { 30.0 } else { -65.0 }))
            .collect();
        let d = decimate(&pts, (0.0, 100.0), 100);
        assert!(d.len() <= 202);
        assert!(d.iter().any(|p| p.1 == 30.0));
    }
}
