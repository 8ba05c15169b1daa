//! # meshmorph-cluster
//!
//! A morph over the ranks of an MPI run (`mpirun -n K meshmorph morph ...`), with
//! the feature `mpi` (rsmpi, on the system's MPI): every rank reads the mesh and
//! the motion and fits the same field, evaluates it at the points it owns (the
//! points of its piece along the Hilbert curve, [`meshmorph_partition`]), and
//! after each increment gets every point's new position from its owner
//! ([`meshmorph_morph::shared`]); then each rank writes its own piece of a
//! `.pvtu`, and rank 0 the index. The fit is made on every rank, over the sources:
//! for RBF-MSA a tenth of the morph of the scale case's million points, for the
//! Delaunay graph with its interior nodes half (BENCHMARKS.md), so that is where a
//! fit made once and broadcast would pay first.
//!
//! Without the feature, [`Cluster::init`] only tells a process an MPI launcher
//! started from one started alone, so that a build without MPI refuses to run
//! under `mpirun` rather than have every rank write the same files.

use meshmorph_core::Mesh;

/// Why a run over several processes cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    #[error(
        "started by an MPI launcher as one of {0} processes, but this meshmorph was built \
         without MPI (build it with the mpi feature), so every process would write the same \
         files (a meshmorph that an MPI program runs as a child: set MESHMORPH_MPI=off)"
    )]
    NoMpi(usize),
    #[error("MPI did not start")]
    NotStarted,
    #[error("another rank failed")]
    AnotherRankFailed,
}

/// The variable that, set to `off`, makes meshmorph ignore an MPI launcher's
/// variables: for a meshmorph that an MPI program (an mpi4py script, say) runs as a
/// child, which inherits them.
pub const MPI_VARIABLE: &str = "MESHMORPH_MPI";

/// How many processes the MPI launcher that started this one started, when one
/// did (Open MPI's `OMPI_COMM_WORLD_SIZE`, MPICH's and Slurm's PMI `PMI_SIZE`),
/// unless [`MPI_VARIABLE`] is `off`.
pub fn launched_ranks() -> Option<usize> {
    if std::env::var(MPI_VARIABLE).as_deref() == Ok("off") {
        return None;
    }
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.trim().parse().ok())
}

/// The points each of `ranks` ranks owns: the points of its piece of the mesh
/// along the Hilbert curve, a point its pieces share owned by the lowest rank.
/// The same on every rank, as the mesh is.
pub fn owners(
    mesh: &Mesh,
    ranks: usize,
) -> Result<Vec<Vec<usize>>, meshmorph_partition::PartitionError> {
    Ok(owners_of(mesh, &meshmorph_partition::assign(mesh, ranks)?))
}

/// [`owners`] of the pieces `shares`, one per rank.
pub fn owners_of(mesh: &Mesh, shares: &[meshmorph_partition::Share]) -> Vec<Vec<usize>> {
    let ranks = shares.len();
    let n = mesh.points().len();
    let mut owner = vec![usize::MAX; n];
    let starts = meshmorph_partition::block_starts(mesh);
    for (rank, share) in shares.iter().enumerate().rev() {
        for &c in &share.cells {
            let (b, i) = meshmorph_partition::locate(&starts, c);
            for &p in mesh.cells()[b].cell(i) {
                owner[p] = rank;
            }
        }
        for &p in &share.loose_points {
            owner[p] = rank;
        }
    }
    let mut out = vec![Vec::new(); ranks];
    for (p, &r) in owner.iter().enumerate() {
        if let Some(list) = out.get_mut(r) {
            list.push(p);
        }
    }
    out
}

#[cfg(feature = "mpi")]
mod mpi_run;
#[cfg(feature = "mpi")]
pub use mpi_run::{Cluster, Sharing};

/// Without MPI: never more than one process.
#[cfg(not(feature = "mpi"))]
pub enum Cluster {}

#[cfg(not(feature = "mpi"))]
impl Cluster {
    /// `None`: this build runs alone; an error when an MPI launcher started
    /// several copies of it.
    pub fn init() -> Result<Option<Cluster>, ClusterError> {
        match launched_ranks() {
            Some(n) if n > 1 => Err(ClusterError::NoMpi(n)),
            _ => Ok(None),
        }
    }
    pub fn rank(&self) -> usize {
        match *self {}
    }
    pub fn size(&self) -> usize {
        match *self {}
    }
    pub fn agree(&self, _ok: bool) -> bool {
        match *self {}
    }
    pub fn bytes_sent(&self) -> u64 {
        match *self {}
    }
    pub fn sharing(
        &self,
        _mesh: &Mesh,
    ) -> Result<Sharing<'_>, meshmorph_partition::PartitionError> {
        match *self {}
    }
}

/// Without MPI there is nothing to share: no value of this type is ever made.
#[cfg(not(feature = "mpi"))]
pub struct Sharing<'a> {
    never: Cluster,
    lives: std::marker::PhantomData<&'a Cluster>,
    pub own: Vec<usize>,
}

#[cfg(not(feature = "mpi"))]
impl Sharing<'_> {
    pub fn summary(
        &self,
        _mesh: &Mesh,
    ) -> Result<meshmorph_quality::Summary, meshmorph_partition::PartitionError> {
        let _ = self.lives;
        match self.never {}
    }
}

#[cfg(not(feature = "mpi"))]
impl Cluster {
    pub fn summary_of_all(&self, _mine: meshmorph_quality::Summary) -> meshmorph_quality::Summary {
        match *self {}
    }
    pub fn distortion_of_all(
        &self,
        _mine: meshmorph_quality::distortion::Distortion,
    ) -> meshmorph_quality::distortion::Distortion {
        match *self {}
    }
}

#[cfg(not(feature = "mpi"))]
impl meshmorph_morph::shared::Collective for Cluster {
    fn any(&self, _flags: &mut [bool]) {
        match *self {}
    }
    fn all_gather(&self, _mine: &[u8]) -> Vec<Vec<u8>> {
        match *self {}
    }
}

#[cfg(not(feature = "mpi"))]
impl meshmorph_morph::shared::Gather for Sharing<'_> {
    fn gather(&self, _own: &[[f64; 3]], _all: &mut [[f64; 3]]) {
        match self.never {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, CellType, MeshParts};

    #[test]
    fn every_point_has_one_owner_and_owners_hold_their_pieces() {
        let n = 6;
        let m = n + 1;
        let points: Vec<[f64; 3]> = (0..m * m)
            .map(|k| [(k % m) as f64, (k / m) as f64, 0.0])
            .collect();
        let mut conn = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let at = |i: usize, j: usize| j * m + i;
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("mesh");
        let owned = owners(&mesh, 3).expect("owners");
        let mut seen = vec![0; mesh.points().len()];
        for list in &owned {
            assert!(!list.is_empty());
            for &p in list {
                seen[p] += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
    }
}
