//! The development's zone outlines and labels as a DXF drawing for CAD, at true size in
//! metres (`$INSUNITS` 6; plot it at 1:N as any survey drawing).
//!
//! Every zone (and the cap) is a block named after it, its corner at the block's origin,
//! inserted where the collage puts it. A block holds the zone's boundaries (outer one and
//! holes) as closed polylines on layer `OUTLINE`, each of its four sides as an open polyline
//! on its own layer (`SIDE_LA`, `SIDE_LD`, `SIDE_LR`, `SIDE_LT`, so they can be switched and
//! measured apart), its name on `LABEL` and each side's length on the surface beside it on
//! `LENGTHS`.
//!
//! Written here as DXF R12 (AC1009), the version every CAD program, QGIS (GDAL) and ezdxf
//! read, which needs no object handles. The `dxf` crate was tried first: its R2000 files
//! gave each block's `ENDBLK` the handle of its `BLOCK` and left the tables' heads without
//! one, which ezdxf's audit reports as 36 duplicate handles and 7 repairs on the demo's
//! development; these files audit clean. Text outside ASCII is written as `\U+XXXX`, as
//! AutoCAD reads it.

use super::pdf::{named_sides, side_label};
use super::sheets::{Print, collage_layout};
use super::{Development, Island};
use glam::DVec2;
use std::fmt::Write as _;

/// The layers, with their colours (AutoCAD's index).
pub const LAYERS: [(&str, u8); 7] = [
    ("OUTLINE", 7),
    ("SIDE_LA", 1),
    ("SIDE_LD", 5),
    ("SIDE_LR", 3),
    ("SIDE_LT", 6),
    ("LABEL", 7),
    ("LENGTHS", 8),
];

/// The development's DXF: one block per island, inserted as the collage lays them out.
pub fn development_dxf(dev: &Development, print: &Print) -> String {
    let layout = collage_layout(dev, print);
    let mut w = Dxf::default();
    w.section("HEADER");
    w.pair(9, "$ACADVER");
    w.pair(1, "AC1009");
    w.pair(9, "$INSUNITS");
    w.pair(70, 6);
    w.pair(9, "$EXTMIN");
    w.point(10, DVec2::ZERO);
    w.pair(9, "$EXTMAX");
    w.point(10, layout.size_m);
    w.pair(0, "ENDSEC");

    w.section("TABLES");
    let text = |s: &str| s.to_string();
    w.table(
        "LTYPE",
        &[vec![
            (2, text("CONTINUOUS")),
            (70, text("0")),
            (3, text("Solid line")),
            (72, text("65")),
            (73, text("0")),
            (40, text("0.0")),
        ]],
    );
    let layers: Vec<Vec<(u16, String)>> = [("0", 7)]
        .into_iter()
        .chain(LAYERS)
        .map(|(name, colour)| {
            vec![
                (2, text(name)),
                (70, text("0")),
                (62, colour.to_string()),
                (6, text("CONTINUOUS")),
            ]
        })
        .collect();
    w.table("LAYER", &layers);
    w.table(
        "STYLE",
        &[vec![
            (2, text("STANDARD")),
            (70, text("0")),
            (40, text("0.0")),
            (41, text("1.0")),
            (50, text("0.0")),
            (71, text("0")),
            (42, text("0.2")),
            (3, text("txt")),
            (4, text("")),
        ]],
    );
    w.pair(0, "ENDSEC");

    w.section("BLOCKS");
    for place in &layout.placements {
        let island = &dev.islands[place.island];
        let name = block_name(&island.name);
        w.pair(0, "BLOCK");
        w.pair(8, "0");
        w.pair(2, &name);
        w.pair(70, 0);
        w.point(10, DVec2::ZERO);
        w.pair(3, &name);
        w.pair(1, "");
        zone(&mut w, island);
        w.pair(0, "ENDBLK");
        w.pair(8, "0");
    }
    w.pair(0, "ENDSEC");

    w.section("ENTITIES");
    for place in &layout.placements {
        w.pair(0, "INSERT");
        w.pair(8, "0");
        w.pair(2, block_name(&dev.islands[place.island].name));
        w.point(10, place.offset);
    }
    w.pair(0, "ENDSEC");
    w.pair(0, "EOF");
    w.text
}

/// A block's name: the zone's, with anything a CAD program would not take in one replaced.
fn block_name(zone: &str) -> String {
    zone.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_$".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The entities of one island's block, in the island's own metres.
fn zone(w: &mut Dxf, i: &Island) {
    let at = |v: &u32| i.plane[*v as usize];
    for l in &i.loops {
        w.polyline("OUTLINE", l.iter().map(at), true);
    }
    // Text a tenth of the zone's width, within a readable range at any scale.
    let height = (0.1 * i.size_m.x.min(i.size_m.y)).clamp(0.02, 0.5);
    let centre = i.size_m * 0.5;
    for (side, chain, length) in named_sides(i) {
        if chain.len() < 2 {
            continue;
        }
        let points: Vec<DVec2> = chain.iter().map(at).collect();
        w.polyline(
            &format!("SIDE_{}", side.to_uppercase()),
            points.iter().copied(),
            false,
        );
        if let Some((mid, along, outward)) = side_label(&points, centre) {
            let text = format!("{side} {length:.3} m");
            w.label(
                "LENGTHS",
                mid + outward * 0.4 * height,
                along,
                0.4 * height,
                &text,
            );
        }
    }
    w.label("LABEL", centre, DVec2::X, height, &i.name);
}

/// A DXF file being written: group codes and their values, a line each.
#[derive(Default)]
struct Dxf {
    text: String,
}

impl Dxf {
    fn pair(&mut self, code: u16, value: impl std::fmt::Display) {
        let _ = write!(self.text, "{code:>3}\n{value}\n");
    }

    /// A point at `code` (10: x, 20: y, 30: z = 0), to the micrometre.
    fn point(&mut self, code: u16, p: DVec2) {
        self.pair(code, format!("{:.6}", p.x));
        self.pair(code + 10, format!("{:.6}", p.y));
        self.pair(code + 20, "0.0");
    }

    fn section(&mut self, name: &str) {
        self.pair(0, "SECTION");
        self.pair(2, name);
    }

    /// A table of `records`, each its group codes and values.
    fn table(&mut self, name: &str, records: &[Vec<(u16, String)>]) {
        self.pair(0, "TABLE");
        self.pair(2, name);
        self.pair(70, records.len());
        for record in records {
            self.pair(0, name);
            for (code, value) in record {
                self.pair(*code, value);
            }
        }
        self.pair(0, "ENDTAB");
    }

    /// A polyline (R12's, its vertices following it) on `layer`.
    fn polyline(&mut self, layer: &str, points: impl IntoIterator<Item = DVec2>, closed: bool) {
        self.pair(0, "POLYLINE");
        self.pair(8, layer);
        self.pair(66, 1);
        self.point(10, DVec2::ZERO);
        self.pair(70, u8::from(closed));
        for p in points {
            self.pair(0, "VERTEX");
            self.pair(8, layer);
            self.point(10, p);
        }
        self.pair(0, "SEQEND");
        self.pair(8, layer);
    }

    /// Text centred on `at`, `height` metres tall, its baseline along `along`.
    fn label(&mut self, layer: &str, at: DVec2, along: DVec2, height: f64, value: &str) {
        self.pair(0, "TEXT");
        self.pair(8, layer);
        self.point(10, at);
        self.pair(40, format!("{height:.6}"));
        self.pair(1, escaped(value));
        self.pair(50, format!("{:.4}", along.y.atan2(along.x).to_degrees()));
        // Centred across and along: the alignment point is the one that counts.
        self.pair(72, 1);
        self.point(11, at);
        self.pair(73, 2);
    }
}

/// `s` in the DXF's ASCII: other characters as `\U+XXXX`.
fn escaped(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii() && !c.is_ascii_control() {
                c.to_string()
            } else {
                format!("\\U+{:04X}", c as u32)
            }
        })
        .collect()
}
