//! A DXF drawing being written, as DXF R12 (AC1009): the version every CAD program, QGIS
//! (GDAL) and ezdxf read, which needs no object handles. Group codes and their values, a line
//! each; coordinates in metres to the micrometre; text outside ASCII as `\U+XXXX`, as AutoCAD
//! reads it. The rooms that draw (a development's zones, the walkthrough's measurements)
//! choose their layers and entities; this writes them.
//!
//! The `dxf` crate was tried first: its R2000 files gave each block's `ENDBLK` the handle of
//! its `BLOCK` and left the tables' heads without one, which ezdxf's audit reports as
//! duplicate handles and repairs; these files audit clean.

use glam::{DVec2, DVec3};
use std::fmt::Write as _;

/// A DXF file being written.
#[derive(Default)]
pub struct Dxf {
    text: String,
}

impl Dxf {
    /// A drawing in metres (`$INSUNITS` 6) over `min`–`max`, with its line type, text style and
    /// `layers` (name, AutoCAD colour index) declared; the caller writes its sections next.
    pub fn with_layers(min: DVec3, max: DVec3, layers: &[(&str, u8)]) -> Dxf {
        let mut w = Dxf::default();
        w.section("HEADER");
        w.pair(9, "$ACADVER");
        w.pair(1, "AC1009");
        w.pair(9, "$INSUNITS");
        w.pair(70, 6);
        w.pair(9, "$EXTMIN");
        w.point3(10, min);
        w.pair(9, "$EXTMAX");
        w.point3(10, max);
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
            .iter()
            .chain(layers)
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
        w
    }

    pub fn pair(&mut self, code: u16, value: impl std::fmt::Display) {
        let _ = write!(self.text, "{code:>3}\n{value}\n");
    }

    /// A point at `code` (10: x, 20: y, 30: z = 0), to the micrometre.
    pub fn point(&mut self, code: u16, p: DVec2) {
        self.point3(code, p.extend(0.0));
    }

    /// A point in 3D at `code` (10, 20, 30), to the micrometre.
    pub fn point3(&mut self, code: u16, p: DVec3) {
        self.pair(code, format!("{:.6}", p.x));
        self.pair(code + 10, format!("{:.6}", p.y));
        self.pair(code + 20, format!("{:.6}", p.z));
    }

    pub fn section(&mut self, name: &str) {
        self.pair(0, "SECTION");
        self.pair(2, name);
    }

    /// A table of `records`, each its group codes and values.
    pub fn table(&mut self, name: &str, records: &[Vec<(u16, String)>]) {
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

    /// A polyline in the plane (R12's, its vertices following it) on `layer`.
    pub fn polyline(&mut self, layer: &str, points: impl IntoIterator<Item = DVec2>, closed: bool) {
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

    /// A 3D polyline (flag 8; its vertices flagged 32) on `layer`.
    pub fn polyline3(
        &mut self,
        layer: &str,
        points: impl IntoIterator<Item = DVec3>,
        closed: bool,
    ) {
        self.pair(0, "POLYLINE");
        self.pair(8, layer);
        self.pair(66, 1);
        self.point3(10, DVec3::ZERO);
        self.pair(70, 8 + u8::from(closed));
        for p in points {
            self.pair(0, "VERTEX");
            self.pair(8, layer);
            self.point3(10, p);
            self.pair(70, 32);
        }
        self.pair(0, "SEQEND");
        self.pair(8, layer);
    }

    /// A point entity on `layer`.
    pub fn point_entity(&mut self, layer: &str, p: DVec3) {
        self.pair(0, "POINT");
        self.pair(8, layer);
        self.point3(10, p);
    }

    /// Text centred on `at`, `height` metres tall, its baseline along `along` (in the plane
    /// of the drawing, at `at`'s elevation).
    pub fn label(&mut self, layer: &str, at: DVec3, along: DVec2, height: f64, value: &str) {
        self.pair(0, "TEXT");
        self.pair(8, layer);
        self.point3(10, at);
        self.pair(40, format!("{height:.6}"));
        self.pair(1, escaped(value));
        self.pair(50, format!("{:.4}", along.y.atan2(along.x).to_degrees()));
        // Centred across and along: the alignment point is the one that counts.
        self.pair(72, 1);
        self.point3(11, at);
        self.pair(73, 2);
    }

    /// Text `height` metres tall along x, its baseline at `at`, aligned left (0), centred
    /// (1) or right (2) on it.
    pub fn text(&mut self, layer: &str, at: DVec2, height: f64, value: &str, align: u8) {
        self.pair(0, "TEXT");
        self.pair(8, layer);
        self.point(10, at);
        self.pair(40, format!("{height:.6}"));
        self.pair(1, escaped(value));
        if align != 0 {
            self.pair(72, align);
            self.point(11, at);
        }
    }

    /// The file, ended.
    pub fn finish(mut self) -> String {
        self.pair(0, "EOF");
        self.text
    }
}

/// `s` in the DXF's ASCII: other characters as `\U+XXXX`.
pub fn escaped(s: &str) -> String {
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
