//! A large mission for benchmarks: a `side` × `side` partition of the unit
//! square written out as explicit `region` items (so the parser does the
//! work, not the `grid` expander), `labels` labels of two regions each, and
//! two agents. Shared by `compiler/benches/check.rs` and `lsp/benches/lsp.rs`.

/// The mission's text.
pub fn mission(side: usize, labels: usize) -> String {
    let mut s = String::with_capacity(side * side * 64);
    s.push_str("mission bench;\n");
    let w = 1.0 / side as f64;
    for i in 0..side {
        for j in 0..side {
            let (x0, y0) = (i as f64 * w, j as f64 * w);
            s.push_str(&format!(
                "region c_{i}_{j} = box [{x0}, {y0}] .. [{}, {}];\n",
                (i + 1) as f64 * w,
                (j + 1) as f64 * w
            ));
        }
    }
    for l in 0..labels {
        let i = (l * 7919) % side;
        let j = (l * 104_729) % side;
        s.push_str(&format!(
            "label l{l} = c_{i}_{j}, c_{}_{};\n",
            (i + 1) % side,
            j
        ));
    }
    s.push_str("dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n");
    s.push_str("agent a { dynamics p; start c_0_0; hard: G !l1; soft: G !l2 && F <= 1 l3 && F <= 2 l4; }\n");
    s.push_str("agent b { dynamics p; start c_0_1; hard: G !l1; soft: F <= 1 l5; }\n");
    s
}
