//! Point codes: how the surveyor says, in the field, what each point measures.
//!
//! The convention Cupola reads (the README's "Survey codes" states it for users):
//!
//! ```text
//! code     := surfaces [ "/" opening ]
//! surfaces := surface { "+" surface }
//! ```
//!
//! * A **surface** is one face of the fabric, named in capitals: `WALL_EAST_IN`, `VAULT_OUT`,
//!   `FLOOR`. Names ending in `_IN` face the monument's inside, `_OUT` its outside; the two
//!   faces of one wall (`WALL_EAST_IN`, `WALL_EAST_OUT`) become one model node, `wall_east`.
//! * A point where surfaces meet — a corner, the foot of a wall on the floor, the springing of
//!   the vault — is shot once and carries every surface: `WALL_EAST_IN+VAULT_IN+GABLE_NORTH_IN`.
//!   Neighbouring surfaces join exactly along such points.
//! * `surface/OPENING` is a point of the outline of an opening in the (first) surface, shot in
//!   order around it: `WALL_EAST_IN/WINDOW_EAST_2`. The opening is a hole in the surface; when
//!   the same opening is outlined on the wall's other face, its reveal joins the two outlines.
//!   An outline whose first point is also on the surface's edge (a door on the floor) opens the
//!   surface's edge.
//! * `surface/OUTLINE` ([`OUTLINE`]) is a point of the surface's own edge, shot in order round
//!   it: the edge of a wall or floor whose outline is not convex (an apse, an L-shaped room, a
//!   stepped gable, the web of a groin vault). A point that names several surfaces is also on
//!   the outline of each later one that has an outline of its own
//!   (`VAULT_N_IN+VAULT_E_IN/OUTLINE`, a point of the groin between two webs, shot once): a
//!   surface's outline points are taken in the order shot, run by run (rows shot one after
//!   another), the runs joined end to nearest end. Without one a surface's edge is the
//!   convex hull of its points.
//!
//! Anything else (an empty code, lowercase remarks) is not a surface and is left out of the
//! reconstruction, with a warning.

/// The opening name that marks a surface's own outline rather than a hole in it.
pub const OUTLINE: &str = "OUTLINE";

/// A parsed point code.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PointCode {
    /// The surfaces the point lies on, as written (at least one).
    pub surfaces: Vec<String>,
    /// The opening whose outline the point belongs to, in the first surface.
    pub opening: Option<String>,
}

impl PointCode {
    /// Reads a code; `None` when it names no surface.
    pub fn parse(code: &str) -> Option<PointCode> {
        let code = code.trim();
        let (surfaces, opening) = match code.split_once('/') {
            Some((s, o)) => (s, Some(o.trim())),
            None => (code, None),
        };
        let surfaces: Vec<String> = surfaces
            .split('+')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .collect();
        if surfaces.is_empty() || !surfaces.iter().all(|s| is_name(s)) {
            return None;
        }
        let opening = match opening {
            Some(o) if is_name(o) => Some(o.to_owned()),
            Some(_) => return None,
            None => None,
        };
        Some(PointCode { surfaces, opening })
    }
}

fn is_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_' || c == '-')
}

/// Which side of the monument a surface faces, from its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Facing {
    Inside,
    Outside,
    /// Neither suffix: horizontal surfaces face up, others the inside.
    Unsaid,
}

/// The facing a surface's name says, and the node it belongs to (the name without its
/// `_IN`/`_OUT` suffix, in lowercase: glTF node names are lowercase in Cupola's models).
pub fn node_of(surface: &str) -> (String, Facing) {
    let (stem, facing) = if let Some(s) = surface.strip_suffix("_IN") {
        (s, Facing::Inside)
    } else if let Some(s) = surface.strip_suffix("_OUT") {
        (s, Facing::Outside)
    } else {
        (surface, Facing::Unsaid)
    };
    (stem.to_ascii_lowercase(), facing)
}

/// The other face of a wall (`WALL_EAST_IN` ↔ `WALL_EAST_OUT`), if the name has one.
pub fn other_face(surface: &str) -> Option<String> {
    if let Some(s) = surface.strip_suffix("_IN") {
        Some(format!("{s}_OUT"))
    } else {
        surface.strip_suffix("_OUT").map(|s| format!("{s}_IN"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_name_surfaces_shared_points_and_openings() {
        let c = PointCode::parse("WALL_EAST_IN+VAULT_IN").unwrap();
        assert_eq!(c.surfaces, ["WALL_EAST_IN", "VAULT_IN"]);
        assert_eq!(c.opening, None);
        let c = PointCode::parse(" WALL_EAST_IN/WINDOW_EAST_2 ").unwrap();
        assert_eq!(
            (c.surfaces.as_slice(), c.opening.as_deref()),
            (&["WALL_EAST_IN".to_owned()][..], Some("WINDOW_EAST_2"))
        );
        for bad in ["", "+", "wall east", "WALL/", "WALL/door 3"] {
            assert_eq!(PointCode::parse(bad), None, "{bad:?}");
        }
        assert_eq!(
            node_of("WALL_EAST_IN"),
            ("wall_east".into(), Facing::Inside)
        );
        assert_eq!(node_of("VAULT_OUT"), ("vault".into(), Facing::Outside));
        assert_eq!(node_of("FLOOR"), ("floor".into(), Facing::Unsaid));
        assert_eq!(other_face("GABLE_N_IN").as_deref(), Some("GABLE_N_OUT"));
        assert_eq!(other_face("FLOOR"), None);
    }
}
