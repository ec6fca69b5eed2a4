//! The occupancy map of the map benchmarks (this crate's `check` and the
//! binary's `scale`, which includes this file by path).

/// A mission on an `n`×`n` occupancy map (a border wall and a wall every
/// 200 pixels with a door, 5 cm a pixel), its image named `{stem}.pgm`
/// and its YAML `{stem}.yaml`: the mission text, the PGM and the YAML.
pub fn occupancy_mission(n: usize, stem: &str) -> (String, Vec<u8>, String) {
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    for y in 0..n {
        for x in 0..n {
            let border = x == 0 || y == 0 || x + 1 == n || y + 1 == n;
            let wall = x % 200 == 100 && y % 200 > 20;
            pgm.push(if border || wall { 0 } else { 254 });
        }
    }
    let yaml = format!(
        "image: {stem}.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"
    );
    let text = format!(
        "mission m;\nmap m {{ file = \"{stem}.yaml\"; occupied = red; }}\nadjacency auto;\n\
         label dock = m_{e}_{e};\n\
         dynamics rover {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 20; }}\n\
         agent scout {{ dynamics rover; start m_3_3; hard: G !red; soft: F <= 60 dock; }}\n\
         simulation {{ dt = 0.005; horizon = 20; }}\n",
        e = n - 5
    );
    (text, pgm, yaml)
}
