//! The unit meshes of [`crate::scene::Mesh`] as triangle lists with normals (CPU side).

use std::f32::consts::{PI, TAU};

/// One vertex: position and outward normal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position.
    pub pos: [f32; 3],
    /// Unit outward normal.
    pub normal: [f32; 3],
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Counter-clockwise triangles seen from outside.
    pub indices: Vec<u32>,
}

impl MeshData {
    fn push(&mut self, pos: [f32; 3], normal: [f32; 3]) -> u32 {
        let i = self.vertices.len() as u32;
        self.vertices.push(Vertex { pos, normal });
        i
    }
}

/// A UV sphere of radius 1 with `rings` latitude bands and `segments` longitude steps.
pub fn sphere(rings: u32, segments: u32) -> MeshData {
    let mut m = MeshData::default();
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        let (st, ct) = theta.sin_cos();
        for s in 0..=segments {
            let phi = TAU * s as f32 / segments as f32;
            let (sp, cp) = phi.sin_cos();
            let p = [st * cp, ct, -st * sp];
            m.push(p, p);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + row;
            m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m
}

/// A closed cylinder of radius 1 from y = −1 to y = 1 with `segments` sides.
pub fn cylinder(segments: u32) -> MeshData {
    let mut m = MeshData::default();
    for s in 0..=segments {
        let phi = TAU * s as f32 / segments as f32;
        let (sp, cp) = phi.sin_cos();
        let n = [cp, 0.0, -sp];
        m.push([cp, -1.0, -sp], n);
        m.push([cp, 1.0, -sp], n);
    }
    for s in 0..segments {
        let a = 2 * s;
        m.indices
            .extend_from_slice(&[a, a + 2, a + 1, a + 1, a + 2, a + 3]);
    }
    for (y, ny) in [(1.0_f32, 1.0_f32), (-1.0, -1.0)] {
        let c = m.push([0.0, y, 0.0], [0.0, ny, 0.0]);
        let first = m.vertices.len() as u32;
        for s in 0..=segments {
            let phi = TAU * s as f32 / segments as f32;
            let (sp, cp) = phi.sin_cos();
            m.push([cp, y, -sp], [0.0, ny, 0.0]);
        }
        for s in 0..segments {
            let (a, b) = (first + s, first + s + 1);
            if ny > 0.0 {
                m.indices.extend_from_slice(&[c, a, b]);
            } else {
                m.indices.extend_from_slice(&[c, b, a]);
            }
        }
    }
    m
}

/// The cube from −1 to 1, flat-shaded (4 vertices per face).
pub fn cube() -> MeshData {
    let mut m = MeshData::default();
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (n, u, v) in faces {
        let corner = |su: f32, sv: f32| {
            [
                n[0] + su * u[0] + sv * v[0],
                n[1] + su * u[1] + sv * v[1],
                n[2] + su * u[2] + sv * v[2],
            ]
        };
        let a = m.push(corner(-1.0, -1.0), n);
        m.push(corner(1.0, -1.0), n);
        m.push(corner(1.0, 1.0), n);
        m.push(corner(-1.0, 1.0), n);
        m.indices
            .extend_from_slice(&[a, a + 1, a + 2, a, a + 2, a + 3]);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    /// Every non-degenerate triangle winds counter-clockwise seen from outside: its face
    /// normal points the way of its vertices' normals.
    fn check_winding(m: &MeshData) {
        for t in m.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.vertices[t[k] as usize]);
            let n = cross(sub(b.pos, a.pos), sub(c.pos, a.pos));
            if dot(n, n) < 1e-10 {
                continue; // the sphere's poles
            }
            let avg = [0, 1, 2].map(|k| a.normal[k] + b.normal[k] + c.normal[k]);
            assert!(dot(n, avg) > 0.0, "triangle {t:?} winds inward");
        }
    }

    #[test]
    fn unit_meshes_have_unit_size_and_outward_triangles() {
        let s = sphere(12, 24);
        assert!(
            s.vertices
                .iter()
                .all(|v| (dot(v.pos, v.pos) - 1.0).abs() < 1e-5)
        );
        check_winding(&s);
        let c = cylinder(24);
        assert!(c.vertices.iter().all(|v| v.pos[1].abs() <= 1.0 + 1e-6));
        check_winding(&c);
        let b = cube();
        assert_eq!((b.vertices.len(), b.indices.len()), (24, 36));
        assert!(
            b.vertices
                .iter()
                .flat_map(|v| v.pos)
                .all(|x| x.abs() == 1.0)
        );
        check_winding(&b);
    }
}
