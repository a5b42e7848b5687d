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
//! Written as DXF R12 by [`crate::io::dxf`] (which says why R12 and not the `dxf` crate).

use super::pdf::{named_sides, side_label};
use super::sheets::{Print, collage_layout};
use super::{Development, Island};
use crate::io::dxf::Dxf;
use glam::DVec2;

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
    let mut w = Dxf::with_layers(DVec2::ZERO.extend(0.0), layout.size_m.extend(0.0), &LAYERS);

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
    w.finish()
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
                (mid + outward * 0.4 * height).extend(0.0),
                along,
                0.4 * height,
                &text,
            );
        }
    }
    w.label("LABEL", centre.extend(0.0), DVec2::X, height, &i.name);
}
