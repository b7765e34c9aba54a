//! Mesh collision geometry of a URDF link: the STL file found (relative to the URDF's folder),
//! its vertices read (binary or ASCII STL, with `stl_io`) and scaled, and the capsule fitted to
//! them.
//!
//! The fit (vertices pᵢ, i = 1…n, their centroid c):
//!
//! ```text
//! u   = the unit eigenvector of the largest eigenvalue of  Σᵢ (pᵢ − c)(pᵢ − c)ᵀ / n
//! tᵢ  = (pᵢ − c)·u                           the position along the axis
//! dᵢ  = |pᵢ − c − tᵢ·u|                      the distance from the axis line
//! r   = maxᵢ dᵢ                              the radius
//! sᵢ  = √(r² − dᵢ²)                          how far past an end pᵢ may lie and stay inside
//! hi  = maxᵢ (tᵢ − sᵢ),   lo = minᵢ (tᵢ + sᵢ)   (both = (lo + hi)/2 if lo > hi)
//! capsule: the segment c + t·u, t ∈ [lo, hi], radius r
//! ```
//!
//! Vertex i lies inside when it is within r of the segment: between the ends (dᵢ ≤ r) or
//! beyond one, (tᵢ − hi)² + dᵢ² ≤ r², i.e. hi ≥ tᵢ − sᵢ — so hi and lo are the shortest ends that
//! keep every vertex in, for this axis and radius (never past the vertices' span [min tᵢ, max tᵢ]).
//! The capsule is convex, so it contains the convex hull of the vertices too.
//!
//! Over-approximation: the hull reaches every axial position t ∈ [min tᵢ, max tᵢ] within r of the
//! axis (it lies inside the cylinder of radius r about the axis, which is convex), so every point
//! of the segment is within r of the hull and every point of the capsule within 2r. The axis is
//! the principal direction, not the one of the least capsule: for a mesh as wide as it is long
//! (a cube) the axis is any of the equal directions, and r up to the vertices' largest distance
//! from c. A tessellated cylinder (long along its axis) gives its own axis, span and radius —
//! the `cylinder` primitive's capsule.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Largest mesh file read, bytes.
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// A capsule: the segment from `a` to `b` and the radius, in the frame of the points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedCapsule {
    /// One end of the segment.
    pub a: Vector3<f64>,
    /// The other end.
    pub b: Vector3<f64>,
    /// The radius.
    pub radius: f64,
}

/// The capsule fitted to `points` (module doc): it contains every point. `None` without points.
pub fn fit_capsule_points(points: &[Vector3<f64>]) -> Option<FittedCapsule> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let covariance = points
        .iter()
        .map(|p| (p - centroid) * (p - centroid).transpose())
        .sum::<Matrix3<f64>>()
        / n;
    let eigen = SymmetricEigen::new(covariance);
    let largest = eigen.eigenvalues.imax();
    let axis = eigen.eigenvectors.column(largest).normalize();
    let axis = if axis.iter().all(|v| v.is_finite()) {
        axis
    } else {
        Vector3::z()
    };
    let along: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let d = p - centroid;
            let t = d.dot(&axis);
            (t, (d - t * axis).norm())
        })
        .collect();
    let radius = along.iter().map(|&(_, d)| d).fold(0.0, f64::max);
    let slack = |d: f64| (radius * radius - d * d).max(0.0).sqrt();
    let mut hi = along
        .iter()
        .map(|&(t, d)| t - slack(d))
        .fold(f64::NEG_INFINITY, f64::max);
    let mut lo = along
        .iter()
        .map(|&(t, d)| t + slack(d))
        .fold(f64::INFINITY, f64::min);
    if lo > hi {
        // Any point of [hi, lo] holds every vertex within r: a ball.
        let mid = (lo + hi) / 2.0;
        (lo, hi) = (mid, mid);
    }
    Some(FittedCapsule {
        a: centroid + lo * axis,
        b: centroid + hi * axis,
        radius,
    })
}

/// Where a mesh `filename` of a URDF points, or why it cannot be read: `package://` (no ROS
/// package path here) and other URLs are refused; `file://` takes an absolute path; a plain path
/// is relative to `dir`, the URDF's folder (`None`: the URDF came inline, and no file is read).
pub fn resolve_mesh_path(filename: &str, dir: Option<&Path>) -> Result<PathBuf, String> {
    if filename.starts_with("package://") {
        return Err(format!(
            "mesh {filename:?}: package:// paths are not resolved (no ROS package path); give \
             the path relative to the URDF file, or a capsule, cylinder, sphere or box"
        ));
    }
    let path = match filename.strip_prefix("file://") {
        Some(path) => {
            if !Path::new(path).is_absolute() {
                return Err(format!(
                    "mesh {filename:?}: a file:// path must be absolute (file:///…)"
                ));
            }
            path
        }
        None if filename.contains("://") => {
            return Err(format!(
                "mesh {filename:?}: only files are read (a path relative to the URDF file, or \
                 file:///…)"
            ));
        }
        None => filename,
    };
    let Some(dir) = dir else {
        return Err(format!(
            "mesh {filename:?}: meshes are read by `nullspace simulate` from files beside the \
             URDF file (`arm.urdf.file`); this URDF came inline and the server reads no files: \
             give a capsule, cylinder, sphere or box"
        ));
    };
    Ok(dir.join(path))
}

/// The vertices of the STL file at `path` (binary or ASCII), each coordinate times `scale`.
pub fn read_mesh_vertices(path: &Path, scale: [f64; 3]) -> Result<Vec<Vector3<f64>>, String> {
    let shown = path.display();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if extension.as_deref() != Some("stl") {
        return Err(format!(
            "{shown}: only STL meshes (.stl) are read, not {}; give a capsule, cylinder, sphere \
             or box",
            extension.map_or("a file without extension".into(), |e| format!(".{e}"))
        ));
    }
    let size = std::fs::metadata(path)
        .map_err(|e| format!("cannot read {shown}: {e}"))?
        .len();
    if size > MAX_MESH_BYTES {
        return Err(format!(
            "{shown}: at most {MAX_MESH_BYTES} bytes, got {size}"
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let vertices = stl_vertices(bytes).map_err(|e| format!("{shown}: not an STL file: {e}"))?;
    if vertices.is_empty() {
        return Err(format!("{shown}: the mesh has no triangles"));
    }
    let scale = Vector3::from(scale);
    vertices
        .into_iter()
        .map(|v| {
            let p = Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64).component_mul(&scale);
            if p.iter().all(|x| x.is_finite()) {
                Ok(p)
            } else {
                Err(format!("{shown}: a vertex is not finite: {p:?}"))
            }
        })
        .collect()
}

/// The distinct vertices of an STL document. A file whose length is that of a binary STL with the
/// triangle count in its header (84 + 50·n bytes) is binary even when its 80-byte header starts
/// with "solid" (as CAD exporters write, and `stl_io` alone would take for ASCII); an ASCII file
/// opening with a bare "solid" line gets a name, which `stl_io` needs.
fn stl_vertices(mut bytes: Vec<u8>) -> std::io::Result<Vec<[f32; 3]>> {
    let count = bytes
        .get(80..84)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64);
    if count.is_some_and(|n| bytes.len() as u64 == 84 + 50 * n) {
        // The header is free text: blanked, it cannot be mistaken for ASCII.
        bytes[..5].fill(0);
    } else if bytes.starts_with(b"solid") && !bytes.starts_with(b"solid ") {
        bytes.splice(..5, b"solid mesh".iter().copied());
    }
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes))?;
    Ok(mesh.vertices.into_iter().map(|v| v.0).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn distance_point_segment(p: &Vector3<f64>, c: &FittedCapsule) -> f64 {
        let ab = c.b - c.a;
        let t = if ab.norm_squared() > 0.0 {
            ((p - c.a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (c.a + t * ab)).norm()
    }

    fn contains(c: &FittedCapsule, points: &[Vector3<f64>]) -> Result<(), String> {
        let scale = points.iter().map(|p| p.norm()).fold(1.0, f64::max);
        for p in points {
            let d = distance_point_segment(p, c);
            if d > c.radius + 1e-12 * scale {
                return Err(format!(
                    "{p:?} is {d} from the segment, radius {}",
                    c.radius
                ));
            }
        }
        Ok(())
    }

    fn point() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        /// Every vertex lies inside the fitted capsule, for clouds of any shape: stretched,
        /// moved and turned (the stretch and shift make long, flat and off-centre clouds).
        #[test]
        fn the_fitted_capsule_contains_every_vertex(
            points in prop::collection::vec(point(), 1..60),
            stretch in (0.01..5.0f64, 0.01..5.0f64, 0.01..5.0f64),
            shift in point(),
            turn in point(),
        ) {
            let rotation = nalgebra::Rotation3::new(turn * 3.0);
            let points: Vec<Vector3<f64>> = points
                .iter()
                .map(|p| rotation * p.component_mul(&Vector3::new(stretch.0, stretch.1, stretch.2)) + shift * 10.0)
                .collect();
            let capsule = fit_capsule_points(&points).unwrap();
            prop_assert!(capsule.radius.is_finite() && capsule.radius >= 0.0);
            if let Err(e) = contains(&capsule, &points) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    fn ring(z: f64, radius: f64, n: usize) -> impl Iterator<Item = Vector3<f64>> {
        (0..n).map(move |k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vector3::new(radius * a.cos(), radius * a.sin(), z)
        })
    }

    fn ends_along_z(c: &FittedCapsule) -> (f64, f64) {
        assert!(c.a.xy().norm() < 1e-12 && c.b.xy().norm() < 1e-12, "{c:?}");
        (c.a.z.min(c.b.z), c.a.z.max(c.b.z))
    }

    /// A tessellated cylinder's rims are on the radius: no shortening, the primitive's capsule
    /// (to 1e-8: sᵢ = √(r² − dᵢ²) turns dᵢ's rounding of 1e-17 into 1e-9).
    #[test]
    fn a_tessellated_cylinder_gives_its_axis_span_and_radius() {
        let points: Vec<_> = ring(-0.2, 0.05, 16).chain(ring(0.2, 0.05, 16)).collect();
        let c = fit_capsule_points(&points).unwrap();
        let (lo, hi) = ends_along_z(&c);
        assert!((lo + 0.2).abs() < 1e-8 && (hi - 0.2).abs() < 1e-8, "{c:?}");
        assert!((c.radius - 0.05).abs() < 1e-12, "{c:?}");
    }

    /// A tessellated capsule (a cylinder and its two hemispheres) is fitted as itself: the ends
    /// move in from the poles to the hemispheres' centres.
    #[test]
    fn a_tessellated_capsule_is_fitted_as_itself() {
        let (r, half) = (0.05, 0.2);
        let mut points: Vec<_> = ring(-half, r, 24).chain(ring(half, r, 24)).collect();
        for k in 1..6 {
            let polar = std::f64::consts::FRAC_PI_2 * k as f64 / 6.0;
            points.extend(ring(half + r * polar.sin(), r * polar.cos(), 24));
            points.extend(ring(-half - r * polar.sin(), r * polar.cos(), 24));
        }
        points.push(Vector3::new(0.0, 0.0, half + r));
        points.push(Vector3::new(0.0, 0.0, -half - r));
        let c = fit_capsule_points(&points).unwrap();
        let (lo, hi) = ends_along_z(&c);
        assert!(
            (lo + half).abs() < 1e-9 && (hi - half).abs() < 1e-9,
            "{c:?}"
        );
        assert!((c.radius - r).abs() < 1e-12, "{c:?}");
    }

    /// Points on a sphere: the segment shrinks to its centre.
    #[test]
    fn a_sphere_of_points_gives_a_ball() {
        let mut points = vec![Vector3::new(0.0, 0.0, 0.3), Vector3::new(0.0, 0.0, -0.3)];
        for k in 1..8 {
            let polar = std::f64::consts::PI * k as f64 / 8.0 - std::f64::consts::FRAC_PI_2;
            points.extend(ring(0.3 * polar.sin(), 0.3 * polar.cos(), 12));
        }
        let c = fit_capsule_points(&points).unwrap();
        assert!((c.a - c.b).norm() < 1e-9, "{c:?}");
        assert!(c.a.norm() < 1e-9 && (c.radius - 0.3).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn one_point_is_a_ball_of_radius_zero() {
        let p = Vector3::new(1.0, 2.0, 3.0);
        let c = fit_capsule_points(&[p]).unwrap();
        assert_eq!((c.a, c.b, c.radius), (p, p, 0.0));
        assert_eq!(fit_capsule_points(&[]), None);
    }

    const TRIANGLE_ASCII: &str = "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  \
                                  vertex 0 2 0\n endloop\nendfacet\nendsolid x\n";

    fn binary_stl(header: &[u8]) -> Vec<u8> {
        let mut bytes = vec![0u8; 80];
        bytes[..header.len()].copy_from_slice(header);
        bytes.extend(1u32.to_le_bytes());
        for v in [[0.0f32; 3], [0.0; 3], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for x in v {
                bytes.extend(x.to_le_bytes());
            }
        }
        bytes.extend([0, 0]);
        bytes
    }

    /// Binary STL (also with a header that starts with "solid", as CAD exporters write) and
    /// ASCII STL (also with a bare "solid" line) give the same vertices.
    #[test]
    fn stl_is_read_binary_and_ascii() {
        let expected = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        for bytes in [
            binary_stl(b""),
            binary_stl(b"solid part exported by CAD"),
            format!("solid x\n{TRIANGLE_ASCII}").into_bytes(),
            format!("solid\n{TRIANGLE_ASCII}").into_bytes(),
        ] {
            let mut got = stl_vertices(bytes).unwrap();
            got.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let mut want = expected.clone();
            want.sort_by(|a, b| a.partial_cmp(b).unwrap());
            assert_eq!(got, want);
        }
        assert!(stl_vertices(b"solid x\nfacet nonsense".to_vec()).is_err());
        assert!(stl_vertices(vec![1, 2, 3]).is_err());
    }

    #[test]
    fn mesh_paths_resolve_beside_the_urdf() {
        let dir = Path::new("/robots/arm");
        assert_eq!(
            resolve_mesh_path("meshes/link2.stl", Some(dir)),
            Ok(PathBuf::from("/robots/arm/meshes/link2.stl"))
        );
        assert_eq!(
            resolve_mesh_path("file:///meshes/link2.stl", Some(dir)),
            Ok(PathBuf::from("/meshes/link2.stl"))
        );
        for (name, words) in [
            ("package://arm/meshes/link2.stl", "package://"),
            ("file://meshes/link2.stl", "absolute"),
            ("https://example.org/link2.stl", "only files"),
        ] {
            let e = resolve_mesh_path(name, Some(dir)).unwrap_err();
            assert!(e.contains(words) && e.contains(name), "{e}");
        }
        let e = resolve_mesh_path("link2.stl", None).unwrap_err();
        assert!(
            e.contains("beside the URDF") && e.contains("cylinder"),
            "{e}"
        );
    }
}
