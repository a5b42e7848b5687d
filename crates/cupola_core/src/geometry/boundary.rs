//! Boundary loops: directed edges chained into loops, as the boundary of a set of triangles
//! (a zone, an island) is traced; and whether a point lies inside a loop.

use crate::geometry::incidence::Incidence;

/// Chains directed edges into loops, each edge used once: from a→b, on along an unused edge
/// from b (the first in id order where several leave b), until the loop closes or no edge
/// goes on. Loops come out in the order of their least edge.
pub fn chain_loops(mut edges: Vec<(u32, u32)>) -> Vec<Vec<u32>> {
    edges.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut loops = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let first = edges[start].0;
        let mut chain = vec![first];
        let mut at = edges[start].1;
        while at != first {
            chain.push(at);
            let from = edges.partition_point(|e| e.0 < at);
            let next = (from..edges.len())
                .take_while(|&i| edges[i].0 == at)
                .find(|&i| !used[i]);
            match next {
                Some(i) => {
                    used[i] = true;
                    at = edges[i].1;
                }
                None => break,
            }
        }
        loops.push(chain);
    }
    loops
}

/// Boundary loops of a triangle mesh: its edges that no triangle shares in the opposite
/// direction, chained in the triangles' winding (counter-clockwise around the outside of a
/// well-oriented island). Loops that do not close (a non-manifold vertex) come out open.
pub fn boundary_loops(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    // Each vertex's edges out, from the triangles at it (linear, where a sort of every edge
    // of an island was most of the time it took to trace it): an edge lies on the boundary
    // where its end has no edge back.
    let indices = triangles.as_flattened();
    let vertices = indices.iter().max().map_or(0, |&v| v as usize + 1);
    let at = Incidence::of_indices(indices, vertices);
    // The far end of the edge that leaves corner `c` in its triangle's winding.
    let next = |c: u32| indices[(c - c % 3 + (c + 1) % 3) as usize];
    let mut list: Vec<(u32, u32)> = Vec::new();
    let mut ends: Vec<u32> = Vec::new();
    for a in 0..vertices as u32 {
        ends.clear();
        ends.extend(at.corners(a as usize).iter().map(|&c| next(c)));
        ends.retain(|&b| b != a);
        ends.sort_unstable();
        ends.dedup();
        for &b in &ends {
            if !at.corners(b as usize).iter().any(|&c| next(c) == a) {
                list.push((a, b));
            }
        }
    }
    chain_loops(list)
}

/// Whether `p` lies inside the closed polygon `ring` (even–odd rule: a ray from `p` crosses
/// its edges an odd number of times).
pub fn encloses(ring: &[glam::DVec2], p: glam::DVec2) -> bool {
    let mut inside = false;
    for k in 0..ring.len() {
        let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_square_with_a_square_hole_gives_two_loops() {
        // Outer 0→1→2→3, inner 4→7→6→5 (the other way round), given shuffled.
        let edges = vec![
            (2, 3),
            (4, 7),
            (0, 1),
            (6, 5),
            (3, 0),
            (7, 6),
            (1, 2),
            (5, 4),
        ];
        let loops = super::chain_loops(edges);
        assert_eq!(loops, vec![vec![0, 1, 2, 3], vec![4, 7, 6, 5]]);
        // An open chain stops where no edge goes on.
        assert_eq!(
            super::chain_loops(vec![(1, 2), (0, 1)]),
            vec![vec![0, 1, 2]]
        );
    }

    /// The boundary as its definition gives it: every distinct directed edge whose reverse
    /// no triangle has, by a search of all edges.
    fn boundary_by_search(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let all: Vec<(u32, u32)> = triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .filter(|(a, b)| a != b)
            .collect();
        let mut list: Vec<(u32, u32)> = all
            .iter()
            .copied()
            .filter(|&(a, b)| !all.contains(&(b, a)))
            .collect();
        list.sort_unstable();
        list.dedup();
        super::chain_loops(list)
    }

    #[test]
    fn boundaries_of_soups_are_the_edges_no_triangle_turns_back() {
        // Grids with triangles left out, repeated, turned over, collapsed and fanned round
        // one vertex: holes, non-manifold edges and vertices, degenerate triangles.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        };
        for case in 0..200 {
            let side = 2 + next(8) as u32;
            let id = |i: u32, j: u32| i * (side + 1) + j;
            let mut tris = Vec::new();
            for i in 0..side {
                for j in 0..side {
                    for t in [
                        [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                        [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                    ] {
                        match next(12) {
                            0 => {}
                            1 => tris.extend([t, t]),
                            2 => tris.push([t[0], t[2], t[1]]),
                            3 => tris.push([t[0], t[0], t[1]]),
                            _ => tris.push(t),
                        }
                    }
                }
            }
            if case % 3 == 0 {
                let hub = id(side / 2, side / 2);
                tris.extend((0..side).map(|k| [hub, id(side, k), id(side, k + 1)]));
            }
            assert_eq!(
                super::boundary_loops(&tris),
                boundary_by_search(&tris),
                "case {case}"
            );
        }
        assert!(super::boundary_loops(&[]).is_empty());
    }
}
