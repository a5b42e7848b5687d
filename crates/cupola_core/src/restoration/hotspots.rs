//! Hotspots: places on the monument where today's fabric and one or more proposed
//! restorations can be shown in turn, from the same camera.
//!
//! A hotspot names glTF nodes: those of today's state (a gap, an infill, patches of cement)
//! and, for each alternative, the nodes that replace them. A state is shown by making its nodes
//! visible and every other node the hotspot names hidden; nodes no hotspot names are never
//! touched. Alternatives are drawn highlighted (a colour, red by default as restoration
//! drawings are, solid or see-through) or as built (in their own materials).
//!
//! What starts hidden follows from this: every node an alternative names that today's state
//! does not ([`hidden_at_start`]), so a scene says it in one way only.

use crate::georef::Enh;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The camera a hotspot flies to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HotspotView {
    pub eye: Enh,
    pub target: Enh,
}

/// How an alternative is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Presentation {
    /// In one colour (linear RGB), `opacity` 1 for solid, less to see today's fabric through it.
    Highlighted { colour: [f32; 3], opacity: f32 },
    /// In the nodes' own materials.
    AsBuilt,
}

impl Default for Presentation {
    fn default() -> Self {
        Presentation::Highlighted {
            colour: RESTORATION_RED,
            opacity: 1.0,
        }
    }
}

/// The red of restoration drawings, linear RGB.
pub const RESTORATION_RED: [f32; 3] = [0.9, 0.08, 0.05];

/// One proposed restoration of a hotspot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alternative {
    pub name: String,
    pub nodes: Vec<String>,
    #[serde(default)]
    pub presentation: Presentation,
}

/// A hotspot of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hotspot {
    /// Unique within the scene; used on the command line and in the session file.
    pub id: String,
    pub title: String,
    /// Paragraphs separated by blank lines.
    #[serde(default)]
    pub description: String,
    /// Where its marker stands, in the scene's CRS.
    pub anchor: Enh,
    pub view: HotspotView,
    /// Today's nodes (may be empty: a gap is shown by the absence of the crown).
    #[serde(default)]
    pub today: Vec<String>,
    pub alternatives: Vec<Alternative>,
}

/// The name of today's state, which every hotspot has.
pub const TODAY: &str = "today";

impl Hotspot {
    /// The state names: `today` first, then the alternatives'.
    pub fn state_names(&self) -> Vec<&str> {
        std::iter::once(TODAY)
            .chain(self.alternatives.iter().map(|a| a.name.as_str()))
            .collect()
    }

    /// The alternative state `state` shows (1 the first; `None` for today, 0, or past the
    /// last).
    pub fn alternative(&self, state: usize) -> Option<&Alternative> {
        self.alternatives.get(state.checked_sub(1)?)
    }

    /// The state of that name (0 is today), matched ignoring case.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names()
            .iter()
            .position(|s| s.eq_ignore_ascii_case(name))
    }

    /// The description's paragraphs (split at blank lines), each on one line.
    pub fn paragraphs(&self) -> Vec<String> {
        self.description
            .split("\n\n")
            .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
            .filter(|p| !p.is_empty())
            .collect()
    }

    /// Every node the hotspot names.
    pub fn nodes(&self) -> BTreeSet<&str> {
        self.today
            .iter()
            .chain(self.alternatives.iter().flat_map(|a| &a.nodes))
            .map(String::as_str)
            .collect()
    }

    /// Which of its nodes are visible in state `state` (0 today, k the k-th alternative), and
    /// the presentation of those an alternative shows.
    pub fn visibility(&self, state: usize) -> BTreeMap<&str, Option<Presentation>> {
        let shown: BTreeSet<&str> = match state {
            0 => self.today.iter().map(String::as_str).collect(),
            k => self
                .alternative(k)
                .map(|a| a.nodes.iter().map(String::as_str).collect())
                .unwrap_or_default(),
        };
        let presentation = self.alternative(state).map(|a| a.presentation);
        self.nodes()
            .into_iter()
            .map(|n| {
                let p = if shown.contains(n) {
                    // Today's fabric within an alternative is not a proposal: as built.
                    Some(if self.today.iter().any(|t| t == n) {
                        Presentation::AsBuilt
                    } else {
                        presentation.unwrap_or(Presentation::AsBuilt)
                    })
                } else {
                    None
                };
                (n, p)
            })
            .collect()
    }
}

/// One stop of a scene's guided tour: a viewpoint, or a hotspot shown in one of its states,
/// with the caption read out to the room.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TourStop {
    /// A viewpoint of the scene to glide to…
    #[serde(default)]
    pub viewpoint: Option<String>,
    /// …or a hotspot, whose view the tour glides to.
    #[serde(default)]
    pub hotspot: Option<String>,
    /// The hotspot's state to show (today when absent).
    #[serde(default)]
    pub state: Option<String>,
    #[serde(default)]
    pub caption: String,
}

/// The nodes hidden when every hotspot shows today.
pub fn hidden_at_start(hotspots: &[Hotspot]) -> BTreeSet<String> {
    let mut hidden = BTreeSet::new();
    for h in hotspots {
        for (n, p) in h.visibility(0) {
            if p.is_none() {
                hidden.insert(n.to_owned());
            }
        }
    }
    // A node one hotspot shows today stays shown.
    for h in hotspots {
        for t in &h.today {
            hidden.remove(t);
        }
    }
    hidden
}

/// Node visibility for a choice of state per hotspot (`choices[i]` for `hotspots[i]`),
/// hotspots later in the list winning where two name the same node.
pub fn visibility_for(
    hotspots: &[Hotspot],
    choices: &[usize],
) -> BTreeMap<String, Option<Presentation>> {
    let mut out = BTreeMap::new();
    for (h, &c) in hotspots.iter().zip(choices) {
        for (n, p) in h.visibility(c) {
            out.insert(n.to_owned(), p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hotspot() -> Hotspot {
        Hotspot {
            id: "door".into(),
            title: "West door".into(),
            description: String::new(),
            anchor: Enh::new(0.0, 0.0, 0.0),
            view: HotspotView {
                eye: Enh::new(0.0, 0.0, 0.0),
                target: Enh::new(1.0, 0.0, 0.0),
            },
            today: vec!["cement".into()],
            alternatives: vec![
                Alternative {
                    name: "Reopened".into(),
                    nodes: vec!["leaves".into()],
                    presentation: Presentation::default(),
                },
                Alternative {
                    name: "Glazed".into(),
                    nodes: vec!["glass".into(), "frame".into()],
                    presentation: Presentation::AsBuilt,
                },
            ],
        }
    }

    #[test]
    fn each_state_shows_its_nodes_and_hides_the_hotspots_others() {
        let h = hotspot();
        assert_eq!(h.state_names(), ["today", "Reopened", "Glazed"]);
        assert_eq!(h.state_index("glazed"), Some(2));
        // State k is the k-th alternative; today and past the last are none.
        assert_eq!(h.alternative(2).map(|a| a.name.as_str()), Some("Glazed"));
        assert!(h.alternative(0).is_none() && h.alternative(3).is_none());
        let today = h.visibility(0);
        assert_eq!(today["cement"], Some(Presentation::AsBuilt));
        assert!(today["leaves"].is_none() && today["glass"].is_none());
        let a = h.visibility(1);
        assert_eq!(a["leaves"], Some(Presentation::default()));
        assert!(a["cement"].is_none() && a["frame"].is_none());
        let b = h.visibility(2);
        assert_eq!(b["frame"], Some(Presentation::AsBuilt));
        assert_eq!(b.len(), 4);
        assert_eq!(
            hidden_at_start(&[h]),
            ["frame", "glass", "leaves"].map(String::from).into()
        );
    }
}
