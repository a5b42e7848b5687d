//! Mesh topology shared by the geometry functions: which triangles meet at each vertex, and
//! a parallel map over vertices (or any index range) on all cores.

use crate::mesh::Mesh;

/// Vertex → the corners at it (positions in the index list), compressed (CSR).
pub struct Incidence {
    start: Vec<u32>,
    corners: Vec<u32>,
}

impl Incidence {
    pub fn new(mesh: &Mesh) -> Incidence {
        let n = mesh.positions.len();
        let mut count = vec![0u32; n + 1];
        for &i in &mesh.indices {
            count[i as usize + 1] += 1;
        }
        for v in 0..n {
            count[v + 1] += count[v];
        }
        let mut fill = count.clone();
        let mut corners = vec![0u32; mesh.indices.len()];
        for (k, &i) in mesh.indices.iter().enumerate() {
            let slot = &mut fill[i as usize];
            corners[*slot as usize] = k as u32;
            *slot += 1;
        }
        Incidence {
            start: count,
            corners,
        }
    }

    /// The corners at vertex `v`: positions in the mesh's index list (triangle = corner / 3).
    pub fn corners(&self, v: usize) -> &[u32] {
        &self.corners[self.start[v] as usize..self.start[v + 1] as usize]
    }

    /// The triangles around vertex `v`.
    pub fn of(&self, v: usize) -> impl Iterator<Item = u32> + '_ {
        self.corners(v).iter().map(|c| c / 3)
    }
}

/// The triangle `t` rotated so that vertex `v` comes first.
pub fn rotated(mesh: &Mesh, t: u32, v: u32) -> [u32; 3] {
    let i = &mesh.indices[3 * t as usize..3 * t as usize + 3];
    if i[0] == v {
        [i[0], i[1], i[2]]
    } else if i[1] == v {
        [i[1], i[2], i[0]]
    } else {
        [i[2], i[0], i[1]]
    }
}

/// Runs `f` over every vertex index on all cores, collecting the results in order.
pub fn per_vertex<T: Send + Default + Clone>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let mut out = vec![T::default(); n];
    fill_per_vertex(&mut out, f);
    out
}

/// Sets `out[v] = f(v)` for every index on all cores: [`per_vertex`] into a list that is
/// already there, for loops that would otherwise take fresh memory (and its page faults)
/// every round.
pub fn fill_per_vertex<T: Send>(out: &mut [T], f: impl Fn(usize) -> T + Sync) {
    let n = out.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(n.max(1));
    let chunk = n.div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        for (c, slice) in out.chunks_mut(chunk).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (k, slot) in slice.iter_mut().enumerate() {
                    *slot = f(c * chunk + k);
                }
            });
        }
    });
}

/// Runs `f` over about equal runs of `items`, one per core, collecting the runs' results in
/// order. For cheap whole-list scans (maxima, checks) that are worth splitting when long.
pub fn per_chunk<T: Sync, R: Send>(items: &[T], f: impl Fn(&[T]) -> R + Sync) -> Vec<R> {
    per_run(items.len(), |run| f(&items[run]))
}

/// Runs `f` over about equal runs of the indices `0..n`, one per core (one run in all when
/// `n` is too small to be worth splitting), collecting the runs' results in order.
pub fn per_run<R: Send>(n: usize, f: impl Fn(std::ops::Range<usize>) -> R + Sync) -> Vec<R> {
    const SERIAL_BELOW: usize = 1 << 16;
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    if n < SERIAL_BELOW || threads == 1 {
        return vec![f(0..n)];
    }
    let chunk = n.div_ceil(threads);
    std::thread::scope(|s| {
        let f = &f;
        let runs: Vec<_> = (0..n)
            .step_by(chunk)
            .map(|first| s.spawn(move || f(first..(first + chunk).min(n))))
            .collect();
        runs.into_iter()
            .map(|r| r.join().expect("a scan worker panicked"))
            .collect()
    })
}
