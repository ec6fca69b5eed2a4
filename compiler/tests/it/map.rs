#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `map` items: a ROS `map_server` map made here (a PGM written byte by byte
//! and its YAML) loads into the cells and labels an independent reading of
//! the same pixels gives, plans, and every way the files can be wrong is an
//! M0317 on the map's `file`.

use missionc_compiler::model::{CheckedMission, Prop};
use missionc_compiler::{check_cached_files, Checked, ModelCache, Options};
use missionc_diagnostics::Code;
use std::collections::HashMap;

const W: usize = 13;
const H: usize = 9;

/// Pixel (x, y), y = 0 the top row: a border wall, a wall at x = 6 with a
/// door in rows 3..5, a grey patch.
fn pixel(x: usize, y: usize) -> u8 {
    if x == 0 || y == 0 || x == W - 1 || y == H - 1 || (x == 6 && !(3..5).contains(&y)) {
        0
    } else if (9..11).contains(&x) && (1..3).contains(&y) {
        205
    } else {
        254
    }
}

fn pgm() -> Vec<u8> {
    let mut v = format!("P5\n{W} {H}\n255\n").into_bytes();
    v.extend((0..H).flat_map(|y| (0..W).map(move |x| pixel(x, y))));
    v
}

const YAML: &str = "image: lab.pgm\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn mission(merge: usize) -> String {
    format!(
        "map lab {{ file = \"maps/lab.yaml\"; merge = {merge}; occupied = red; unknown = grey; }}
adjacency auto;
dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20; gain = 10; }}
agent a {{ dynamics p; start lab_2_2; hard: G !red; soft: F <= 30 goal; }}
label goal = lab_{}_2;
simulation {{ dt = 0.01; horizon = 40; }}
",
        W.div_ceil(merge) - 1
    )
}

fn check(text: &str, files: &HashMap<&str, Vec<u8>>) -> Checked {
    let load = |p: &str| {
        files
            .get(p)
            .cloned()
            .ok_or_else(|| missionc_compiler::FileError::Unreadable(format!("no file {p}")))
    };
    check_cached_files(
        text,
        Options { feasibility: false },
        &mut ModelCache::default(),
        Some(&load),
    )
}

fn files() -> HashMap<&'static str, Vec<u8>> {
    HashMap::from([
        ("maps/lab.yaml", YAML.as_bytes().to_vec()),
        ("maps/lab.pgm", pgm()),
    ])
}

/// Whether `label` holds in region `r` (false when no cell has it).
fn holds(m: &CheckedMission, label: &str, r: usize) -> bool {
    let Some(l) = m.labels.iter().position(|l| l.name == label) else {
        return false;
    };
    m.holds(
        Prop::Label(missionc_compiler::model::LabelId(l as u32)),
        missionc_compiler::model::RegionId(r as u32),
    )
}

#[test]
fn a_map_loads_into_the_cells_and_labels_of_its_pixels() {
    for merge in [1, 2, 3] {
        let c = check(&mission(merge), &files());
        let m = c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics));
        let (nx, ny) = (W.div_ceil(merge), H.div_ceil(merge));
        let cells: Vec<_> = m
            .regions
            .iter()
            .filter(|r| r.name.starts_with("lab_"))
            .collect();
        assert_eq!(cells.len(), nx * ny, "merge {merge}");
        let grey = (0..m.regions.len())
            .filter(|&r| holds(&m, "grey", r))
            .count();
        assert!(merge > 1 || grey == 4, "{grey} grey cells");
        // Each label's list of regions is where it holds.
        for (l, label) in m.labels.iter().enumerate() {
            let p = Prop::Label(missionc_compiler::model::LabelId(l as u32));
            let listed: Vec<u32> = m.regions_where(&p).iter().map(|r| r.0).collect();
            let holding: Vec<u32> = (0..m.regions.len() as u32)
                .filter(|&r| holds(&m, &label.name, r as usize))
                .collect();
            assert_eq!(listed, holding, "{}, merge {merge}", label.name);
        }
        for (idx, r) in m.regions.iter().enumerate() {
            let parts: Vec<usize> = r
                .name
                .split('_')
                .skip(1)
                .map(|s| s.parse().unwrap())
                .collect();
            let (i, j) = (parts[0] - 1, parts[1] - 1);
            // The box, from the origin (-1, 2), 0.5 m a pixel, clipped.
            let (x0, x1) = (i * merge, ((i + 1) * merge).min(W));
            let (y0, y1) = (j * merge, ((j + 1) * merge).min(H));
            assert_eq!(
                r.min.as_slice(),
                [-1.0 + 0.5 * x0 as f64, 2.0 + 0.5 * y0 as f64],
                "{}",
                r.name
            );
            assert_eq!(
                r.max.as_slice(),
                [-1.0 + 0.5 * x1 as f64, 2.0 + 0.5 * y1 as f64],
                "{}",
                r.name
            );
            // The worst pixel of the block (rows counted from the bottom).
            let block: Vec<u8> = (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| pixel(x, H - 1 - y)))
                .collect();
            let red = block.contains(&0);
            let grey = !red && block.contains(&205);
            assert_eq!(holds(&m, "red", idx), red, "{} red, merge {merge}", r.name);
            assert_eq!(
                holds(&m, "grey", idx),
                grey,
                "{} grey, merge {merge}",
                r.name
            );
        }
    }
}

#[test]
fn a_mission_on_a_map_plans_through_the_door() {
    let text = mission(1);
    let c = check(&text, &files());
    let m = c.mission.unwrap();
    let plan = missionc_compiler::plan::plan_agent(
        &m,
        &m.agents[0],
        0.5,
        missionc_compiler::plan::Search::Exact,
    )
    .unwrap();
    let names: Vec<_> = plan
        .steps
        .iter()
        .map(|s| m.regions.name(s.state.region.0 as usize))
        .collect();
    // Through the door: column 7 (x = 6) at rows 3..5 from the top, that is
    // J = 5 or 6 from the bottom.
    assert!(
        names.iter().any(|n| *n == "lab_7_5" || *n == "lab_7_6"),
        "{names:?}"
    );
    for s in &plan.steps {
        assert!(!holds(&m, "red", s.state.region.0 as usize));
    }
}

#[test]
fn every_broken_map_is_an_error_on_its_file() {
    let text = mission(1);
    let at = text.find("\"maps/lab.yaml\"").unwrap();
    let with = |k: &'static str, v: Vec<u8>| {
        let mut f = files();
        f.insert(k, v);
        f
    };
    let without = |k: &str| {
        let mut f = files();
        f.remove(k);
        f
    };
    let truncated = pgm()[..40].to_vec();
    let cases: Vec<(HashMap<&str, Vec<u8>>, &str)> = vec![
        (without("maps/lab.yaml"), "cannot read the map"),
        (without("maps/lab.pgm"), "cannot read the image"),
        (
            with("maps/lab.pgm", b"GIF89a....".to_vec()),
            "cannot read the image",
        ),
        (
            with("maps/lab.pgm", b"not an image at all".to_vec()),
            "neither PGM",
        ),
        (with("maps/lab.pgm", truncated), "cannot decode"),
        (
            with("maps/lab.yaml", YAML.replace("0.65", "1.65").into_bytes()),
            "[0, 1]",
        ),
        (
            with("maps/lab.yaml", YAML.replace("0.196", "0.9").into_bytes()),
            "above",
        ),
        (
            with("maps/lab.yaml", YAML.replace("0.0]", "0.7]").into_bytes()),
            "rotated",
        ),
        (
            with("maps/lab.yaml", b"resolution: 1\n".to_vec()),
            "no `image`",
        ),
        (with("maps/lab.yaml", vec![0xff, 0xfe]), "UTF-8"),
    ];
    for (f, want) in cases {
        let c = check(&text, &f);
        let d = c
            .diagnostics
            .iter()
            .find(|d| d.code == Code::MapUnreadable)
            .unwrap_or_else(|| panic!("{want}: {:?}", c.diagnostics));
        assert!(d.message.contains(want), "{want}: {}", d.message);
        assert_eq!(d.primary.span.start, at, "{want}");
        assert!(c.mission.is_none());
    }
    // Without a loader (the text alone) the map is not read, and says so.
    let c = missionc_compiler::check_with(&text, Options { feasibility: false });
    assert!(c
        .diagnostics
        .iter()
        .any(|d| d.code == Code::MapUnreadable && d.message.contains("not read here")));
}

#[test]
fn boxes_in_world_coordinates_label_the_cells_they_meet() {
    let text = mission(1).replace(
        "unknown = grey; }",
        "unknown = grey; labels { dock = [1.2, 3.0, 2.1, 3.6]; bay = [4.0, 4.0, 4.5, 4.5]; } }",
    );
    let c = check(&text, &files());
    let m = c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics));
    for (name, [x0, y0, x1, y1]) in [
        ("dock", [1.2, 3.0, 2.1, 3.6]),
        ("bay", [4.0, 4.0, 4.5, 4.5]),
    ] {
        let mut n = 0;
        for (i, r) in m.regions.iter().enumerate() {
            // Interiors meet: a cell only touching the box is not labelled.
            let meets = r.min[0] < x1 && x0 < r.max[0] && r.min[1] < y1 && y0 < r.max[1];
            assert_eq!(holds(&m, name, i), meets, "{name} on {}", r.name);
            n += usize::from(meets);
        }
        // dock spans x cells [1.0, 1.5) .. [2.0, 2.5) and y cells [3.0, 3.5), [3.5, 4.0).
        assert_eq!(n, if name == "dock" { 6 } else { 1 }, "{name}");
    }
    for bad in ["[1, 2, 3]", "[2, 2, 1, 3]", "x"] {
        let t = mission(1).replace(
            "unknown = grey; }",
            &format!("unknown = grey; labels {{ dock = {bad}; }} }}"),
        );
        let c = check(&t, &files());
        assert!(
            c.diagnostics.iter().any(|d| d.code == Code::WrongValueKind),
            "{bad}: {:?}",
            c.diagnostics
        );
    }
}

/// A label image of the map's size: black pixels at `marked` (x, y from the
/// top row), white elsewhere.
fn layer(marked: &[(usize, usize)], w: usize, h: usize) -> Vec<u8> {
    let mut v = format!("P5\n{w} {h}\n255\n").into_bytes();
    v.extend(
        (0..h).flat_map(|y| (0..w).map(move |x| if marked.contains(&(x, y)) { 0 } else { 255 })),
    );
    v
}

#[test]
fn a_second_image_labels_the_cells_holding_its_marked_pixels() {
    // Pixels (x, y) from the top; the cell of pixel (x, y) merged k×k is
    // lab_{x/k+1}_{(H-1-y)/k+1}, counted from the lower left.
    let marked = [(3, 2), (4, 2), (11, 7)];
    for merge in [1, 2, 3] {
        let text = mission(merge).replace(
            "unknown = grey; }",
            "unknown = grey; labels { kitchen = \"maps/kitchen.pgm\"; } }",
        );
        let mut fs = files();
        fs.insert("maps/kitchen.pgm", layer(&marked, W, H));
        let c = check(&text, &fs);
        let m = c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics));
        let expected: std::collections::BTreeSet<String> = marked
            .iter()
            .map(|&(x, y)| format!("lab_{}_{}", x / merge + 1, (H - 1 - y) / merge + 1))
            .collect();
        let got: std::collections::BTreeSet<String> = (0..m.regions.len())
            .filter(|&r| holds(&m, "kitchen", r))
            .map(|r| m.regions.get(r).name.to_string())
            .collect();
        assert_eq!(got, expected, "merge {merge}");
    }
    // A label image of another size, or missing, is an M0317 on its name.
    for (file, what) in [
        (Some(layer(&[], W + 1, H)), "pixels"),
        (None, "cannot read"),
    ] {
        let text = mission(1).replace(
            "unknown = grey; }",
            "unknown = grey; labels { kitchen = \"maps/kitchen.pgm\"; } }",
        );
        let mut fs = files();
        if let Some(f) = file {
            fs.insert("maps/kitchen.pgm", f);
        }
        let c = check(&text, &fs);
        let d = c
            .diagnostics
            .iter()
            .find(|d| d.code == Code::MapUnreadable)
            .unwrap_or_else(|| panic!("{:?}", c.diagnostics));
        assert!(d.message.contains(what), "{}", d.message);
        assert_eq!(
            &text[d.primary.span.start..d.primary.span.end],
            "\"maps/kitchen.pgm\""
        );
    }
}
