//! `map NAME { file = "lab.yaml"; merge = 2; occupied = red; … }`: a grid
//! of regions read from a ROS `map_server` map (`crate::map`). The files are
//! read through the caller's loader, relative to the mission file.

use super::*;
use crate::map::{self, Class};

/// The fields of a `map` block.
const MAP_FIELDS: &[&str] = &["file", "merge", "occupied", "unknown", "free", "labels"];

/// Where a map's further label lies.
enum Area {
    /// A box `[x0, y0, x1, y1]` in world coordinates.
    Box([f64; 4]),
    /// An image of the map's size, relative to the mission file: its
    /// pixels that the map's thresholds call occupied (dark) are marked.
    Image(String, Span),
}

/// The path of `image` beside the YAML file `yaml` (both relative to the
/// mission file, as the loader takes them).
fn beside(yaml: &str, image: &str) -> String {
    if image.starts_with('/') {
        return image.to_string();
    }
    match yaml.rfind('/') {
        Some(i) => format!("{}/{image}", &yaml[..i]),
        None => image.to_string(),
    }
}

impl Checker<'_> {
    /// The `labels { NAME = [x0, y0, x1, y1]; NAME = "layer.pgm"; … }`
    /// block of a map: labels of the cells that meet a box in world
    /// coordinates, or that hold a marked pixel of a second image.
    fn map_areas(&mut self, set: &Fields<'_>) -> Vec<(Ident, Area)> {
        let Some(f) = set.get("labels") else {
            return Vec::new();
        };
        let FieldValue::Block(fs) = &f.node.value else {
            self.wrong_kind(f, "a block of boxes", "labels { dock = [1, 1, 2, 2]; }");
            return Vec::new();
        };
        let example = "dock = [x0, y0, x1, y1]; or kitchen = \"kitchen.pgm\";";
        let mut out = Vec::new();
        for g in fs {
            let area = match self.value(g) {
                Some(v) => match &v.node {
                    Value::Str(path) => Some(Area::Image(path.clone(), v.span)),
                    Value::List(vs) if vs.len() == 4 => vs
                        .iter()
                        .map(|v| match v.node {
                            Value::Number(x) if x.is_finite() => Some(x),
                            _ => None,
                        })
                        .collect::<Option<Vec<f64>>>()
                        .filter(|c| c[0] < c[2] && c[1] < c[3])
                        .map(|c| Area::Box([c[0], c[1], c[2], c[3]])),
                    _ => None,
                },
                None => None,
            };
            match area {
                Some(a) => out.push((g.node.name.clone(), a)),
                None => self.wrong_kind(
                    g,
                    "a box `[x0, y0, x1, y1]` with x0 < x1 and y0 < y1, or an image file in quotes",
                    example,
                ),
            }
        }
        out
    }

    /// M0318: a path the mission names leaves the file-access root.
    fn outside_root(&mut self, at: Span, message: String) {
        self.push(FileError::outside(at, message));
    }

    fn map_error(&mut self, at: Span, message: String, help: &str) {
        self.push(
            Diagnostic::new(Code::MapUnreadable, at, message)
                .label("this map")
                .help(help.to_string()),
        );
    }

    /// The regions of a `map` item, with the labels its classes carry.
    pub(super) fn map(&mut self, b: &ast::Block, inline: &mut Vec<(Ident, Vec<RegionId>)>) {
        let Some(name) = &b.name else { return };
        let set = self.fields("a map", &b.fields, MAP_FIELDS);
        let Some(file) = self.required(&set, "file", "a map", name.span, "file = \"map.yaml\";")
        else {
            return;
        };
        let path = match self.value(file).map(|v| &v.node) {
            Some(Value::Str(s)) => s.clone(),
            _ => {
                self.wrong_kind(file, "a file name in quotes", "file = \"map.yaml\";");
                return;
            }
        };
        let at = self.value(file).map_or(file.span, |v| v.span);
        let merge = match self.ranged(
            &set,
            "merge",
            |x| x >= 1.0 && x.fract() == 0.0 && x <= 4096.0,
            "a whole number from 1 to 4096",
        ) {
            Some(m) => m.unwrap_or(1.0) as usize,
            None => return,
        };
        let mut labels: Vec<(Class, Ident)> = Vec::new();
        for (field, class) in [
            ("occupied", Class::Occupied),
            ("unknown", Class::Unknown),
            ("free", Class::Free),
        ] {
            if let Some(f) = set.get(field) {
                if let Some(l) = self.name_field(f, &format!("{field} = red;")) {
                    labels.push((class, l));
                }
            }
        }
        let areas = self.map_areas(&set);
        let Some(files) = self.files else {
            self.map_error(
                at,
                format!("the map `{path}` is not read here"),
                "maps are read when a mission file is checked from the command line",
            );
            return;
        };
        let yaml = match files(&path) {
            Ok(bytes) => bytes,
            Err(FileError::Outside(e)) => return self.outside_root(at, e),
            Err(FileError::Unreadable(e)) => {
                return self.map_error(
                    at,
                    format!("cannot read the map `{path}`: {e}"),
                    "the path is relative to the mission file",
                )
            }
        };
        let meta = match std::str::from_utf8(&yaml)
            .map_err(|_| "the YAML file is not UTF-8".to_string())
            .and_then(map::parse_meta)
        {
            Ok(m) => m,
            Err(e) => {
                return self.map_error(
                    at,
                    format!("the map `{path}` is not a map_server YAML file: {e}"),
                    "it needs `image`, `resolution` and `origin`; thresholds lie in [0, 1]",
                )
            }
        };
        if meta.origin[2] != 0.0 {
            return self.map_error(
                at,
                format!(
                    "the map `{path}` is rotated (yaw {}); regions are axis-aligned boxes",
                    meta.origin[2]
                ),
                "rotate the image so that the yaw is 0",
            );
        }
        let image_path = beside(&path, &meta.image);
        let budget = &mut self.image_pixels;
        let occupancy = match files(&image_path).and_then(|bytes| {
            map::decode_within(&bytes, &meta, None, budget).map_err(FileError::Unreadable)
        }) {
            Ok(o) => o,
            Err(FileError::Outside(e)) => {
                return self.outside_root(at, format!("the image of the map `{path}`: {e}"))
            }
            Err(FileError::Unreadable(e)) => {
                return self.map_error(
                    at,
                    format!("cannot read the image `{image_path}` of the map `{path}`: {e}"),
                    "map images are PGM (P2 or P5) or PNG, beside the YAML file",
                )
            }
        };
        // Second images: decoded like the map, and of its size.
        let mut layers: Vec<(Ident, map::Occupancy)> = Vec::new();
        let mut boxes: Vec<(Ident, [f64; 4])> = Vec::new();
        for (label, area) in areas {
            match area {
                Area::Box(b) => boxes.push((label, b)),
                Area::Image(p, span) => {
                    let size = Some((occupancy.width, occupancy.height));
                    let budget = &mut self.image_pixels;
                    let read = files(&p).and_then(|bytes| {
                        map::decode_within(&bytes, &meta, size, budget)
                            .map_err(FileError::Unreadable)
                    });
                    match read {
                        Ok(o) if (o.width, o.height) == (occupancy.width, occupancy.height) => {
                            layers.push((label, o))
                        }
                        Ok(o) => {
                            return self.map_error(
                                span,
                                format!(
                                    "the label image `{p}` is {}×{} pixels, but the map `{path}` is {}×{}",
                                    o.width, o.height, occupancy.width, occupancy.height
                                ),
                                "a label image covers the map pixel for pixel",
                            )
                        }
                        Err(FileError::Outside(e)) => return self.outside_root(span, e),
                        Err(FileError::Unreadable(e)) => {
                            return self.map_error(
                                span,
                                format!("cannot read the label image `{p}`: {e}"),
                                "label images are PGM or PNG, relative to the mission file",
                            )
                        }
                    }
                }
            }
        }
        match self.dimension {
            None => self.dimension = Some((2, name.span)),
            Some((d, _)) if d != 2 => {
                self.push(Diagnostic::new(
                    Code::DimensionMismatch,
                    name.span,
                    format!("a map is two-dimensional, but the mission has {d} dimensions"),
                ));
                return;
            }
            _ => {}
        }
        let (nx, ny) = (
            occupancy.width.div_ceil(merge),
            occupancy.height.div_ceil(merge),
        );
        let room = MAX_REGIONS - self.regions.len().min(MAX_REGIONS);
        if nx.saturating_mul(ny) > room {
            self.region_limit_hit = true;
            self.push(
                Diagnostic::new(
                    Code::TooManyRegions,
                    at,
                    format!(
                        "the map has {nx}×{ny} cells, more than the {room} regions left of the limit of {MAX_REGIONS}"
                    ),
                )
                .help("merge more pixels into a cell (`merge = 4;`)"),
            );
            return;
        }
        let (res, ox, oy) = (meta.resolution, meta.origin[0], meta.origin[1]);
        let (w, h) = (occupancy.width as f64, occupancy.height as f64);
        let k = merge as f64;
        // Cut points along each axis; the last cell ends at the image's edge.
        let ex: Vec<f64> = (0..=nx).map(|i| ox + (i as f64 * k).min(w) * res).collect();
        let ey: Vec<f64> = (0..=ny).map(|j| oy + (j as f64 * k).min(h) * res).collect();
        // Cells arithmetic can work with: a huge origin rounds a cell away,
        // a huge resolution makes it infinite (the boxes of `region` and
        // `grid` are held to the same rule).
        let far = ex.iter().chain(&ey).find(|c| c.abs() > MAX_COORDINATE);
        if let Some(c) = far {
            return self.map_error(
                at,
                format!(
                    "the map `{path}` reaches coordinate {c:e}, beyond ±{MAX_COORDINATE:e} (resolution {res:e}, origin [{ox:e}, {oy:e}])"
                ),
                "give the map an origin nearer 0 or a resolution that keeps the workspace finite",
            );
        }
        let thin = |e: &[f64]| e.windows(2).position(|w| !super::has_extent(w[0], w[1]));
        if let Some((axis, i)) = thin(&ex)
            .map(|i| (0, i))
            .or_else(|| thin(&ey).map(|i| (1, i)))
        {
            let e = if axis == 0 { &ex } else { &ey };
            return self.map_error(
                at,
                format!(
                    "the cells of the map `{path}` have no extent in floating point along axis {axis}: cell {} runs from {:e} to {:e} (resolution {res:e}, origin [{ox:e}, {oy:e}])",
                    i + 1,
                    e[i],
                    e[i + 1]
                ),
                "give the map an origin nearer 0 or a resolution that keeps the workspace finite",
            );
        }
        let by_block = !self.names.any_cell_taken(&name.node, &[nx, ny]);
        let block = by_block.then(|| self.push_cells(name, vec![ex.clone(), ey.clone()]));
        let mut ids = Vec::with_capacity(if by_block { 0 } else { nx * ny });
        // The cells of each occupancy label, world box and label image.
        let mut of_class = vec![Vec::new(); labels.len()];
        let mut of_box = vec![Vec::new(); boxes.len()];
        let mut of_layer = vec![Vec::new(); layers.len()];
        for i in 0..nx {
            for j in 0..ny {
                let (lo, hi) = ([ex[i], ey[j]], [ex[i + 1], ey[j + 1]]);
                let id = match &block {
                    Some(cells) => Some(cells[i * ny + j]),
                    None => {
                        let cell = crate::model::cell_name(&name.node, [i + 1, j + 1]);
                        let bx = Some((lo.into_iter().collect(), hi.into_iter().collect()));
                        self.declare_cell(false, cell, name.span, bx)
                    }
                };
                let Some(id) = id else { continue };
                if block.is_none() {
                    ids.push(id);
                }
                let class = occupancy.block(i, j, merge);
                for (cells, (c, _)) in of_class.iter_mut().zip(&labels) {
                    if *c == class {
                        cells.push(id);
                    }
                }
                // World boxes: the cells whose interior meets them.
                for (cells, (_, a)) in of_box.iter_mut().zip(&boxes) {
                    if (0..2).all(|k| lo[k] < a[2 + k] && a[k] < hi[k]) {
                        cells.push(id);
                    }
                }
                // Label images: the cells holding a marked pixel.
                for (cells, (_, o)) in of_layer.iter_mut().zip(&layers) {
                    if o.block(i, j, merge) == Class::Occupied {
                        cells.push(id);
                    }
                }
            }
        }
        let named = labels.iter().map(|(_, l)| l);
        let named = named.chain(boxes.iter().map(|(l, _)| l));
        let named = named.chain(layers.iter().map(|(l, _)| l));
        let cells = of_class.into_iter().chain(of_box).chain(of_layer);
        inline.extend(named.cloned().zip(cells));
        let ids = block.unwrap_or(ids);
        self.record_block(name, by_block, &ids, vec![nx, ny], true);
    }
}
