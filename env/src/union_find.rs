//! The root-finding half of a union-find over `u32` indices, shared by the mesh and cloud graphs.

/// The root of `x` in the forest `parent` (a root is its own parent), halving the path on the way.
pub(crate) fn find_root(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}
