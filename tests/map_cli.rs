#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The example mission on a ROS map (`examples/map.mission`) from the
//! command line: the map is read beside the mission file, wherever the
//! command runs from, and the mission plans and runs to its end.

use assert_cmd::Command;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_map_example_plans_and_runs_from_any_directory() {
    let mission = root().join("examples/map.mission");
    let elsewhere = std::env::temp_dir();
    let out = Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(&elsewhere)
        .args(["plan", "--format", "json"])
        .arg(&mission)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let run = plan["agents"][0]["run"].as_array().unwrap();
    let regions: Vec<&str> = run.iter().map(|s| s["region"].as_str().unwrap()).collect();
    assert_eq!(regions.first(), Some(&"lab_3_12"));
    assert!(
        regions.contains(&"lab_17_12") && regions.last() == Some(&"lab_4_3"),
        "{regions:?}"
    );
    // The inner wall is pixel column 20, cell column 11: crossed only at
    // the door (pixel rows 12..18 from the top, cell rows 7..9).
    for r in &regions {
        let parts: Vec<usize> = r.split('_').skip(1).map(|p| p.parse().unwrap()).collect();
        if parts[0] == 11 {
            assert!((7..=9).contains(&parts[1]), "{r} is in the wall");
        }
    }
    // The wet floor of the label image (its black pixels, read here from
    // the file) is avoided: no cell of the plan holds one.
    let pgm = std::fs::read(root().join("examples/maps/lab_wet.pgm")).unwrap();
    let header = b"P5\n40 30\n255\n";
    assert!(pgm.starts_with(header));
    let pixels = &pgm[header.len()..];
    let wet: std::collections::BTreeSet<(usize, usize)> = (0..30)
        .flat_map(|y| (0..40).map(move |x| (x, y)))
        .filter(|&(x, y)| pixels[y * 40 + x] < 128)
        .map(|(x, y)| (x / 2 + 1, (29 - y) / 2 + 1))
        .collect();
    assert!(!wet.is_empty());
    for r in &regions {
        let parts: Vec<usize> = r.split('_').skip(1).map(|p| p.parse().unwrap()).collect();
        assert!(!wet.contains(&(parts[0], parts[1])), "{r} is wet");
    }
    Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(&elsewhere)
        .arg("simulate")
        .arg(&mission)
        .assert()
        .success()
        .stdout(predicates::str::contains("task done"));
}

#[test]
fn hostile_map_yaml_gets_a_diagnostic_at_once() {
    // An alias bomb, a huge origin (cells round away) and a huge
    // resolution (cells overflow): each a map diagnostic, quickly.
    let dir = std::env::temp_dir().join(format!("missionc-hostile-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("m.pgm"),
        b"P2\n4 2\n255\n255 255 255 255\n255 255 255 255\n",
    )
    .unwrap();
    let mut bomb = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
    for (i, c) in ('b'..='j').enumerate() {
        let p = (b'a' + i as u8) as char;
        bomb +=
            &format!("{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n");
    }
    bomb += "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";
    let cases = [
        (bomb, "alias"),
        (
            "image: m.pgm\nresolution: 0.1\norigin: [1e17, 0, 0]\n".to_string(),
            "beyond",
        ),
        (
            "image: m.pgm\nresolution: 1e308\norigin: [0, 0, 0]\n".to_string(),
            "beyond",
        ),
        (
            "image: m.pgm\nresolution: 1e-6\norigin: [1e11, 0, 0]\n".to_string(),
            "no extent",
        ),
    ];
    for (yaml, says) in cases {
        std::fs::write(dir.join("m.yaml"), &yaml).unwrap();
        std::fs::write(dir.join("m.mission"), "map m { file = \"m.yaml\"; }\n").unwrap();
        let t0 = std::time::Instant::now();
        let out = Command::cargo_bin("missionc")
            .unwrap()
            .args(["--message-format", "json", "check"])
            .arg(dir.join("m.mission"))
            .output()
            .unwrap();
        assert!(t0.elapsed().as_secs() < 10, "{says}: {:?}", t0.elapsed());
        assert_eq!(out.status.code(), Some(1), "{says}");
        // JSON diagnostics go to stderr (docs/INTERFACES.md).
        let text = String::from_utf8_lossy(&out.stderr);
        assert!(
            text.contains(says) && text.contains("M0317"),
            "{says}: {text}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
