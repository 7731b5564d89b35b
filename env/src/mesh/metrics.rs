use std::collections::HashMap;

use super::TriMesh;

/// Combinatorial facts about a mesh's surface, used to decide whether it bounds a solid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshTopology {
    /// Undirected edges used by exactly one triangle (holes).
    pub boundary_edges: usize,
    /// Undirected edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Directed edges used twice in the same direction: neighbours wound inconsistently.
    pub misoriented_edges: usize,
    /// Triangles with a repeated vertex index.
    pub degenerate_triangles: usize,
    /// Connected components by shared edges.
    pub components: usize,
    /// V − E + F over the referenced vertices; 2 per sphere-like closed component.
    pub euler_characteristic: i64,
    /// Whether the signed volume is positive (outward winding).
    pub outward: bool,
}

impl MeshTopology {
    /// Computes the report for `mesh`.
    pub fn of(mesh: &TriMesh) -> Self {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3);
        let mut degenerate = 0;
        for t in &mesh.triangles {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                degenerate += 1;
                continue;
            }
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        let mut undirected: HashMap<(u32, u32), u32> = HashMap::with_capacity(directed.len());
        let mut misoriented = 0;
        for (&(a, b), &n) in &directed {
            if n > 1 {
                misoriented += 1;
            }
            *undirected.entry((a.min(b), a.max(b))).or_default() += n;
        }
        let boundary = undirected.values().filter(|&&n| n == 1).count();
        let non_manifold = undirected.values().filter(|&&n| n > 2).count();

        // Components by union-find over edges.
        let mut parent: HashMap<u32, u32> = HashMap::new();
        fn find(p: &mut HashMap<u32, u32>, x: u32) -> u32 {
            let mut r = x;
            while let Some(&q) = p.get(&r) {
                if q == r {
                    break;
                }
                r = q;
            }
            p.insert(x, r);
            r
        }
        for &(a, b) in undirected.keys() {
            parent.entry(a).or_insert(a);
            parent.entry(b).or_insert(b);
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent.insert(rb, ra);
            }
        }
        let verts: Vec<u32> = parent.keys().copied().collect();
        let mut roots = std::collections::HashSet::new();
        for v in verts {
            roots.insert(find(&mut parent, v));
        }
        let faces = (mesh.triangles.len() - degenerate) as i64;
        MeshTopology {
            boundary_edges: boundary,
            non_manifold_edges: non_manifold,
            misoriented_edges: misoriented,
            degenerate_triangles: degenerate,
            components: roots.len(),
            euler_characteristic: parent.len() as i64 - undirected.len() as i64 + faces,
            outward: mesh.volume() > 0.0,
        }
    }

    /// Closed, manifold, consistently and outwardly oriented: the mesh bounds a solid.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.misoriented_edges == 0
            && self.degenerate_triangles == 0
            && self.outward
    }
}
