//! Overlaps among grid cells are searched by the grids' blocks (cells of
//! one block never overlap); checked against brute force over every pair
//! of boxes, the cells written out by the test.

use missionc_compiler::check::check;
use missionc_diagnostics::Code;
use std::collections::HashMap;

type Boxes = HashMap<String, ([f64; 2], [f64; 2])>;

fn grid(boxes: &mut Boxes, name: &str, lo: [f64; 2], n: [usize; 2], size: f64) -> String {
    for i in 0..n[0] {
        for j in 0..n[1] {
            let a = [lo[0] + i as f64 * size, lo[1] + j as f64 * size];
            let b = [a[0] + size, a[1] + size];
            boxes.insert(format!("{name}_{}_{}", i + 1, j + 1), (a, b));
        }
    }
    format!(
        "grid {name} = box [{}, {}] .. [{}, {}] divide [{}, {}];\n",
        lo[0],
        lo[1],
        lo[0] + n[0] as f64 * size,
        lo[1] + n[1] as f64 * size,
        n[0],
        n[1]
    )
}

fn meet(a: &([f64; 2], [f64; 2]), b: &([f64; 2], [f64; 2])) -> bool {
    (0..2).all(|k| a.0[k] < b.1[k] && b.0[k] < a.1[k])
}

#[test]
fn overlaps_found_by_blocks_agree_with_brute_force() {
    let mut seed: u64 = 11;
    let mut next = |n: u64| {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (seed >> 33) % n
    };
    let (mut with, mut without) = (0, 0);
    for case in 0..120 {
        let mut boxes = Boxes::new();
        let mut text = String::new();
        let n = [1 + next(6) as usize, 1 + next(6) as usize];
        text += &grid(&mut boxes, "g", [0.0, 0.0], n, 1.0);
        // A second grid of half cells, often beside the first, sometimes
        // across it.
        let at = [n[0] as f64 - next(3) as f64 * 0.5, next(4) as f64 * 0.5];
        let m = [1 + next(4) as usize, 1 + next(4) as usize];
        text += &grid(&mut boxes, "h", at, m, 0.5);
        for b in 0..next(4) {
            let a = [next(16) as f64 * 0.5 - 1.0, next(16) as f64 * 0.5 - 1.0];
            let size = [0.25 + next(6) as f64 * 0.5, 0.25 + next(6) as f64 * 0.5];
            let hi = [a[0] + size[0], a[1] + size[1]];
            boxes.insert(format!("r{b}"), (a, hi));
            text += &format!(
                "region r{b} = box [{}, {}] .. [{}, {}];\n",
                a[0], a[1], hi[0], hi[1]
            );
        }
        let checked = check(&text);
        let reported: Vec<(String, String)> = checked
            .diagnostics
            .iter()
            .filter(|d| d.code == Code::OverlappingRegions)
            .map(|d| {
                let names: Vec<&str> = d.message.split('`').collect();
                (names[1].to_string(), names[3].to_string())
            })
            .collect();
        for (a, b) in &reported {
            assert!(
                meet(&boxes[a], &boxes[b]),
                "case {case}: {a} and {b} do not overlap\n{text}"
            );
        }
        let names: Vec<&String> = boxes.keys().collect();
        let any = names.iter().enumerate().any(|(i, a)| {
            names[i + 1..]
                .iter()
                .any(|b| meet(&boxes[a.as_str()], &boxes[b.as_str()]))
        });
        assert_eq!(!reported.is_empty(), any, "case {case}\n{text}");
        if any {
            with += 1;
        } else {
            without += 1;
        }
    }
    assert!(
        with > 20 && without > 20,
        "{with} with overlaps, {without} without"
    );
}
