//! ROS `map_server` maps: the YAML description and the occupancy image,
//! read into a grid of free, unknown and occupied pixels. Pure: the caller
//! reads the files.
//!
//! The YAML has `image` (relative to the YAML file), `resolution` (metres a
//! pixel), `origin` (`[x, y, yaw]` of the lower-left pixel), `occupied_thresh`,
//! `free_thresh`, `negate` and `mode` (`trinary`, the default, `scale` or
//! `raw`). As `map_server` does, a pixel of value `v` (the mean of its
//! colour channels) has occupancy `p = (255 − v) / 255` (`v / 255` with
//! `negate`); it is occupied when `p > occupied_thresh`, free when `p <
//! free_thresh` and unknown between. In `raw` mode `p = v / 100` and values
//! above 100 are unknown.

use yaml_rust2::{Yaml, YamlLoader};

pub use missionc_diagnostics::limits::MAX_MAP_PIXELS;

/// How a map's pixel values read as occupancy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Occupied, free or unknown by the thresholds.
    Trinary,
    /// The same classes (a planner needs no more than the classes).
    Scale,
    /// Values are occupancy percentages.
    Raw,
}

/// The YAML description of a map.
#[derive(Clone, Debug, PartialEq)]
pub struct Meta {
    /// The image file, relative to the YAML file.
    pub image: String,
    /// Metres a pixel.
    pub resolution: f64,
    /// `[x, y, yaw]` of the lower-left pixel.
    pub origin: [f64; 3],
    /// Occupancy above which a pixel is occupied.
    pub occupied_thresh: f64,
    /// Occupancy below which a pixel is free.
    pub free_thresh: f64,
    /// Whether white is occupied.
    pub negate: bool,
    /// How values read.
    pub mode: Mode,
}

/// A pixel's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Below `free_thresh`.
    Free,
    /// Between the thresholds.
    Unknown,
    /// Above `occupied_thresh`.
    Occupied,
}

/// A decoded map: `width × height` classes, row 0 the top of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Occupancy {
    /// Pixels a row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major classes.
    pub classes: Vec<Class>,
}

impl Occupancy {
    /// The class of a block of `k × k` pixels whose lower-left pixel is
    /// column `i·k` from the left and row `j·k` from the bottom: the worst of
    /// its pixels (occupied over unknown over free), clipped at the edges.
    pub fn block(&self, i: usize, j: usize, k: usize) -> Class {
        let (x0, x1) = (i * k, ((i + 1) * k).min(self.width));
        let (y0, y1) = (j * k, ((j + 1) * k).min(self.height));
        let mut worst = Class::Free;
        for y in y0..y1 {
            let row = self.height - 1 - y;
            for x in x0..x1 {
                worst = worst.max(self.classes[row * self.width + x]);
                if worst == Class::Occupied {
                    return worst;
                }
            }
        }
        worst
    }
}

fn number(doc: &Yaml, key: &str) -> Result<Option<f64>, String> {
    match &doc[key] {
        Yaml::BadValue => Ok(None),
        Yaml::Real(s) => s
            .parse::<f64>()
            .map(Some)
            .map_err(|_| format!("`{key}` is not a number")),
        Yaml::Integer(i) => Ok(Some(*i as f64)),
        _ => Err(format!("`{key}` is not a number")),
    }
}

fn required(doc: &Yaml, key: &str) -> Result<f64, String> {
    number(doc, key)?.ok_or_else(|| format!("the map has no `{key}`"))
}

pub use missionc_diagnostics::limits::MAX_YAML_DEPTH;

/// Refuses, in one linear pass over the parser's events and before anything
/// is built, what a map YAML never needs and a hostile one uses: aliases
/// (`*name`, which the loader expands into copies: nested ones grow
/// exponentially) and nesting deeper than [`MAX_YAML_DEPTH`].
fn refuse_expansions(text: &str) -> Result<(), String> {
    use yaml_rust2::parser::{Event, Parser};
    let mut parser = Parser::new_from_str(text);
    let mut depth = 0usize;
    loop {
        let (event, mark) = parser.next_token().map_err(|e| format!("not YAML: {e}"))?;
        match event {
            Event::StreamEnd => return Ok(()),
            Event::Alias(_) => {
                return Err(format!(
                    "line {}: an alias (`*name`): a map YAML takes plain values only (an alias expands into a copy of its anchor)",
                    mark.line()
                ))
            }
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                depth += 1;
                if depth > MAX_YAML_DEPTH {
                    return Err(format!(
                        "line {}: nested more than {MAX_YAML_DEPTH} deep",
                        mark.line()
                    ));
                }
            }
            Event::SequenceEnd | Event::MappingEnd => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
}

/// Reads a map's YAML description.
pub fn parse_meta(text: &str) -> Result<Meta, String> {
    refuse_expansions(text)?;
    let docs = YamlLoader::load_from_str(text).map_err(|e| format!("not YAML: {e}"))?;
    let doc = docs.first().ok_or("the YAML file is empty")?;
    let image = match &doc["image"] {
        Yaml::String(s) => s.clone(),
        Yaml::BadValue => return Err("the map has no `image`".into()),
        _ => return Err("`image` is not a file name".into()),
    };
    let resolution = required(doc, "resolution")?;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(format!("`resolution` must be positive, found {resolution}"));
    }
    let origin = match &doc["origin"] {
        Yaml::Array(v) if v.len() == 3 => {
            let mut o = [0.0; 3];
            for (slot, y) in o.iter_mut().zip(v) {
                *slot = match y {
                    Yaml::Real(s) => s.parse().map_err(|_| "`origin` holds a non-number")?,
                    Yaml::Integer(i) => *i as f64,
                    _ => return Err("`origin` holds a non-number".into()),
                };
                if !slot.is_finite() {
                    return Err("`origin` holds a non-finite number".into());
                }
            }
            o
        }
        Yaml::BadValue => return Err("the map has no `origin`".into()),
        _ => return Err("`origin` is not `[x, y, yaw]`".into()),
    };
    let occupied_thresh = number(doc, "occupied_thresh")?.unwrap_or(0.65);
    let free_thresh = number(doc, "free_thresh")?.unwrap_or(0.196);
    for (k, v) in [
        ("occupied_thresh", occupied_thresh),
        ("free_thresh", free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("`{k}` must lie in [0, 1], found {v}"));
        }
    }
    if free_thresh > occupied_thresh {
        return Err(format!(
            "`free_thresh` ({free_thresh}) is above `occupied_thresh` ({occupied_thresh})"
        ));
    }
    let negate = match &doc["negate"] {
        Yaml::BadValue => false,
        Yaml::Integer(0) | Yaml::Boolean(false) => false,
        Yaml::Integer(1) | Yaml::Boolean(true) => true,
        _ => return Err("`negate` must be 0 or 1".into()),
    };
    let mode = match &doc["mode"] {
        Yaml::BadValue => Mode::Trinary,
        Yaml::String(s) if s == "trinary" => Mode::Trinary,
        Yaml::String(s) if s == "scale" => Mode::Scale,
        Yaml::String(s) if s == "raw" => Mode::Raw,
        _ => return Err("`mode` must be `trinary`, `scale` or `raw`".into()),
    };
    Ok(Meta {
        image,
        resolution,
        origin,
        occupied_thresh,
        free_thresh,
        negate,
        mode,
    })
}

/// Decodes a PGM or PNG occupancy image by `meta`'s rules.
pub fn decode(bytes: &[u8], meta: &Meta) -> Result<Occupancy, String> {
    let mut budget = MAX_MISSION_PIXELS;
    decode_within(bytes, meta, None, &mut budget)
}

pub use missionc_diagnostics::limits::MAX_MISSION_PIXELS;

/// [`decode`], refusing from the header alone (before anything is
/// decoded) an image not of `size` (when given) or with more pixels than
/// are left in `budget`, which it then takes from.
pub fn decode_within(
    bytes: &[u8],
    meta: &Meta,
    size: Option<(usize, usize)>,
    budget: &mut u64,
) -> Result<Occupancy, String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?;
    // The `pnm` decoder also reads PBM (P1/P4), PPM (P3/P6) and PAM (P7);
    // maps are grey levels, as map_server's PGM and PNG.
    let pgm = bytes.starts_with(b"P2") || bytes.starts_with(b"P5");
    match reader.format() {
        Some(image::ImageFormat::Png) => {}
        Some(image::ImageFormat::Pnm) if pgm => {}
        Some(image::ImageFormat::Pnm) => {
            let magic = String::from_utf8_lossy(&bytes[..2.min(bytes.len())]).into_owned();
            return Err(format!(
                "the image is a portable bitmap of kind `{magic}`, not PGM (P2/P5) or PNG"
            ));
        }
        _ => return Err("the image is neither PGM (P2/P5) nor PNG".into()),
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| format!("cannot read the image's header: {e}"))?;
    if w == 0 || h == 0 {
        return Err("the image has no pixels".into());
    }
    if u64::from(w) * u64::from(h) > MAX_MAP_PIXELS {
        return Err(format!(
            "the image has {w}×{h} pixels, more than {MAX_MAP_PIXELS}"
        ));
    }
    if let Some((ew, eh)) = size {
        if (w as usize, h as usize) != (ew, eh) {
            return Err(format!(
                "the image is {w}×{h} pixels, but the map is {ew}×{eh}"
            ));
        }
    }
    let pixels = u64::from(w) * u64::from(h);
    if pixels > *budget {
        return Err(format!(
            "its {pixels} pixels are more than the {budget} left of the {MAX_MISSION_PIXELS} a mission's images may have in all"
        ));
    }
    *budget -= pixels;
    let img = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?
        .decode()
        .map_err(|e| format!("cannot decode the image: {e}"))?
        .to_rgb8();
    let classes = img
        .pixels()
        .map(|p| {
            let v = (u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])) as f64 / 3.0;
            classify(v, meta)
        })
        .collect();
    Ok(Occupancy {
        width: w as usize,
        height: h as usize,
        classes,
    })
}

fn classify(v: f64, meta: &Meta) -> Class {
    let p = match meta.mode {
        Mode::Raw if v > 100.0 => return Class::Unknown,
        Mode::Raw => v / 100.0,
        _ if meta.negate => v / 255.0,
        _ => (255.0 - v) / 255.0,
    };
    if p > meta.occupied_thresh {
        Class::Occupied
    } else if p < meta.free_thresh {
        Class::Free
    } else {
        Class::Unknown
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_of_the_wrong_size_or_past_the_pixel_budget_is_refused_from_its_header() {
        let meta = parse_meta("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n").unwrap();
        // A header of 4000×4000 pixels and no pixels: decoding would fail
        // differently; the header alone decides.
        let big = b"P5\n4000 4000\n255\n";
        let mut budget = MAX_MISSION_PIXELS;
        let e = decode_within(big, &meta, Some((3, 2)), &mut budget).unwrap_err();
        assert!(e.contains("but the map is 3×2"), "{e}");
        let mut budget = 1_000_000;
        let e = decode_within(big, &meta, None, &mut budget).unwrap_err();
        assert!(e.contains("more than the 1000000 left"), "{e}");
        assert_eq!(budget, 1_000_000, "nothing taken for a refused image");
        // A small image takes its pixels from the budget.
        let mut budget = 100;
        decode_within(
            b"P2\n3 2\n255\n0 0 0\n255 255 255\n",
            &meta,
            Some((3, 2)),
            &mut budget,
        )
        .unwrap();
        assert_eq!(budget, 94);
    }

    #[test]
    fn aliases_and_deep_nesting_are_refused_before_anything_is_built() {
        // The "billion laughs" of YAML: each level doubles tenfold; the
        // loader would build 10⁹ nodes.
        let mut bomb = String::from(
            "a: &a [\"x\", \"x\", \"x\", \"x\", \"x\", \"x\", \"x\", \"x\", \"x\", \"x\"]\n",
        );
        for (i, c) in ('b'..='j').enumerate() {
            let prev = (b'a' + i as u8) as char;
            bomb += &format!("{c}: &{c} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n");
        }
        bomb += "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";
        let t0 = std::time::Instant::now();
        let e = parse_meta(&bomb).unwrap_err();
        assert!(e.contains("alias"), "{e}");
        let deep = format!(
            "image: m.pgm\nx: {}{}\n",
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        let e = parse_meta(&deep).unwrap_err();
        // The scanner's own limit on flow nesting, or ours.
        assert!(
            e.contains("nested more than") || e.contains("recursion limit"),
            "{e}"
        );
        // Block nesting, which the scanner takes: ours.
        let block: String = (0..40)
            .map(|i| format!("{}k{i}:\n", "  ".repeat(i)))
            .collect();
        let e = parse_meta(&format!("image: m.pgm\n{block}{}v: 1\n", "  ".repeat(40))).unwrap_err();
        assert!(e.contains("nested more than"), "{e}");
        assert!(t0.elapsed().as_secs() < 5);
        // An anchor without an alias is harmless and still read.
        let ok = parse_meta("image: &i m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n").unwrap();
        assert_eq!(ok.image, "m.pgm");
    }

    #[test]
    fn the_yaml_of_map_server_reads_with_its_defaults() {
        let m = parse_meta("image: lab.pgm\nresolution: 0.05\norigin: [-1.0, 2, 0.0]\nnegate: 0\n")
            .unwrap();
        assert_eq!(m.image, "lab.pgm");
        assert_eq!(m.origin, [-1.0, 2.0, 0.0]);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.65, 0.196));
        assert_eq!(m.mode, Mode::Trinary);
        for (text, want) in [
            ("resolution: 1\norigin: [0, 0, 0]\n", "no `image`"),
            ("image: a.pgm\norigin: [0, 0, 0]\n", "no `resolution`"),
            (
                "image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
                "positive",
            ),
            ("image: a.pgm\nresolution: 1\norigin: [0, 0]\n", "`origin`"),
            (
                "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n",
                "[0, 1]",
            ),
            (
                "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n",
                "above",
            ),
            (
                "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fancy\n",
                "`mode`",
            ),
            ("image: [\n", "not YAML"),
        ] {
            let e = parse_meta(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }

    #[test]
    fn pixels_classify_by_the_thresholds_and_blocks_take_the_worst() {
        let meta = parse_meta("image: a\nresolution: 1\norigin: [0, 0, 0]\n").unwrap();
        // A 3×2 P5 image: top row white, grey, black; bottom row white.
        let mut pgm = b"P5\n3 2\n255\n".to_vec();
        pgm.extend([255, 205, 0, 255, 255, 255]);
        let o = decode(&pgm, &meta).unwrap();
        assert_eq!((o.width, o.height), (3, 2));
        assert_eq!(
            o.classes,
            [
                Class::Free,
                Class::Unknown,
                Class::Occupied,
                Class::Free,
                Class::Free,
                Class::Free
            ]
        );
        // Bottom row (j = 0) is free; the top row's blocks: free, unknown, occupied.
        assert_eq!(o.block(2, 0, 1), Class::Free);
        assert_eq!(o.block(1, 1, 1), Class::Unknown);
        assert_eq!(o.block(2, 1, 1), Class::Occupied);
        // One 2×2 block covers the unknown pixel; the clipped one the black.
        assert_eq!(o.block(0, 0, 2), Class::Unknown);
        assert_eq!(o.block(1, 0, 2), Class::Occupied);
        assert!(decode(b"P5\n3 2\n255\n", &meta).is_err());
        assert!(decode(b"GIF89a", &meta).is_err());
    }

    #[test]
    fn only_grey_portable_maps_are_read() {
        let meta = parse_meta("image: a\nresolution: 1\norigin: [0, 0, 0]\n").unwrap();
        assert!(decode(b"P2\n2 1\n255\n0 255\n", &meta).is_ok());
        // The same pixels as a colour image (P3, P6) and a bitmap (P1).
        for ppm in [
            b"P3\n2 1\n255\n0 0 0 255 255 255\n".to_vec(),
            [b"P6\n2 1\n255\n".to_vec(), vec![0, 0, 0, 255, 255, 255]].concat(),
            b"P1\n2 1\n1 0\n".to_vec(),
        ] {
            let e = decode(&ppm, &meta).unwrap_err();
            assert!(e.contains("not PGM"), "{e}");
        }
    }
}
