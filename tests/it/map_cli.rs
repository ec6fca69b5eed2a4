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

/// Runs `missionc ARGS` with JSON diagnostics: exit code, stderr.
fn json_run(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = Command::cargo_bin("missionc")
        .unwrap()
        .args(["--message-format", "json"])
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The JSON records on stderr with code `code`.
fn records(stderr: &str, code: &str) -> Vec<serde_json::Value> {
    stderr
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|r| r["code"] == code)
        .collect()
}

#[test]
fn files_a_mission_names_stay_inside_its_root() {
    // tmp/site/m.mission; tmp/maps/lab.yaml and its image; tmp/secret.csv.
    let top = std::env::temp_dir().join(format!("missionc-root-{}", std::process::id()));
    let (site, maps) = (top.join("site"), top.join("maps"));
    std::fs::create_dir_all(&site).unwrap();
    std::fs::create_dir_all(&maps).unwrap();
    let pgm = b"P2\n2 2\n255\n255 255\n255 255\n";
    std::fs::write(maps.join("lab.pgm"), pgm).unwrap();
    let yaml = "image: lab.pgm\nresolution: 1\norigin: [0, 0, 0]\n";
    std::fs::write(maps.join("lab.yaml"), yaml).unwrap();
    std::fs::write(top.join("secret.csv"), "t,u0,u1\n0,1,1\n").unwrap();
    let mission = site.join("m.mission");
    let m = mission.as_os_str();
    let outside_yaml = maps.join("lab.yaml");
    // A YAML inside the root whose image lies outside it; a link inside
    // the root to the YAML outside it.
    std::fs::write(
        site.join("near.yaml"),
        "image: ../maps/lab.pgm\nresolution: 1\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let _ = std::fs::remove_file(site.join("link.yaml"));
    std::os::unix::fs::symlink(&outside_yaml, site.join("link.yaml")).unwrap();
    // (Its image is read beside the link, as map_server does.)
    let _ = std::fs::remove_file(site.join("lab.pgm"));
    std::os::unix::fs::symlink(maps.join("lab.pgm"), site.join("lab.pgm")).unwrap();
    let agent = "agent r { dynamics p; start m_1_1; hard: true; soft: F m_2_2; }\n\
                 dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 2; }\n\
                 simulation { dt = 0.01; horizon = 5; }\n";
    for (file, says) in [
        ("../maps/lab.yaml", "lies outside"),
        (outside_yaml.to_str().unwrap(), "lies outside"),
        ("link.yaml", "is a link"),
        ("near.yaml", "lies outside"),
        ("sub/../../maps/lab.yaml", "lies outside"),
    ] {
        let text = format!("map m {{ file = \"{file}\"; }}\n{agent}");
        std::fs::write(&mission, &text).unwrap();
        let (code, err) = json_run(&["check".as_ref(), m]);
        assert_eq!(code, Some(1), "{file}: {err}");
        let found = records(&err, "M0318");
        assert_eq!(found.len(), 1, "{file}: {err}");
        assert!(
            found[0]["message"].as_str().unwrap().contains(says),
            "{err}"
        );
        // On the path's string.
        let at = found[0]["span"]["offset"].as_u64().unwrap() as usize;
        assert_eq!(&text[at..at + file.len() + 2], format!("\"{file}\""));
        // `--root` the parent: read, and the mission checks.
        let (code, err) = json_run(&["--root".as_ref(), top.as_os_str(), "check".as_ref(), m]);
        assert_eq!(code, Some(0), "{file}: {err}");
    }
    // An operator script outside the root: refused on its string before a
    // byte is read; inside a wider root it replays.
    let text = format!(
        "map m {{ file = \"../maps/lab.yaml\"; }}\n{agent}operator r {{ script \"../secret.csv\"; }}\n"
    );
    std::fs::write(&mission, &text).unwrap();
    let (code, err) = json_run(&["--root".as_ref(), maps.as_os_str(), "simulate".as_ref(), m]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(records(&err, "M0318").len(), 1, "{err}");
    let (code, err) = json_run(&["--root".as_ref(), top.as_os_str(), "simulate".as_ref(), m]);
    assert_eq!(code, Some(0), "{err}");
    assert!(records(&err, "M0318").is_empty(), "{err}");
    std::fs::remove_dir_all(&top).unwrap();
}
