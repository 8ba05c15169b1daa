//! # meshmorph-partition
//!
//! A mesh in pieces, and pieces back into one mesh: what a partitioned file
//! (`.pvtu`) and a run over several processes need.
//!
//! [`split`] cuts a mesh along the Hilbert curve through its cells' centroids
//! ([`hilbert`]): every cell whole in one piece, the points it needs copied into
//! that piece, the cuts placed so that the pieces hold about equal numbers of
//! points. A space-filling curve keeps each piece compact (few points on its
//! boundary) without a graph partitioner, and it is deterministic: the same mesh
//! gives the same pieces on every machine. Each piece carries each point's and
//! cell's position in the whole mesh (`GlobalPointIds`, `GlobalCellIds`, the names
//! VTK's `vtkGenerateGlobalIds` gives them), so [`join`] gives the mesh back as
//! it was, points and cells in their order, every field, id and set.
//!
//! [`join`] also takes pieces written by other programs: see [`join`]'s module
//! for how it matches their points.
//!
//! # References
//! J. Skilling, "Programming the Hilbert curve", AIP Conf. Proc. 707 (2004) 381.
//! J. R. Pilkington and S. B. Baden, "Dynamic partitioning of non-uniform
//! structured workloads with spacefilling curves", IEEE TPDS 7 (1996) 288: cutting
//! a curve's order into equal runs as a partitioner.

pub mod hilbert;
mod join;
mod runs;
mod split;

pub use join::{join, join_part, Joined};
pub use split::{assign, block_starts, extract, locate, split, Share};

use meshmorph_core::MeshError;

/// Why a mesh could not be split or its pieces joined.
#[derive(Debug, thiserror::Error)]
pub enum PartitionError {
    #[error("{pieces} pieces cannot be cut from {items} cells and loose points")]
    Pieces { pieces: usize, items: usize },
    #[error("a piece of {0} points is more than this partitioner numbers")]
    TooLarge(usize),
    #[error("no pieces to join")]
    NoPieces,
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod testutil;
