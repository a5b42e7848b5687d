//! Point clouds as scanners and offices hold them: LAS and LAZ (the `las` crate, with `laz`),
//! E57 (the `e57` crate), and a PLY with vertices and no faces, read into a [`Cloud`] in
//! `f64` in the file's frame (LAS's scale and offset applied in `f64`, so coordinates read
//! back as the file holds them, to its own step).
//!
//! What Cupola does with a cloud: `cupola info` describes it, the walkthrough draws and
//! measures it as points ([`crate::visit::point_cloud`]), and `segment` and `develop` mesh a
//! dome's or a vault's cloud ([`crate::geometry::cloud_surface`], through
//! [`super::model::cloud_surface`]) and go on as with a mesh.
//!
//! A cloud whose [`bounds`] needs its points (a face-less PLY, an E57 without its scans'
//! boxes) is read once for them and kept for the [`read`] that draws it, while the file stays
//! as it was.

use glam::DVec3;
use std::path::Path;

/// The cloud formats, as a user reads them.
pub const FORMATS: &str =
    "a LAS or LAZ (.las, .laz), E57 (.e57) or face-less PLY (.ply) point cloud";

/// Points are read this many at a time, so a header that lies about their number takes no
/// more memory than the points that are there.
const CHUNK: u64 = 1 << 20;

/// A point cloud read from a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cloud {
    /// The format, as `info` names it (`LAS 1.4, point format 7`, `E57`, `PLY`).
    pub format: String,
    /// The points in the file's frame, metres (z up for LAS and E57).
    pub points: Vec<DVec3>,
    /// sRGB colours, one per point, or none.
    pub colors: Vec<[u8; 3]>,
    /// Intensities in 0..1, one per point, or none.
    pub intensity: Vec<f32>,
    /// LAS's scale and offset of x, y, z (`None` for other formats).
    pub scale_offset: Option<[(f64, f64); 3]>,
    /// What a user should know.
    pub warnings: Vec<String>,
}

/// Reads a LAS, LAZ, E57 or face-less PLY file. Fails naming the point or the part of the
/// file that is wrong.
pub fn read(path: &Path) -> Result<Cloud, String> {
    if !path.exists() {
        return Err("the file does not exist".into());
    }
    if let Some(cloud) = FileStamp::of(path).and_then(|stamp| READ_FOR_BOUNDS.take(&stamp)) {
        return Ok(cloud);
    }
    read_file(path)
}

fn read_file(path: &Path) -> Result<Cloud, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    // The readers are other people's: a file they stumble on is refused, not a crash.
    let read = || match ext.as_deref() {
        Some("las" | "laz") => las(path),
        Some("e57") => e57(path),
        Some("ply") => ply(path),
        _ => Err(format!("not {FORMATS}")),
    };
    let cloud = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read))
        .unwrap_or_else(|_| Err("the file's reader failed on it: it is damaged".into()))?;
    if let Some(k) = cloud.points.iter().position(|p| !p.is_finite()) {
        return Err(format!("point {k} is not a number ({})", cloud.points[k]));
    }
    if cloud.points.is_empty() {
        return Err("it holds no points".into());
    }
    Ok(cloud)
}

/// Whether a file is a point cloud: a LAS, LAZ or E57, or a PLY with no faces.
pub fn is_cloud(path: &Path) -> bool {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("las" | "laz" | "e57") => true,
        Some("ply") => super::ply::has_faces(path).is_ok_and(|faces| !faces),
        _ => false,
    }
}

/// The box of a cloud's points in the file's frame: a LAS or LAZ header's, or the box of an
/// E57's scans' own boxes placed by their poses (which holds the points, a little more than
/// them where a pose turns its scan), when it is a box of finite numbers that holds the first
/// point (some writers leave it at zero, which would read a CRS's cloud as local metres);
/// else the points', read.
pub fn bounds(path: &Path) -> Result<(DVec3, DVec3), String> {
    let is_e57 = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("e57"));
    if is_e57 && let Ok(Some(b)) = std::panic::catch_unwind(|| e57_header_bounds(path)) {
        return Ok(b);
    }
    let is_las = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("las") || e.eq_ignore_ascii_case("laz"));
    if is_las {
        check_las_sizes(path)?;
        let header = std::panic::catch_unwind(|| {
            let mut reader = las::Reader::from_path(path).ok()?;
            let b = reader.header().bounds();
            let data = reader.read_points(1).ok()?;
            let first = data.points().next()?.ok()?;
            Some((b, DVec3::new(first.x, first.y, first.z)))
        });
        if let Ok(Some((b, first))) = header {
            let (lo, hi) = (
                DVec3::new(b.min.x, b.min.y, b.min.z),
                DVec3::new(b.max.x, b.max.y, b.max.z),
            );
            // A header's box is written to its own step: a point may stand that far outside.
            let holds = first.cmpge(lo - 0.01).all() && first.cmple(hi + 0.01).all();
            if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() && holds {
                return Ok((lo, hi));
            }
        }
    }
    let points_box = |cloud: &Cloud| {
        cloud
            .points
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            })
    };
    let stamp = FileStamp::of(path);
    if let Some(b) = stamp
        .as_ref()
        .and_then(|s| READ_FOR_BOUNDS.with(s, points_box))
    {
        return Ok(b);
    }
    let cloud = read(path)?;
    let b = points_box(&cloud);
    if let Some(stamp) = stamp {
        READ_FOR_BOUNDS.keep(stamp, cloud, std::time::SystemTime::now());
    }
    Ok(b)
}

/// The cloud [`bounds`] last had to read whole, kept for the [`read`] that follows it: a scene
/// around a face-less PLY (or an E57 without its scans' boxes) is checked, then drawn, and its
/// points would otherwise be read twice. One cloud at most, given to the first `read` of the
/// same file unchanged and dropped from here then.
static READ_FOR_BOUNDS: Kept = Kept(std::sync::Mutex::new(None));

/// How long a file must have been left alone before its read is kept: a write within the
/// file system's clock step could change its bytes and leave its stamp as it was (git's
/// "racy" files); a file untouched for longer is told changed by its stamp.
const STEADY: std::time::Duration = std::time::Duration::from_secs(2);

/// What tells a file unchanged: its place, length, modification and (on Unix) its inode and
/// status-change time, which no program sets back.
#[derive(Clone, Debug, PartialEq)]
struct FileStamp {
    path: std::path::PathBuf,
    len: u64,
    modified: std::time::SystemTime,
    /// The inode, and the status change in nanoseconds since 1970 (Unix only).
    node: Option<(u64, i128)>,
}

impl FileStamp {
    fn of(path: &Path) -> Option<FileStamp> {
        let meta = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let node = {
            use std::os::unix::fs::MetadataExt;
            Some((
                meta.ino(),
                meta.ctime() as i128 * 1_000_000_000 + meta.ctime_nsec() as i128,
            ))
        };
        #[cfg(not(unix))]
        let node = None;
        Some(FileStamp {
            path: std::fs::canonicalize(path).ok()?,
            len: meta.len(),
            modified: meta.modified().ok()?,
            node,
        })
    }

    /// Whether the file was last touched at least [`STEADY`] before `now`.
    fn steady_at(&self, now: std::time::SystemTime) -> bool {
        let changed = self.node.map_or(self.modified, |(_, ns)| {
            let since = std::time::Duration::from_nanos(ns.clamp(0, u64::MAX as i128) as u64);
            self.modified.max(std::time::UNIX_EPOCH + since)
        });
        now.duration_since(changed).is_ok_and(|d| d >= STEADY)
    }
}

struct Kept(std::sync::Mutex<Option<(FileStamp, Cloud)>>);

impl Kept {
    fn lock(&self) -> std::sync::MutexGuard<'_, Option<(FileStamp, Cloud)>> {
        // A reader's panic is caught in `read`, never while this is held: the data is whole.
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Keeps `cloud`, read from the file `stamp` describes, if that file was steady at `now`.
    fn keep(&self, stamp: FileStamp, cloud: Cloud, now: std::time::SystemTime) {
        if stamp.steady_at(now) {
            *self.lock() = Some((stamp, cloud));
        }
    }

    /// `f` of the kept cloud, if it was read from the file as `stamp` finds it.
    fn with<R>(&self, stamp: &FileStamp, f: impl FnOnce(&Cloud) -> R) -> Option<R> {
        match &*self.lock() {
            Some((kept, cloud)) if kept == stamp => Some(f(cloud)),
            _ => None,
        }
    }

    /// The kept cloud, if it was read from the file as `stamp` finds it; it is kept no more.
    fn take(&self, stamp: &FileStamp) -> Option<Cloud> {
        let mut kept = self.lock();
        if kept.as_ref().is_some_and(|(k, _)| k == stamp) {
            kept.take().map(|(_, cloud)| cloud)
        } else {
            None
        }
    }
}

fn las(path: &Path) -> Result<Cloud, String> {
    check_las_sizes(path)?;
    let mut reader = las::Reader::from_path(path).map_err(|e| format!("not a LAS file: {e}"))?;
    let header = reader.header().clone();
    let format = header.point_format();
    let t = header.transforms();
    let mut cloud = Cloud {
        format: format!(
            "{} {}.{}, point format {}",
            if format.is_compressed { "LAZ" } else { "LAS" },
            header.version().major,
            header.version().minor,
            format
                .to_u8()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ),
        scale_offset: Some([
            (t.x.scale, t.x.offset),
            (t.y.scale, t.y.offset),
            (t.z.scale, t.z.offset),
        ]),
        ..Default::default()
    };
    let declared = header.number_of_points();
    let mut colours: Vec<[u16; 3]> = Vec::new();
    loop {
        let data = reader
            .read_points(CHUNK)
            .map_err(|e| format!("point {}: {e}", cloud.points.len()))?;
        if data.is_empty() {
            break;
        }
        for point in data.points() {
            let point = point.map_err(|e| format!("point {}: {e}", cloud.points.len()))?;
            cloud.points.push(DVec3::new(point.x, point.y, point.z));
            cloud.intensity.push(point.intensity as f32 / 65535.0);
            if let Some(c) = point.color {
                colours.push([c.red, c.green, c.blue]);
            }
        }
        if cloud.points.len() as u64 >= declared {
            break;
        }
    }
    // LAS colours are 16-bit; some writers store 8-bit values in them.
    let wide = colours.iter().flatten().any(|&v| v > 255);
    cloud.colors = colours
        .iter()
        .map(|c| c.map(|v| if wide { (v >> 8) as u8 } else { v as u8 }))
        .collect();
    if cloud.intensity.iter().all(|&i| i == 0.0) {
        cloud.intensity.clear();
    }
    if (cloud.points.len() as u64) < declared {
        cloud.warnings.push(format!(
            "the header says {declared} points; the file holds {}",
            cloud.points.len()
        ));
    }
    if cloud.colors.len() != cloud.points.len() {
        cloud.colors.clear();
    }
    Ok(cloud)
}

/// The sizes a LAS or LAZ header gives, checked against the file's length before the `las`
/// crate reads it: it reserves what they say, and a lying one (an extended record of 40 GB,
/// a LAZ chunk table of four billion entries) stops the process for want of memory, which no
/// error handling can catch.
fn check_las_sizes(path: &Path) -> Result<(), String> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).map_err(|e| format!("cannot open it: {e}"))?;
    let len = f.metadata().map_err(|e| e.to_string())?.len();
    let mut at = |offset: u64, n: usize| -> Result<Vec<u8>, String> {
        if offset.checked_add(n as u64).is_none_or(|end| end > len) {
            return Err(format!(
                "it ends before byte {}",
                offset.saturating_add(n as u64)
            ));
        }
        let mut b = vec![0u8; n];
        f.seek(SeekFrom::Start(offset))
            .and_then(|_| f.read_exact(&mut b))
            .map_err(|e| format!("cannot read byte {offset}: {e}"))?;
        Ok(b)
    };
    let head = at(0, 227).map_err(|e| format!("not a LAS file: {e}"))?;
    if &head[..4] != b"LASF" {
        return Err("not a LAS file: it does not begin with `LASF`".into());
    }
    let u16_at = |b: &[u8], k: usize| u16::from_le_bytes([b[k], b[k + 1]]) as u64;
    let u32_at = |b: &[u8], k: usize| u32::from_le_bytes(b[k..k + 4].try_into().expect("4")) as u64;
    let u64_at = |b: &[u8], k: usize| u64::from_le_bytes(b[k..k + 8].try_into().expect("8"));
    let (minor, header_size) = (head[25], u16_at(&head, 94));
    let (data_at, vlrs) = (u32_at(&head, 96), u32_at(&head, 100));
    if header_size < 227 || data_at < header_size || data_at > len {
        return Err(format!(
            "the header says it is {header_size} bytes and the points begin at byte {data_at}, \
             in a file of {len}"
        ));
    }
    // Each variable-length record has a 54-byte header before the points.
    if vlrs.saturating_mul(54) > data_at - header_size {
        return Err(format!(
            "the header counts {vlrs} variable-length records, more than fit before the points"
        ));
    }
    if minor >= 4 && header_size >= 375 {
        let ext = at(235, 12)?;
        let (first, count) = (u64_at(&ext, 0), u32_at(&ext, 8));
        let mut next = first;
        for k in 0..count {
            let record = at(next, 60).map_err(|e| format!("extended record {k}: {e}"))?;
            next = next.saturating_add(60).saturating_add(u64_at(&record, 20));
            if next > len {
                return Err(format!("extended record {k} runs past the file's end"));
            }
        }
    }
    // A LAZ file's points begin with where its chunk table is; the table with its count.
    if head[104] & 0x80 != 0 || head[104] & 0x40 != 0 {
        let table = u64_at(&at(data_at, 8)?, 0);
        if table != u64::MAX {
            let entry = at(table, 8).map_err(|e| format!("the LAZ chunk table: {e}"))?;
            let chunks = u32_at(&entry, 4);
            if chunks > len {
                return Err(format!(
                    "the LAZ chunk table counts {chunks} chunks in a file of {len} bytes"
                ));
            }
        }
    }
    Ok(())
}

/// The box an E57's headers give its points ([`bounds`]); `None` where a scan
/// has none, or not of finite numbers, or it misses the first point.
fn e57_header_bounds(path: &Path) -> Option<(DVec3, DVec3)> {
    let mut reader = e57::E57Reader::from_file(path).ok()?;
    let scans = reader.pointclouds();
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for pc in &scans {
        let b = pc.cartesian_bounds.as_ref()?;
        let min = DVec3::new(b.x_min?, b.y_min?, b.z_min?);
        let max = DVec3::new(b.x_max?, b.y_max?, b.z_max?);
        if !(min.is_finite() && max.is_finite() && min.cmple(max).all()) {
            return None;
        }
        // The scan's box is in its own frame: its corners go where its pose takes them.
        let pose = |p: DVec3| match &pc.transform {
            Some(t) => {
                let (q, d) = (&t.rotation, &t.translation);
                glam::DQuat::from_xyzw(q.x, q.y, q.z, q.w).normalize() * p
                    + DVec3::new(d.x, d.y, d.z)
            }
            None => p,
        };
        for k in 0..8 {
            let corner = DVec3::select(
                glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0),
                max,
                min,
            );
            let q = pose(corner);
            (lo, hi) = (lo.min(q), hi.max(q));
        }
    }
    // The first valid point of the first scan, placed, within the box.
    let mut points = reader.pointcloud_simple(scans.first()?).ok()?;
    points.apply_pose(true);
    let first = points.take(1000).find_map(|p| match p.ok()?.cartesian {
        e57::CartesianCoordinate::Valid { x, y, z } => Some(DVec3::new(x, y, z)),
        _ => None,
    })?;
    let holds = first.cmpge(lo - 0.01).all() && first.cmple(hi + 0.01).all();
    (lo.is_finite() && hi.is_finite() && holds).then_some((lo, hi))
}

fn e57(path: &Path) -> Result<Cloud, String> {
    let mut reader =
        e57::E57Reader::from_file(path).map_err(|e| format!("not an E57 file: {e}"))?;
    let mut cloud = Cloud {
        format: "E57".into(),
        ..Default::default()
    };
    let scans = reader.pointclouds();
    let mut invalid = 0usize;
    for (s, pc) in scans.iter().enumerate() {
        let mut points = reader
            .pointcloud_simple(pc)
            .map_err(|e| format!("scan {s}: {e}"))?;
        // Each scan placed by its pose, as the scanner registered it.
        points.apply_pose(true);
        for (k, p) in points.enumerate() {
            let p = p.map_err(|e| format!("scan {s}, point {k}: {e}"))?;
            let e57::CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                invalid += 1;
                continue;
            };
            cloud.points.push(DVec3::new(x, y, z));
            if let Some(c) = p.color {
                cloud.colors.push(
                    [c.red, c.green, c.blue].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8),
                );
            }
            if let Some(i) = p.intensity {
                cloud.intensity.push(i.clamp(0.0, 1.0));
            }
        }
    }
    if scans.len() > 1 {
        cloud.format = format!("E57, {} scans", scans.len());
    }
    if invalid > 0 {
        cloud.warnings.push(format!(
            "{invalid} points have no valid position and are left out"
        ));
    }
    if cloud.colors.len() != cloud.points.len() {
        cloud.colors.clear();
    }
    if cloud.intensity.len() != cloud.points.len() {
        cloud.intensity.clear();
    }
    Ok(cloud)
}

fn ply(path: &Path) -> Result<Cloud, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
    let model = super::ply::points_and_faces(&bytes, path)?;
    let mut cloud = Cloud {
        format: "PLY".into(),
        warnings: model.warnings,
        ..Default::default()
    };
    for m in model.meshes {
        if !m.indices.is_empty() {
            return Err("it has faces: a mesh, not a point cloud".into());
        }
        if m.colors.len() == m.positions.len() {
            cloud
                .colors
                .extend(m.colors.iter().map(|c| [c[0], c[1], c[2]]));
        }
        // Moved, not copied, when the file holds one element of vertices (as they all do).
        if cloud.points.is_empty() {
            cloud.points = m.positions;
        } else {
            cloud.points.extend(m.positions);
        }
    }
    if cloud.colors.len() != cloud.points.len() {
        cloud.colors.clear();
    }
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    fn face_less_ply(path: &Path, points: &[[f32; 3]]) {
        let mut text = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\n\
             property float y\nproperty float z\nend_header\n",
            points.len()
        );
        for p in points {
            text += &format!("{} {} {}\n", p[0], p[1], p[2]);
        }
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn a_cloud_read_for_its_bounds_is_given_once_to_the_read_of_the_same_file_unchanged() {
        let dir = std::env::temp_dir().join(format!("cupola-kept-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scan.ply");
        face_less_ply(&path, &[[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
        // Modified well before the rewrite below, which the clock's step could not hide.
        let file = std::fs::File::options().write(true).open(&path).unwrap();
        file.set_modified(SystemTime::now() - Duration::from_secs(10))
            .unwrap();
        drop(file);
        let cloud = read_file(&path).unwrap();
        let stamp = FileStamp::of(&path).unwrap();
        let kept = Kept(std::sync::Mutex::new(None));

        // Just written: within the clock's step of a change, so not kept.
        let now = SystemTime::now();
        assert!(!stamp.steady_at(now));
        kept.keep(stamp.clone(), cloud.clone(), now);
        assert_eq!(kept.take(&stamp), None);

        // Left alone long enough: kept, seen by `with`, then taken once.
        let later = now + STEADY + Duration::from_millis(10);
        assert!(stamp.steady_at(later));
        kept.keep(stamp.clone(), cloud.clone(), later);
        assert_eq!(kept.with(&stamp, |c| c.points.len()), Some(2));
        assert_eq!(kept.take(&stamp), Some(cloud.clone()));
        assert_eq!(kept.take(&stamp), None);

        // Rewritten with as many bytes: its stamp is another, so the kept read is not given.
        kept.keep(stamp.clone(), cloud.clone(), later);
        face_less_ply(&path, &[[9.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
        let rewritten = FileStamp::of(&path).unwrap();
        assert_eq!(rewritten.len, stamp.len);
        assert_ne!(rewritten, stamp);
        assert_eq!(kept.take(&rewritten), None);
        assert_eq!(read(&path).unwrap().points[0], DVec3::new(9.0, 0.0, 0.0));

        // The same file by another name is the same file.
        let other_name = dir.join(".").join("scan.ply");
        assert_eq!(FileStamp::of(&other_name), Some(rewritten));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_face_less_ply_checked_for_its_bounds_then_drawn_is_read_once() {
        let dir = std::env::temp_dir().join(format!("cupola-once-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scan.ply");
        face_less_ply(
            &path,
            &[[-1.0, 0.5, 0.0], [1.0, 2.0, 3.0], [0.0, 0.0, -2.0]],
        );
        // Only a file left alone is kept (its status-change time cannot be set back).
        std::thread::sleep(STEADY + Duration::from_millis(100));
        let stamp = FileStamp::of(&path).unwrap();
        let b = bounds(&path).unwrap();
        assert_eq!(b, (DVec3::new(-1.0, 0.0, -2.0), DVec3::new(1.0, 2.0, 3.0)));
        assert_eq!(READ_FOR_BOUNDS.with(&stamp, |c| c.points.len()), Some(3));
        assert_eq!(bounds(&path).unwrap(), b);
        assert_eq!(read(&path).unwrap(), read_file(&path).unwrap());
        assert_eq!(READ_FOR_BOUNDS.with(&stamp, |c| c.points.len()), None);
        std::fs::remove_dir_all(&dir).ok();
    }
}
