//! The shared PNG line-chart helper.
use study::plot::{Figure, Layout, LegendPosition, Panel, Series};

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn draws_two_panels_with_several_series_into_a_png() {
    let dir = std::env::temp_dir().join(format!("harness-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sine: Vec<(f64, f64)> = (0..400)
        .map(|k| (k as f64 * 0.01, (k as f64 * 0.01).sin()))
        .collect();
    let cosine: Vec<(f64, f64)> = sine.iter().map(|&(t, _)| (t, t.cos())).collect();
    let mut gap = cosine.clone();
    gap[200].1 = f64::NAN; // breaks the line, does not fail
    let fig = Figure::new("test figure")
        .panel(
            Panel::new("time [s]", "value [-]")
                .title("first")
                .series(Series::line("sin", sine.clone()))
                .series(Series::line("cos", gap).dashed())
                .legend(LegendPosition::LowerLeft),
        )
        .panel(
            Panel::new("sin", "cos")
                .series(
                    Series::line(
                        "phase",
                        sine.iter().zip(&cosine).map(|(a, b)| (a.1, b.1)).collect(),
                    )
                    .color((200, 0, 0)),
                )
                .x_range(-1.5, 1.5)
                .y_range(-1.5, 1.5),
        );
    let path = dir.join("two_panels.png");
    fig.save_png(&path).unwrap();
    assert_eq!(png_size(&path), (1800, 640));
    let rows = fig.clone().layout(Layout::Rows).size(800, 900);
    let path2 = dir.join("rows.png");
    rows.save_png(&path2).unwrap();
    assert_eq!(png_size(&path2), (800, 900));
}

#[test]
fn a_figure_without_panels_is_an_error_naming_the_file() {
    let e = Figure::new("empty")
        .save_png(std::path::Path::new("/tmp/never-written.png"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("never-written.png") && e.contains("no panels"),
        "{e}"
    );
}

/// The title of the report's Table 3 figure, which ran off both edges of its 1000 px
/// image when titles were set on one line at a fixed size.
const LONG_TITLE: &str = "Table 3 runs: adaptive vs hmpc vs pi, 300 kg, no delay, setpoint 0 / +50 mm at 5 s / 0 at 13 s";

fn two_rows(title: &str, panel_title: &str) -> Figure {
    let line: Vec<(f64, f64)> = (0..50).map(|k| (k as f64, (k % 7) as f64)).collect();
    Figure::new(title)
        .layout(Layout::Rows)
        .panel(
            Panel::new("time [s]", "x [-]")
                .title(panel_title)
                .series(Series::line("a", line.clone())),
        )
        .panel(Panel::new("time [s]", "y [-]").series(Series::line("b", line)))
}

/// Whether any pixel of columns `cols` in rows `rows` is darker than light grey.
fn ink(rgb: &[u8], width: u32, rows: std::ops::Range<u32>, cols: std::ops::Range<u32>) -> bool {
    rows.flat_map(|y| cols.clone().map(move |x| (x, y)))
        .any(|(x, y)| {
            let i = 3 * (y as usize * width as usize + x as usize);
            rgb[i..i + 3].iter().any(|&c| c < 200)
        })
}

#[test]
fn long_titles_wrap_or_shrink_to_fit_the_image_and_keep_every_word() {
    for (title, width) in [
        (LONG_TITLE, 1000),
        (LONG_TITLE, 400),
        ("Fig. 3: damper force, held-out stroke 15 mm at 0.75 Hz around +20 mm, 0 A (smooth_hysteretic bench)", 1800),
        ("a_single_identifier_far_too_long_for_a_narrow_image_without_any_space", 300),
    ] {
        let fig = two_rows(title, "").size(width, 900);
        let layout = fig.title_layout(width).unwrap();
        assert!(layout.available < width, "{title}: {layout:?}");
        for (line, (w, _)) in layout.lines.iter().zip(&layout.line_sizes) {
            assert!(
                *w <= layout.available,
                "{title} at {width} px: line '{line}' is {w} px wide, {} px available",
                layout.available
            );
        }
        // Nothing dropped: the lines put back together are the title (a word broken
        // between lines only loses the break).
        let joined: String = layout.lines.concat().split_whitespace().collect();
        let original: String = title.split_whitespace().collect();
        assert_eq!(joined, original, "{layout:?}");
    }
    // The short title keeps its size and one line.
    let short = two_rows("test figure", "").title_layout(1000).unwrap();
    assert_eq!((short.lines.len(), short.font_size), (1, 28));
    // Table 3's title at 1000 px: two lines at the full size, broken after a comma
    // rather than inside "at 5 s".
    let t3 = two_rows(LONG_TITLE, "").title_layout(1000).unwrap();
    assert_eq!((t3.lines.len(), t3.font_size), (2, 28), "{t3:?}");
    assert!(t3.lines[0].ends_with(','), "{t3:?}");
    assert!(t3.lines[1].ends_with("at 5 s / 0 at 13 s"), "{t3:?}");
}

#[test]
fn titles_leave_the_image_edges_blank() {
    // Drawn pixels, not the layout's own measurements: text running off an edge leaves
    // ink in the outermost columns. The panels keep a 16 px margin, so the outer 6
    // columns hold nothing else.
    for (title, width) in [(LONG_TITLE, 1000), (LONG_TITLE, 420), ("x", 1000)] {
        let fig = two_rows(title, LONG_TITLE).size(width, 900);
        let (rgb, (w, h)) = fig.render_rgb().unwrap();
        assert_eq!((w, h), (width, 900));
        assert!(
            !ink(&rgb, w, 0..h, 0..6),
            "{title} at {width} px: ink at the left edge"
        );
        assert!(
            !ink(&rgb, w, 0..h, w - 6..w),
            "{title} at {width} px: ink at the right edge"
        );
        // The title is drawn in the top band.
        assert!(
            ink(&rgb, w, 0..40, 0..w),
            "{title} at {width} px: no title drawn"
        );
    }
    // The check can fail: a line wider than the image, drawn as plotters' own one-line
    // title did, leaves ink at the edge.
    let (rgb, (w, h)) = {
        use plotters::prelude::*;
        let (w, h) = (1000u32, 200u32);
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            // Registers the font through the helper first.
            two_rows("x", "").render_rgb().unwrap();
            root.titled(LONG_TITLE, ("sans-serif", 28)).unwrap();
            root.present().unwrap();
        }
        (rgb, (w, h))
    };
    // (plotters drops whole glyphs that would start left of the image, so a centred
    // line shows its overflow as ink at the right edge and missing glyphs at the left.)
    assert!(ink(&rgb, w, 0..h, w - 6..w));
}
