#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
//! `simulate --plot` draws the paper's Figure 1: two panels, a legend, axis
//! titles, regions coloured by role. The SVG is parsed and rendered with
//! resvg; the test looks at the pixels of both panels.

use assert_cmd::Command;
use resvg::{tiny_skia, usvg};

#[test]
fn the_case_study_figure_renders_with_both_panels_and_a_legend() {
    let fig = std::env::temp_dir().join(format!("missionc-plot-{}.svg", std::process::id()));
    Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["simulate", "examples/case_study.mission", "--plot"])
        .arg(&fig)
        .assert()
        .success();
    let svg = std::fs::read_to_string(&fig).unwrap();
    std::fs::remove_file(&fig).unwrap();
    for text in [
        "(a) workspace and initial plans",
        "(b) trajectories",
        "ag1 initial plan",
        "ag2 initial plan",
        "ag1 trajectory",
        "ag2 trajectory",
        "forbidden (hard)",
        "avoided (soft)",
        "target of ag1",
        "start of ag2",
        "chance to act (every 0.015)",
        "x₁",
        "x₂",
    ] {
        assert!(svg.contains(text), "no `{text}` in the figure");
    }
    let tree = usvg::Tree::from_str(&svg, &usvg::Options::default()).unwrap();
    let size = tree.size().to_int_size();
    assert_eq!((size.width(), size.height()), (1800, 900));
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    // Forbidden regions (red, half transparent over white) and the agents'
    // lines (orange, magenta) appear in each half.
    let px = |x: u32, y: u32| {
        let p = pixmap.pixel(x, y).unwrap();
        (p.red(), p.green(), p.blue())
    };
    let count = |x0: u32, x1: u32, pred: &dyn Fn((u8, u8, u8)) -> bool| {
        (x0..x1)
            .flat_map(|x| (0..900).map(move |y| (x, y)))
            .filter(|&(x, y)| pred(px(x, y)))
            .count()
    };
    let reddish = |(r, g, b): (u8, u8, u8)| r > 200 && g < 170 && b < 160 && g > 100;
    let magenta = |(r, g, b): (u8, u8, u8)| r > 170 && g < 40 && b > 170;
    let orange = |(r, g, b): (u8, u8, u8)| r > 200 && (100..150).contains(&g) && b < 60;
    for (x0, x1) in [(0, 900), (900, 1800)] {
        assert!(
            count(x0, x1, &reddish) > 10_000,
            "no forbidden regions in {x0}..{x1}"
        );
        assert!(
            count(x0, x1, &magenta) > 200,
            "no magenta line in {x0}..{x1}"
        );
        assert!(count(x0, x1, &orange) > 200, "no orange line in {x0}..{x1}");
    }
}
