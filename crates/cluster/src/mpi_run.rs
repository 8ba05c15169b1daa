//! The MPI side (rsmpi): the world's ranks, their agreement, and the collective of
//! a shared morph (an or-reduction of flags, an all-gather of the points each
//! rank owns).

use std::cell::Cell;

use meshmorph_core::Mesh;
use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use crate::{launched_ranks, ClusterError};

/// This process's place among the ranks of an MPI run.
pub struct Cluster {
    /// MPI stays up while this lives (dropping it finalises MPI).
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
    sent: Cell<u64>,
}

impl Cluster {
    /// MPI started when an MPI launcher started this process as one of several;
    /// `None` when it runs alone (no MPI is started then).
    pub fn init() -> Result<Option<Cluster>, ClusterError> {
        if launched_ranks().is_none_or(|n| n < 2) {
            return Ok(None);
        }
        // One thread at a time calls MPI (the morph may run on a rayon thread).
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Serialized)
            .ok_or(ClusterError::NotStarted)?;
        let world = universe.world();
        if world.size() < 2 {
            return Ok(None);
        }
        Ok(Some(Cluster {
            _universe: universe,
            world,
            sent: Cell::new(0),
        }))
    }

    pub fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    pub fn size(&self) -> usize {
        self.world.size() as usize
    }

    /// Whether every rank says `ok` (each rank must call this the same number of
    /// times, in the same places).
    pub fn agree(&self, ok: bool) -> bool {
        let mine = u8::from(ok);
        let mut all = 0u8;
        self.world
            .all_reduce_into(&mine, &mut all, SystemOperation::min());
        all == 1
    }

    /// The bytes this rank has sent in the gathers so far.
    pub fn bytes_sent(&self) -> u64 {
        self.sent.get()
    }

    /// This rank's share of a morph of `mesh` (see [`crate::owners`]).
    pub fn sharing(&self, mesh: &Mesh) -> Result<Sharing<'_>, meshmorph_partition::PartitionError> {
        let mut shares = meshmorph_partition::assign(mesh, self.size())?;
        let owners = crate::owners_of(mesh, &shares);
        let counts: Vec<i32> = owners.iter().map(|o| (3 * o.len()) as i32).collect();
        let displs = offsets(&counts);
        let own = owners[self.rank()].clone();
        Ok(Sharing {
            cluster: self,
            piece: shares.swap_remove(self.rank()),
            owners,
            counts,
            displs,
            own,
        })
    }
}

/// A rank's share of a morph: its own points, and everyone's (to put gathered
/// positions where they belong).
pub struct Sharing<'a> {
    cluster: &'a Cluster,
    /// This rank's cells (and loose points), whose quality it measures.
    piece: meshmorph_partition::Share,
    owners: Vec<Vec<usize>>,
    counts: Vec<i32>,
    displs: Vec<i32>,
    /// This rank's points, ascending.
    pub own: Vec<usize>,
}

impl Sharing<'_> {
    /// The quality summary of `mesh` (this morph's, its points where they are),
    /// each rank measuring the cells of its piece and the ranks' figures reduced
    /// ([`Cluster::summary_of_all`]).
    pub fn summary(
        &self,
        mesh: &Mesh,
    ) -> Result<meshmorph_quality::Summary, meshmorph_partition::PartitionError> {
        let piece = meshmorph_partition::extract(mesh, &self.piece)?;
        Ok(self
            .cluster
            .summary_of_all(meshmorph_quality::summary(&piece)))
    }
}

impl Cluster {
    /// Every rank's quality summary of its own cells made one: the least scaled
    /// Jacobian of all, the inverted and measured cells summed.
    pub fn summary_of_all(&self, mine: meshmorph_quality::Summary) -> meshmorph_quality::Summary {
        let least = mine.min_scaled_jacobian.unwrap_or(f64::INFINITY);
        let mut all_least = 0.0f64;
        self.world
            .all_reduce_into(&least, &mut all_least, SystemOperation::min());
        let counts = [mine.inverted as u64, mine.cells as u64];
        let mut all_counts = [0u64; 2];
        self.world
            .all_reduce_into(&counts[..], &mut all_counts[..], SystemOperation::sum());
        meshmorph_quality::Summary {
            min_scaled_jacobian: all_least.is_finite().then_some(all_least),
            inverted: all_counts[0] as usize,
            cells: all_counts[1] as usize,
        }
    }
}

impl Cluster {
    /// The whole mesh's distortion from every rank's of its part (each cell in one
    /// part; see [`meshmorph_quality::distortion::Distortion::combined`]).
    pub fn distortion_of_all(
        &self,
        mine: meshmorph_quality::distortion::Distortion,
    ) -> meshmorph_quality::distortion::Distortion {
        let mine = [
            mine.max_area_change,
            mine.mean_area_change,
            mine.max_shape_change,
            mine.mean_shape_change,
            mine.cells as f64,
            mine.degenerate as f64,
        ];
        let parts = meshmorph_morph::pieces::every(self, &mine)
            .into_iter()
            .map(|v| meshmorph_quality::distortion::Distortion {
                max_area_change: v[0],
                mean_area_change: v[1],
                max_shape_change: v[2],
                mean_shape_change: v[3],
                cells: v[4] as usize,
                degenerate: v[5] as usize,
            });
        meshmorph_quality::distortion::Distortion::combined(parts)
    }
}

impl meshmorph_morph::shared::Collective for Cluster {
    fn any(&self, flags: &mut [bool]) {
        // Every rank passes as many flags: none, and none calls MPI (which refuses
        // the dangling buffers of empty slices).
        if flags.is_empty() {
            return;
        }
        let mine: Vec<u8> = flags.iter().map(|&f| u8::from(f)).collect();
        let mut all = vec![0u8; mine.len()];
        self.world
            .all_reduce_into(&mine[..], &mut all[..], SystemOperation::max());
        self.sent.set(self.sent.get() + mine.len() as u64);
        for (f, a) in flags.iter_mut().zip(all) {
            *f = a == 1;
        }
    }

    fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        let size = self.size();
        let length = mine.len() as u64;
        let mut lengths = vec![0u64; size];
        self.world.all_gather_into(&length, &mut lengths[..]);
        // MPI counts are i32: a rank's part past 2 GiB goes in several rounds.
        const ROUND: u64 = 1 << 30;
        let mut out: Vec<Vec<u8>> = lengths
            .iter()
            .map(|&l| Vec::with_capacity(l as usize))
            .collect();
        let rounds = lengths.iter().map(|l| l.div_ceil(ROUND)).max().unwrap_or(0);
        for round in 0..rounds {
            let from = round * ROUND;
            let part = |l: u64| l.saturating_sub(from).min(ROUND);
            let counts: Vec<i32> = lengths.iter().map(|&l| part(l) as i32).collect();
            let displs = offsets(&counts);
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mine_part = &mine[(from.min(length) as usize)..((from + part(length)) as usize)];
            let mut everyone = vec![0u8; total];
            {
                let mut parts = PartitionMut::new(&mut everyone[..], counts.clone(), &displs[..]);
                self.world.all_gather_varcount_into(mine_part, &mut parts);
            }
            for (r, o) in out.iter_mut().enumerate() {
                let at = displs[r] as usize;
                o.extend_from_slice(&everyone[at..at + counts[r] as usize]);
            }
        }
        self.sent.set(self.sent.get() + length);
        out
    }
}

impl meshmorph_morph::shared::Gather for Sharing<'_> {
    fn gather(&self, own: &[[f64; 3]], all: &mut [[f64; 3]]) {
        let mine: Vec<f64> = own.iter().flatten().copied().collect();
        let total: usize = self.counts.iter().map(|&c| c as usize).sum();
        let mut everyone = vec![0.0f64; total];
        {
            let mut parts =
                PartitionMut::new(&mut everyone[..], self.counts.clone(), &self.displs[..]);
            self.cluster
                .world
                .all_gather_varcount_into(&mine[..], &mut parts);
        }
        self.cluster
            .sent
            .set(self.cluster.sent.get() + 8 * mine.len() as u64);
        for (r, list) in self.owners.iter().enumerate() {
            let from = self.displs[r] as usize;
            for (k, &p) in list.iter().enumerate() {
                let at = from + 3 * k;
                all[p] = [everyone[at], everyone[at + 1], everyone[at + 2]];
            }
        }
    }
}

/// Where each rank's run starts in a gathered buffer (MPI's displacements): the
/// running sum of the counts before it.
fn offsets(counts: &[i32]) -> Vec<i32> {
    counts
        .iter()
        .scan(0i32, |at, &c| {
            let d = *at;
            *at += c;
            Some(d)
        })
        .collect()
}
