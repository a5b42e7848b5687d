//! Boundary loops: directed edges chained into loops, as the boundary of a set of triangles
//! (a zone, an island) is traced; and whether a point lies inside a loop.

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
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .filter(|(a, b)| a != b)
        .collect();
    edges.sort_unstable();
    let inner = |(a, b): (u32, u32)| edges.binary_search(&(b, a)).is_ok();
    let mut list: Vec<(u32, u32)> = edges.iter().copied().filter(|e| !inner(*e)).collect();
    list.dedup();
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
}
