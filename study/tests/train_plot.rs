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
